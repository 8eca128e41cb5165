// The 3D lowest-variance streamline filter (Paper E, E.3) on volumes whose answer is known from
// outside the filter (constant volumes, analytic planar edges and plane waves, speckle of known
// variance), and stacks of parallel scans filtered as volumes.

#include "echoslice/filter/streamline_filter_3d.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "echoslice/filter/float_image.hpp"
#include "echoslice/filter/reference_filter_3d.hpp"
#include "echoslice/filter/scan_stack.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::filter {
namespace {

using Vec3 = std::array<double, 3>;
constexpr double kPi = std::numbers::pi;

Vec3 normalised(Vec3 v) {
  const double length = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / length, v[1] / length, v[2] / length};
}

Vec3 centre_of(const FloatVolume& volume) {
  return {0.5 * (volume.width - 1), 0.5 * (volume.height - 1), 0.5 * (volume.depth - 1)};
}

// A planar edge through the centre with unit normal `n`: 0.8 where (p − c)·n > offset, else
// 0.2, with 6 × 6 × 6 supersampled voxel coverage. Voxel (x, y, z) is the box of sides
// `spacing` around (x, y, z)·spacing; normal and offset are in those units.
FloatVolume edge_volume(std::uint32_t size, const Vec3& n, double offset,
                        const Vec3& spacing = {1, 1, 1}) {
  FloatVolume volume(size, size, size);
  const Vec3 c = centre_of(volume);
  for (std::uint32_t z = 0; z < size; ++z) {
    for (std::uint32_t y = 0; y < size; ++y) {
      for (std::uint32_t x = 0; x < size; ++x) {
        int bright = 0;
        for (int sz = 0; sz < 6; ++sz) {
          for (int sy = 0; sy < 6; ++sy) {
            for (int sx = 0; sx < 6; ++sx) {
              const double px = (x - 0.5 + (sx + 0.5) / 6 - c[0]) * spacing[0];
              const double py = (y - 0.5 + (sy + 0.5) / 6 - c[1]) * spacing[1];
              const double pz = (z - 0.5 + (sz + 0.5) / 6 - c[2]) * spacing[2];
              bright += px * n[0] + py * n[1] + pz * n[2] > offset;
            }
          }
        }
        volume.at(x, y, z) = static_cast<float>(0.2 + 0.6 * bright / 216.0);
      }
    }
  }
  return volume;
}

// The edge's offset along its normal, one per voxel line crossing it along the axis on which
// it is sharpest (largest |n_a|·spacing_a): the dark area Σ (p − 0.8)/(0.2 − 0.8)·spacing
// over 17 voxels around the true crossing is exact for coverage-sampled planes, and blur
// symmetric about the edge leaves it unchanged.
std::vector<double> edge_offsets(const FloatVolume& volume, const Vec3& n, double offset,
                                 const Vec3& spacing = {1, 1, 1}) {
  const Vec3 c = centre_of(volume);
  const std::uint32_t size[3] = {volume.width, volume.height, volume.depth};
  std::size_t along = 0;
  for (std::size_t a = 1; a < 3; ++a) {
    if (std::abs(n[a]) * spacing[a] > std::abs(n[along]) * spacing[along]) along = a;
  }
  const std::size_t b = (along + 1) % 3;
  const std::size_t e = (along + 2) % 3;
  std::vector<double> offsets;
  for (int line_b = -6; line_b <= 6; line_b += 3) {
    for (int line_e = -6; line_e <= 6; line_e += 3) {
      long q[3];
      q[b] = std::lround(c[b]) + line_b;
      q[e] = std::lround(c[e]) + line_e;
      const double cb = (static_cast<double>(q[b]) - c[b]) * spacing[b];
      const double ce = (static_cast<double>(q[e]) - c[e]) * spacing[e];
      const double crossing = (offset - cb * n[b] - ce * n[e]) / n[along];
      const long first = std::lround(c[along] + crossing / spacing[along]) - 8;
      EXPECT_GE(first, 0);
      EXPECT_LE(first + 16, static_cast<long>(size[along]) - 1);
      double dark = 0.0;
      for (long i = first; i <= first + 16; ++i) {
        q[along] = i;
        const float value =
            volume.at(static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[1]),
                      static_cast<std::uint32_t>(q[2]));
        dark += (value - 0.8) / (0.2 - 0.8);
      }
      const double s = spacing[along];
      const double low = (static_cast<double>(first) - 0.5 - c[along]) * s;
      const double estimate = n[along] > 0 ? low + dark * s : low + (17.0 - dark) * s;
      offsets.push_back(estimate * n[along] + cb * n[b] + ce * n[e]);
    }
  }
  return offsets;
}

