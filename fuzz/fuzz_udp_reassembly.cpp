// UDP reassembly (docs/protocol.md, UDP; UdpReassembly) on a sequence of datagrams from three
// senders on a fake clock, with bounds small enough that every eviction path is reached. The
// input is records: u8 sender (mod 3: "a", "b", "c"), u8 time step in ms (the clock advances,
// then expire() runs), u16 little-endian length, then that many datagram bytes (fewer where
// the input ends). Every whole frame goes through a FrameDecoder as the receiver does.
// A broken invariant traps with a line saying which; a crash, a leak or a hang is a finding.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "echoslice/io/wire/udp_reassembly.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace {

using echoslice::io::UdpReassembly;
using Clock = UdpReassembly::Clock;

constexpr std::string_view kSenders[3] = {"a", "b", "c"};
constexpr auto kTimeout = std::chrono::milliseconds(50);
constexpr std::size_t kMaxScansPerSender = 3;
// Each open scan is charged at least a frame header and one fragment's bookkeeping.
constexpr std::uint64_t kLeastCharge = 16 + echoslice::io::kReassemblyBytesPerFragment;

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_udp_reassembly: invariant broken: %s\n", what);
  __builtin_trap();
}

std::uint32_t u32_at(std::span<const std::uint8_t> bytes, std::size_t at) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) value |= std::uint32_t{bytes[at + i]} << (8 * i);
  return value;
}

// A datagram's fragment header as docs/protocol.md's table lays it out, read here rather than
// by parse_fragment, and only as far as the invariants below need it.
struct Header {
  std::uint32_t scan_id, index, count, frame_bytes, offset;
};
bool read_header(std::span<const std::uint8_t> d, Header& h) {
  if (d.size() <= 28 || std::memcmp(d.data(), "ESLU", 4) != 0) return false;
  h = {u32_at(d, 8), u32_at(d, 12), u32_at(d, 16), u32_at(d, 20), u32_at(d, 24)};
  return true;
}

// Every slice a sender sent, by (scan id, count, frame length, index): a completed frame must
// be made of slices that were sent, each where it said it goes.
using SliceKey = std::tuple<std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t>;
struct SentSlice {
  std::uint32_t offset;
  std::span<const std::uint8_t> payload;
};
struct SenderLog {
  std::uint64_t bytes_sent = 0;
  std::map<SliceKey, std::vector<SentSlice>> slices;
};

bool names_a_sender(const std::string& message) {
  for (const auto name : kSenders) {
    if (message.starts_with("udp " + std::string(name) + ": ")) return true;
  }
  return false;
}

const SenderLog& log_of(const std::map<std::string, SenderLog, std::less<>>& logs,
                        const std::string& message) {
  // "udp a: …": the sender is the one letter after "udp ".
  const auto it = logs.find(std::string_view(message).substr(4, 1));
  static const SenderLog none;
  return it == logs.end() ? none : it->second;
}

