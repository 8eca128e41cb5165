// Render configuration: files, --set overrides, and their errors (key, line, what is accepted).

#include "echoslice/daemon/render_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace echoslice::daemon {
namespace {

using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using ::testing::HasSubstr;

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "no error";
}

TEST(RenderConfig, ShippedConfigurationAppliesItsDocumentedDefaults) {
  RenderCommandOptions options;
  options.settings.width = 1;
  apply_render_config_file(ECHOSLICE_CONFIG_DIR "/echoslice.toml", options);
  EXPECT_EQ(options.settings.width, 768u);
  EXPECT_EQ(options.settings.height, 407u);
  EXPECT_EQ(options.settings.skip, 1u);
  EXPECT_EQ(options.settings.compositing, render::Compositing::AlphaBlend);
  EXPECT_EQ(options.settings.transfer.points().size(), 5u);  // transfer/default.toml
  EXPECT_FALSE(options.settings.camera.has_value());
  EXPECT_EQ(options.limits.max_width, 8192u);
}

TEST(RenderConfig, FileThenOverridesKeyByKey) {
  TempDir dir;
  write_file(dir / "tf.toml",
             "reference_spacing = 2.0\npoints = [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]\n");
  write_file(
      dir / "c.toml",
      "[render]\nplanes = 259\ntransfer_function = \"tf.toml\"\ncompositing = \"overwrite\"\n"
      "[camera]\neye = [1, 2, 3]\ntarget = [0, 0, 0]\northo_height_m = 50\n"
      "[store]\ncapacity = 64\ntime_to_live_s = 30\n");
  RenderCommandOptions options;
  apply_render_config_file(dir / "c.toml", options);
  EXPECT_EQ(options.settings.planes, 259u);
  EXPECT_EQ(options.settings.transfer.reference_spacing_m(), 2.0);  // relative to the file
  EXPECT_EQ(options.settings.compositing, render::Compositing::Overwrite);
  ASSERT_TRUE(options.settings.camera.has_value());
  EXPECT_EQ(options.settings.camera->eye, glm::dvec3(1, 2, 3));
  EXPECT_EQ(options.settings.camera->ortho_height_m, 50.0);
  EXPECT_EQ(options.capacity, 64u);
  EXPECT_EQ(options.time_to_live_s, 30.0);

  apply_render_override("render.planes=518", options);
  apply_render_override("render.compositing=alpha", options);  // a bare word is a string
  apply_render_override("render.background=[0, 0, 0.5]", options);
  apply_render_override("camera.fov_deg=20", options);
  EXPECT_EQ(options.settings.planes, 518u);
  EXPECT_EQ(options.settings.compositing, render::Compositing::AlphaBlend);
  EXPECT_EQ(options.settings.background, glm::dvec3(0, 0, 0.5));
  EXPECT_EQ(options.settings.camera->vertical_fov_deg, 20.0);
  EXPECT_EQ(options.settings.camera->eye, glm::dvec3(1, 2, 3));  // the rest of the camera stays
}

TEST(RenderConfig, ErrorsNameTheKeyTheLineAndWhatIsAccepted) {
  TempDir dir;
  write_file(dir / "typo.toml", "[render]\nwidth = 64\ncompositng = \"alpha\"\n");
  RenderCommandOptions options;
  EXPECT_THAT(error_of([&] { apply_render_config_file(dir / "typo.toml", options); }),
              HasSubstr("typo.toml:3: render.compositng: unknown key (known: render.background, "
                        "render.compositing"));
  write_file(dir / "type.toml", "[render]\nskip = \"two\"\n");
  EXPECT_THAT(error_of([&] { apply_render_config_file(dir / "type.toml", options); }),
              HasSubstr("type.toml:2: render.skip: must be an integer from 1 to"));
  write_file(dir / "mode.toml", "[render]\ncompositing = \"over\"\n");
  EXPECT_THAT(error_of([&] { apply_render_config_file(dir / "mode.toml", options); }),
              HasSubstr("render.compositing: is \"over\" (must be \"alpha\" or \"overwrite\")"));
  write_file(dir / "flat.toml", "width = 64\n");
  EXPECT_THAT(error_of([&] { apply_render_config_file(dir / "flat.toml", options); }),
              HasSubstr("flat.toml:1: width: must be a section"));
  EXPECT_THAT(error_of([&] { apply_render_override("render.width", options); }),
              HasSubstr("--set render.width: expected section.key=value"));
  EXPECT_THAT(error_of([&] { apply_render_override("render.background=[2, 0, 0]", options); }),
              HasSubstr("--set: render.background: colour components must lie in [0, 1]"));
  EXPECT_THAT(error_of([&] { apply_render_override("light.tilt_deg=10", options); }),
              HasSubstr("light.tilt_deg: unknown key (known: camera."));
}

}  // namespace
}  // namespace echoslice::daemon