FloatVolume speckled(std::uint32_t size, float level, double looks, std::uint64_t seed) {
  FloatVolume volume(size, size, size);
  std::mt19937_64 random(seed);
  std::gamma_distribution<double> gamma(looks, 1.0 / looks);
  for (float& value : volume.values) value = static_cast<float>(level * gamma(random));
  return volume;
}

// Mean and variance over voxels more than `border` from every face.
std::array<double, 2> interior_moments(const FloatVolume& volume, std::uint32_t border) {
  double sum = 0.0, sum_sq = 0.0;
  std::size_t count = 0;
  for (std::uint32_t z = border; z + border < volume.depth; ++z) {
    for (std::uint32_t y = border; y + border < volume.height; ++y) {
      for (std::uint32_t x = border; x + border < volume.width; ++x) {
        const double v = volume.at(x, y, z);
        sum += v;
        sum_sq += v * v;
        ++count;
      }
    }
  }
  const double mean = sum / static_cast<double>(count);
  return {mean, sum_sq / static_cast<double>(count) - mean * mean};
}

// A noisy planar edge: structure and speckle for the implementation comparisons.
FloatVolume noisy_edge(std::uint32_t size, std::uint64_t seed) {
  FloatVolume volume = edge_volume(size, normalised({0.3, -0.8, 0.5}), 0.4);
  std::mt19937_64 random(seed);
  std::gamma_distribution<double> gamma(4.0, 0.25);
  for (float& value : volume.values) value = static_cast<float>(value * gamma(random));
  return volume;
}

TEST(StreamlineFilter3D, DirectionsComeFromTheXYAndXZPlanesWithTheXAxisOnce) {
  const StreamlineFilter3D filter({});
  ASSERT_EQ(filter.direction_count(), 23u);  // δ = 15°: 12 in XY, 11 more in XZ
  EXPECT_EQ(filter.direction(0), (Vec3{1.0, 0.0, 0.0}));
  for (std::uint32_t j = 0; j < 12; ++j) {
    const Vec3 d = filter.direction(j);
    EXPECT_NEAR(d[0], std::cos(j * 15.0 * kPi / 180.0), 1e-12) << j;
    EXPECT_NEAR(d[1], std::sin(j * 15.0 * kPi / 180.0), 1e-12) << j;
    EXPECT_EQ(d[2], 0.0) << j;
  }
  for (std::uint32_t j = 1; j < 12; ++j) {
    const Vec3 d = filter.direction(11 + j);
    EXPECT_NEAR(d[0], std::cos(j * 15.0 * kPi / 180.0), 1e-12) << j;
    EXPECT_EQ(d[1], 0.0) << j;
    EXPECT_NEAR(d[2], std::sin(j * 15.0 * kPi / 180.0), 1e-12) << j;
  }
}

TEST(StreamlineFilter3D, RejectsUnusableParameters) {
  StreamlineFilter3DParams params;
  EXPECT_TRUE(validate(params).ok());
  params.spacing = {1.0, 0.0, 1.0};
  ASSERT_FALSE(validate(params).ok());
  EXPECT_NE(validate(params).error().message.find("spacing[1]"), std::string::npos);
  params = {};
  params.spacing = {1.0, 1.0, 0.01};  // 5 steps of 1 reach 500 voxels along z
  ASSERT_FALSE(validate(params).ok());
  EXPECT_NE(validate(params).error().message.find("reach"), std::string::npos);
  params = {};
  params.base.samples = 0;
  EXPECT_FALSE(validate(params).ok());
}

