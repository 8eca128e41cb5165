#include "stream_ingest.hpp"

namespace echoslice::io::detail {

namespace {

void reject(const Rejected& r, SourceCounters& counters, const RejectionReport& report) {
  if (report) report(r);  // reported before counted: a counter seen, its report made
  counters.count_rejection(r.reason);
}

}  // namespace

bool ingest_bytes(FrameDecoder& decoder, std::span<const std::uint8_t> bytes, ScanQueue& queue,
                  SourceCounters& counters, const RejectionReport& report, std::stop_token stop) {
  counters.bytes.fetch_add(bytes.size());
  decoder.feed(bytes);
  while (auto event = decoder.next()) {
    if (auto* scan = std::get_if<DecodedScan>(&*event)) {
      counters.accepted.fetch_add(1);
      if (!queue.push(std::move(scan->scan), stop)) {
        counters.accepted.fetch_sub(1);  // shutting down: not handed over
        return false;
      }
    } else {
      reject(std::get<Rejected>(*event), counters, report);
    }
  }
  return true;
}

void end_stream(FrameDecoder& decoder, SourceCounters& counters, const RejectionReport& report) {
  for (const Rejected& r : decoder.finish()) reject(r, counters, report);
}

}  // namespace echoslice::io::detail
