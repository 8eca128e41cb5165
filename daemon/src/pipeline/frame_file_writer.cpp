// The frame file: the newest frame, at most every output.frame_file_interval_s, on a thread
// of its own so that encoding never holds up the render thread; and replace_file, which the
// status file is written through too.

#include <filesystem>
#include <functional>

#include <fmt/format.h>

#include "pipeline/live_daemon_impl.hpp"

namespace echoslice::daemon {

namespace {

// Beside the target; the extension stays last: OpenImageIO picks the format by it.
std::filesystem::path partial_name(const std::filesystem::path& file) {
  return file.parent_path() /
         fmt::format(".{}.partial{}", file.stem().string(), file.extension().string());
}

}  // namespace

io::Status replace_file(const std::filesystem::path& file,
                        const std::function<io::Status(const std::filesystem::path&)>& write) {
  const std::filesystem::path partial = partial_name(file);
  if (io::Status written = write(partial); !written) return written;
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec) {
    return io::Error{fmt::format("{}: cannot replace: {}", file.string(), ec.message())};
  }
  return io::Success{};
}

void LiveDaemon::Impl::frame_file_loop() {
  std::uint64_t written = 0;
  Clock::time_point last_write{};
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config.frame_file_interval_s));
  while (!stopping.load()) {
    const auto frame = frames.wait_newer(written, std::chrono::milliseconds(200));
    if (!frame) continue;
    if (Clock::now() - last_write < interval) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;  // the newest frame at the end of the interval is the one written
    }
    const io::Status status = replace_file(
        config.frame_file, [&](const auto& path) { return io::write_image(path, frame->image); });
    if (!status) spdlog::error("frame file: {}", status.error().message);
    written = frame->number;
    last_write = Clock::now();
  }
  // A clean stop leaves the last frame in the file, not one up to an interval older.
  if (const auto last = frames.latest(); last && last->number > written) {
    const io::Status status = replace_file(
        config.frame_file, [&](const auto& path) { return io::write_image(path, last->image); });
    if (!status) spdlog::error("frame file: {}", status.error().message);
  }
}

}  // namespace echoslice::daemon
