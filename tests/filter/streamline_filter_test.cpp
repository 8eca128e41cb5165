// The lowest-variance streamline filter (Paper E, E.3) on images whose answer is known from
// outside the filter: constant images, analytic edges and stripes, speckle of known variance.

#include "echoslice/filter/streamline_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "echoslice/filter/reference_filter.hpp"
#include "echoslice/filter/speckle_phantom.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::filter {
namespace {

constexpr double kPi = std::numbers::pi;

// A straight edge through the image centre, `angle_deg` from the +u axis (towards +v),
// levels 0.2 (left of the edge's direction) and 0.8, with 8 × 8 supersampled coverage.
FloatImage edge_image(std::uint32_t w, std::uint32_t h, double angle_deg, double offset_px) {
  FloatImage image(w, h);
  const double a = angle_deg * kPi / 180.0;
  const double nx = -std::sin(a);
  const double ny = std::cos(a);
  const double cx = 0.5 * (w - 1);
  const double cy = 0.5 * (h - 1);
  for (std::uint32_t v = 0; v < h; ++v) {
    for (std::uint32_t u = 0; u < w; ++u) {
      double sum = 0.0;
      for (int sy = 0; sy < 8; ++sy) {
        for (int sx = 0; sx < 8; ++sx) {
          const double x = u - 0.5 + (sx + 0.5) / 8 - cx;
          const double y = v - 0.5 + (sy + 0.5) / 8 - cy;
          sum += (x * nx + y * ny > offset_px) ? 0.8 : 0.2;
        }
      }
      image.at(u, v) = static_cast<float>(sum / 64);
    }
  }
  return image;
}

// Offset of the edge along its normal, one per image line crossing it (rows for steep
// edges, columns for flat ones): the dark area Σ (p − 0.8)/(0.2 − 0.8) over 17 pixels of a
// line around the true crossing is exact for coverage-sampled straight edges, and blur that
// is symmetric about the edge leaves it unchanged; a shift moves it.
std::vector<double> edge_offsets(const FloatImage& image, double angle_deg) {
  const double a = angle_deg * kPi / 180.0;
  const double n[2] = {-std::sin(a), std::cos(a)};
  const double centre[2] = {0.5 * (image.width - 1), 0.5 * (image.height - 1)};
  const int along = std::abs(n[0]) >= std::abs(n[1]) ? 0 : 1;  // the axis each line runs on
  const int across = 1 - along;
  std::vector<double> offsets;
  for (int line = -20; line <= 20; ++line) {
    const long q_across = std::lround(centre[across]) + line;  // the line's pixel index
    const double c_across =
        static_cast<double>(q_across) - centre[across];  // relative to the centre
    // True crossing where x·n = 0.3 along this line.
    const double crossing = (0.3 - c_across * n[across]) / n[along];
    const long first = std::lround(centre[along] + crossing) - 8;
    double dark = 0.0;
    for (long i = first; i <= first + 16; ++i) {
      long q[2];
      q[along] = i;
      q[across] = q_across;
      const float value =
          image.at(static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[1]));
      dark += (value - 0.8) / (0.2 - 0.8);
    }
    // Bright where x·n > 0.3: the dark pixels lie below the crossing when n[along] > 0.
    const double low = static_cast<double>(first) - 0.5 - centre[along];
    const double estimate = n[along] > 0 ? low + dark : low + 17.0 - dark;
    offsets.push_back(estimate * n[along] + c_across * n[across]);
  }
  return offsets;
}

double variance(const FloatImage& image, std::uint32_t border) {
  double sum = 0.0, sum_sq = 0.0;
  std::size_t count = 0;
  for (std::uint32_t v = border; v + border < image.height; ++v) {
    for (std::uint32_t u = border; u + border < image.width; ++u) {
      sum += image.at(u, v);
      sum_sq += double{image.at(u, v)} * image.at(u, v);
      ++count;
    }
  }
  const double mean = sum / static_cast<double>(count);
  return sum_sq / static_cast<double>(count) - mean * mean;
}

double mean(const FloatImage& image, std::uint32_t border) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::uint32_t v = border; v + border < image.height; ++v) {
    for (std::uint32_t u = border; u + border < image.width; ++u) {
      sum += image.at(u, v);
      ++count;
    }
  }
  return sum / static_cast<double>(count);
}

FloatImage speckled(std::uint32_t w, std::uint32_t h, float level, double looks,
                    std::uint64_t seed) {
  FloatImage image(w, h);
  std::mt19937_64 random(seed);
  std::gamma_distribution<double> gamma(looks, 1.0 / looks);
  for (float& value : image.values) value = static_cast<float>(level * gamma(random));
  return image;
}

