#include "echoslice/io/wire/udp_reassembly.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <iterator>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/wire/udp_fragments.hpp"

namespace echoslice::io {

namespace {

// Scan ids of a sender completed or dropped lately: fragments of them that come after
// (duplicates, stragglers) are ignored rather than opening a scan that could only be lost.
constexpr std::size_t kFinishedIdsKept = 64;
// A sender with nothing in reassembly silent this long is forgotten, so that a flood of
// senders (or spoofed source ports) cannot grow the table without bound.
constexpr auto kSenderForgotten = std::chrono::seconds(60);

// Serial-number order (RFC 1982): ids keep their order across the u32 wrap.
bool older(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) < 0; }

struct Slice {
  std::uint32_t offset = 0;
  std::uint32_t end = 0;  // one past the slice's last frame byte
};

struct Assembly {
  std::uint32_t scan_id = 0;
  std::uint32_t count = 0;
  std::uint32_t frame_bytes = 0;
  std::uint64_t charged_bytes = 0;
  std::unique_ptr<std::uint8_t[]> frame;  // uninitialised: pages are touched as slices arrive
  std::map<std::uint32_t, Slice> slices;  // by fragment index
  std::uint64_t received_bytes = 0;
  std::uint64_t stream_offset = 0;
  std::uint64_t opened_order = 0;  // across senders: which scan opened first
  std::chrono::steady_clock::time_point opened;
};

struct Sender {
  std::string name;
  std::deque<Assembly> assemblies;  // in the order their first fragments came
  std::deque<std::uint32_t> finished;
  std::optional<std::uint32_t> newest_completed;
  std::uint64_t bytes_received = 0;
  std::uint64_t bytes_held = 0;
  std::chrono::steady_clock::time_point last_heard;
};

std::uint64_t charge_for(std::uint32_t frame_bytes, std::uint32_t count) {
  return std::uint64_t{frame_bytes} + std::uint64_t{count} * kReassemblyBytesPerFragment;
}

}  // namespace

struct UdpReassembly::State {
  UdpReassemblyOptions options;
  std::chrono::steady_clock::duration timeout{};
  std::map<std::string, Sender, std::less<>> senders;
  std::uint64_t bytes_held = 0;
  std::size_t scans_held = 0;
  std::uint64_t senders_heard = 0;
  std::uint64_t next_order = 0;
  std::vector<ReassemblyEvent>* out = nullptr;  // the events of the call in progress

  void reject(FrameRejection reason, std::string message, std::uint64_t offset,
              std::uint64_t bytes) {
    out->push_back(Rejected{reason, std::move(message), offset, bytes});
  }

  void mark_finished(Sender& s, std::uint32_t scan_id) {
    s.finished.push_back(scan_id);
    if (s.finished.size() > kFinishedIdsKept) s.finished.pop_front();
  }

  void release(Sender& s, const Assembly& a) {
    ECHOSLICE_ASSERT(s.bytes_held >= a.charged_bytes && bytes_held >= a.charged_bytes,
                     "reassembly charges balance");
    s.bytes_held -= a.charged_bytes;
    bytes_held -= a.charged_bytes;
    --scans_held;
  }

  // Drops an open scan, counted once as fragment_lost.
  void lose(Sender& s, std::deque<Assembly>::iterator a, const std::string& why) {
    reject(FrameRejection::FragmentLost,
           fmt::format("udp {}: scan {}: {} of {} fragments ({} of {} bytes) arrived; {}; scan "
                       "dropped",
                       s.name, a->scan_id, a->slices.size(), a->count, a->received_bytes,
                       a->frame_bytes, why),
           a->stream_offset, a->received_bytes);
    mark_finished(s, a->scan_id);
    release(s, *a);
    s.assemblies.erase(a);
  }

  // The scan opened first among all senders', for the total bound.
  std::pair<Sender*, std::deque<Assembly>::iterator> oldest_open() {
    std::pair<Sender*, std::deque<Assembly>::iterator> oldest{nullptr, {}};
    for (auto& [name, s] : senders) {
      if (s.assemblies.empty()) continue;
      if (oldest.first == nullptr ||
          s.assemblies.front().opened_order < oldest.second->opened_order) {
        oldest = {&s, s.assemblies.begin()};
      }
    }
    return oldest;
  }

