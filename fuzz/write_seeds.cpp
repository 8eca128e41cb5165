// Seeds for the fuzzers' corpora that no file in the repository holds as such: wire-protocol
// frames of valid scans (each pixel format, both geometries). scripts/fuzz.sh adds the real
// recordings' heads, the shipped configuration and control commands.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "echoslice/io/wire_protocol.hpp"
#include "scan_factory.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_seeds WIRE_CORPUS_DIR\n");
    return 2;
  }
  using namespace echoslice;
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  int n = 0;
  for (const io::PixelFormat format :
       {io::PixelFormat::U8, io::PixelFormat::U16, io::PixelFormat::F32}) {
    for (const bool fan : {false, true}) {
      io::Scan scan = testing::make_scan(6, 4, format);
      if (fan) scan.geometry = io::FanGeometry{-60.0, 60.0, {}, 0.5, 20.0};
      const auto bytes = io::encode_scan(scan);
      // One frame, and two in a row (the decoder's state between frames).
      std::ofstream(dir / ("scan-" + std::to_string(n++) + ".bin"), std::ios::binary)
          .write(reinterpret_cast<const char*>(bytes.data()),
                 static_cast<std::streamsize>(bytes.size()));
      std::ofstream two(dir / ("scans-" + std::to_string(n++) + ".bin"), std::ios::binary);
      for (int i = 0; i < 2; ++i) {
        two.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
      }
    }
  }
  std::printf("%d wire seeds in %s\n", n, dir.c_str());
  return 0;
}