TEST(StreamlineFilter3D, ConstantVolumeStaysConstant) {
  const FloatVolume volume(20, 17, 13, 0.3712f);
  for (const Vec3 spacing : {Vec3{1, 1, 1}, Vec3{1.0, 0.7, 2.5}}) {
    StreamlineFilter3DParams params;
    params.spacing = spacing;
    const FloatVolume filtered = StreamlineFilter3D(params).apply(volume);
    for (std::size_t i = 0; i < volume.values.size(); ++i) {
      // Trilinear weights and the 11-sample mean round in float: a few ulps of 0.37.
      ASSERT_NEAR(filtered.values[i], 0.3712f, 1e-6f) << i;
    }
  }
}

TEST(StreamlineFilter3D, PlanarEdgeStaysWithinHalfAVoxel) {
  // Normals along the axes, between them in one plane, and tilted out of every axis plane.
  const Vec3 normals[] = {{1, 0, 0},
                          {0, 1, 0},
                          {0, 0, 1},
                          normalised({1, 1, 0}),
                          normalised({1, 0, -1}),
                          normalised({0.3, -0.8, 0.5}),
                          normalised({-0.6, 0.45, 0.66})};
  for (const Vec3& n : normals) {
    const FloatVolume volume = edge_volume(40, n, 0.3);
    const FloatVolume filtered = StreamlineFilter3D({}).apply(volume);
    const std::vector<double> before = edge_offsets(volume, n, 0.3);
    const std::vector<double> after = edge_offsets(filtered, n, 0.3);
    double worst = 0.0;
    for (std::size_t i = 0; i < before.size(); ++i) {
      // 6³ coverage sampling puts the unfiltered edge within ~0.05 voxel of 0.3.
      EXPECT_NEAR(before[i], 0.3, 0.1) << n[0] << "," << n[1] << "," << n[2] << " line " << i;
      worst = std::max(worst, std::abs(after[i] - before[i]));
    }
    // The bound: half a voxel along the normal (measured values in docs/filtering.md).
    EXPECT_LT(worst, 0.5) << "normal " << n[0] << "," << n[1] << "," << n[2];
  }
}

TEST(StreamlineFilter3D, PlanarEdgeStaysWithinHalfAVoxelWithAnisotropicSpacing) {
  // Slices 2.5 pixels apart, the edge placed and the filter stepping in physical units.
  const Vec3 spacing{1.0, 1.0, 2.5};
  StreamlineFilter3DParams params;
  params.spacing = spacing;
  const Vec3 normals[] = {{1, 0, 0},
                          {0, 0, 1},
                          normalised({1, 0, -1}),
                          normalised({0.3, -0.8, 0.5}),
                          normalised({-0.6, 0.45, 0.66})};
  for (const Vec3& n : normals) {
    const FloatVolume volume = edge_volume(40, n, 0.3, spacing);
    const FloatVolume filtered = StreamlineFilter3D(params).apply(volume);
    const std::vector<double> before = edge_offsets(volume, n, 0.3, spacing);
    const std::vector<double> after = edge_offsets(filtered, n, 0.3, spacing);
    double worst = 0.0;
    for (std::size_t i = 0; i < before.size(); ++i) {
      // 6 coverage samples per voxel side, 2.5/6 apart along z: the unfiltered edge lies
      // within one sub-sample pitch of 0.3 (measured 0.42 for the z normal).
      EXPECT_NEAR(before[i], 0.3, spacing[2] / 6)
          << n[0] << "," << n[1] << "," << n[2] << " line " << i;
      worst = std::max(worst, std::abs(after[i] - before[i]));
    }
    // Half the smallest voxel side (the pixel, 1); measured 0.000 for the axis and 45°
    // normals, 0.043 and 0.072 for the tilted ones.
    EXPECT_LT(worst, 0.5) << "normal " << n[0] << "," << n[1] << "," << n[2];
  }
}

TEST(StreamlineFilter3D, SpeckleVarianceDropsOnAUniformRegion) {
  // 4-look speckle (gamma, mean 1, variance 1/4) on a uniform 0.5: variance 0.0625.
  const FloatVolume volume = speckled(40, 0.5f, 4.0, 17);
  const FloatVolume filtered = StreamlineFilter3D({}).apply(volume);
  const auto [mean_before, before] = interior_moments(volume, 8);
  const auto [mean_after, after] = interior_moments(filtered, 8);
  EXPECT_NEAR(before, 0.0625, 0.003);
  // 11 samples along the streamline, each trilinear between up to 8 voxels (in 2D 4): more
  // averaging than 11 independent samples. Measured 17.1× (0.0638 → 0.00373; 17.1–17.4 with
  // seeds 1–3); the stated bound is 15×, a bit below.
  EXPECT_GT(before / after, 15.0) << "variance " << before << " → " << after;
  // The least varying line under multiplicative speckle is a darker one: the mean drops,
  // measured by 3.3 % (0.4837); bound 6 % as in 2D.
  EXPECT_NEAR(mean_after, 0.5, 0.03);
  EXPECT_NEAR(mean_before, 0.5, 0.005);
}