TEST(StreamlineFilter, ConstantImageStaysConstant) {
  for (const io::PixelFormat format :
       {io::PixelFormat::U8, io::PixelFormat::U16, io::PixelFormat::F32}) {
    io::Scan scan = testing::make_scan(40, 30, format);
    const std::size_t bytes = io::bytes_per_pixel(format);
    for (std::size_t i = 0; i < std::size_t{40} * 30; ++i) {
      if (format == io::PixelFormat::U8) scan.pixels[i] = 137;
      if (format == io::PixelFormat::U16) {
        const std::uint16_t value = 40000;
        std::memcpy(scan.pixels.data() + i * bytes, &value, 2);
      }
      if (format == io::PixelFormat::F32) {
        const float value = 0.3712f;
        std::memcpy(scan.pixels.data() + i * bytes, &value, 4);
      }
    }
    const io::Scan filtered = StreamlineFilter({}).apply(scan);
    if (format == io::PixelFormat::F32) {
      for (std::uint32_t v = 0; v < 30; ++v) {
        for (std::uint32_t u = 0; u < 40; ++u) {
          // Bilinear weights and the 11-sample mean round in float: a few ulps of 0.37.
          ASSERT_NEAR(filtered.intensity(u, v), 0.3712f, 1e-6f) << u << "," << v;
        }
      }
    } else {
      // Stored formats round to the nearest step, far from the float error above: exact.
      EXPECT_EQ(filtered.pixels, scan.pixels) << io::to_string(format);
    }
  }
}

TEST(StreamlineFilter, StraightEdgeStaysWithinHalfAPixel) {
  // Edges at directions on (0°, 45°, 90°, 135°) and between (20°, 70°, 112.5°, 161°) the
  // 15° grid of directions, and at a sub-pixel offset.
  for (const double angle : {0.0, 20.0, 45.0, 70.0, 90.0, 112.5, 135.0, 161.0}) {
    const FloatImage image = edge_image(96, 72, angle, 0.3);
    const FloatImage filtered = StreamlineFilter({}).apply(image);
    const std::vector<double> before = edge_offsets(image, angle);
    const std::vector<double> after = edge_offsets(filtered, angle);
    for (std::size_t i = 0; i < before.size(); ++i) {
      // Coverage sampling puts the unfiltered edge within ~0.05 px of 0.3.
      EXPECT_NEAR(before[i], 0.3, 0.1) << angle << "° profile " << i;
      // The bound; measured at most 0.042 px (112.5°), 0.02 px elsewhere.
      EXPECT_NEAR(after[i], before[i], 0.5) << angle << "° profile " << i;
    }
  }
}

TEST(StreamlineFilter, SpeckleVarianceDropsOnAUniformRegion) {
  // 4-look speckle (gamma, mean 1, variance 1/4) on a uniform 0.5: variance 0.0625.
  const FloatImage image = speckled(128, 96, 0.5f, 4.0, 11);
  const FloatImage filtered = StreamlineFilter({}).apply(image);
  const double before = variance(image, 8);
  const double after = variance(filtered, 8);
  EXPECT_NEAR(before, 0.0625, 0.004);
  // 11 independent samples would give a factor 11; bilinear samples between pixels average
  // a little further, and the least varying line is picked: measured 11.2 (0.0628 →
  // 0.00560). The stated factor is 8, with margin for other seeds and parameters' rounding.
  EXPECT_GT(before / after, 8.0) << "variance " << before << " → " << after;
  // Lines of low variance under multiplicative speckle are darker lines: the mean drops,
  // measured by 3.4 % (0.483); bound 6 %.
  EXPECT_NEAR(mean(filtered, 8), 0.5, 0.03);
}

TEST(StreamlineFilter, StripeOrientationFoundWithinTheAngularStep) {
  for (const double step : {15.0, 7.5}) {
    StreamlineFilterParams params;
    params.angle_step_deg = step;
    const StreamlineFilter filter(params);
    for (const double stripe_deg : {0.0, 10.0, 37.0, 80.0, 123.0, 170.0}) {
      // Stripes running along `stripe_deg`, period 8 px.
      const double a = stripe_deg * kPi / 180.0;
      FloatImage image(64, 64);
      for (std::uint32_t v = 0; v < 64; ++v) {
        for (std::uint32_t u = 0; u < 64; ++u) {
          const double across = -u * std::sin(a) + v * std::cos(a);
          image.at(u, v) = static_cast<float>(0.5 + 0.4 * std::sin(2 * kPi * across / 8.0));
        }
      }
      const DirectionField field = filter.directions(image);
      for (std::uint32_t v = 8; v < 56; ++v) {
        for (std::uint32_t u = 8; u < 56; ++u) {
          const double chosen = filter.direction_angle_deg(field.index[std::size_t{v} * 64 + u]);
          double difference = std::fmod(std::abs(chosen - stripe_deg), 180.0);
          difference = std::min(difference, 180.0 - difference);
          ASSERT_LE(difference, step) << "step " << step << "°, stripes " << stripe_deg
                                      << "°, pixel " << u << "," << v << " chose " << chosen;
        }
      }
    }
  }
}

