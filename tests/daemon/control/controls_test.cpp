// The control API's command set (docs/protocol.md, "Control"), without a server: what a
// command changes, what it refuses and why, and that a refused command changes nothing.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/control/controls.hpp"

namespace echoslice::daemon {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

json body_of(const ControlReply& reply) { return json::parse(reply.body); }

std::string error_of(const ControlReply& reply) {
  EXPECT_EQ(reply.http_status, 400u) << reply.body;
  return body_of(reply).value("error", std::string());
}

render::Camera framed_camera() {
  render::Camera camera;
  camera.eye = {10.0, 0.0, 0.0};
  camera.target = {0.0, 0.0, 0.0};
  return camera;
}

TEST(Controls, SetChangesTheSettingsTheRenderThreadTakesAndCountsVersions) {
  Controls controls{RenderOptions{}};
  EXPECT_FALSE(controls.newer_than(0));
  const ControlReply reply = controls.apply(
      R"({"set": {"light.tilt": 40, "render.skip": 3, "render.compositing": "overwrite",
                  "outline.enabled": true, "measures.grid": true, "store.capacity": 64}})",
      std::nullopt);
  ASSERT_EQ(reply.http_status, 200u) << reply.body;
  EXPECT_EQ(body_of(reply)["version"], 1);
  const auto taken = controls.newer_than(0);
  ASSERT_TRUE(taken);
  EXPECT_EQ(taken->version, 1u);
  EXPECT_EQ(taken->settings.light.tilt_deg, 40.0);
  EXPECT_EQ(taken->settings.skip, 3u);
  EXPECT_EQ(taken->settings.compositing, render::Compositing::Overwrite);
  EXPECT_TRUE(taken->settings.outlines.enabled);
  EXPECT_TRUE(taken->settings.measures.grid);
  EXPECT_EQ(taken->capacity, 64u);
  EXPECT_FALSE(controls.newer_than(1));  // nothing newer than what was taken

  const json state = json::parse(controls.state_json());
  EXPECT_EQ(state["version"], 1);
  EXPECT_EQ(state["light.tilt"], 40.0);
  EXPECT_EQ(state["render.compositing"], "overwrite");
  EXPECT_EQ(state["store.capacity"], 64);
  EXPECT_EQ(state["camera"], "default");
  EXPECT_EQ(controls.accepted(), 1u);
}

TEST(Controls, ARefusedCommandChangesNothingAndSaysWhichKeyAndWhy) {
  Controls controls{RenderOptions{}};
  // The first key is valid, the second is not: neither is applied.
  const ControlReply reply =
      controls.apply(R"({"set": {"render.skip": 4, "light.aperture": 80}})", std::nullopt);
  EXPECT_THAT(error_of(reply), HasSubstr("control: light.aperture"));
  EXPECT_EQ(controls.version(), 0u);
  EXPECT_FALSE(controls.newer_than(0));
  EXPECT_EQ(controls.refused(), 1u);

  EXPECT_THAT(error_of(controls.apply(R"({"set": {"render.skip": 2.5}})", std::nullopt)),
              HasSubstr("render.skip: must be an integer"));
  EXPECT_THAT(error_of(controls.apply(R"({"set": {"light.tilt": null}})", std::nullopt)),
              HasSubstr("light.tilt: null is not a value"));
  EXPECT_THAT(error_of(controls.apply(R"({"set": {"render.tiles": 4}})", std::nullopt)),
              HasSubstr("\"render.tiles\" is not a key the control API sets"));
  EXPECT_THAT(error_of(controls.apply(R"({"set": {"render.width": 5000}})", std::nullopt)),
              HasSubstr("at most 4096 pixels"));
  EXPECT_THAT(error_of(controls.apply(R"({"zoom": 2})", std::nullopt)),
              HasSubstr("unknown command \"zoom\""));
  EXPECT_THAT(error_of(controls.apply(R"({"set": )", std::nullopt)), HasSubstr("not JSON"));
  EXPECT_THAT(error_of(controls.apply(R"([1, 2])", std::nullopt)), HasSubstr("JSON object"));
  EXPECT_THAT(error_of(controls.apply(R"({"camera": {"orbit_deg": [1e400, 0]}})", framed_camera())),
              HasSubstr("not JSON"));  // 1e400 is no double: the parser refuses it
  EXPECT_THAT(error_of(controls.apply(R"({"camera": {"zoom": 0}})", framed_camera())),
              HasSubstr("camera.zoom: must be a number from 0.01 to 100"));
  EXPECT_EQ(controls.version(), 0u);
}