TEST(StreamlineFilter3D, ChosenDirectionLiesInThePlanesWithinTheAngularStep) {
  const Vec3 normals[] = {{1, 0, 0},
                          {0, 1, 0},
                          {0, 0, 1},
                          normalised({1, 1, 0}),
                          normalised({1, 0, 1}),
                          normalised({0.3, -0.8, 0.5}),
                          normalised({-0.6, 0.45, 0.66}),
                          normalised({0.2, 0.1, 0.97})};
  for (const double step : {15.0, 7.5}) {
    StreamlineFilter3DParams params;
    params.base.angle_step_deg = step;
    const StreamlineFilter3D filter(params);
    for (const Vec3& n : normals) {
      // Planes of constant (p·n), period 8 voxels.
      FloatVolume volume(32, 32, 32);
      for (std::uint32_t z = 0; z < 32; ++z) {
        for (std::uint32_t y = 0; y < 32; ++y) {
          for (std::uint32_t x = 0; x < 32; ++x) {
            const double across = x * n[0] + y * n[1] + z * n[2];
            volume.at(x, y, z) = static_cast<float>(0.5 + 0.4 * std::sin(2 * kPi * across / 8.0));
          }
        }
      }
      const DirectionField3D field = filter.directions(volume);
      // Away from the replicated faces (n·Δ = 5 voxels).
      for (std::uint32_t z = 7; z < 25; ++z) {
        for (std::uint32_t y = 7; y < 25; ++y) {
          for (std::uint32_t x = 7; x < 25; ++x) {
            const Vec3 d = filter.direction(field.index[volume.index(x, y, z)]);
            const double out_of_plane_deg =
                std::asin(std::min(1.0, std::abs(d[0] * n[0] + d[1] * n[1] + d[2] * n[2]))) *
                180.0 / kPi;
            ASSERT_LE(out_of_plane_deg, step)
                << "step " << step << "°, normal " << n[0] << "," << n[1] << "," << n[2]
                << ", voxel " << x << "," << y << "," << z;
          }
        }
      }
    }
  }
}

TEST(StreamlineFilter3D, FastImplementationMatchesTheReference) {
  const FloatVolume volume = noisy_edge(24, 5);
  for (const Vec3 spacing : {Vec3{1, 1, 1}, Vec3{1.0, 0.5, 2.0}, Vec3{1.0, 0.8, 2.5}}) {
    StreamlineFilter3DParams params;
    params.spacing = spacing;
    const DirectionField3D fast_field = StreamlineFilter3D(params).directions(volume);
    const DirectionField3D plain_field = reference_directions_3d(volume, params);
    // One-pass float variance against two-pass double: only near-ties may pick differently
    // (measured: none, for each spacing).
    std::size_t differing = 0;
    for (std::size_t i = 0; i < fast_field.index.size(); ++i) {
      differing += fast_field.index[i] != plain_field.index[i];
    }
    EXPECT_LT(differing, fast_field.index.size() / 200)
        << differing << " directions differ, spacing z " << spacing[2];

    const FloatVolume fast = StreamlineFilter3D(params).apply(volume);
    const FloatVolume plain = reference_streamline_filter_3d(volume, params);
    std::size_t far = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < fast.values.size(); ++i) {
      const double d = std::abs(fast.values[i] - plain.values[i]);
      worst = std::max(worst, d);
      far += d > 1e-4;  // float (fast) against double (plain) positions and sums: ~1e-6
    }
    // The nearest-voxel field is discontinuous: a streamline position within rounding of
    // halfway between voxels, or a direction within rounding of perpendicular to the heading,
    // goes one way in float and the other in double, and the walk continues elsewhere (every
    // voxel beyond 1e-4 was traced to one of the two). Measured: 47 (0.34 %), 23 (0.17 %) and
    // 155 (1.1 %) of 13824 voxels; 1/0.8 and 1/2.5 round in float, so the last case is
    // allowed 2 %, the others 1 %.
    const bool dyadic = spacing[1] != 0.8;
    const std::size_t allowed = fast.values.size() / (dyadic ? 100 : 50);
    EXPECT_LT(far, allowed) << far << " voxels differ, worst by " << worst << ", spacing "
                            << spacing[0] << "," << spacing[1] << "," << spacing[2];
  }
}