  // Why fragment `index` at [offset, end) cannot belong to `a`, or nothing. Fragments tile the
  // frame in index order, each at least one byte: a fragment must start where its present
  // predecessor ends (or leave a byte for each missing one between), likewise before its
  // successor, fragment 0 at byte 0 and the last ending at the frame's end.
  static std::optional<std::string> misplaced(const Assembly& a, std::uint32_t index,
                                              std::uint32_t offset, std::uint32_t end) {
    const auto next = a.slices.upper_bound(index);
    const bool has_previous = next != a.slices.begin();
    const std::int64_t previous_index =
        has_previous ? std::int64_t{std::prev(next)->first} : std::int64_t{-1};
    const std::uint32_t previous_end = has_previous ? std::prev(next)->second.end : 0;
    const std::int64_t next_index = next != a.slices.end() ? std::int64_t{next->first} : a.count;
    const std::uint32_t next_offset = next != a.slices.end() ? next->second.offset : a.frame_bytes;
    const auto missing_before = static_cast<std::uint64_t>(index - previous_index - 1);
    const auto missing_after = static_cast<std::uint64_t>(next_index - index - 1);
    const auto name = [](std::int64_t i, std::uint32_t count, bool start) {
      if (i < 0 || i >= count) return std::string(start ? "the frame's start" : "the frame's end");
      return fmt::format("fragment {}", i);
    };
    if (offset < previous_end) {
      return fmt::format("frame bytes {}…{} overlap {}, which ends at {}", offset, end - 1,
                         name(previous_index, a.count, true), previous_end);
    }
    if (offset - previous_end != 0 && missing_before == 0) {
      return fmt::format("starts at frame byte {}, {} ends at {} (fragments tile the frame)",
                         offset, name(previous_index, a.count, true), previous_end);
    }
    if (offset - previous_end < missing_before) {
      return fmt::format(
          "starts at frame byte {}: no room after {} (ending at {}) for the {} "
          "fragments between",
          offset, name(previous_index, a.count, true), previous_end, missing_before);
    }
    if (end > next_offset) {
      return fmt::format("frame bytes {}…{} overlap {}, which starts at {}", offset, end - 1,
                         name(next_index, a.count, false), next_offset);
    }
    if (next_offset - end != 0 && missing_after == 0) {
      return fmt::format("ends at frame byte {}, {} starts at {} (fragments tile the frame)", end,
                         name(next_index, a.count, false), next_offset);
    }
    if (next_offset - end < missing_after) {
      return fmt::format(
          "ends at frame byte {}: no room before {} (at {}) for the {} fragments "
          "between",
          end, name(next_index, a.count, false), next_offset, missing_after);
    }
    return std::nullopt;
  }

  // Room for a new scan charged `charge` bytes: drops the sender's oldest scans over its
  // bounds, then the oldest of any sender over the total. False: it can never fit.
  bool make_room(Sender& s, std::uint64_t charge, const UdpFragment& f, std::uint64_t offset,
                 std::size_t datagram_bytes) {
    const auto limit = std::min(options.max_bytes_per_sender, options.max_bytes);
    if (charge > limit) {
      reject(FrameRejection::Oversized,
             fmt::format("udp {}: scan {} fragment {}: a frame of {} bytes in {} fragments needs "
                         "{} bytes of reassembly, over the bound of {} ({}); datagram dropped",
                         s.name, f.scan_id, f.index, f.frame_bytes, f.count, charge, limit,
                         limit == options.max_bytes_per_sender
                             ? "source.max_reassembly_bytes_per_sender"
                             : "source.max_reassembly_bytes"),
             offset, datagram_bytes);
      return false;
    }
    while (s.assemblies.size() >= options.max_scans_per_sender) {
      lose(s, s.assemblies.begin(),
           fmt::format("more than {} of the sender's scans in reassembly "
                       "(source.max_scans_in_reassembly)",
                       options.max_scans_per_sender));
    }
    while (s.bytes_held + charge > options.max_bytes_per_sender) {
      lose(s, s.assemblies.begin(),
           fmt::format("the sender's scans would hold more than {} bytes "
                       "(source.max_reassembly_bytes_per_sender)",
                       options.max_bytes_per_sender));
    }
    while (bytes_held + charge > options.max_bytes) {
      auto [owner, a] = oldest_open();
      ECHOSLICE_ASSERT(owner != nullptr, "bytes held belong to an open scan");
      lose(*owner, a,
           fmt::format("all senders' scans would hold more than {} bytes "
                       "(source.max_reassembly_bytes)",
                       options.max_bytes));
    }
    return true;
  }

