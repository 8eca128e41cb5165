#include "echoslice/io/wire/udp_fragments.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/little_endian.hpp"

namespace echoslice::io {

std::vector<std::vector<std::uint8_t>> fragment_frame(std::span<const std::uint8_t> frame,
                                                      std::uint32_t scan_id,
                                                      std::size_t datagram_bytes) {
  ECHOSLICE_ASSERT(datagram_bytes > kFragmentHeaderBytes && datagram_bytes <= kMaxDatagramBytes,
                   "a datagram holds the fragment header and fits UDP");
  ECHOSLICE_ASSERT(!frame.empty() && frame.size() <= 0xffffffffu, "a frame fits its u32 length");
  const std::size_t slice = datagram_bytes - kFragmentHeaderBytes;
  const std::size_t count = (frame.size() + slice - 1) / slice;
  std::vector<std::vector<std::uint8_t>> datagrams;
  datagrams.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t offset = i * slice;
    const std::size_t size = std::min(slice, frame.size() - offset);
    std::vector<std::uint8_t>& d = datagrams.emplace_back();
    d.reserve(kFragmentHeaderBytes + size);
    d.insert(d.end(), kFragmentMagic, kFragmentMagic + 4);
    append_little<std::uint16_t>(d, kFragmentVersion);
    append_little<std::uint16_t>(d, 0);
    append_little<std::uint32_t>(d, scan_id);
    append_little<std::uint32_t>(d, static_cast<std::uint32_t>(i));
    append_little<std::uint32_t>(d, static_cast<std::uint32_t>(count));
    append_little<std::uint32_t>(d, static_cast<std::uint32_t>(frame.size()));
    append_little<std::uint32_t>(d, static_cast<std::uint32_t>(offset));
    d.insert(d.end(), frame.begin() + static_cast<std::ptrdiff_t>(offset),
             frame.begin() + static_cast<std::ptrdiff_t>(offset + size));
  }
  return datagrams;
}

std::variant<UdpFragment, FragmentProblem> parse_fragment(std::span<const std::uint8_t> datagram,
                                                          std::uint32_t max_body_bytes) {
  if (datagram.size() < 4 || !std::equal(kFragmentMagic, kFragmentMagic + 4, datagram.begin())) {
    return FragmentProblem{
        FrameRejection::Garbage,
        fmt::format("datagram of {} bytes without the \"ESLU\" fragment magic", datagram.size())};
  }
  if (datagram.size() < kFragmentHeaderBytes) {
    return FragmentProblem{FrameRejection::Malformed,
                           fmt::format("datagram of {} bytes, shorter than the {}-byte fragment "
                                       "header",
                                       datagram.size(), kFragmentHeaderBytes)};
  }
  const std::uint8_t* p = datagram.data();
  const auto version = load_little<std::uint16_t>(p + 4);
  if (version != kFragmentVersion) {
    return FragmentProblem{
        FrameRejection::BadVersion,
        fmt::format("fragment version {} (this reads version {})", version, kFragmentVersion)};
  }
  UdpFragment f;
  f.scan_id = load_little<std::uint32_t>(p + 8);
  f.index = load_little<std::uint32_t>(p + 12);
  f.count = load_little<std::uint32_t>(p + 16);
  f.frame_bytes = load_little<std::uint32_t>(p + 20);
  f.offset = load_little<std::uint32_t>(p + 24);
  f.payload = datagram.subspan(kFragmentHeaderBytes);
  const auto malformed = [&](const std::string& why) {
    return FragmentProblem{FrameRejection::Malformed,
                           fmt::format("scan {} fragment {}: {}", f.scan_id, f.index, why)};
  };
  const std::uint64_t limit = std::uint64_t{kFrameHeaderBytes} + max_body_bytes;
  if (f.frame_bytes > limit) {
    return FragmentProblem{
        FrameRejection::Oversized,
        fmt::format("scan {} fragment {}: frame of {} bytes exceeds the limit "
                    "of {} (ingest.max_frame_bytes plus the {}-byte frame "
                    "header)",
                    f.scan_id, f.index, f.frame_bytes, limit, kFrameHeaderBytes)};
  }
  if (f.frame_bytes < kFrameHeaderBytes) {
    return malformed(fmt::format("frame of {} bytes, shorter than the {}-byte frame header",
                                 f.frame_bytes, kFrameHeaderBytes));
  }
  if (f.count == 0 || f.index >= f.count) {
    return malformed(
        fmt::format("index {} of {} fragments (must be below the count)", f.index, f.count));
  }
  if (f.count > f.frame_bytes) {
    return malformed(fmt::format("{} fragments for a frame of {} bytes (each carries at least one)",
                                 f.count, f.frame_bytes));
  }
  if (f.payload.empty()) return malformed("no frame bytes after the header");
  if (std::uint64_t{f.offset} + f.payload.size() > f.frame_bytes) {
    return malformed(fmt::format("{} bytes at frame byte {} run past the frame's {} bytes",
                                 f.payload.size(), f.offset, f.frame_bytes));
  }
  return f;
}

}  // namespace echoslice::io
