#pragma once
// The readers that take a path (PLUS sequences, KMALL, configuration files) are fuzzed through
// a file: the input is written to a file of this process's own, with the extension the reader
// picks its format by, and read back from there.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace echoslice::fuzz {

// A folder of this process's own under the temporary directory.
inline const std::filesystem::path& scratch_folder() {
  static const std::filesystem::path folder = [] {
    auto dir =
        std::filesystem::temp_directory_path() / ("echoslice-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir;
  }();
  return folder;
}

inline std::filesystem::path input_file(const std::uint8_t* data, std::size_t size,
                                        const std::string& extension) {
  const auto file = scratch_folder() / ("input" + extension);
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return file;
}

}  // namespace echoslice::fuzz
