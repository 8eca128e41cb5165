// Shadow transfer functions: the file format, the presets and their meaning.

#include "echoslice/render/core/shadow_transfer.hpp"

#include <gtest/gtest.h>

#include "echoslice/render/core/cielab.hpp"

namespace echoslice::render {
namespace {

TEST(ShadowTransfer, PresetFilesInConfigMatchTheBuiltIns) {
  const std::string dir = ECHOSLICE_CONFIG_DIR "/shadow/";
  struct Case {
    const char* file;
    ShadowTransferFunction built_in;
  };
  for (const Case& c : {Case{"black.toml", black_shadows()}, Case{"blue.toml", blue_shadows()},
                        Case{"palette.toml", default_shadows()}}) {
    auto loaded = ShadowTransferFunction::from_file(dir + c.file);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_EQ(loaded.value().tabulate(kShadowTableSize), c.built_in.tabulate(kShadowTableSize))
        << c.file;
  }
}

TEST(ShadowTransfer, BlackIsOrdinaryShadowBlueIsThePapers) {
  const ShadowTransferFunction black = black_shadows();
  for (double s : {0.0, 0.3, 1.0}) {
    const glm::dvec4 v = black.evaluate(s);
    EXPECT_EQ(glm::dvec3(v), glm::dvec3(0.0));
    EXPECT_DOUBLE_EQ(v.a, s);  // (1 − S)·colour = λ·colour
  }
  const glm::dvec4 blue = blue_shadows().evaluate(0.5);
  EXPECT_NEAR(blue.r * 255.0, 0.0, 1.0);
  EXPECT_NEAR(blue.g * 255.0, 66.0, 1.0);
  EXPECT_NEAR(blue.b * 255.0, 116.0, 1.0);
  EXPECT_DOUBLE_EQ(blue.a, 0.5);
  // The default lies between S1 and S2 of the palette, in CIELAB.
  const glm::dvec3 lab = srgb_to_lab(glm::dvec3(default_shadows().evaluate(1.0)));
  const auto palette = shadow_palette({60.0, 0.0, 0.0}, 55.0, {-16.0, -39.0});
  EXPECT_GT(lab.x, palette[1].x);
  EXPECT_LT(lab.x, palette[2].x);
}

TEST(ShadowTransfer, InterpolatesInItsColourSpace) {
  auto f = ShadowTransferFunction::parse(
      "colour_space = \"cielab\"\npoints = [[0.0, 20.0, 0.0, 0.0, 0.0], [1.0, 60.0, 0.0, 0.0, "
      "1.0]]\n",
      "test.toml");
  ASSERT_TRUE(f.ok()) << f.error().message;
  // Halfway is L* 40, not the RGB midpoint of L* 20 and 60.
  EXPECT_NEAR(srgb_to_lab(glm::dvec3(f.value().evaluate(0.5))).x, 40.0, 1e-6);
  EXPECT_DOUBLE_EQ(f.value().evaluate(0.5).a, 0.5);
}

TEST(ShadowTransfer, BadFilesSayWhatAndWhere) {
  struct Case {
    const char* text;
    const char* expected;
  };
  for (const Case& c : {
           Case{"points = [[0.0, 0.0, 0.0, 0.0]]", "points[0]: must be an array of 5 numbers"},
           Case{"points = [[0.5, 0, 0, 0, 0], [0.2, 0, 0, 0, 1]]", "is not above the previous"},
           Case{"points = [[0.0, 2.0, 0, 0, 0]]", "RGB components must lie in [0, 1]"},
           Case{"colour_space = \"hsv\"\npoints = [[0.0, 0, 0, 0, 0]]",
                "test.toml:1: colour_space"},
           Case{"colour = 1", "unknown key 'colour'"},
           Case{"[palette]\nobject = [60, 0, 0]\nradius = 55\nhue = [0, 0]\nindex = 1",
                "palette.hue must be a direction"},
           Case{"[palette]\nobject = [60, 0, 0]\nradius = 55\nhue = [-16, -39]\nindex = 7",
                "palette.index must lie in [0, 5]"},
           Case{"points = [[0.0, 0, 0, 0, 0]]\n[palette]\nindex = 1", "either points"},
           // Beyond 2^53: a number for the range check, not an exception out of the reader.
           Case{"points = [[0.0, 9007199254740993, 0, 0, 0]]", "RGB components must lie in [0, 1]"},
       }) {
    auto f = ShadowTransferFunction::parse(c.text, "test.toml");
    ASSERT_FALSE(f.ok()) << c.text;
    EXPECT_NE(f.error().message.find(c.expected), std::string::npos)
        << "for: " << c.text << "\ngot: " << f.error().message;
  }
  auto unknown = ShadowTransferFunction::preset("grey");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("black, blue, default"), std::string::npos);
}

}  // namespace
}  // namespace echoslice::render