TEST(StreamlineFilter3D, ResultsIdenticalAcrossThreadCounts) {
  const FloatVolume volume = noisy_edge(28, 9);
  StreamlineFilter3DParams params;
  params.spacing = {1.0, 1.0, 1.7};
  params.base.threads = 1;
  const FloatVolume one = StreamlineFilter3D(params).apply(volume);
  for (const std::uint32_t threads : {2u, 3u, 7u, 64u}) {
    params.base.threads = threads;
    const FloatVolume many = StreamlineFilter3D(params).apply(volume);
    ASSERT_EQ(many.values.size(), one.values.size());
    EXPECT_EQ(std::memcmp(many.values.data(), one.values.data(), one.values.size() * 4), 0)
        << threads << " threads";
  }
}

// ---- Stacks of scans ----

// `count` scans of width × height placed in parallel planes: a rotation about (1, 2, 3), the
// first origin at (0.1, −0.2, 0.3) m, then `step_m` apart along the plane normal.
std::vector<io::Scan> make_stack(std::size_t count, std::uint32_t width, std::uint32_t height,
                                 io::PixelFormat format, double step_m) {
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  const double angle = 0.4;
  // Rodrigues' rotation, by hand: columns are the rotated unit vectors.
  glm::dmat4 pose(1.0);
  for (int c = 0; c < 3; ++c) {
    glm::dvec3 e(0.0);
    e[c] = 1.0;
    const glm::dvec3 r = e * std::cos(angle) + glm::cross(axis, e) * std::sin(angle) +
                         axis * glm::dot(axis, e) * (1 - std::cos(angle));
    pose[c] = glm::dvec4(r, 0.0);
  }
  const glm::dvec3 normal = glm::dvec3(pose[2]);
  std::vector<io::Scan> scans;
  for (std::size_t i = 0; i < count; ++i) {
    io::Scan scan = testing::make_scan(width, height, format);
    scan.sequence = 100 + i;
    scan.pose = pose;
    scan.pose[3] =
        glm::dvec4(glm::dvec3(0.1, -0.2, 0.3) + static_cast<double>(i) * step_m * normal, 1.0);
    scans.push_back(std::move(scan));
  }
  return scans;
}

