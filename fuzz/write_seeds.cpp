// Seeds for the fuzzers' corpora that no file in the repository holds as such: wire-protocol
// frames of valid scans (each pixel format, both geometries, version 2's metadata block), survey
// headers (a manifest with and without a default geometry and metadata, a scan header with and
// without its own), datagram sequences
// of fragmented scans from three senders (in order, interleaved, reordered, duplicated, lost,
// overtaken, over the bounds) and raw frame stream commands and headers (from the tables of
// docs/protocol.md). scripts/fuzz.sh --merge adds the real recordings' heads, the shipped
// configuration and control commands, and minimises them all into fuzz/corpus/.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"
#include "echoslice/io/wire/udp_fragments.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "reference/scan_factory.hpp"

namespace {

std::string file_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// fuzz_survey_header's input: survey.toml, its separator line, scans/000000.toml.
int write_survey_header_seeds(const std::filesystem::path& dir) {
  using namespace echoslice;
  std::filesystem::create_directories(dir);
  const auto work = dir / "survey.tmp";
  int n = 0;
  for (const bool default_fan : {false, true}) {
    for (const bool own_geometry : {false, true}) {
      std::filesystem::remove_all(work);
      std::filesystem::create_directories(work / "scans");
      io::SurveyManifest manifest;
      manifest.name = "seed";
      manifest.source["generator"] = "write_seeds";
      if (default_fan) {
        manifest.default_geometry = io::FanGeometry{-60.0, 60.0, {}, 0.5, 20.0};
        manifest.default_metadata =
            io::ScanMetadata{io::Modality::Sonar, io::DbScale{io::DbQuantity::Sv, -90.0, -30.0}};
      }
      io::Scan scan = testing::make_scan(6, 4, io::PixelFormat::U8);
      scan.metadata = manifest.default_metadata.value_or(io::ScanMetadata{});
      if (own_geometry) {
        scan.geometry = io::FanGeometry{-45.0, 45.0, {}, 1.0, 30.0};
        scan.metadata = {io::Modality::Other, io::DbScale{io::DbQuantity::Ts, -70.0, -10.0}};
        // The sounder's bottom per column, one beam without a detection.
        scan.bottom_range_m = {12.5f, 13.0f, std::numeric_limits<float>::quiet_NaN(), 13.5f,
                               14.0f, 14.25f};
      }
      if (!io::write_survey_manifest(work, manifest) ||
          !io::write_scan_files(work, 0, scan, manifest, io::BitmapFormat::Png)) {
        std::fprintf(stderr, "write_seeds: cannot write a survey in %s\n", work.c_str());
        return -1;
      }
      std::ofstream(dir / ("survey-" + std::to_string(n++) + ".toml"), std::ios::binary)
          << file_text(work / "survey.toml") << "\n#--- scan header\n"
          << file_text(work / "scans" / "000000.toml");
    }
  }
  std::filesystem::remove_all(work);
  return n;
}

void write_file(const std::filesystem::path& file, std::span<const std::uint8_t> bytes) {
  std::ofstream(file, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

// fuzz_wire_decoder's input: frames as a TCP stream carries them.
int write_wire_seeds(const std::filesystem::path& dir) {
  using namespace echoslice;
  std::filesystem::create_directories(dir);
  int n = 0;
  for (const io::PixelFormat format :
       {io::PixelFormat::U8, io::PixelFormat::U16, io::PixelFormat::F32}) {
    for (const bool fan : {false, true}) {
      io::Scan scan = testing::make_scan(6, 4, format);
      if (fan) scan.geometry = io::FanGeometry{-60.0, 60.0, {}, 0.5, 20.0};
      const auto bytes = io::encode_scan(scan);
      // One frame, and two in a row (the decoder's state between frames).
      write_file(dir / ("scan-" + std::to_string(n++) + ".bin"), bytes);
      std::vector<std::uint8_t> two(bytes);
      two.insert(two.end(), bytes.begin(), bytes.end());
      write_file(dir / ("scans-" + std::to_string(n++) + ".bin"), two);
    }
  }
  // The metadata block with every documented entry: a sonar scan with a dB scale and the
  // sounder's bottom, then an ultrasound one with neither.
  io::Scan sonar = testing::make_scan(6, 4, io::PixelFormat::U8);
  sonar.metadata = {io::Modality::Sonar, io::DbScale{io::DbQuantity::Sv, -90.0, -30.0}};
  sonar.bottom_range_m = {0.5f, 1.0f, std::numeric_limits<float>::quiet_NaN(), 2.0f, 2.5f, 3.0f};
  io::Scan ultrasound = testing::make_scan(6, 4, io::PixelFormat::U16);
  ultrasound.timestamp_s = sonar.timestamp_s + 1.0;
  ultrasound.metadata.modality = io::Modality::Ultrasound;
  std::vector<std::uint8_t> metadata = io::encode_scan(sonar);
  const auto second = io::encode_scan(ultrasound);
  metadata.insert(metadata.end(), second.begin(), second.end());
  write_file(dir / ("metadata-" + std::to_string(n++) + ".bin"), metadata);
  return n;
}

// fuzz_udp_reassembly's input: records of u8 sender (0 "a", 1 "b", 2 "c"), u8 milliseconds
// before the datagram, u16 little-endian datagram length, the datagram.
class Datagrams {
 public:
  void add(int sender, int step_ms, std::span<const std::uint8_t> datagram) {
    bytes_.push_back(static_cast<std::uint8_t>(sender));
    bytes_.push_back(static_cast<std::uint8_t>(step_ms));
    bytes_.push_back(static_cast<std::uint8_t>(datagram.size() & 0xffu));
    bytes_.push_back(static_cast<std::uint8_t>(datagram.size() >> 8));
    bytes_.insert(bytes_.end(), datagram.begin(), datagram.end());
  }
  void add_all(int sender, int step_ms, const std::vector<std::vector<std::uint8_t>>& datagrams) {
    for (const auto& d : datagrams) add(sender, step_ms, d);
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

// A real scan's frame cut into `datagram_bytes` datagrams.
std::vector<std::vector<std::uint8_t>> fragments(std::uint32_t width, std::uint32_t height,
                                                 echoslice::io::PixelFormat format,
                                                 std::uint32_t scan_id,
                                                 std::size_t datagram_bytes) {
  using namespace echoslice;
  io::Scan scan = testing::make_scan(width, height, format);
  scan.sequence = scan_id;
  return io::fragment_frame(io::encode_scan(scan), scan_id, datagram_bytes);
}

// The fragment header's u32 at `offset` (docs/protocol.md, UDP), set by hand.
std::vector<std::uint8_t> with_u32(std::vector<std::uint8_t> datagram, std::size_t offset,
                                   std::uint32_t value) {
  for (std::size_t i = 0; i < 4; ++i)
    datagram[offset + i] = static_cast<std::uint8_t>(value >> (8 * i));
  return datagram;
}

int write_udp_reassembly_seeds(const std::filesystem::path& dir) {
  using echoslice::io::PixelFormat;
  std::filesystem::create_directories(dir);
  int n = 0;
  const auto save = [&](const char* name, const Datagrams& d) {
    write_file(dir / (std::string(name) + ".bin"), d.bytes());
    ++n;
  };
  // 6 × 4 u8: a 252-byte frame, 6 fragments of 76-byte datagrams.
  const auto small = [](std::uint32_t id) { return fragments(6, 4, PixelFormat::U8, id, 76); };
  {
    Datagrams d;  // two scans of one sender, in order
    d.add_all(0, 1, small(1));
    d.add_all(0, 1, fragments(5, 3, PixelFormat::U16, 2, 100));
    save("in-order", d);
  }
  {
    Datagrams d;  // three senders interleaved: one in order, one reversed, one duplicated
    const auto a = small(10);
    const auto b = fragments(4, 4, PixelFormat::F32, 20, 60);
    const auto c = small(30);
    for (std::size_t i = 0; i < std::max({a.size(), b.size(), c.size()}); ++i) {
      if (i < a.size()) d.add(0, 1, a[i]);
      if (i < b.size()) d.add(1, 0, b[b.size() - 1 - i]);
      if (i < c.size()) {
        d.add(2, 0, c[i]);
        d.add(2, 0, c[i]);
      }
    }
    save("interleaved", d);
  }
  {
    Datagrams d;  // a lost fragment: the scan times out, the next one completes
    auto lost = small(40);
    lost.pop_back();
    d.add_all(0, 1, lost);
    const auto next = small(41);
    d.add(0, 60, next[0]);
    d.add_all(0, 1, std::vector(next.begin() + 1, next.end()));
    save("timeout", d);
  }
  {
    Datagrams d;  // scan 51 completes while 50 is open: 50 is dropped, its rest ignored,
                  // and 49's first fragment comes after both
    const auto older = small(50);
    d.add(0, 1, older[0]);
    d.add_all(0, 1, small(51));
    for (std::size_t i = 1; i < older.size(); ++i) d.add(0, 1, older[i]);
    d.add(0, 1, small(49)[0]);
    save("overtaken", d);
  }
  {
    Datagrams d;  // more scans open than a sender may hold (3 in the fuzzer)
    for (std::uint32_t id = 60; id < 65; ++id) d.add(1, 1, small(id)[0]);
    d.add_all(1, 1, small(65));
    save("scans-per-sender", d);
  }
  {
    Datagrams d;  // first fragments of ~0.9 MB frames: the per-sender bound (1 MiB), then the
                  // total (2 MiB) drop the oldest; a ~1.1 MB frame never fits
    const auto big = [](std::uint32_t id, std::uint32_t height) {
      return fragments(1000, height, PixelFormat::U8, id, 1028);
    };
    d.add(0, 1, big(70, 900)[0]);
    d.add(0, 1, big(71, 900)[0]);
    d.add(1, 1, big(80, 900)[0]);
    d.add(2, 1, big(90, 900)[0]);
    d.add(2, 1, big(91, 1100)[0]);
    d.add_all(0, 1, small(72));
    save("byte-bounds", d);
  }
  {
    Datagrams d;  // a 64 × 48 u16 scan in 1400-byte datagrams, two fragments swapped
    auto f = fragments(64, 48, PixelFormat::U16, 100, 1400);
    std::swap(f[1], f[2]);
    d.add_all(2, 0, f);
    save("lan-datagrams", d);
  }
  {
    Datagrams d;  // one of each bad datagram, between the fragments of a scan that completes
    const auto f = small(110);
    const std::vector<std::uint8_t> garbage = {'G', 'E', 'T', ' ', '/'};
    auto bad_version = f[0];
    bad_version[4] = 2;
    const std::vector<std::uint8_t> short_header(f[0].begin(), f[0].begin() + 20);
    d.add(0, 0, f[0]);
    d.add(0, 0, garbage);
    d.add(0, 0, bad_version);
    d.add(0, 0, short_header);
    d.add(0, 0, with_u32(f[1], 16, 7));            // a count unlike the scan's
    d.add(0, 0, with_u32(f[1], 24, 40));           // a slice overlapping fragment 0
    d.add(0, 0, with_u32(f[1], 20, 0x7fffffffu));  // an oversized frame length
    d.add(0, 0, with_u32(f[1], 12, 6));            // an index past the count
    for (std::size_t i = 1; i < f.size(); ++i) d.add(0, 0, f[i]);
    save("bad-datagrams", d);
  }
  return n;
}

// fuzz_frame_stream_command's input, built from docs/protocol.md's tables ("Raw frame
// stream"): 8-byte commands, or 56-byte frame headers (the fuzzer reads every input as both).
int write_frame_stream_seeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const auto command = [](std::uint8_t format, std::uint8_t version = 1) {
    return std::vector<std::uint8_t>{'E', 'S', 'L', 'C', version, 0, format, 0};
  };
  const auto frame_header = [](std::uint8_t format, std::uint32_t width, std::uint32_t height,
                               std::uint64_t payload_bytes) {
    std::vector<std::uint8_t> h(56, 0);
    std::memcpy(h.data(), "ESLF", 4);
    h[4] = 1;
    h[6] = 56;
    const auto put = [&](std::size_t at, std::uint64_t value, std::size_t bytes) {
      for (std::size_t i = 0; i < bytes; ++i)
        h[at + i] = static_cast<std::uint8_t>(value >> (8 * i));
    };
    put(8, 42, 8);
    put(16, width, 4);
    put(20, height, 4);
    h[24] = format;
    put(28, 17, 4);
    const double oldest = 12.5;
    const double newest = 13.25;
    std::uint64_t bits = 0;
    std::memcpy(&bits, &oldest, 8);
    put(32, bits, 8);
    std::memcpy(&bits, &newest, 8);
    put(40, bits, 8);
    put(48, payload_bytes, 8);
    return h;
  };
  int n = 0;
  const auto save = [&](const char* name, const std::vector<std::uint8_t>& bytes) {
    write_file(dir / (std::string(name) + ".bin"), bytes);
    ++n;
  };
  save("command-jpeg", command(1));
  save("command-rgba", command(2));
  save("command-format-7", command(7));
  save("command-version-2", command(2, 2));
  const std::string get = "GET / HTTP/1.1\r\n";
  save("not-a-command", std::vector<std::uint8_t>(get.begin(), get.end()));
  save("frame-jpeg", frame_header(1, 640, 480, 23456));
  save("frame-rgba", frame_header(2, 64, 48, 64 * 48 * 4));
  std::vector<std::uint8_t> stream = frame_header(2, 64, 48, 64 * 48 * 4);
  for (const std::uint8_t format : {std::uint8_t{1}, std::uint8_t{2}, std::uint8_t{1}}) {
    const auto c = command(format);
    stream.insert(stream.end(), c.begin(), c.end());
  }
  save("header-then-commands", stream);
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_seeds CORPUS_DIR (writes CORPUS_DIR/FUZZER/*)\n");
    return 2;
  }
  const std::filesystem::path root = argv[1];
  const int wire = write_wire_seeds(root / "fuzz_wire_decoder");
  const int headers = write_survey_header_seeds(root / "fuzz_survey_header");
  if (headers < 0) return 1;
  const int udp = write_udp_reassembly_seeds(root / "fuzz_udp_reassembly");
  const int stream = write_frame_stream_seeds(root / "fuzz_frame_stream_command");
  std::printf(
      "write_seeds: %d wire, %d survey header, %d udp reassembly, %d frame stream seeds "
      "in %s\n",
      wire, headers, udp, stream, root.c_str());
  return 0;
}
