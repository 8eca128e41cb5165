// The renderer on a real GL context (EGL; llvmpipe in CI) against independent references:
// the analytic Beer–Lambert opacity of a known path, the CPU reference of
// docs/rendering.md (cpu_reference.cpp), invariants of the store (the parity layer, capacity
// changes), and a golden image.

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "cpu_reference.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"
#include "reference/image_compare.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::render {
namespace {

using echoslice::testing::expect_images_close;

class VolumeRendererGL : public testing::HeadlessGLTest {};

// A constant-intensity scan of 10 × 10 one-metre pixels in the vertical plane y = `y`:
// plane x → world x (0..10 m), plane y → world −z (0..−10 m).
io::Scan constant_scan(double y, double timestamp, std::uint8_t value) {
  io::Scan scan = testing::make_scan(10, 10);
  std::fill(scan.pixels.begin(), scan.pixels.end(), value);
  testing::place_in_vertical_plane(scan, y, timestamp);
  return scan;
}

// The unshaded model of docs/rendering.md; shading has tests of its own
// (shading_gl_test.cpp).
RenderSettings unshaded() {
  RenderSettings settings;
  settings.light.enabled = false;
  return settings;
}

TransferFunction constant_transfer(glm::dvec3 colour, double opacity, double reference_m) {
  return TransferFunction(reference_m,
                          {{0.0, glm::dvec4(colour, opacity)}, {1.0, glm::dvec4(colour, opacity)}});
}

TEST_F(VolumeRendererGL, ContextIsOpenGL45Core) {
  EXPECT_NE(context_->version().find("4.5"), std::string::npos) << context_->version();
  EXPECT_FALSE(context_->renderer().empty());
}

TEST_F(VolumeRendererGL, RefusesStoresAndScansBeyondTheTextureLimits) {
  const std::uint32_t side = VolumeRenderer::largest_scan_side();
  EXPECT_EQ(VolumeRenderer::largest_capacity(), side - 1);  // one layer is the parity layer
  try {
    VolumeRenderer too_big(side);
    FAIL() << "a store of " << side << " scans cannot have its parity layer";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("use at most"), std::string::npos) << error.what();
  }
  VolumeRenderer renderer(4);
  const io::Scan wide = testing::make_scan(side + 1, 2);
  const io::Status refused = renderer.insert(wide);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("exceed this OpenGL's largest 3D texture side"),
            std::string::npos)
      << refused.error().message;
  EXPECT_TRUE(renderer.store().empty());  // refused before it reached the store
  io::Scan fine = testing::make_scan(8, 6);
  fine.timestamp_s = 20.0;
  EXPECT_TRUE(renderer.insert(fine).ok());
}