// Found by fuzz_control_command: a key that is not UTF-8 made the parser's message quote its
// bytes, and writing that message as JSON threw (type_error 316) out of the handler — a
// crash of the daemon from one POST /control.
TEST(Controls, BytesThatAreNotUtf8AreRefusedWithAReplyThatIsValidJson) {
  Controls controls{RenderOptions{}};
  const std::string command = "{\"camera\": {\"orbit_d\xb1g\": [15, -5], \"zoom\": 1.2}}";
  ControlReply reply;
  ASSERT_NO_THROW(reply = controls.apply(command, framed_camera()));
  EXPECT_EQ(reply.http_status, 400u);
  const json body = json::parse(reply.body);  // throws, failing the test, if not valid JSON
  EXPECT_THAT(body["error"].get<std::string>(), HasSubstr("not JSON"));
  EXPECT_EQ(controls.version(), 0u);
}

TEST(Controls, PlanesBackToAutoClearsBothCountAndSpacing) {
  RenderOptions configured;
  configured.settings.sample_spacing_m = 0.5;
  Controls controls{configured};
  ASSERT_EQ(controls.apply(R"({"set": {"render.planes": 64}})", std::nullopt).http_status, 200u);
  auto taken = controls.newer_than(0);
  EXPECT_EQ(taken->settings.planes, 64u);
  EXPECT_FALSE(taken->settings.sample_spacing_m);  // the last way set wins
  ASSERT_EQ(controls.apply(R"({"set": {"render.planes": "auto"}})", std::nullopt).http_status,
            200u);
  taken = controls.newer_than(1);
  EXPECT_FALSE(taken->settings.planes);
  EXPECT_FALSE(taken->settings.sample_spacing_m);
  EXPECT_THAT(error_of(controls.apply(R"({"set": {"render.planes": "many"}})", std::nullopt)),
              HasSubstr("render.planes: must be an integer"));
}

TEST(Controls, PresetsAreNamesNeverFiles) {
  Controls controls{RenderOptions{}};
  ASSERT_EQ(controls
                .apply(R"({"set": {"render.transfer_function": "schools",
                                       "shadow.transfer_function": "blue"}})",
                       std::nullopt)
                .http_status,
            200u);
  const auto taken = controls.newer_than(0);
  ASSERT_TRUE(taken);
  // config/transfer/schools.toml: transparent to 0.5, then rising to 0.9 opacity.
  EXPECT_EQ(taken->settings.transfer.evaluate(0.5).a, 0.0);
  EXPECT_NEAR(taken->settings.transfer.evaluate(1.0).a, 0.9, 1e-12);
  const json state = json::parse(controls.state_json());
  EXPECT_EQ(state["render.transfer_function"], "schools");
  EXPECT_EQ(state["shadow.transfer_function"], "blue");

  EXPECT_THAT(error_of(controls.apply(R"({"set": {"render.transfer_function": "/etc/passwd"}})",
                                      std::nullopt)),
              HasSubstr("not a preset (default, schools, ultrasound)"));
  EXPECT_THAT(error_of(controls.apply(
                  R"({"set": {"shadow.transfer_function": "../config/shadow/palette.toml"}})",
                  std::nullopt)),
              HasSubstr("not a preset (default, black, blue)"));
}

TEST(Controls, ThresholdCutsTheTransferFunctionInForceAndKeepsItAcrossPresetChanges) {
  Controls controls{RenderOptions{}};
  ASSERT_EQ(controls.apply(R"({"set": {"render.threshold": 0.8}})", std::nullopt).http_status,
            200u);
  auto taken = controls.newer_than(0);
  EXPECT_EQ(taken->settings.transfer.evaluate(0.79).a, 0.0);
  const double default_at_09 = render::default_transfer_function().evaluate(0.9).a;
  EXPECT_NEAR(taken->settings.transfer.evaluate(0.9).a, default_at_09, 1e-12);
  // A new preset is cut at the same threshold; threshold 0 restores the preset as it is.
  ASSERT_EQ(controls.apply(R"({"set": {"render.transfer_function": "ultrasound"}})", std::nullopt)
                .http_status,
            200u);
  taken = controls.newer_than(1);
  EXPECT_EQ(taken->settings.transfer.evaluate(0.79).a, 0.0);
  EXPECT_EQ(taken->settings.transfer.reference_spacing_m(), 0.0005);
  ASSERT_EQ(controls.apply(R"({"set": {"render.threshold": 0}})", std::nullopt).http_status, 200u);
  taken = controls.newer_than(2);
  EXPECT_NEAR(taken->settings.transfer.evaluate(0.7).a,
              render::ultrasound_transfer_function().evaluate(0.7).a, 1e-12);
  EXPECT_THAT(error_of(controls.apply(R"({"set": {"render.threshold": 1.5}})", std::nullopt)),
              HasSubstr("render.threshold: must be a number from 0 to 1"));
}

