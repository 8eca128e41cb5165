#include "echoslice/io/sources/watched_directory_source.hpp"

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <unistd.h>

#include "echoslice/io/core/timestamp_order.hpp"
#include "echoslice/io/sources/source_thread.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"
#include "echoslice/io/survey/survey_reader.hpp"
#include "scan_file_rejection.hpp"

namespace echoslice::io {

namespace fs = std::filesystem;

namespace {

// How long one attempt to hand a scan to a full queue waits before looking at stop().

std::optional<std::uint64_t> scan_number(const std::string& stem) {
  if (stem.empty() || stem.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(stem.data(), stem.data() + stem.size(), value);
  if (ec != std::errc() || end != stem.data() + stem.size()) return std::nullopt;
  return value;
}

bool is_bitmap_extension(const std::string& ext) {
  return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".exr";
}

std::string errno_text() { return std::strerror(errno); }

// A file descriptor closed with its owner.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd = -1) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }
  void reset(int fd) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_;
};

// What identifies a file's contents well enough to tell a rewrite: inode, size, mtime.
struct FileStamp {
  ino_t inode = 0;
  off_t size = 0;
  std::int64_t mtime_ns = 0;
  bool operator==(const FileStamp&) const = default;
};

std::optional<FileStamp> stamp_of(const fs::path& file) {
  struct stat status {};
  if (::stat(file.c_str(), &status) != 0) return std::nullopt;
  return FileStamp{status.st_ino, status.st_size,
                   std::int64_t{status.st_mtim.tv_sec} * 1'000'000'000 + status.st_mtim.tv_nsec};
}

// The complete files seen for one scan number.
struct PendingScan {
  std::optional<fs::path> header;
  std::set<fs::path> bitmaps;  // more than one is reported when the scan is read
  bool done = false;           // handed over (or passed over at start): never read again
  // The files as they were when reading them failed: an event for files unchanged since
  // (one queued before the directory was listed, a rescan) does not report them again.
  std::optional<std::vector<std::optional<FileStamp>>> failed;
};

}  // namespace

struct WatchedDirectorySource::Impl {
  fs::path directory;
  fs::path scans_dir;
  ScanQueue& queue;
  WatchedDirectoryOptions options;
  std::function<void(const Rejected&)> on_rejected;
  SurveyManifest manifest;
  SourceCounters counters;
  std::atomic<bool> running{true};
  FileDescriptor inotify;
  FileDescriptor stop_event;
  int scans_watch = -1;
  int directory_watch = -1;
  std::map<std::uint64_t, PendingScan> pending;
  std::vector<ScanFilePair> existing;  // listed by the constructor: what "at start" means
  TimestampOrder order;
  SourceThread thread;  // its token ends a push blocked on a full queue; the wake, the poll

  Impl(fs::path dir, ScanQueue& q, WatchedDirectoryOptions o,
       std::function<void(const Rejected&)> report)
      : directory(std::move(dir)),
        scans_dir(directory / "scans"),
        queue(q),
        options(std::move(o)),
        on_rejected(std::move(report)) {}

  void reject(const Rejected& r) {
    if (on_rejected) on_rejected(r);  // reported before counted: a counter seen, its report made
    counters.count_rejection(r.reason);
  }

  // Reads survey.toml if it is there; without it, each header needs its own [geometry].
  Status load_manifest() {
    std::error_code ec;
    if (!fs::exists(directory / "survey.toml", ec)) {
      manifest = SurveyManifest{};
      manifest.path = directory / "survey.toml";
      return Success{};
    }
    std::vector<std::string> warnings;
    auto read = read_survey_manifest(directory, warnings);
    if (!read) return read.error();
    manifest = std::move(read.value());
    return Success{};
  }

  bool stopping() const { return thread.stop_requested(); }

  // Hands the scan over; false when stopping (a wait for room ends with the stop).
  bool hand_over(Scan&& scan) {
    const std::size_t bytes = scan.pixels.size();
    counters.accepted.fetch_add(1);  // counted before the hand-over, as the consumer sees it
    if (!queue.push(std::move(scan), thread.token())) {
      counters.accepted.fetch_sub(1);  // shutting down: not handed over
      return false;
    }
    counters.bytes.fetch_add(bytes);
    return true;
  }