TEST_F(VolumeRendererGL, SideOnStackGivesBeerLambertOpacityOfThePathLength) {
  VolumeRenderer renderer(16);
  for (int k = 0; k <= 10; ++k) ASSERT_TRUE(renderer.insert(constant_scan(k, 1.0 + k, 204)).ok());
  RenderSettings settings = unshaded();
  settings.width = 40;
  settings.height = 30;
  // Orthographic, looking along −x across the 10 m wide scans, perpendicular to the track.
  Camera camera;
  camera.eye = {30.0, 5.0, -5.0};
  camera.target = {5.0, 5.0, -5.0};
  camera.up = {0.0, 0.0, 1.0};
  camera.ortho_height_m = 16.0;
  settings.camera = camera;
  settings.planes = 40;
  settings.background = {0.0, 0.0, 0.2};
  const glm::dvec3 colour(1.0, 0.5, 0.25);
  settings.transfer = constant_transfer(colour, 0.1, 1.0);
  const io::RgbaImage image = renderer.render(settings);
  EXPECT_EQ(renderer.last_frame().planes, 40u);

  // Through 10 m at opacity 0.1 per metre: A = 1 − 0.9^10.
  const double a = 1.0 - std::pow(0.9, 10.0);
  int inside = 0;
  for (std::uint32_t j = 0; j < settings.height; ++j) {
    for (std::uint32_t i = 0; i < settings.width; ++i) {
      // Pixel centre in world (y, z): the view's right is −y... computed from the camera.
      const double x_ndc = 2.0 * (i + 0.5) / settings.width - 1.0;
      const double y_ndc = 1.0 - 2.0 * (j + 0.5) / settings.height;
      const double world_y = 5.0 - x_ndc * 8.0 * settings.width / settings.height;  // right = −y
      const double world_z = -5.0 + y_ndc * 8.0;
      const bool in_volume = world_y > 0.3 && world_y < 9.7 && world_z < -0.3 && world_z > -9.7;
      const bool outside = world_y < -0.3 || world_y > 10.3 || world_z > 0.3 || world_z < -10.3;
      const std::uint8_t* px = image.at(i, j);
      if (in_volume) {
        ++inside;
        const glm::dvec3 expected = colour * a + (1.0 - a) * settings.background;
        for (int c = 0; c < 3; ++c) {
          // ±1 level: 8-bit rounding of float results.
          EXPECT_NEAR(px[c], 255.0 * expected[c], 1.0) << "pixel " << i << "," << j << " c" << c;
        }
      } else if (outside) {
        EXPECT_EQ(px[0], 0);
        EXPECT_EQ(px[1], 0);
        EXPECT_EQ(px[2], 51);
      }
    }
  }
  EXPECT_GT(inside, 200);
}

