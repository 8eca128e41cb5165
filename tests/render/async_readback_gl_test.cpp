// The asynchronous readback (pixel buffer objects behind fences) against the synchronous one:
// the same frames, bit for bit, also with two frames in flight while the store changes
// between them (each frame is the one its store gave, measures included).

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"

namespace echoslice::render {
namespace {

class AsyncReadbackGL : public testing::HeadlessGLTest {};

std::vector<io::Scan> sonar_scans(std::uint32_t pings) {
  io::SyntheticOptions options;
  options.kind = io::SyntheticKind::Sonar;
  options.pings = pings;
  options.width = 45;
  options.height = 64;
  options.seed = 3;
  const io::SyntheticSurvey survey(options);
  std::vector<io::Scan> scans;
  for (std::uint32_t i = 0; i < pings; ++i) scans.push_back(survey.scan(i));
  return scans;
}

// Shaded, with the depth axis and grid drawn over the frame on the CPU after the readback:
// those come from the store, which changes between a frame's start and its collection.
RenderSettings small_frame() {
  RenderSettings settings;
  settings.width = 128;
  settings.height = 96;
  settings.planes = 48;
  settings.measures.depth_axis = true;
  settings.measures.grid = true;
  return settings;
}

std::size_t lit(const io::RgbaImage& image) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < image.pixels.size(); i += 4) {
    count += (image.pixels[i] | image.pixels[i + 1] | image.pixels[i + 2]) != 0 ? 1 : 0;
  }
  return count;
}

TEST_F(AsyncReadbackGL, ReturnsExactlyThePixelsOfTheSynchronousReadback) {
  const auto scans = sonar_scans(12);
  const RenderSettings settings = small_frame();
  VolumeRenderer renderer(16);
  for (const io::Scan& scan : scans) ASSERT_TRUE(renderer.insert(scan).ok());
  const io::RgbaImage sync = renderer.render(settings);
  ASSERT_GT(lit(sync), sync.pixels.size() / 4 / 20) << "an empty frame proves nothing";

  EXPECT_EQ(renderer.frames_in_flight(), 0u);
  EXPECT_FALSE(renderer.frame_ready());
  EXPECT_FALSE(renderer.collect_frame());
  renderer.render_async(settings);
  EXPECT_EQ(renderer.frames_in_flight(), 1u);
  // The fence was flushed: it signals without anyone waiting on it (bounded: 10 s).
  for (int i = 0; i < 1000 && !renderer.frame_ready(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(renderer.frame_ready());
  const auto async = renderer.collect_frame();
  ASSERT_TRUE(async);
  EXPECT_EQ(async->width, sync.width);
  EXPECT_EQ(async->height, sync.height);
  EXPECT_EQ(async->pixels, sync.pixels);  // bit-exact: the same GL frame, read another way
  EXPECT_EQ(renderer.frames_in_flight(), 0u);
}

TEST_F(AsyncReadbackGL, TwoFramesInFlightAreEachTheFrameOfTheirStore) {
  const auto scans = sonar_scans(12);
  const RenderSettings settings = small_frame();
  // The references, synchronously: the first 8 pings, then all 12.
  VolumeRenderer reference(16);
  for (std::size_t i = 0; i < 8; ++i) ASSERT_TRUE(reference.insert(scans[i]).ok());
  const io::RgbaImage first = reference.render(settings);
  for (std::size_t i = 8; i < scans.size(); ++i) ASSERT_TRUE(reference.insert(scans[i]).ok());
  const io::RgbaImage second = reference.render(settings);
  ASSERT_NE(first.pixels, second.pixels);

  VolumeRenderer renderer(16);
  for (std::size_t i = 0; i < 8; ++i) ASSERT_TRUE(renderer.insert(scans[i]).ok());
  renderer.render_async(settings);
  for (std::size_t i = 8; i < scans.size(); ++i) ASSERT_TRUE(renderer.insert(scans[i]).ok());
  renderer.render_async(settings);
  EXPECT_EQ(renderer.frames_in_flight(), 2u);
  const auto a = renderer.collect_frame();  // oldest first, waiting for the GPU
  const auto b = renderer.collect_frame();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->pixels, first.pixels);
  EXPECT_EQ(b->pixels, second.pixels);
  EXPECT_FALSE(renderer.collect_frame());

  // And the synchronous path still works beside it, on the same renderer.
  EXPECT_EQ(renderer.render(settings).pixels, second.pixels);
}

}  // namespace
}  // namespace echoslice::render
