#pragma once
// What every byte-stream source (a TCP connection either way round, a USB bulk pipe) does with
// the bytes it receives: decode them, hand valid scans over (counted before the hand-over, so
// whoever takes a scan sees it counted) and report then count each rejection.

#include <functional>
#include <span>
#include <stop_token>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io::detail {

using RejectionReport = std::function<void(const Rejected&)>;

// False when the queue closed or `stop` was requested (shutting down) before every scan was
// handed over.
bool ingest_bytes(FrameDecoder& decoder, std::span<const std::uint8_t> bytes, ScanQueue& queue,
                  SourceCounters& counters, const RejectionReport& report,
                  std::stop_token stop = {});
// The stream ended: what was cut short is reported and counted.
void end_stream(FrameDecoder& decoder, SourceCounters& counters, const RejectionReport& report);

}  // namespace echoslice::io::detail
