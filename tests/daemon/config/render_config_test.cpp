// Render configuration: files, --set overrides, and their errors (key, line, what is accepted).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config_error.hpp"
#include "echoslice/daemon/config/render_config.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::daemon {
namespace {

using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using ::testing::HasSubstr;

TEST(RenderConfig, ShippedConfigurationAppliesItsDocumentedDefaults) {
  RenderOptions options;
  options.settings.width = 1;
  apply_render_config_file(ECHOSLICE_CONFIG_DIR "/echoslice.toml", options);
  EXPECT_EQ(options.settings.width, 768u);
  EXPECT_EQ(options.settings.height, 407u);
  EXPECT_EQ(options.settings.skip, 1u);
  EXPECT_EQ(options.settings.compositing, render::Compositing::AlphaBlend);
  EXPECT_EQ(options.settings.transfer.points().size(), 5u);  // transfer/default.toml
  EXPECT_FALSE(options.settings.camera.has_value());
  EXPECT_EQ(options.limits.max_width, 8192u);
  // The light people assume: 12° left of vertical, 25° above the view axis.
  EXPECT_TRUE(options.settings.light.enabled);
  EXPECT_EQ(options.settings.light.tilt_deg, 25.0);
  EXPECT_EQ(options.settings.light.azimuth_deg, 12.0);
  EXPECT_EQ(options.settings.light.aperture_deg, 10.0);
  EXPECT_EQ(options.settings.light.falloff, render::Falloff::Gaussian);
  EXPECT_EQ(options.settings.shadows.transfer.tabulate(8), render::default_shadows().tabulate(8));
  EXPECT_EQ(options.settings.shadows.buffer_divisor, 4u);
  EXPECT_FALSE(options.settings.shadows.planes_per_step.has_value());
  EXPECT_FALSE(options.settings.outlines.enabled);
  EXPECT_EQ(options.settings.outlines.threshold, 0.75);
  EXPECT_EQ(options.settings.outlines.bands, 5u);
  EXPECT_EQ(options.settings.outlines.band_duration_s, 10.0);
  EXPECT_EQ(options.settings.outlines.scale_px, 8.0);
  EXPECT_FALSE(options.choices.follow.has_value());  // "auto"
  EXPECT_EQ(options.choices.follow_s, 30.0);
  EXPECT_EQ(options.near_field.mode, reconstruction::NearField::Mode::Saturated);  // "auto"
}

TEST(RenderConfig, NearFieldIsAutoOffOrADepthInMetres) {
  using Mode = reconstruction::NearField::Mode;
  RenderOptions options;
  EXPECT_EQ(options.near_field.mode, Mode::Saturated) << "the default without a file";
  apply_render_override("render.near_field=off", options);
  EXPECT_EQ(options.near_field.mode, Mode::Off);
  apply_render_override("render.near_field=0.012", options);
  EXPECT_EQ(options.near_field, (reconstruction::NearField{Mode::Depth, 0.012}));
  apply_render_override("render.near_field=auto", options);
  EXPECT_EQ(options.near_field.mode, Mode::Saturated);
  EXPECT_THAT(error_of([&] { apply_render_override("render.near_field=skin", options); }),
              HasSubstr("render.near_field: is \"skin\" (must be \"auto\", \"off\" or a depth in "
                        "metres)"));
  EXPECT_THAT(error_of([&] { apply_render_override("render.near_field=-0.01", options); }),
              HasSubstr("render.near_field: -0.01 m must be a positive depth"));
  EXPECT_THAT(error_of([&] { apply_render_override("render.near_field=[1]", options); }),
              HasSubstr("render.near_field: must be \"auto\", \"off\" or a depth in metres"));
}

TEST(RenderConfig, FollowIsAutoOrABooleanOverSomeSeconds) {
  RenderOptions options;
  apply_render_override("camera.follow=false", options);
  EXPECT_EQ(options.choices.follow, false);
  EXPECT_FALSE(options.settings.camera.has_value()) << "following is not a camera";
  apply_render_override("camera.follow=auto", options);
  EXPECT_FALSE(options.choices.follow.has_value());
  apply_render_override("camera.follow_s=120", options);
  EXPECT_EQ(options.choices.follow_s, 120.0);
  EXPECT_THAT(error_of([&] { apply_render_override("camera.follow=yes", options); }),
              HasSubstr("camera.follow: must be \"auto\" (sonar while scans arrive), true or "
                        "false"));
  EXPECT_THAT(error_of([&] { apply_render_override("camera.follow_s=0", options); }),
              HasSubstr("camera.follow_s: must be"));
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
  RenderOptions options;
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
  RenderOptions options;
  EXPECT_THAT(error_of([&] { apply_render_config_file(dir / "typo.toml", options); }),
              HasSubstr("typo.toml:3: render.compositng: unknown key (known: render.background, "
                        "render.bottom, render.bottom_back_step_m, render.colour_scale, "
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
  EXPECT_THAT(error_of([&] { apply_render_override("lamp.tilt=10", options); }),
              HasSubstr("lamp.tilt: unknown key (known: camera."));
  EXPECT_THAT(error_of([&] { apply_render_override("light.tilt_deg=10", options); }),
              HasSubstr("light.tilt_deg: unknown key (known: light.aperture, light.azimuth"));
}

TEST(RenderConfig, LightAndShadowKeys) {
  RenderOptions options;
  apply_render_override("light.tilt=30", options);
  apply_render_override("light.azimuth=-20", options);
  apply_render_override("light.falloff=linear", options);
  apply_render_override("shadow.transfer_function=black", options);
  apply_render_override("shadow.buffer_divisor=2", options);
  apply_render_override("shadow.planes_per_step=3", options);
  EXPECT_EQ(options.settings.light.tilt_deg, 30.0);
  EXPECT_EQ(options.settings.light.azimuth_deg, -20.0);
  EXPECT_EQ(options.settings.light.falloff, render::Falloff::Linear);
  EXPECT_EQ(options.settings.shadows.transfer.tabulate(8), render::black_shadows().tabulate(8));
  EXPECT_EQ(options.settings.shadows.buffer_divisor, 2u);
  EXPECT_EQ(options.settings.shadows.planes_per_step, 3u);
  apply_render_override("shadow.transfer_function=\"" ECHOSLICE_CONFIG_DIR "/shadow/blue.toml\"",
                        options);
  EXPECT_EQ(options.settings.shadows.transfer.tabulate(8), render::blue_shadows().tabulate(8));
  apply_render_override("light.enabled=false", options);
  EXPECT_FALSE(options.settings.light.enabled);

  // The tilt is checked against the aperture in force, whichever key comes last.
  EXPECT_THAT(error_of([&] { apply_render_override("light.tilt=85", options); }),
              HasSubstr("--set: light.tilt: light.tilt = 85: with light.aperture = 10 the tilt "
                        "must lie in [0°, 80°)"));
  apply_render_override("light.tilt=70", options);
  EXPECT_THAT(error_of([&] { apply_render_override("light.aperture=25", options); }),
              HasSubstr("light.aperture: light.tilt = 70: with light.aperture = 25"));
  EXPECT_EQ(options.settings.light.aperture_deg, 10.0);  // refused values change nothing
  EXPECT_THAT(error_of([&] { apply_render_override("shadow.transfer_function=grey", options); }),
              HasSubstr("unknown shadow preset 'grey' (known: black, blue, default"));
  EXPECT_THAT(error_of([&] { apply_render_override("shadow.buffer_divisor=32", options); }),
              HasSubstr("shadow.buffer_divisor: must be an integer from 1 to 16"));
  EXPECT_THAT(error_of([&] { apply_render_override("light.enabled=1", options); }),
              HasSubstr("light.enabled: must be true or false"));
}

TEST(RenderConfig, OutlineKeys) {
  RenderOptions options;
  EXPECT_FALSE(options.settings.outlines.enabled);
  apply_render_override("outline.enabled=true", options);
  apply_render_override("outline.threshold=0.6", options);
  apply_render_override("outline.band_duration_s=30", options);
  apply_render_override("outline.scale_px=12", options);
  apply_render_override("outline.colours=[[1, 1, 1], [1, 0.5, 0], [0.4, 0.2, 0.6]]", options);
  EXPECT_TRUE(options.settings.outlines.enabled);
  EXPECT_EQ(options.settings.outlines.threshold, 0.6);
  EXPECT_EQ(options.settings.outlines.band_duration_s, 30.0);
  EXPECT_EQ(options.settings.outlines.scale_px, 12.0);
  EXPECT_EQ(options.settings.outlines.bands, 3u);  // one band per colour
  EXPECT_EQ(options.settings.outlines.band_colours[1], glm::dvec3(1, 0.5, 0));
  EXPECT_THAT(error_of([&] { apply_render_override("outline.bands=5", options); }),
              HasSubstr("outline.bands: is 5, but outline.colours lists 3 colours"));
  EXPECT_THAT(error_of([&] { apply_render_override("outline.threshold=1.5", options); }),
              HasSubstr("outline.threshold: must be \"auto\" or an intensity in [0, 1]"));
  EXPECT_THAT(error_of([&] { apply_render_override("outline.threshold=\"high\"", options); }),
              HasSubstr("outline.threshold: is \"high\" (must be \"auto\" or an intensity"));
  // "auto" (the default): the data decide (render::auto_outline_threshold); a number is kept.
  EXPECT_EQ(render_key_value("outline.threshold", RenderOptions{}), "auto");
  apply_render_override("outline.threshold=0.4", options);
  EXPECT_EQ(options.choices.outline_threshold, 0.4);
  apply_render_override("outline.threshold=\"auto\"", options);
  EXPECT_FALSE(options.choices.outline_threshold);
  EXPECT_THAT(
      error_of([&] { apply_render_override("outline.colours=[[1, 1, 1], [2, 0, 0]]", options); }),
      HasSubstr("outline.colours[1]: colour components must lie in [0, 1]"));
  EXPECT_THAT(error_of([&] { apply_render_override("outline.scale_px=100", options); }),
              HasSubstr("outline.scale_px: must be at most 64 pixels"));
  apply_render_override("measures.depth_axis=true", options);
  apply_render_override("measures.grid=true", options);
  apply_render_override("measures.grid_depth_m=35", options);
  apply_render_override("measures.legend=false", options);
  EXPECT_TRUE(options.settings.measures.depth_axis);
  EXPECT_TRUE(options.settings.measures.grid);
  EXPECT_EQ(options.settings.measures.grid_depth_m, 35.0);
  EXPECT_FALSE(options.settings.measures.legend);
  EXPECT_THAT(error_of([&] { apply_render_override("measures.grid_depth_m=-3", options); }),
              HasSubstr("measures.grid_depth_m: must be a depth in metres"));
}

}  // namespace
}  // namespace echoslice::daemon