TEST_F(VolumeRendererGL, PerspectiveRaysAreCorrectedForTheirSlant) {
  VolumeRenderer renderer(16);
  for (int k = 0; k <= 10; ++k) ASSERT_TRUE(renderer.insert(constant_scan(k, 1.0 + k, 255)).ok());
  RenderSettings settings = unshaded();
  settings.width = 33;
  settings.height = 25;
  Camera camera;
  camera.eye = {40.0, 5.0, -5.0};
  camera.target = {5.0, 5.0, -5.0};
  camera.vertical_fov_deg = 20.0;
  settings.camera = camera;
  settings.planes = 50;
  settings.transfer = constant_transfer({1.0, 1.0, 1.0}, 0.05, 1.0);
  const io::RgbaImage image = renderer.render(settings);
  const double tan_half = std::tan(10.0 * 3.14159265358979 / 180.0);
  int checked = 0;
  for (std::uint32_t j = 0; j < settings.height; ++j) {
    for (std::uint32_t i = 0; i < settings.width; ++i) {
      const double x_ndc = 2.0 * (i + 0.5) / settings.width - 1.0;
      const double y_ndc = 1.0 - 2.0 * (j + 0.5) / settings.height;
      const glm::dvec3 d(-1.0, -x_ndc * tan_half * settings.width / settings.height,
                         y_ndc * tan_half);
      // The ray crosses x = 10 … 0; it must stay inside y, z ∈ (0.3, 9.7) all the way.
      const double t_in = 30.0, t_out = 40.0;
      const glm::dvec3 enter = camera.eye + t_in * d, leave = camera.eye + t_out * d;
      auto ok = [](const glm::dvec3& p) {
        return p.y > 0.3 && p.y < 9.7 && p.z < -0.3 && p.z > -9.7;
      };
      if (!ok(enter) || !ok(leave)) continue;
      const double length = 10.0 * glm::length(d);  // path through the 10 m slab
      const double expected = 255.0 * (1.0 - std::pow(0.95, length));
      EXPECT_NEAR(image.at(i, j)[0], expected, 1.0) << i << "," << j;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

std::vector<io::Scan> synthetic_scans(io::SyntheticKind kind, io::SyntheticTrack track,
                                      std::uint32_t pings, std::uint32_t width,
                                      std::uint32_t height) {
  io::SyntheticOptions options;
  options.kind = kind;
  options.track = track;
  options.pings = pings;
  options.width = width;
  options.height = height;
  options.seed = 3;
  const io::SyntheticSurvey survey(options);
  std::vector<io::Scan> scans;
  for (std::uint32_t i = 0; i < pings; ++i) scans.push_back(survey.scan(i));
  return scans;
}

// Tolerances for comparing the GL frame (float) with the reference (double). Hexahedra
// between scans a few pixels or less apart cut planes in slivers; whether a pixel centre
// falls inside a sliver, and which of a sliver's nearly collinear points make its hull,
// flips with the last bits of a position, so single pixels may differ by a whole sliver's
// contribution. 4 × 4 averages cancel most of that coverage noise while any systematic
// error (sampling, classification, compositing) would remain in every block.
struct Tolerance {
  int levels;
  double fraction;
  double mean;
};

void expect_matches_reference(const std::string& name, const std::vector<io::Scan>& scans,
                              std::uint32_t capacity, const RenderSettings& settings,
                              Tolerance full, Tolerance blocks) {
  VolumeRenderer renderer(capacity);
  for (const io::Scan& scan : scans) ASSERT_TRUE(renderer.insert(scan).ok());
  // The reference renders what a camera sees; which camera frames the data is framing's
  // business (framing_test.cpp): both get the renderer's default one.
  RenderSettings framed = settings;
  if (!framed.camera) framed.camera = renderer.default_camera(settings);
  const io::RgbaImage gl = renderer.render(framed);
  const auto reference = testing::render_reference(scans, capacity, framed);
  // Both must show something: a comparison of two empty frames proves nothing.
  std::size_t covered = 0;
  for (double a : reference.alpha) covered += a > 0.05 ? 1 : 0;
  EXPECT_GT(covered, reference.alpha.size() / 50)
      << name << ": the reference frame is nearly empty";
  expect_images_close(name, gl, reference.image, full.levels, full.fraction, full.mean);
  expect_images_close(name + "_4x4", testing::downsample(gl, 4),
                      testing::downsample(reference.image, 4), blocks.levels, blocks.fraction,
                      blocks.mean);
}

// Well resolved: pings 2 m apart against ~2.5 m pixels, viewed obliquely.
constexpr Tolerance kResolvedFull{6, 0.03, 0.5};
constexpr Tolerance kResolvedBlocks{3, 0.01, 0.1};
// A loop: prisms fan out from the turning centre, most of them slivers in any view.
constexpr Tolerance kSliversFull{6, 0.06, 1.5};
constexpr Tolerance kSliversBlocks{6, 0.05, 0.4};

TEST_F(VolumeRendererGL, SonarSurveyMatchesTheCpuReference) {
  RenderSettings settings = unshaded();
  settings.width = 128;
  settings.height = 96;
  const auto scans =
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Straight, 12, 45, 64);
  expect_matches_reference("sonar_straight", scans, 16, settings, kResolvedFull, kResolvedBlocks);
  // Error-bounded skipping: longer pairs interpolating across the skipped layers.
  settings.skip_tolerance_m = 3.0;
  VolumeRenderer probe(16);
  for (const auto& scan : scans) ASSERT_TRUE(probe.insert(scan).ok());
  (void)probe.render(settings);
  EXPECT_LT(probe.last_frame().hexahedra, 11u) << "a 3 m tolerance must merge some pairs";
  expect_matches_reference("sonar_straight_skip_within_3m", scans, 16, settings, kResolvedFull,
                           kResolvedBlocks);
}

TEST_F(VolumeRendererGL, LoopingSonarWithPrismsSkippingAndOverwriteMatchesTheCpuReference) {
  RenderSettings settings = unshaded();
  settings.width = 64;
  settings.height = 48;
  settings.skip = 3;
  settings.compositing = Compositing::Overwrite;
  expect_matches_reference(
      "sonar_loop_skip3_overwrite",
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Loop, 14, 45, 48), 16, settings,
      kSliversFull, kSliversBlocks);
}

TEST_F(VolumeRendererGL, UltrasoundSweepMatchesTheCpuReference) {
  const auto scans =
      synthetic_scans(io::SyntheticKind::Ultrasound, io::SyntheticTrack::Straight, 10, 32, 40);
  RenderSettings settings = unshaded();
  settings.width = 64;
  settings.height = 64;
  settings.planes = 80;
  // Looking along the sweep (+y), 25° to the side and from above, zoomed so that frames
  // 0.3 mm apart cut planes in polygons several pixels wide.
  io::Aabb box;
  for (const auto& scan : scans) box.extend(io::world_bounds(scan));
  const glm::dvec3 centre = 0.5 * (box.min + box.max);
  Camera camera;
  camera.target = centre;
  camera.eye = centre + 0.1 * glm::dvec3(-std::sin(0.44), -std::cos(0.44), 0.35);
  camera.ortho_height_m = 0.03;
  settings.camera = camera;
  // From 0.2: the gel's speckle (mostly 0.1–0.35) shows as haze around the vessel's bright
  // wall (0.8–1.0), the only object these 12 mm deep frames hold.
  settings.transfer = TransferFunction(
      5e-4, {{0.0, {0, 0, 0, 0}}, {0.2, {0.3, 0.3, 0.3, 0.0}}, {1.0, {1.0, 0.9, 0.8, 0.6}}});
  expect_matches_reference("ultrasound_sweep", scans, 12, settings, kResolvedFull, kResolvedBlocks);
}

// A straight sonar survey of 45 × 64 fans whose operator lengthens the range after scan 4:
// more samples (80 rows), a longer fan (125 m instead of 100 m).
std::vector<io::Scan> range_change_scans(std::uint32_t pings) {
  auto scans =
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Straight, pings, 45, 64);
  for (std::size_t i = 5; i < scans.size(); ++i) {
    io::Scan& scan = scans[i];
    std::vector<std::uint8_t> longer(45 * 80, 0);
    std::memcpy(longer.data(), scan.pixels.data(), scan.pixels.size());
    scan.pixels = std::move(longer);
    scan.height = 80;
    std::get<io::FanGeometry>(scan.geometry).range_stop_m = 125.0;
  }
  return scans;
}

