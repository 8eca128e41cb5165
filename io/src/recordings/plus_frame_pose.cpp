// Where a PLUS frame lies: its tracker transforms (and their status fields) chained with the
// calibration's ImageToProbe, split into a rigid pose and the pixel spacing.

#include "echoslice/io/recordings/plus_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "echoslice/io/core/scan.hpp"
#include "plus_header.hpp"

namespace echoslice::io {

namespace {

Result<glm::dmat4> transform_of(const std::map<std::string, std::string>& fields,
                                const std::string& name, const std::string& where) {
  auto it = fields.find(name);
  if (it == fields.end()) return Error{fmt::format("{}: no {}", where, name)};
  auto values = detail::numbers(it->second);
  if (!values || values->size() != 16) {
    return Error{fmt::format("{}: {} must be 16 numbers, is \"{:.80}\"", where, name, it->second)};
  }
  glm::dmat4 m(1.0);
  for (int i = 0; i < 16; ++i) set_pose_element(m, i, (*values)[static_cast<std::size_t>(i)]);
  return m;
}

// A status field that is absent counts as OK (PLUS omits it for some devices).
Status status_ok(const std::map<std::string, std::string>& fields, const std::string& name,
                 const std::string& where) {
  auto it = fields.find(name);
  if (it == fields.end() || it->second == "OK") return Success{};
  return Error{fmt::format("{}: {} is {} (only OK frames are used)", where, name, it->second)};
}

}  // namespace

PlusFramePose plus_frame_pose(const glm::dmat4& probe_to_reference_mm,
                              const glm::dmat4& image_to_probe_mm) {
  PlusFramePose out;
  const glm::dmat4 image_to_reference_mm = probe_to_reference_mm * image_to_probe_mm;
  out.image_to_reference_mm = image_to_reference_mm;
  const glm::dvec3 c0(image_to_reference_mm[0]);
  const glm::dvec3 c1(image_to_reference_mm[1]);
  const glm::dvec3 c2(image_to_reference_mm[2]);
  // The scale is the calibration's: trackers are rigid, and their six-digit matrices would
  // otherwise make every frame's spacing differ in the seventh digit.
  out.spacing_m = {glm::length(glm::dvec3(image_to_probe_mm[0])) / 1000.0,
                   glm::length(glm::dvec3(image_to_probe_mm[1])) / 1000.0};
  const glm::dvec3 a = glm::normalize(c0);
  const glm::dvec3 b = glm::normalize(c1);
  out.shear_deg = 90.0 - std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * 180.0 / M_PI;
  // a + b and a − b are perpendicular for unit a, b; their bisectors are the nearest
  // perpendicular pair, each axis turned by half the shear.
  const glm::dvec3 p = glm::normalize(a + b);
  const glm::dvec3 q = glm::normalize(a - b);
  const glm::dvec3 e0 = glm::normalize(p + q);
  const glm::dvec3 e1 = glm::normalize(p - q);
  glm::dvec3 e2 = glm::cross(e0, e1);
  if (glm::dot(e2, c2) < 0.0) e2 = -e2;
  out.pose = glm::dmat4(1.0);
  out.pose[0] = glm::dvec4(e0, 0.0);
  out.pose[1] = glm::dvec4(e1, 0.0);
  out.pose[2] = glm::dvec4(e2, 0.0);
  out.pose[3] = glm::dvec4(glm::dvec3(image_to_reference_mm[3]) / 1000.0, 1.0);
  return out;
}

Result<PlusFramePose> PlusSequenceReader::frame_pose(std::size_t i) const {
  const auto& fields = frames_.at(i);
  const std::string where = fmt::format("{}: frame {}", file_.string(), i);
  if (Status image = status_ok(fields, "ImageStatus", where); !image) return image.error();
  glm::dmat4 probe_to_reference(1.0);
  if (fields.count("ProbeToTrackerTransform") && fields.count("ReferenceToTrackerTransform")) {
    for (const char* name :
         {"ProbeToTrackerTransformStatus", "ReferenceToTrackerTransformStatus"}) {
      if (Status ok = status_ok(fields, name, where); !ok) return ok.error();
    }
    auto probe = transform_of(fields, "ProbeToTrackerTransform", where);
    if (!probe) return probe.error();
    auto reference = transform_of(fields, "ReferenceToTrackerTransform", where);
    if (!reference) return reference.error();
    if (std::abs(glm::determinant(reference.value())) < 1e-12) {
      return Error{fmt::format("{}: ReferenceToTrackerTransform is singular", where)};
    }
    probe_to_reference = glm::inverse(reference.value()) * probe.value();
  } else if (fields.count("ProbeToReferenceTransform")) {
    if (Status ok = status_ok(fields, "ProbeToReferenceTransformStatus", where); !ok) {
      return ok.error();
    }
    auto direct = transform_of(fields, "ProbeToReferenceTransform", where);
    if (!direct) return direct.error();
    probe_to_reference = direct.value();
  } else {
    return Error{
        fmt::format("{}: no ProbeToTrackerTransform with ReferenceToTrackerTransform, nor "
                    "ProbeToReferenceTransform",
                    where)};
  }
  glm::dmat4 image_to_probe(1.0);
  if (calibration_) {
    image_to_probe = calibration_->image_to_probe_mm;
  } else {
    image_to_probe[0][0] = element_spacing_mm_[0];
    image_to_probe[1][1] = element_spacing_mm_[1];
  }
  return plus_frame_pose(probe_to_reference, image_to_probe);
}

}  // namespace echoslice::io
