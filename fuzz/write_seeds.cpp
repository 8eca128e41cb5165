// Seeds for the fuzzers' corpora that no file in the repository holds as such: wire-protocol
// frames of valid scans (each pixel format, both geometries) and survey headers (a manifest
// with and without a default geometry, a scan header with and without its own). scripts/fuzz.sh
// adds the real recordings' heads, the shipped configuration and control commands.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <iterator>

#include "echoslice/io/scan_files.hpp"
#include "echoslice/io/survey_manifest.hpp"
#include "echoslice/io/wire_protocol.hpp"
#include "scan_factory.hpp"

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
      if (default_fan) manifest.default_geometry = io::FanGeometry{-60.0, 60.0, {}, 0.5, 20.0};
      io::Scan scan = testing::make_scan(6, 4, io::PixelFormat::U8);
      if (own_geometry) scan.geometry = io::FanGeometry{-45.0, 45.0, {}, 1.0, 30.0};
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

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: write_seeds WIRE_CORPUS_DIR SURVEY_HEADER_CORPUS_DIR\n");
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
  const int headers = write_survey_header_seeds(argv[2]);
  if (headers < 0) return 1;
  std::printf("%d survey header seeds in %s\n", headers, argv[2]);
  return 0;
}