TEST_F(VolumeRendererGL, RangeChangeWithinTheStreamMatchesTheCpuReference) {
  const auto scans = range_change_scans(10);
  RenderSettings settings = unshaded();
  settings.width = 128;
  settings.height = 96;
  settings.skip = 2;
  // Opaque from just under the noise (−75 dB Sv, intensity 0.17): every fan shows whole,
  // so the longer ones' extra range is in the picture, not only the bottom and a school.
  settings.transfer = TransferFunction(0.5, {{0.0, {0.0, 0.0, 0.0, 0.0}},
                                             {0.1, {0.05, 0.15, 0.6, 0.0}},
                                             {0.35, {0.1, 0.55, 0.9, 0.03}},
                                             {1.0, {1.0, 1.0, 0.9, 0.8}}});
  expect_matches_reference("sonar_range_change", scans, 16, settings, kResolvedFull,
                           kResolvedBlocks);
}

TEST_F(VolumeRendererGL, CartesianAndFanScansInOneStoreMatchTheCpuReference) {
  // The first pings as Cartesian images over the fan's bounding rectangle (x ±94 m, y 0 to
  // 100 m of the plane), the rest as fans: both pixel mappings in one frame, and the pair
  // between them of different faces.
  auto scans = synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Straight, 10, 45, 64);
  const double half_width = 100.0 * std::sin(70.0 * std::numbers::pi / 180.0);
  for (std::size_t i = 0; i < 4; ++i) {
    scans[i].geometry =
        io::CartesianGeometry{{2.0 * half_width / 45.0, 100.0 / 64.0}, {-half_width, 0.0}};
  }
  RenderSettings settings = unshaded();
  settings.width = 128;
  settings.height = 96;
  expect_matches_reference("cartesian_then_fan", scans, 16, settings, kResolvedFull,
                           kResolvedBlocks);
}

