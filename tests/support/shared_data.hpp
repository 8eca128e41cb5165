#pragma once
// The real recordings in ../shared/data (beside the repository; read-only). Tests that need
// them skip, saying why, where the folder is missing.

#include <filesystem>

#include <gtest/gtest.h>

namespace echoslice::testing {

inline std::filesystem::path shared_data_dir() { return ECHOSLICE_SHARED_DATA_DIR; }

}  // namespace echoslice::testing

#define ECHOSLICE_REQUIRE_SHARED_DATA(relative)                                         \
  do {                                                                                  \
    if (!std::filesystem::exists(::echoslice::testing::shared_data_dir() / (relative))) \
      GTEST_SKIP() << "no " << (::echoslice::testing::shared_data_dir() / (relative))   \
                   << " (the shared data folder beside the repository)";                \
  } while (0)