TEST(ScanStack, RefusesScansThatAreNotAParallelEquallySpacedStack) {
  const auto expect_refused = [](const std::vector<io::Scan>& scans, const std::string& what) {
    const io::Result<ScanStackLayout> layout = check_scan_stack(scans);
    ASSERT_FALSE(layout.ok()) << what;
    EXPECT_NE(layout.error().message.find(what), std::string::npos) << layout.error().message;
    std::vector<io::Scan> copy = scans;
    const io::Status status = filter_scan_stack(copy, {});
    ASSERT_FALSE(status.ok());
    EXPECT_EQ(status.error().message, layout.error().message);
    for (std::size_t i = 0; i < scans.size(); ++i) EXPECT_EQ(copy[i].pixels, scans[i].pixels);
  };
  const std::vector<io::Scan> good = make_stack(5, 12, 10, io::PixelFormat::U8, 2e-3);
  ASSERT_TRUE(check_scan_stack(good).ok()) << check_scan_stack(good).error().message;

  std::vector<io::Scan> tilted = good;  // scan 3 turned by 0.01 rad about its x axis
  const glm::dvec3 y = glm::dvec3(tilted[3].pose[1]);
  const glm::dvec3 z = glm::dvec3(tilted[3].pose[2]);
  tilted[3].pose[1] = glm::dvec4(std::cos(0.01) * y + std::sin(0.01) * z, 0.0);
  tilted[3].pose[2] = glm::dvec4(std::cos(0.01) * z - std::sin(0.01) * y, 0.0);
  expect_refused(tilted, "scan 3 (sequence 103): not parallel to scan 0");

  std::vector<io::Scan> uneven = good;  // scan 2 half a step too far
  uneven[2].pose[3] += glm::dvec4(glm::dvec3(good[0].pose[2]) * 1e-3, 0.0);
  expect_refused(uneven,
                 "scan 2 (sequence 102): 0.005 m from scan 0 along the normal, "
                 "expected 0.004 m for equal steps");

  std::vector<io::Scan> shifted = good;  // scan 4 moved within its plane
  shifted[4].pose[3] += glm::dvec4(glm::dvec3(good[0].pose[0]) * 1e-4, 0.0);
  expect_refused(shifted, "scan 4 (sequence 104): origin lies 0.0001 m off scan 0's plane normal");

  std::vector<io::Scan> same_plane = good;
  same_plane[1].pose = same_plane[0].pose;
  expect_refused(same_plane, "scan 1 (sequence 101): 0 m from scan 0 along the normal");

  std::vector<io::Scan> resized = good;
  resized[1] = testing::make_scan(12, 9, io::PixelFormat::U8);
  resized[1].sequence = 101;
  resized[1].pose = good[1].pose;
  expect_refused(resized, "scan 1 (sequence 101): 12 × 9 pixels");

  std::vector<io::Scan> fan = good;
  fan[0].geometry = io::FanGeometry{};
  expect_refused(fan, "scan 0 (sequence 100): fan geometry");

  std::vector<io::Scan> other_spacing = good;
  other_spacing[2].geometry = io::CartesianGeometry{{1e-3, 2e-3}, {0.0, 0.0}};
  expect_refused(other_spacing, "scan 2 (sequence 102): geometry differs");

  std::vector<io::Scan> clipped = good;
  clipped[1].valid_extent = io::PixelRect{1, 1, 10, 8};
  expect_refused(clipped, "scan 1 (sequence 101): valid extent differs");

  expect_refused({good[0]}, "scan stack of 1 scans");
}

TEST(ScanStack, AcceptsSmallPoseErrorsWithinTolerance) {
  std::vector<io::Scan> scans = make_stack(4, 12, 10, io::PixelFormat::U8, -3e-3);
  scans[2].pose[0][1] += 5e-7;                                             // rotation
  scans[3].pose[3] += glm::dvec4(glm::dvec3(scans[0].pose[2]) * 5e-6, 0);  // 5 µm of 1 mm pixels
  const io::Result<ScanStackLayout> layout = check_scan_stack(scans);
  ASSERT_TRUE(layout.ok()) << layout.error().message;
  EXPECT_NEAR(layout->signed_slice_step_m, -3e-3, 1e-12);
  EXPECT_NEAR(layout->spacing_m[2], 3e-3, 1e-12);
  EXPECT_EQ(layout->spacing_m[0], 1e-3);
  EXPECT_EQ(layout->spacing_m[1], 1e-3);
}

// The stack's valid rectangles as a volume, read back by hand (not by the code under test).
FloatVolume stack_volume(const std::vector<io::Scan>& scans, const io::PixelRect& rect) {
  FloatVolume volume(rect.width, rect.height, static_cast<std::uint32_t>(scans.size()));
  for (std::uint32_t z = 0; z < volume.depth; ++z) {
    for (std::uint32_t y = 0; y < rect.height; ++y) {
      for (std::uint32_t x = 0; x < rect.width; ++x) {
        volume.at(x, y, z) = scans[z].intensity(rect.x + x, rect.y + y);
      }
    }
  }
  return volume;
}

