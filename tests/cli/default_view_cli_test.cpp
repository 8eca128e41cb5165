// What a new user sees (issue 22's criteria): `echoslice render` of the real recordings in
// ../shared/data and of the synthetic surveys, default options, at the two sizes the
// daemon and the viewer use. A pixel is lit when it differs from the background by more than
// 8/255 in some channel. Thresholds are the issue's; the images are kept on failure.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/core/rgba_image.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/run_command.hpp"
#include "reference/view_measures.hpp"

namespace {

using echoslice::testing::quoted;
using echoslice::testing::run_command;
using echoslice::testing::shared_data_dir;
using echoslice::testing::TempDir;

std::string data(const std::string& relative) {
  return quoted((shared_data_dir() / relative).string());
}

using echoslice::testing::measure_view;
using echoslice::testing::ViewMeasures;

struct Case {
  std::string name;
  std::string input;  // arguments before -o
  echoslice::testing::ViewKind kind;
};

constexpr echoslice::testing::ViewKind kKongsberg{.volumetric = false, .kongsberg = true};

std::vector<Case> cases(const std::filesystem::path& synthetic_dir) {
  return {
      {"spine",
       data("ultrasound/SpinePhantomFreehand.igs.mha") + " --calibration " +
           data("ultrasound/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml"),
       {}},
      {"nwire",
       data("ultrasound/NwirePhantomFreehand.igs.mha") + " --calibration " +
           data("ultrasound/PlusDeviceSet_NwirePhantomFreehand_vtkVolumeReconstructorTest2.xml"),
       {.sparse = true}},
      {"em2040", data("sonar/kmall/em2040-tampa-bay.kmall"), kKongsberg},
      {"em2042", data("sonar/kmall/em2042-ostend.kmall"), kKongsberg},
      {"synthetic-sonar", quoted((synthetic_dir / "sonar").string()), {.fill = 0.55}},
      {"synthetic-ultrasound", quoted((synthetic_dir / "ultrasound").string()), {}},
  };
}

TEST(DefaultView, RealAndSyntheticDataFillTheViewBrightly) {
  TempDir dir;  // kept on failure, with the images
  for (const char* kind : {"sonar", "ultrasound"}) {
    const auto made =
        run_command(fmt::format("{} synth --kind {} --pings 64 {}", quoted(ECHOSLICE_CLI_PATH),
                                kind, quoted((dir.path() / kind).string())));
    ASSERT_EQ(made.exit_status, 0) << made.output;
  }
  for (const Case& c : cases(dir.path())) {
    for (const auto& [width, height] : {std::pair{384u, 204u}, std::pair{768u, 407u}}) {
      const auto file = dir.path() / fmt::format("{}-{}.png", c.name, width);
      // The content alone: the colour scale is looked at below.
      const auto rendered = run_command(
          fmt::format("{} render {} --width {} --height {} --set render.colour_scale=false -o {}",
                      quoted(ECHOSLICE_CLI_PATH), c.input, width, height, quoted(file.string())));
      ASSERT_EQ(rendered.exit_status, 0) << rendered.output;
      const auto image = echoslice::io::read_image(file);
      ASSERT_TRUE(image.ok()) << image.error().message;
      const ViewMeasures m = measure_view(image.value());
      const std::string where =
          fmt::format("{} at {}×{} ({})", c.name, width, height, file.string());
      echoslice::testing::expect_default_view(m, c.kind, where);
    }
  }
}

// On by default, with dB on Kongsberg data: the scale's corner differs from the same frame
// without it, and its units label is there (the words' pixels: lit in the corner only with it).
TEST(DefaultView, TheColourScaleIsDrawnWithDecibelsOnKongsbergData) {
  TempDir dir;
  const auto with = dir.path() / "with.png";
  const auto without = dir.path() / "without.png";
  const std::string input = data("sonar/kmall/em2040-tampa-bay.kmall");
  ASSERT_EQ(run_command(fmt::format("{} render {} --width 384 --height 204 -o {}",
                                    quoted(ECHOSLICE_CLI_PATH), input, quoted(with.string())))
                .exit_status,
            0);
  ASSERT_EQ(run_command(fmt::format("{} render {} --width 384 --height 204 --set "
                                    "render.colour_scale=false -o {}",
                                    quoted(ECHOSLICE_CLI_PATH), input, quoted(without.string())))
                .exit_status,
            0);
  const auto a = echoslice::io::read_image(with);
  const auto b = echoslice::io::read_image(without);
  ASSERT_TRUE(a.ok() && b.ok());
  std::size_t differing = 0;
  for (std::uint32_t y = 204 - 40; y < 204; ++y) {
    for (std::uint32_t x = 384 / 2; x < 384; ++x) {
      const std::uint8_t* p = a->at(x, y);
      const std::uint8_t* q = b->at(x, y);
      differing +=
          std::max({std::abs(p[0] - q[0]), std::abs(p[1] - q[1]), std::abs(p[2] - q[2])}) > 8;
    }
  }
  EXPECT_GT(differing, 500u) << "no colour scale in the bottom right corner";
  // dB: the command's own status says which units the frame had.
  const auto info = run_command(fmt::format("{} render {} --width 64 --height 48 -o {}",
                                            quoted(ECHOSLICE_CLI_PATH), input,
                                            quoted((dir.path() / "small.png").string())));
  EXPECT_THAT(info.output, ::testing::HasSubstr("colour scale in amplitude dB"));
}

// The spine sweep's saturated first rows are left out by default and said so, with their
// depth: 141–176 rows of 0.079 mm by an independent measurement (near_field_test.cpp), so
// 11–14 mm; `--near-field off` keeps them, and a typo is refused naming the key.
TEST(DefaultView, TheSpinesSaturatedNearFieldIsLeftOutAndSaidSo) {
  ECHOSLICE_REQUIRE_SHARED_DATA("ultrasound/SpinePhantomFreehand.igs.mha");
  TempDir dir;
  const std::string spine =
      data("ultrasound/SpinePhantomFreehand.igs.mha") + " --calibration " +
      data("ultrasound/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml");
  const auto render = [&](const std::string& flags) {
    return run_command(fmt::format("{} render {} --width 96 --height 51 {} -o {}",
                                   quoted(ECHOSLICE_CLI_PATH), spine, flags,
                                   quoted((dir.path() / "s.png").string())));
  };
  const auto cut = render("");
  ASSERT_EQ(cut.exit_status, 0) << cut.output;
  const std::string said = "mm of each scan left out (near field)";
  const std::size_t at = cut.output.find(said);
  ASSERT_NE(at, std::string::npos) << cut.output;
  const std::size_t number = cut.output.rfind("the first ", at) + std::string("the first ").size();
  const double depth_mm = std::stod(cut.output.substr(number, at - number));
  EXPECT_GE(depth_mm, 11.0);
  EXPECT_LE(depth_mm, 14.2);

  const auto kept = render("--near-field off");
  ASSERT_EQ(kept.exit_status, 0) << kept.output;
  EXPECT_THAT(kept.output, ::testing::Not(::testing::HasSubstr("near field")));

  const auto typo = render("--near-field skin");
  EXPECT_NE(typo.exit_status, 0);
  EXPECT_THAT(typo.output,
              ::testing::HasSubstr("--near-field: --set: render.near_field: is \"skin\" (must be "
                                   "\"auto\", \"off\" or a depth in metres)"));
}

}  // namespace
