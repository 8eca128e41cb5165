#pragma once
// A recording replayed as a live source: any input io::open_recording reads (a survey
// directory, a PLUS sequence, a KMALL recording) handed to a ScanQueue on its own thread at
// the recorded pace × speed, once or looping. Bad scans are reported and counted by reason
// (Unreadable: a file that does not read; InvalidScan: a scan that fails validation or the
// timestamp order) and the rest replayed. stop() never closes the queue: several sources may
// share it.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct ReplayOptions {
  double speed = 1.0;  // × the recorded pace; 0: as fast as the queue takes the scans
  // Replays again and again. Each pass is shifted so that timestamps and sequence numbers keep
  // increasing (io/replay_clock.hpp's ReplayLoop); bad scans are reported and counted in the
  // first pass only (later passes hold the same ones).
  bool loop = false;
  RecordingOptions recording;
};

class ReplaySource final : public ScanSource {
 public:
  // Opens `input` and starts replaying. Throws std::runtime_error with the recording's message
  // (which names the path) when it cannot be opened, or naming the speed when it is negative
  // or not finite (start-up errors).
  ReplaySource(const std::filesystem::path& input, ScanQueue& queue, ReplayOptions options = {},
               std::function<void(const Rejected&)> on_rejected = {});
  ~ReplaySource();  // stops and joins the replay thread
  ReplaySource(const ReplaySource&) = delete;
  ReplaySource& operator=(const ReplaySource&) = delete;

  std::string description() const override;  // "replay survey /data/line3 ×2 loop"
  // connections: passes begun; bytes: pixel bytes handed over.
  const SourceCounters& counters() const override;
  // Returns within a few tens of milliseconds, even while the queue is full; the scan being
  // handed over then is dropped (not counted as accepted).
  void stop() override;
  // False once a replay without loop has handed over everything, or after stop().
  bool running() const override;
  // Passes begun (1 during the first).
  std::uint64_t passes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