void decode(const echoslice::io::ReassembledFrame& frame) {
  echoslice::io::DecoderLimits limits;
  limits.max_body_bytes = 1u << 20;
  echoslice::io::FrameDecoder decoder(limits);
  decoder.feed(frame.frame());
  while (decoder.next()) {
  }
  (void)decoder.finish();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice::io;
  UdpReassemblyOptions options;
  options.timeout_s = 0.05;
  options.max_scans_per_sender = kMaxScansPerSender;
  options.max_bytes_per_sender = 1u << 20;
  options.max_bytes = 2u << 20;
  UdpReassembly reassembly(options);

  Clock::time_point now{std::chrono::hours(1)};
  std::map<std::string, SenderLog, std::less<>> logs;
  std::deque<Clock::time_point> recent;  // arrival times of the datagrams of the last timeout
  std::uint64_t senders_heard = 0;

  const auto check_bounds = [&] {
    check(reassembly.bytes_held() <= reassembly.options().max_bytes, "bytes_held <= max_bytes");
    check((reassembly.scans_held() == 0) == (reassembly.bytes_held() == 0),
          "scans_held == 0 exactly when bytes_held == 0");
    check(reassembly.bytes_held() >= reassembly.scans_held() * kLeastCharge,
          "each open scan is charged its frame header and a fragment");
    check(reassembly.scans_held() <= 3 * kMaxScansPerSender, "scans_held <= the senders' bounds");
    check(reassembly.senders_heard() >= senders_heard, "senders_heard never goes back");
    senders_heard = reassembly.senders_heard();
  };
  // A rejection names its sender, and its bytes lie within what that sender sent.
  const auto check_rejection = [&](const Rejected& r) {
    check(names_a_sender(r.message), "a rejection's message starts \"udp SENDER: \"");
    const SenderLog& log = log_of(logs, r.message);
    check(r.stream_offset <= log.bytes_sent && r.bytes <= log.bytes_sent - r.stream_offset,
          "a rejection's bytes lie within its sender's datagrams");
  };
  // After expire(now), only scans opened by a datagram of the last timeout may be open.
  const auto expire = [&](Clock::time_point at) {
    const std::size_t before = reassembly.scans_held();
    std::size_t lost = 0;
    for (auto& event : reassembly.expire(at)) {
      const auto* r = std::get_if<Rejected>(&event);
      check(r != nullptr, "expire() hands over no frame");
      check(r->reason == FrameRejection::FragmentLost, "expire() only loses scans");
      check_rejection(*r);
      ++lost;
    }
    check(reassembly.scans_held() + lost == before, "each scan expired is reported once");
    while (!recent.empty() && at - recent.front() >= kTimeout) recent.pop_front();
    check(reassembly.scans_held() <= recent.size(), "no scan outlives its timeout");
    check_bounds();
  };

  std::size_t at = 0;
  while (size - at >= 4) {
    const std::string_view sender = kSenders[data[at] % 3];
    now += std::chrono::milliseconds(data[at + 1]);
    const std::size_t length =
        std::min<std::size_t>(data[at + 2] | std::size_t{data[at + 3]} << 8, size - at - 4);
    const std::span<const std::uint8_t> datagram(data + at + 4, length);
    at += 4 + length;

    expire(now);

    SenderLog& log = logs[std::string(sender)];
    log.bytes_sent += datagram.size();
    Header h{};
    const bool has_header = read_header(datagram, h);
    if (has_header) {
      log.slices[{h.scan_id, h.count, h.frame_bytes, h.index}].push_back(
          {h.offset, datagram.subspan(28)});
    }
    recent.push_back(now);

    const std::size_t before = reassembly.scans_held();
    std::size_t frames = 0;
    std::size_t lost = 0;
    for (auto& event : reassembly.on_datagram(sender, datagram, now)) {
      if (const auto* r = std::get_if<Rejected>(&event)) {
        check_rejection(*r);
        lost += r->reason == FrameRejection::FragmentLost;
        continue;
      }
      const auto& frame = std::get<ReassembledFrame>(event);
      ++frames;
      check(frames == 1, "one datagram completes at most one frame");
      check(has_header, "a frame completes on a fragment");
      check(frame.sender == sender && frame.scan_id == h.scan_id,
            "the frame completed is the datagram's sender's and scan's");
      check(frame.size == h.frame_bytes,
            "a completed frame's size is the frame length its fragments declared");
      check(frame.stream_offset < log.bytes_sent, "a frame starts within its sender's datagrams");
      // Every fragment index is present among the slices sent, one of them in place.
      for (std::uint32_t i = 0; i < h.count; ++i) {
        const auto sent = log.slices.find({h.scan_id, h.count, h.frame_bytes, i});
        check(sent != log.slices.end(), "every fragment of a completed frame was sent");
        bool in_place = false;
        for (const SentSlice& s : sent->second) {
          in_place = in_place || (std::uint64_t{s.offset} + s.payload.size() <= frame.size &&
                                  std::memcmp(frame.bytes.get() + s.offset, s.payload.data(),
                                              s.payload.size()) == 0);
        }
        check(in_place, "every fragment's slice is in the frame where it said");
      }
      decode(frame);
    }
    const std::size_t after = reassembly.scans_held();
    check(after + frames <= before + 1, "a datagram opens at most one scan");
    check(after + frames + lost >= before, "every scan closed is handed over or reported lost");
    check_bounds();
  }

  // Far in the future everything has timed out and every sender is forgotten.
  expire(now + std::chrono::hours(1));
  check(reassembly.bytes_held() == 0 && reassembly.scans_held() == 0,
        "nothing is held after every timeout");
  return 0;
}