  // Reads the scan if both its files are complete; false when stopping.
  bool try_ingest(std::uint64_t number) {
    PendingScan& entry = pending[number];
    if (entry.done || !entry.header || entry.bitmaps.empty()) return true;
    ScanFilePair files;
    files.number = number;
    files.header = entry.header;
    files.bitmap = *entry.bitmaps.begin();
    files.extra_bitmaps.assign(std::next(entry.bitmaps.begin()), entry.bitmaps.end());
    // Stamped before reading, so that a rewrite while it is read shows as a change.
    std::vector<std::optional<FileStamp>> stamps{stamp_of(*files.header)};
    for (const fs::path& bitmap : entry.bitmaps) stamps.push_back(stamp_of(bitmap));
    if (entry.failed && *entry.failed == stamps) return true;
    auto read = detail::read_scan_pair(files, manifest, options.limits);
    if (auto* rejected = std::get_if<Rejected>(&read)) {
      entry.failed = std::move(stamps);  // not done: a rewrite of either file tries again
      reject(*rejected);
      return true;
    }
    Scan& scan = std::get<ScanRead>(read).scan;
    if (Status admitted = order.admit(scan.sequence, scan.timestamp_s); !admitted) {
      entry.failed = std::move(stamps);
      reject({FrameRejection::InvalidScan,
              fmt::format("{}: {}", files.header->string(), admitted.error().message)});
      return true;
    }
    entry.done = true;
    entry.header.reset();
    entry.bitmaps.clear();
    return hand_over(std::move(scan));
  }

  // A file in scans/ was closed after writing or renamed into place; false when stopping.
  bool file_complete(const std::string& name) {
    // Writers' temporaries (N.partial.png) and hidden files are passed over, as by readers.
    if (name.starts_with(".") || name.find(".partial.") != std::string::npos) return true;
    const fs::path path = scans_dir / name;
    const std::string ext = path.extension().string();
    const auto number = scan_number(path.stem().string());
    if (!number || !(ext == ".toml" || is_bitmap_extension(ext))) return true;
    PendingScan& entry = pending[*number];
    if (entry.done) return true;  // each scan is read once
    if (ext == ".toml") {
      entry.header = path;
    } else {
      entry.bitmaps.insert(path);
    }
    return try_ingest(*number);
  }

  // Files found by listing scans/ count as complete: at start, and after the kernel's event
  // queue overflowed (events were lost). False when stopping.
  bool take_listed(const std::vector<ScanFilePair>& listed, bool ingest) {
    for (const ScanFilePair& files : listed) {
      if (stopping()) return false;
      PendingScan& entry = pending[files.number];
      if (entry.done) continue;
      if (files.header) entry.header = files.header;
      if (files.bitmap) entry.bitmaps.insert(*files.bitmap);
      for (const fs::path& extra : files.extra_bitmaps) entry.bitmaps.insert(extra);
      if (!ingest) {
        // Passed over: a pair complete now is not read; half a pair is, once completed.
        if (entry.header && !entry.bitmaps.empty()) entry.done = true;
        continue;
      }
      if (!try_ingest(files.number)) return false;
    }
    return true;
  }

  bool rescan() {
    std::vector<std::string> warnings;
    auto listed = list_scan_files(scans_dir, warnings);
    if (!listed) {
      reject({FrameRejection::Unreadable, listed.error().message});
      return true;
    }
    return take_listed(listed.value(), true);
  }

  // survey.toml was (re)written: its geometry applies from now on, and scans that failed
  // (perhaps for want of it) are read again.
  bool manifest_changed() {
    if (Status loaded = load_manifest(); !loaded) {
      reject({FrameRejection::Unreadable,
              fmt::format("{} (the previous survey.toml stays in use)", loaded.error().message)});
      return true;
    }
    for (auto& [number, entry] : pending) {
      entry.failed.reset();  // the files did not change, what they are read with did
      if (!try_ingest(number)) return false;
    }
    return true;
  }

  void run() {
    if (take_listed(existing, options.ingest_existing)) watch();
    running.store(false);
  }