TEST(Controls, CameraMovesStartFromTheFramedCameraThenFromTheirOwn) {
  Controls controls{RenderOptions{}};
  // Before any frame there is no camera to move from.
  EXPECT_THAT(error_of(controls.apply(R"({"camera": {"zoom": 2}})", std::nullopt)),
              HasSubstr("no frame rendered yet"));
  ASSERT_EQ(controls.apply(R"({"camera": {"zoom": 2}})", framed_camera()).http_status, 200u);
  auto taken = controls.newer_than(0);
  ASSERT_TRUE(taken->settings.camera);
  EXPECT_NEAR(taken->settings.camera->eye.x, 5.0, 1e-12);
  // The second move starts from the first's result, not from the (stale) framed camera.
  ASSERT_EQ(controls.apply(R"({"camera": {"orbit_deg": [90, 0]}})", framed_camera()).http_status,
            200u);
  taken = controls.newer_than(1);
  EXPECT_NEAR(taken->settings.camera->eye.x, 0.0, 1e-9);
  EXPECT_NEAR(taken->settings.camera->eye.y, 5.0, 1e-9);
  const json state = json::parse(controls.state_json());
  EXPECT_EQ(state["camera"], "explicit");
  EXPECT_NEAR(state["camera.eye"][1].get<double>(), 5.0, 1e-9);
  // camera.* keys edit the camera in force; "reset" returns to the default framing.
  ASSERT_EQ(controls.apply(R"({"set": {"camera.fov_deg": 50}})", framed_camera()).http_status,
            200u);
  taken = controls.newer_than(2);
  EXPECT_EQ(taken->settings.camera->vertical_fov_deg, 50.0);
  EXPECT_NEAR(taken->settings.camera->eye.y, 5.0, 1e-9);
  ASSERT_EQ(controls.apply(R"({"camera": "reset"})", framed_camera()).http_status, 200u);
  EXPECT_FALSE(controls.newer_than(3)->settings.camera);
}

}  // namespace
}  // namespace echoslice::daemon

namespace echoslice::daemon {
namespace {

TEST(Controls, AReloadedConfigurationReplacesCommandedChangesAsANewVersion) {
  Controls controls{RenderOptions{}};
  ASSERT_EQ(controls
                .apply(R"({"set": {"light.tilt": 40, "render.threshold": 0.5,
                                   "render.transfer_function": "schools"}})",
                       std::nullopt)
                .http_status,
            200u);
  RenderOptions reloaded;
  reloaded.settings.light.tilt_deg = 55.0;
  reloaded.capacity = 96;
  EXPECT_EQ(controls.reset(reloaded), 2u);
  const auto taken = controls.newer_than(1);
  ASSERT_TRUE(taken);
  EXPECT_EQ(taken->version, 2u);
  EXPECT_EQ(taken->settings.light.tilt_deg, 55.0);
  EXPECT_EQ(taken->capacity, 96u);
  // The configured transfer function, not the commanded preset cut at 0.5.
  EXPECT_EQ(taken->settings.transfer.points().size(), reloaded.settings.transfer.points().size());
  const json state = json::parse(controls.state_json());
  EXPECT_EQ(state["render.threshold"], 0.0);
  EXPECT_EQ(state["render.transfer_function"], "configured");
  EXPECT_EQ(state["light.tilt"], 55.0);
  // Reloads are not commands: the command counters stay.
  EXPECT_EQ(controls.accepted(), 1u);
  // A command afterwards changes the reloaded settings, not the commanded ones before.
  ASSERT_EQ(controls.apply(R"({"set": {"light.azimuth": 10}})", std::nullopt).http_status, 200u);
  EXPECT_EQ(controls.newer_than(2)->settings.light.tilt_deg, 55.0);
}

}  // namespace
}  // namespace echoslice::daemon