  void on_datagram(std::string_view sender, std::span<const std::uint8_t> bytes,
                   std::chrono::steady_clock::time_point now) {
    auto it = senders.find(sender);
    if (it == senders.end()) {
      it = senders.emplace(std::string(sender), Sender{}).first;
      it->second.name = std::string(sender);
      ++senders_heard;
    }
    Sender& s = it->second;
    const std::uint64_t offset = s.bytes_received;
    s.bytes_received += bytes.size();
    s.last_heard = now;
    auto parsed = parse_fragment(bytes, options.max_body_bytes);
    if (const auto* problem = std::get_if<FragmentProblem>(&parsed)) {
      return reject(problem->reason,
                    fmt::format("udp {}: {}; datagram dropped", s.name, problem->message), offset,
                    bytes.size());
    }
    const UdpFragment& f = std::get<UdpFragment>(parsed);
    const auto drop_datagram = [&](const std::string& why) {
      reject(FrameRejection::Malformed,
             fmt::format("udp {}: scan {} fragment {}: {}; datagram dropped", s.name, f.scan_id,
                         f.index, why),
             offset, bytes.size());
    };
    if (std::find(s.finished.begin(), s.finished.end(), f.scan_id) != s.finished.end()) {
      return;  // a duplicate of a scan handed over, or a straggler of one counted as lost
    }
    auto a = std::find_if(s.assemblies.begin(), s.assemblies.end(),
                          [&](const Assembly& x) { return x.scan_id == f.scan_id; });
    if (a == s.assemblies.end() && s.newest_completed && older(f.scan_id, *s.newest_completed) &&
        *s.newest_completed - f.scan_id <= kFinishedIdsKept) {
      // Overtaken: handing it over now would put it after a newer scan.
      reject(FrameRejection::FragmentLost,
             fmt::format("udp {}: scan {}: its first fragment came after scan {} completed; "
                         "scan dropped",
                         s.name, f.scan_id, *s.newest_completed),
             offset, bytes.size());
      mark_finished(s, f.scan_id);
      return;
    }
    const auto end = static_cast<std::uint32_t>(f.offset + f.payload.size());
    if (a == s.assemblies.end()) {
      Assembly probe;  // checks the fragment against an empty frame before anything is kept
      probe.count = f.count;
      probe.frame_bytes = f.frame_bytes;
      if (auto why = misplaced(probe, f.index, f.offset, end)) return drop_datagram(*why);
      const std::uint64_t charge = charge_for(f.frame_bytes, f.count);
      if (!make_room(s, charge, f, offset, bytes.size())) return;
      Assembly& opened = s.assemblies.emplace_back();
      opened.scan_id = f.scan_id;
      opened.count = f.count;
      opened.frame_bytes = f.frame_bytes;
      opened.charged_bytes = charge;
      opened.frame.reset(new std::uint8_t[f.frame_bytes]);
      opened.stream_offset = offset;
      opened.opened_order = next_order++;
      opened.opened = now;
      s.bytes_held += charge;
      bytes_held += charge;
      ++scans_held;
      a = s.assemblies.end() - 1;
    } else if (a->count != f.count || a->frame_bytes != f.frame_bytes) {
      return drop_datagram(
          fmt::format("{} fragments of a {}-byte frame, earlier fragments said "
                      "{} of {} bytes",
                      f.count, f.frame_bytes, a->count, a->frame_bytes));
    } else if (const auto known = a->slices.find(f.index); known != a->slices.end()) {
      if (known->second.offset == f.offset && known->second.end == end &&
          std::memcmp(a->frame.get() + f.offset, f.payload.data(), f.payload.size()) == 0) {
        return;  // a duplicate
      }
      return drop_datagram(
          fmt::format("frame bytes {}…{}, unlike the fragment {} that came "
                      "before (bytes {}…{})",
                      f.offset, end - 1, f.index, known->second.offset, known->second.end - 1));
    } else if (auto why = misplaced(*a, f.index, f.offset, end)) {
      return drop_datagram(*why);
    }
    std::memcpy(a->frame.get() + f.offset, f.payload.data(), f.payload.size());
    a->slices.emplace(f.index, Slice{f.offset, end});
    a->received_bytes += f.payload.size();
    // Every fragment present and none misplaced: they tile the frame.
    if (a->slices.size() == a->count) complete(s, a);
  }