TEST_F(VolumeRendererGL, OneRendererFollowsTheStreamIntoAndOutOfMixedFaces) {
  // The slice variant follows the drawn pairs: alike faces only, then the range change's
  // pair of different faces, then (once it has left the store) alike faces again. Each
  // frame must equal a fresh renderer's frame of the same live scans, which
  // RangeChangeWithinTheStreamMatchesTheCpuReference checks against the CPU reference.
  const auto scans = range_change_scans(12);
  RenderSettings settings = unshaded();
  settings.width = 96;
  settings.height = 72;
  constexpr std::uint32_t kCapacity = 4;
  VolumeRenderer live(kCapacity);
  auto fresh_frame = [&](std::size_t end) {
    VolumeRenderer fresh(kCapacity);
    for (std::size_t i = end - kCapacity; i < end; ++i) EXPECT_TRUE(fresh.insert(scans[i]).ok());
    return fresh.render(settings);
  };
  std::size_t inserted = 0;
  for (std::size_t end : {5u, 7u, 12u}) {
    for (; inserted < end; ++inserted) ASSERT_TRUE(live.insert(scans[inserted]).ok());
    const io::RgbaImage frame = live.render(settings);
    // Live scans 1–4 are alike; 3–6 hold the change (the pair 4–5); 8–11 are alike again.
    EXPECT_EQ(live.last_frame().mixed_face_hexahedra, end == 7 ? 1u : 0u) << "after " << end;
    // The stores hold the scans in different layers: only float rounding of r may differ.
    expect_images_close("variant_after_" + std::to_string(end), frame, fresh_frame(end), 1, 0.0,
                        0.05);
  }
}

TEST_F(VolumeRendererGL, WrappedStoreRendersAsAFreshStoreOfTheSameScans) {
  // Capacity 5 after 8 scans: E = 3, the pair (layer 4, layer 0) uses the parity layer.
  const auto scans = synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Turn, 8, 45, 64);
  RenderSettings settings = unshaded();
  settings.width = 64;
  settings.height = 48;
  VolumeRenderer wrapped(5);
  for (const auto& scan : scans) ASSERT_TRUE(wrapped.insert(scan).ok());
  ASSERT_EQ(wrapped.store().entry_position(), 3u);
  VolumeRenderer fresh(5);
  for (std::size_t i = 3; i < scans.size(); ++i) ASSERT_TRUE(fresh.insert(scans[i]).ok());
  ASSERT_EQ(fresh.store().entry_position(), 0u);
  // Different layers, same scans: only float rounding of r may differ.
  expect_images_close("parity_layer", wrapped.render(settings), fresh.render(settings), 1, 0.0,
                      0.05);

  // Shrinking at run time keeps the newest scans.
  wrapped.set_capacity(3);
  VolumeRenderer newest(3);
  for (std::size_t i = 5; i < scans.size(); ++i) ASSERT_TRUE(newest.insert(scans[i]).ok());
  expect_images_close("capacity_change", wrapped.render(settings), newest.render(settings), 1, 0.0,
                      0.05);
}

TEST_F(VolumeRendererGL, TilesPartitionTheVolumeAndCullOnlyTransparentOnes) {
  // A transfer function transparent below 0.6 leaves most tiles of the sonar's water column
  // out; what remains must render exactly as the untiled volume.
  const auto scans =
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Straight, 12, 45, 64);
  RenderSettings settings = unshaded();
  settings.width = 128;
  settings.height = 96;
  settings.transfer = TransferFunction(
      0.5, {{0.0, {0, 0, 0, 0}}, {0.6, {0.2, 0.5, 1.0, 0.0}}, {1.0, {1.0, 0.8, 0.2, 0.7}}});
  VolumeRenderer whole(16, std::nullopt, 1);
  VolumeRenderer tiled(16, std::nullopt, 8);
  for (const auto& scan : scans) {
    ASSERT_TRUE(whole.insert(scan).ok());
    ASSERT_TRUE(tiled.insert(scan).ok());
  }
  // The whole survey in view (the bounding sphere's camera), as these bounds were set for:
  // framing the content alone would magnify the tiles' interpolation differences.
  settings.camera = default_camera(whole.live_bounds(), 128.0 / 96.0);
  const io::RgbaImage a = whole.render(settings);
  const io::RgbaImage b = tiled.render(settings);
  EXPECT_GT(tiled.last_frame().transparent_hexahedra, 0u);
  EXPECT_GT(tiled.last_frame().hexahedra, whole.last_frame().hexahedra);
  // Pitch tilts successive fans against each other: a tile's hexahedron interpolates
  // positions across its own span, not the whole pair's, so the two differ slightly.
  expect_images_close("tiles_vs_whole_sonar", b, a, 6, 0.03, 0.3);
  // The tiled GL image matches the tiled reference.
  const auto reference = testing::render_reference(scans, 16, settings, 8);
  expect_images_close("tiles_reference", b, reference.image, kResolvedFull.levels,
                      kResolvedFull.fraction, kResolvedFull.mean);
}