TEST(StreamlineFilter, ResultsIdenticalAcrossThreadCounts) {
  const SpecklePhantom phantom = make_speckle_phantom(128, 96, 3);
  StreamlineFilterParams params;
  params.threads = 1;
  const FloatImage one = StreamlineFilter(params).apply(phantom.noisy);
  for (const std::uint32_t threads : {2u, 3u, 7u, 96u, 200u}) {
    params.threads = threads;
    const FloatImage many = StreamlineFilter(params).apply(phantom.noisy);
    ASSERT_EQ(many.values.size(), one.values.size());
    EXPECT_EQ(std::memcmp(many.values.data(), one.values.data(), one.values.size() * 4), 0)
        << threads << " threads";
  }
}

TEST(StreamlineFilter, Avx2AndPortableKernelsAgreeBitForBit) {
  // Where the CPU has AVX2, stage 2 uses gathers; ECHOSLICE_FILTER_NO_AVX2 forces the portable
  // kernel. Both perform the same IEEE operations in the same order: equal bits.
  const SpecklePhantom phantom = make_speckle_phantom(100, 70, 9);
  const StreamlineFilter filter({});
  const FloatImage vectorised = filter.apply(phantom.noisy);
  setenv("ECHOSLICE_FILTER_NO_AVX2", "1", 1);
  const FloatImage portable = filter.apply(phantom.noisy);
  unsetenv("ECHOSLICE_FILTER_NO_AVX2");
  ASSERT_EQ(vectorised.values.size(), portable.values.size());
  EXPECT_EQ(
      std::memcmp(vectorised.values.data(), portable.values.data(), portable.values.size() * 4), 0);
}

TEST(StreamlineFilter, FastImplementationMatchesThePlainOne) {
  const SpecklePhantom phantom = make_speckle_phantom(96, 72, 5);
  const StreamlineFilterParams params;
  const DirectionField fast_field = StreamlineFilter(params).directions(phantom.noisy);
  const DirectionField plain_field = reference_directions(phantom.noisy, params);
  // One-pass float variance against two-pass double: only near-ties may pick differently.
  std::size_t differing = 0;
  for (std::size_t i = 0; i < fast_field.index.size(); ++i) {
    differing += fast_field.index[i] != plain_field.index[i];
  }
  EXPECT_LT(differing, fast_field.index.size() / 200) << differing << " directions differ";

  const FloatImage fast = StreamlineFilter(params).apply(phantom.noisy);
  const FloatImage plain = reference_streamline_filter(phantom.noisy, params);
  std::size_t far = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < fast.values.size(); ++i) {
    const double d = std::abs(fast.values[i] - plain.values[i]);
    worst = std::max(worst, d);
    far += d > 1e-4;  // float rounding of positions padded vs unpadded stays far below
  }
  EXPECT_LT(far, fast.values.size() / 100) << far << " pixels differ, worst by " << worst;
}

TEST(StreamlineFilter, ScanKeepsGeometryAndFiltersOnlyItsValidExtent) {
  io::Scan scan = testing::make_scan(48, 40, io::PixelFormat::U8);
  scan.geometry = io::FanGeometry{-30.0, 30.0, {}, 0.01, 0.12};
  scan.valid_extent = io::PixelRect{4, 6, 30, 24};
  const io::Scan filtered = StreamlineFilter({}).apply(scan);
  EXPECT_EQ(filtered.width, scan.width);
  EXPECT_EQ(filtered.height, scan.height);
  EXPECT_EQ(filtered.pixel_format, scan.pixel_format);
  EXPECT_EQ(filtered.geometry, scan.geometry);
  EXPECT_EQ(filtered.valid_extent, scan.valid_extent);
  EXPECT_EQ(filtered.pose, scan.pose);
  EXPECT_EQ(filtered.sequence, scan.sequence);
  std::size_t changed_inside = 0;
  for (std::uint32_t v = 0; v < scan.height; ++v) {
    for (std::uint32_t u = 0; u < scan.width; ++u) {
      const std::size_t i = std::size_t{v} * scan.width + u;
      const bool inside = u >= 4 && u < 34 && v >= 6 && v < 30;
      if (!inside) {
        ASSERT_EQ(filtered.pixels[i], scan.pixels[i]) << u << "," << v;
      } else {
        changed_inside += filtered.pixels[i] != scan.pixels[i];
      }
    }
  }
  // make_scan's pattern varies from pixel to pixel: filtering changes most of it.
  EXPECT_GT(changed_inside, std::size_t{30 * 24 / 2});
}

TEST(StreamlineFilter, RejectsUnusableParameters) {
  StreamlineFilterParams params;
  EXPECT_TRUE(validate(params).ok());
  params.angle_step_deg = 0.0;
  ASSERT_FALSE(validate(params).ok());
  EXPECT_NE(validate(params).error().message.find("angle step"), std::string::npos);
  params = {};
  params.samples = 0;
  EXPECT_FALSE(validate(params).ok());
  params = {};
  params.step_px = -1.0;
  EXPECT_FALSE(validate(params).ok());
  EXPECT_EQ(StreamlineFilter({}).direction_count(), 12u);
  params = {};
  params.angle_step_deg = 7.0;  // 180/7 is not whole: 26 directions 6.92° apart
  EXPECT_EQ(StreamlineFilter(params).direction_count(), 26u);
}

}  // namespace
}  // namespace echoslice::filter
