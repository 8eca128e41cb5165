// The GLFW window context, on a real X server (Xvfb in CI: ctest runs this under xvfb-run).

#include "echoslice/render/window/window_context.hpp"

#include <gtest/gtest.h>

#include "echoslice/render/volume_renderer.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::render {
namespace {

TEST(WindowContextGL, OpensAnOpenGL45CoreWindowThatRenders) {
  WindowOptions options;
  options.width = 96;
  options.height = 64;
  options.title = "echoslice test";
  std::unique_ptr<WindowContext> window;
  try {
    window = WindowContext::create(options);
  } catch (const std::exception& error) {
    FAIL() << error.what();
  }
  EXPECT_FALSE(window->renderer().empty());
  EXPECT_EQ(window->framebuffer_width(), 96u);
  EXPECT_EQ(window->framebuffer_height(), 64u);
  EXPECT_FALSE(window->should_close());
  // The renderer works in this context as in the headless one.
  VolumeRenderer renderer(4);
  for (int i = 0; i < 3; ++i) {
    io::Scan scan = testing::make_scan(8, 6);
    scan.timestamp_s = 1.0 + i;
    scan.pose[3] = glm::dvec4(0.0, 0.0, 0.002 * i, 1.0);
    std::fill(scan.pixels.begin(), scan.pixels.end(), std::uint8_t{255});
    ASSERT_TRUE(renderer.insert(scan).ok());
  }
  RenderSettings settings;
  settings.width = 32;
  settings.height = 24;
  settings.transfer = TransferFunction(1e-3, {{0.0, {1, 1, 1, 0.5}}, {1.0, {1, 1, 1, 0.5}}});
  const io::RgbaImage image = renderer.render(settings);
  EXPECT_GT(image.at(16, 12)[0], 0);  // the stack at the centre of the default view
  window->swap_buffers();
  window->poll_events();
}

}  // namespace
}  // namespace echoslice::render