TEST_F(VolumeRendererGL, TilesOfParallelScansRenderExactlyAsTheWholeScans) {
  // Parallel scans with random pixels: every tile's hexahedron is a box of the whole one.
  std::vector<io::Scan> scans;
  std::uint32_t state = 12345;
  for (int k = 0; k <= 8; ++k) {
    io::Scan scan = constant_scan(k, 1.0 + k, 0);
    for (auto& value : scan.pixels) {
      state = state * 1664525u + 1013904223u;
      value = static_cast<std::uint8_t>(state >> 24);
    }
    scans.push_back(scan);
  }
  RenderSettings settings = unshaded();
  settings.width = 64;
  settings.height = 48;
  settings.transfer = TransferFunction(
      1.0, {{0.0, {0, 0, 0, 0}}, {0.5, {0.2, 0.5, 1.0, 0.0}}, {1.0, {1.0, 0.8, 0.2, 0.5}}});
  VolumeRenderer whole(16, std::nullopt, 1);
  VolumeRenderer tiled(16, std::nullopt, 4);
  for (const auto& scan : scans) {
    ASSERT_TRUE(whole.insert(scan).ok());
    ASSERT_TRUE(tiled.insert(scan).ok());
  }
  // Float rounding where tile borders cross a pixel centre: one level.
  expect_images_close("tiles_vs_whole_parallel", tiled.render(settings), whole.render(settings), 1,
                      0.0, 0.02);
}

TEST_F(VolumeRendererGL, OverwriteAndAlphaBlendDifferOnlyWhereScansOverlapInAPlane) {
  const auto scans =
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Loop, 16, 45, 48);
  VolumeRenderer renderer(16);
  for (const auto& scan : scans) ASSERT_TRUE(renderer.insert(scan).ok());
  RenderSettings settings = unshaded();
  settings.width = 64;
  settings.height = 48;
  const io::RgbaImage blended = renderer.render(settings);
  settings.compositing = Compositing::Overwrite;
  const io::RgbaImage overwritten = renderer.render(settings);
  const auto d = testing::difference(blended, overwritten, 2);
  EXPECT_GT(d.max, 2) << "a loop's prisms overlap: the modes must differ somewhere";
}