TEST(ScanStack, FiltersTheStackAsAVolumeInEachScansPixelFormat) {
  for (const io::PixelFormat format :
       {io::PixelFormat::U8, io::PixelFormat::U16, io::PixelFormat::F32}) {
    for (const StackSpacing spacing : {StackSpacing::kVoxels, StackSpacing::kPhysical}) {
      std::vector<io::Scan> scans = make_stack(9, 20, 16, format, 2.5e-3);
      const io::PixelRect rect{2, 3, 15, 11};
      std::mt19937 random(3);
      std::uniform_real_distribution<float> intensity(0.1f, 0.9f);
      for (io::Scan& scan : scans) {
        scan.valid_extent = rect;
        // Random intensities in every slice: make_scan's pattern repeats from slice to slice,
        // and a stack constant along z keeps its values (the z axis has no variance).
        FloatImage image(scan.width, scan.height);
        for (float& value : image.values) value = intensity(random);
        store_intensities(image, io::PixelRect{0, 0, scan.width, scan.height}, scan);
      }
      const std::vector<io::Scan> original = scans;
      ScanStackOptions options;
      options.spacing = spacing;
      const io::Status status = filter_scan_stack(scans, {}, options);
      ASSERT_TRUE(status.ok()) << status.error().message;

      // Expected: the volume filter on the same intensities, stored by the format's rule.
      StreamlineFilter3DParams params;
      if (spacing == StackSpacing::kPhysical) params.spacing = {1.0, 1.0, 2.5};  // 2.5 mm / 1 mm
      const FloatVolume expected = StreamlineFilter3D(params).apply(stack_volume(original, rect));
      std::size_t changed = 0;
      for (std::uint32_t z = 0; z < scans.size(); ++z) {
        const io::Scan& scan = scans[z];
        EXPECT_EQ(scan.pixel_format, format);
        EXPECT_EQ(scan.width, original[z].width);
        EXPECT_EQ(scan.pose, original[z].pose);
        EXPECT_EQ(scan.geometry, original[z].geometry);
        EXPECT_EQ(scan.valid_extent, original[z].valid_extent);
        EXPECT_EQ(scan.sequence, original[z].sequence);
        EXPECT_EQ(scan.timestamp_s, original[z].timestamp_s);
        ASSERT_EQ(scan.pixels.size(), original[z].pixels.size());
        for (std::uint32_t v = 0; v < scan.height; ++v) {
          for (std::uint32_t u = 0; u < scan.width; ++u) {
            const bool inside =
                u >= rect.x && u < rect.x + rect.width && v >= rect.y && v < rect.y + rect.height;
            if (!inside) {
              ASSERT_EQ(scan.intensity(u, v), original[z].intensity(u, v)) << u << "," << v;
              continue;
            }
            const float want = expected.at(u - rect.x, v - rect.y, z);
            // u8 and u16 store the nearest step: half a step; f32 exactly.
            const float tolerance = format == io::PixelFormat::U8    ? 0.5f / 255.0f
                                    : format == io::PixelFormat::U16 ? 0.5f / 65535.0f
                                                                     : 0.0f;
            ASSERT_NEAR(scan.intensity(u, v), want, tolerance * 1.0001f)
                << io::to_string(format) << " scan " << z << " pixel " << u << "," << v;
            changed += scan.intensity(u, v) != original[z].intensity(u, v);
          }
        }
      }
      EXPECT_GT(changed, std::size_t{9 * 15 * 11 / 2}) << io::to_string(format);
    }
  }
}

TEST(ScanStack, ConstantStackRoundTripsEveryPixelFormatExactly) {
  for (const io::PixelFormat format :
       {io::PixelFormat::U8, io::PixelFormat::U16, io::PixelFormat::F32}) {
    std::vector<io::Scan> scans = make_stack(6, 14, 12, format, 1e-3);
    for (io::Scan& scan : scans) {
      const std::size_t bytes = io::bytes_per_pixel(format);
      for (std::size_t i = 0; i < std::size_t{14} * 12; ++i) {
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
    }
    const std::vector<io::Scan> original = scans;
    ASSERT_TRUE(filter_scan_stack(scans, {}).ok());
    for (std::size_t z = 0; z < scans.size(); ++z) {
      if (format == io::PixelFormat::F32) {
        for (std::uint32_t v = 0; v < 12; ++v) {
          for (std::uint32_t u = 0; u < 14; ++u) {
            // A few ulps of 0.37 from trilinear weights and the mean in float.
            ASSERT_NEAR(scans[z].intensity(u, v), 0.3712f, 1e-6f);
          }
        }
      } else {
        // Stored formats round to the nearest step, far from that float error: exact.
        EXPECT_EQ(scans[z].pixels, original[z].pixels) << io::to_string(format) << " scan " << z;
      }
    }
  }
}

}  // namespace
}  // namespace echoslice::filter