  void watch() {
    // Aligned for the inotify_event records the kernel writes into it.
    alignas(inotify_event) char buffer[64 * 1024];
    pollfd fds[2] = {{inotify.get(), POLLIN, 0}, {stop_event.get(), POLLIN, 0}};
    while (!stopping()) {
      if (::poll(fds, 2, -1) < 0) {
        if (errno == EINTR) continue;
        reject({FrameRejection::Unreadable, fmt::format("{}: poll failed: {} (no longer watched)",
                                                        scans_dir.string(), errno_text())});
        return;
      }
      if (fds[1].revents != 0) return;
      const ssize_t length = ::read(inotify.get(), buffer, sizeof buffer);
      if (length < 0) {
        if (errno == EAGAIN || errno == EINTR) continue;
        reject({FrameRejection::Unreadable,
                fmt::format("{}: reading inotify events failed: {} (no longer watched)",
                            scans_dir.string(), errno_text())});
        return;
      }
      for (ssize_t offset = 0; offset < length;) {
        const auto* event = reinterpret_cast<const inotify_event*>(buffer + offset);
        offset += static_cast<ssize_t>(sizeof(inotify_event) + event->len);
        bool go_on = true;
        if ((event->mask & IN_Q_OVERFLOW) != 0) {
          go_on = rescan();
        } else if (event->len == 0) {
          continue;
        } else if (event->wd == scans_watch) {
          go_on = file_complete(event->name);
        } else if (event->wd == directory_watch && std::strcmp(event->name, "survey.toml") == 0) {
          go_on = manifest_changed();
        }
        if (!go_on) return;
      }
    }
  }
};

WatchedDirectorySource::WatchedDirectorySource(const fs::path& survey_dir, ScanQueue& queue,
                                               WatchedDirectoryOptions options,
                                               std::function<void(const Rejected&)> on_rejected)
    : impl_(std::make_unique<Impl>(survey_dir, queue, std::move(options), std::move(on_rejected))) {
  Impl& impl = *impl_;
  std::error_code ec;
  for (const fs::path& dir : {impl.directory, impl.scans_dir}) {
    if (!fs::is_directory(dir, ec)) {
      throw std::runtime_error(fmt::format(
          "{}: no such directory (a watched survey directory holds scans/ and, optionally, "
          "survey.toml; create both before watching)",
          dir.string()));
    }
  }
  if (Status loaded = impl.load_manifest(); !loaded) {
    throw std::runtime_error(loaded.error().message);
  }
  impl.inotify.reset(::inotify_init1(IN_NONBLOCK | IN_CLOEXEC));
  impl.stop_event.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (impl.inotify.get() < 0 || impl.stop_event.get() < 0) {
    throw std::runtime_error(
        fmt::format("{}: cannot watch: {}", impl.directory.string(), errno_text()));
  }
  constexpr std::uint32_t kComplete = IN_CLOSE_WRITE | IN_MOVED_TO;
  impl.scans_watch = ::inotify_add_watch(impl.inotify.get(), impl.scans_dir.c_str(), kComplete);
  if (impl.scans_watch < 0) {
    throw std::runtime_error(
        fmt::format("{}: cannot watch: {}", impl.scans_dir.string(), errno_text()));
  }
  impl.directory_watch = ::inotify_add_watch(impl.inotify.get(), impl.directory.c_str(), kComplete);
  if (impl.directory_watch < 0) {
    throw std::runtime_error(
        fmt::format("{}: cannot watch: {}", impl.directory.string(), errno_text()));
  }
  // Listed after the watches are set, so that no file completed in between is missed (one
  // seen twice is read once), and before the constructor returns, so that a file written
  // after it is not taken for one present at start.
  std::vector<std::string> warnings;
  auto listed = list_scan_files(impl.scans_dir, warnings);
  if (!listed) throw std::runtime_error(listed.error().message);
  impl.existing = std::move(listed.value());
  impl.counters.connections.fetch_add(1);
  impl.thread.start([this](std::stop_token) { impl_->run(); },
                    [impl = impl_.get()] {
                      // Wakes the poll(); an eventfd write fails only if its counter would
                      // overflow, which one write cannot make it.
                      const std::uint64_t one = 1;
                      [[maybe_unused]] const ssize_t written =
                          ::write(impl->stop_event.get(), &one, sizeof one);
                    });
}

WatchedDirectorySource::~WatchedDirectorySource() { stop(); }

void WatchedDirectorySource::stop() { impl_->thread.stop(); }

std::string WatchedDirectorySource::description() const {
  return fmt::format("watch {}", impl_->directory.string());
}
const SourceCounters& WatchedDirectorySource::counters() const { return impl_->counters; }
bool WatchedDirectorySource::running() const { return impl_->running.load(); }

}  // namespace echoslice::io