TEST_F(VolumeRendererGL, SchoolAndBottomAppearWhereTheGeneratorPutThem) {
  io::SyntheticOptions options;
  options.pings = 48;
  options.height = 128;
  options.seed = 1;
  const io::SyntheticSurvey survey(options);
  VolumeRenderer renderer(48);
  for (std::uint32_t i = 0; i < survey.size(); ++i)
    ASSERT_TRUE(renderer.insert(survey.scan(i)).ok());
  // The first school and the bottom, read from the generator's own ground-truth file.
  const toml::table truth = toml::parse(survey.ground_truth_toml());
  const toml::table& school = *truth["school"][0].as_table();
  auto vec3_at = [](const toml::table& t, const char* key) {
    const toml::array& a = *t[key].as_array();
    return glm::dvec3(a[0].value<double>().value(), a[1].value<double>().value(),
                      a[2].value<double>().value());
  };
  const io::Scan middle = survey.scan(survey.size() / 2);
  const double t = middle.timestamp_s - truth["start_time_s"].value<double>().value();
  const glm::dvec3 centre = vec3_at(school, "centre_m") + vec3_at(school, "drift_m_per_s") * t;
  const double half_height = vec3_at(school, "semi_axes_m").z;
  const double bottom_depth = truth["bottom"]["base_depth_m"].value<double>().value();

  // Side-on and orthographic, looking across the track at the school's depth: 1 m a pixel.
  const glm::dvec3 across(middle.pose[0]);
  const glm::dvec3 along(middle.pose[2]);
  Camera camera;
  camera.target = {centre.x, centre.y, -60.0};
  camera.eye = camera.target - 300.0 * glm::normalize(glm::dvec3(across.x, across.y, 0.0));
  camera.ortho_height_m = 120.0;
  RenderSettings settings = unshaded();
  settings.width = 120;
  settings.height = 120;
  settings.camera = camera;
  auto preset = TransferFunction::from_file(ECHOSLICE_CONFIG_DIR "/transfer/schools.toml");
  ASSERT_TRUE(preset.ok()) << preset.error().message;
  settings.transfer = preset.value();
  const io::RgbaImage image = renderer.render(settings);
  if (std::getenv("ECHOSLICE_SAVE_ACTUAL")) testing::save_comparison("school_side", image, image);
  // The view spans depths 0–120 m from the top row down: row = depth.
  auto pixel_at_depth = [&](double depth, double along_offset) {
    const glm::dvec3 right = glm::normalize(glm::cross(camera.target - camera.eye, camera.up));
    const double x = glm::dot(glm::dvec3(centre.x, centre.y, 0.0) +
                                  along_offset * glm::normalize(glm::dvec3(along.x, along.y, 0.0)) -
                                  glm::dvec3(camera.target.x, camera.target.y, 0.0),
                              right);
    const auto column = static_cast<std::uint32_t>(std::clamp(60.0 + x, 0.0, 119.0));
    const auto row = static_cast<std::uint32_t>(std::clamp(depth, 0.0, 119.0));
    const std::uint8_t* p = image.at(column, row);
    return p[0] + p[1] + p[2];
  };
  const double school_depth = -centre.z;
  EXPECT_GT(pixel_at_depth(school_depth, 0.0), 60) << "the school at " << school_depth << " m";
  EXPECT_GT(pixel_at_depth(bottom_depth + 3.0, 0.0), 60)
      << "the bottom below " << bottom_depth << " m";
  // Clear water between the school and the bottom, and beside the school along the track.
  const double gap = 0.5 * (school_depth + half_height + bottom_depth - 8.0);
  EXPECT_EQ(pixel_at_depth(gap, 0.0), 0) << "water at " << gap << " m";
  EXPECT_EQ(pixel_at_depth(school_depth, 45.0), 0) << "beyond the school's along-track end";
}

TEST_F(VolumeRendererGL, GoldenSonarTurn) {
  const auto scans =
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Turn, 32, 45, 96);
  VolumeRenderer renderer(32);
  for (const auto& scan : scans) ASSERT_TRUE(renderer.insert(scan).ok());
  RenderSettings settings = unshaded();
  settings.width = 128;
  settings.height = 96;
  // The view the golden image was made with (the bounding sphere's, before framing).
  settings.camera = default_camera(renderer.live_bounds(), 128.0 / 96.0);
  const io::RgbaImage image = renderer.render(settings);
  const auto golden = io::read_image(ECHOSLICE_GOLDEN_DIR "/sonar_turn.png");
  if (!golden) {
    testing::save_comparison("sonar_turn", image, image);
    FAIL() << golden.error().message << " (the actual image was saved to compare and add)";
  }
  if (std::getenv("ECHOSLICE_SAVE_ACTUAL"))
    testing::save_comparison("sonar_turn", image, golden.value());
  // Looked at when made (and remade when the synthetic sonar's ringing shrank and its schools
  // grew, and when its echoes became Sv: the school blue at −55 to −30 dB instead of pale
  // yellow, the −62 dB plankton layer below the default's 0.35, the ringing a thin line at
  // the transducer): the bottom under both sides of the turn and a school where the
  // generator put them. Another llvmpipe or a GPU rounds filtering and blending
  // differently, and slivers' edge pixels may flip; that change of the synthetic data moved
  // 0.46 % of the pixels by more than 8 levels (mean 0.33), which these bounds catch.
  expect_images_close("sonar_turn", image, golden.value(), 8, 0.003, 0.2);
}

