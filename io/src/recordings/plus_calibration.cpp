#include "echoslice/io/recordings/plus_calibration.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <pugixml.hpp>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::io {

namespace {

// Whitespace-separated numbers of an attribute; none when any is not a finite number.
std::optional<std::vector<double>> numbers_of(const char* text) {
  std::istringstream in(text);
  std::vector<double> values;
  std::string word;
  while (in >> word) {
    char* end = nullptr;
    const double value = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0' || !std::isfinite(value)) return std::nullopt;
    values.push_back(value);
  }
  return values;
}

// An optional attribute of `count` numbers; an Error when present but malformed.
Result<std::optional<std::vector<double>>> attribute_numbers(const pugi::xml_node& node,
                                                             const char* name, std::size_t count,
                                                             const std::filesystem::path& file) {
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) return std::optional<std::vector<double>>{};
  auto values = numbers_of(attribute.value());
  if (!values || values->size() != count) {
    return Error{fmt::format("{}: <{}> {}=\"{}\" must be {} number{}", file.string(), node.name(),
                             name, attribute.value(), count, count == 1 ? "" : "s")};
  }
  return std::optional<std::vector<double>>(std::move(*values));
}

}  // namespace

bool PlusFan::contains(double x_px, double y_px) const {
  const double dx = x_px - origin_px[0];
  const double dy = y_px - origin_px[1];
  const double radius = std::hypot(dx, dy);
  if (radius < radius_start_px || radius > radius_stop_px) return false;
  const double angle_deg = std::atan2(dx, dy) * 180.0 / M_PI;
  return angle_deg >= angle_start_deg && angle_deg <= angle_stop_deg;
}

Result<PlusCalibration> read_plus_calibration(const std::filesystem::path& xml_file) {
  pugi::xml_document document;
  const pugi::xml_parse_result parsed = document.load_file(xml_file.c_str());
  if (!parsed) {
    return Error{fmt::format("{}: not readable as XML at byte {}: {}", xml_file.string(),
                             parsed.offset, parsed.description())};
  }
  const pugi::xml_node root = document.child("PlusConfiguration");
  if (!root) {
    return Error{fmt::format("{}: no <PlusConfiguration> element (a PLUS device-set file has one)",
                             xml_file.string())};
  }
  PlusCalibration calibration;
  calibration.file = xml_file;

  pugi::xml_node image_to_probe;
  for (pugi::xml_node transform : root.child("CoordinateDefinitions").children("Transform")) {
    if (std::string(transform.attribute("From").value()) == "Image" &&
        std::string(transform.attribute("To").value()) == "Probe") {
      image_to_probe = transform;
    }
  }
  if (!image_to_probe) {
    return Error{fmt::format(
        "{}: no <CoordinateDefinitions><Transform From=\"Image\" To=\"Probe\"> (the probe "
        "calibration the pose chain needs)",
        xml_file.string())};
  }
  auto matrix = attribute_numbers(image_to_probe, "Matrix", 16, xml_file);
  if (!matrix) return matrix.error();
  if (!matrix.value()) {
    return Error{fmt::format("{}: <Transform From=\"Image\" To=\"Probe\"> has no Matrix attribute",
                             xml_file.string())};
  }
  for (int i = 0; i < 16; ++i) {
    set_pose_element(calibration.image_to_probe_mm, i, (**matrix)[static_cast<std::size_t>(i)]);
  }

  const pugi::xml_node reconstruction = root.child("VolumeReconstruction");
  if (reconstruction) {
    auto origin = attribute_numbers(reconstruction, "ClipRectangleOrigin", 2, xml_file);
    if (!origin) return origin.error();
    auto size = attribute_numbers(reconstruction, "ClipRectangleSize", 2, xml_file);
    if (!size) return size.error();
    if (size.value() && ((**size)[0] > 0 || (**size)[1] > 0)) {
      const std::vector<double> o = origin.value().value_or(std::vector<double>{0.0, 0.0});
      const std::vector<double>& s = **size;
      if (o[0] < 0 || o[1] < 0 || s[0] <= 0 || s[1] <= 0) {
        return Error{fmt::format(
            "{}: <VolumeReconstruction> clip rectangle origin ({}, {}) size ({}, {}) must have "
            "a non-negative origin and a positive size",
            xml_file.string(), o[0], o[1], s[0], s[1])};
      }
      calibration.clip_rect =
          PixelRect{static_cast<std::uint32_t>(o[0]), static_cast<std::uint32_t>(o[1]),
                    static_cast<std::uint32_t>(s[0]), static_cast<std::uint32_t>(s[1])};
    }
    // PLUS renamed the fan attributes; the old names are still read, the new ones win.
    auto angles = attribute_numbers(reconstruction, "FanAnglesDeg", 2, xml_file);
    if (!angles) return angles.error();
    if (!angles.value()) {
      angles = attribute_numbers(reconstruction, "FanAngles", 2, xml_file);
      if (!angles) return angles.error();
    }
    if (angles.value() && ((**angles)[0] != 0.0 || (**angles)[1] != 0.0)) {
      PlusFan fan;
      fan.angle_start_deg = std::min((**angles)[0], (**angles)[1]);
      fan.angle_stop_deg = std::max((**angles)[0], (**angles)[1]);
      auto fan_origin = attribute_numbers(reconstruction, "FanOriginPixel", 2, xml_file);
      if (!fan_origin) return fan_origin.error();
      if (!fan_origin.value()) {
        fan_origin = attribute_numbers(reconstruction, "FanOrigin", 2, xml_file);
        if (!fan_origin) return fan_origin.error();
      }
      if (fan_origin.value()) fan.origin_px = {(**fan_origin)[0], (**fan_origin)[1]};
      auto start = attribute_numbers(reconstruction, "FanRadiusStartPixel", 1, xml_file);
      if (!start) return start.error();
      if (start.value()) fan.radius_start_px = (**start)[0];
      auto stop = attribute_numbers(reconstruction, "FanRadiusStopPixel", 1, xml_file);
      if (!stop) return stop.error();
      if (!stop.value()) {
        stop = attribute_numbers(reconstruction, "FanDepth", 1, xml_file);
        if (!stop) return stop.error();
      }
      if (stop.value()) fan.radius_stop_px = (**stop)[0];
      if (fan.radius_stop_px <= fan.radius_start_px) {
        return Error{fmt::format(
            "{}: <VolumeReconstruction> fan radius stop {} must exceed its start {} (pixels)",
            xml_file.string(), fan.radius_stop_px, fan.radius_start_px)};
      }
      if (std::string(reconstruction.attribute("EnableFanAnglesAutoDetect").value()) == "TRUE") {
        calibration.warnings.push_back(fmt::format(
            "{}: EnableFanAnglesAutoDetect is not applied; the fan is clipped at FanAnglesDeg",
            xml_file.string()));
      }
      calibration.fan = fan;
    }
  }
  return calibration;
}

}  // namespace echoslice::io