  void complete(Sender& s, std::deque<Assembly>::iterator a) {
    const std::uint32_t scan_id = a->scan_id;
    ReassembledFrame done{s.name, scan_id, a->stream_offset, std::move(a->frame), a->frame_bytes};
    release(s, *a);
    s.assemblies.erase(a);
    // One sender's datagrams mostly arrive in order: an older scan still open when a newer one
    // completes has lost a fragment, and waiting for it would hand scans over out of order.
    for (auto older_scan = s.assemblies.begin(); older_scan != s.assemblies.end();) {
      if (older(older_scan->scan_id, scan_id)) {
        const auto at = older_scan - s.assemblies.begin();
        lose(s, older_scan, fmt::format("scan {} completed after it", scan_id));
        older_scan = s.assemblies.begin() + at;
      } else {
        ++older_scan;
      }
    }
    mark_finished(s, scan_id);
    if (!s.newest_completed || older(*s.newest_completed, scan_id)) s.newest_completed = scan_id;
    out->push_back(std::move(done));
  }

  void expire(std::chrono::steady_clock::time_point now) {
    for (auto it = senders.begin(); it != senders.end();) {
      Sender& s = it->second;
      for (auto a = s.assemblies.begin(); a != s.assemblies.end();) {
        if (now - a->opened >= timeout) {
          const auto at = a - s.assemblies.begin();
          lose(s, a,
               fmt::format("not complete {} s after its first fragment "
                           "(source.reassembly_timeout_s)",
                           options.timeout_s));
          a = s.assemblies.begin() + at;
        } else {
          ++a;
        }
      }
      if (s.assemblies.empty() && now - s.last_heard > kSenderForgotten) {
        it = senders.erase(it);
      } else {
        ++it;
      }
    }
  }
};

UdpReassembly::UdpReassembly(UdpReassemblyOptions options) : state_(std::make_unique<State>()) {
  if (!std::isfinite(options.timeout_s) || options.timeout_s <= 0.0) {
    throw std::invalid_argument(
        fmt::format("source.reassembly_timeout_s = {}: must be a positive number of seconds",
                    options.timeout_s));
  }
  if (options.max_scans_per_sender == 0) {
    throw std::invalid_argument("source.max_scans_in_reassembly = 0: must be at least 1");
  }
  if (options.max_bytes_per_sender == 0 || options.max_bytes == 0) {
    throw std::invalid_argument(
        "source.max_reassembly_bytes_per_sender and source.max_reassembly_bytes must be at "
        "least 1");
  }
  state_->options = options;
  state_->timeout = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options.timeout_s));
}

UdpReassembly::~UdpReassembly() = default;
UdpReassembly::UdpReassembly(UdpReassembly&&) noexcept = default;
UdpReassembly& UdpReassembly::operator=(UdpReassembly&&) noexcept = default;

std::vector<ReassemblyEvent> UdpReassembly::on_datagram(std::string_view sender,
                                                        std::span<const std::uint8_t> datagram,
                                                        Clock::time_point now) {
  std::vector<ReassemblyEvent> events;
  state_->out = &events;
  state_->on_datagram(sender, datagram, now);
  state_->out = nullptr;
  return events;
}

std::vector<ReassemblyEvent> UdpReassembly::expire(Clock::time_point now) {
  std::vector<ReassemblyEvent> events;
  state_->out = &events;
  state_->expire(now);
  state_->out = nullptr;
  return events;
}

std::uint64_t UdpReassembly::bytes_held() const { return state_->bytes_held; }
std::size_t UdpReassembly::scans_held() const { return state_->scans_held; }
std::uint64_t UdpReassembly::senders_heard() const { return state_->senders_heard; }
const UdpReassemblyOptions& UdpReassembly::options() const { return state_->options; }

}  // namespace echoslice::io