TEST_F(VolumeRendererGL, ABatchRendersAsItsScansInsertedOneByOne) {
  // 11 scans into a store of 4, wrapping twice: the batch writes each layer once.
  const auto scans =
      synthetic_scans(io::SyntheticKind::Sonar, io::SyntheticTrack::Turn, 11, 45, 48);
  VolumeRenderer one_by_one(4);
  for (const io::Scan& scan : scans) ASSERT_TRUE(one_by_one.insert(scan).ok());
  VolumeRenderer batched(4);
  std::vector<io::Scan> first(scans.begin(), scans.begin() + 2);
  std::vector<io::Scan> rest(scans.begin() + 2, scans.end());
  for (const auto& batch : {first, rest}) {
    for (const io::Status& status : batched.insert_batch(batch)) ASSERT_TRUE(status.ok());
  }
  EXPECT_EQ(batched.store().size(), 4u);
  RenderSettings settings = unshaded();
  settings.width = 96;
  settings.height = 64;
  expect_images_close("batch_vs_one_by_one", batched.render(settings), one_by_one.render(settings),
                      0, 0.0, 0.0);
  // A scan too large for the texture is refused within a batch; the others still land.
  std::vector<io::Scan> mixed = {scans[0],
                                 testing::make_scan(VolumeRenderer::largest_scan_side() + 1, 2)};
  mixed[1].timestamp_s = 1e9;
  VolumeRenderer refusing(4);
  const auto statuses = refusing.insert_batch(mixed);
  EXPECT_TRUE(statuses[0].ok());
  EXPECT_FALSE(statuses[1].ok());
  EXPECT_EQ(refusing.store().size(), 1u);
}

TEST_F(VolumeRendererGL, RefusesAScanNotLaterThanTheNewestStoredAndKeepsTheRest) {
  // Two senders, or one whose clock stepped back: the store stays in time order, the
  // daemon keeps running (this was an assertion in the store, reached from the network).
  io::Scan first = testing::make_scan(8, 6);
  first.sequence = 1;
  first.timestamp_s = 10.0;
  io::Scan repeated = first;
  repeated.sequence = 2;
  io::Scan earlier = first;
  earlier.sequence = 3;
  earlier.timestamp_s = 9.5;
  io::Scan later = first;
  later.sequence = 4;
  later.timestamp_s = 10.5;
  VolumeRenderer renderer(4);
  ASSERT_TRUE(renderer.insert(first).ok());
  const io::Status refused = renderer.insert(repeated);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find(
                "scan 2: timestamp 10 s is not later than 10 s of the newest stored scan 1"),
            std::string::npos)
      << refused.error().message;
  // Within a batch too: each scan against the newest stored before it.
  const auto statuses = renderer.insert_batch({earlier, later, repeated});
  ASSERT_EQ(statuses.size(), 3u);
  EXPECT_FALSE(statuses[0].ok());
  EXPECT_TRUE(statuses[1].ok());
  EXPECT_FALSE(statuses[2].ok());
  EXPECT_NE(statuses[2].error().message.find("newest stored scan 4"), std::string::npos)
      << statuses[2].error().message;
  ASSERT_EQ(renderer.store().size(), 2u);
  EXPECT_EQ(renderer.store().newest().sequence, 4u);
}

}  // namespace
}  // namespace echoslice::render
