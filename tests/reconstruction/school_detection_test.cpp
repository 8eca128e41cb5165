// School detection (reconstruction/school_detection.hpp): on pings written here, where the
// regions, volumes and events follow by hand; and on synthetic surveys against their analytic
// schools (ground_truth.toml), integrated on a 3D grid independently of the detector's slabs.

#include "echoslice/reconstruction/school_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <toml++/toml.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "reference/synthetic_schools.hpp"

namespace echoslice::reconstruction {
namespace {

using testing::pooled;
using testing::StoredPing;
using testing::truth_schools;
using testing::truth_volume;
using testing::TruthSchool;
using testing::TruthVolume;

// A 20 × 20 cartesian u8 image of 0.5 m pixels in the plane z = `along_m` (the plane's
// normal is world +z), all 0 but the rectangles given at 200.
io::Scan cartesian_ping(std::uint64_t sequence, double along_m,
                        const std::vector<io::PixelRect>& bright) {
  io::Scan scan;
  scan.sequence = sequence;
  scan.timestamp_s = static_cast<double>(sequence);
  scan.width = 20;
  scan.height = 20;
  scan.geometry = io::CartesianGeometry{{0.5, 0.5}, {0.0, 0.0}};
  scan.pose[3] = glm::dvec4(0.0, 0.0, along_m, 1.0);
  scan.pixels.assign(400, 0);
  for (const io::PixelRect& r : bright) {
    for (std::uint32_t v = r.y; v < r.y + r.height; ++v) {
      for (std::uint32_t u = r.x; u < r.x + r.width; ++u) scan.pixels[v * 20 + u] = 200;
    }
  }
  return scan;
}

SchoolDetection written_rule() {
  SchoolDetection rule;
  rule.threshold = 0.5;
  rule.min_samples = 4;
  rule.link_distance_m = 1.0;
  rule.close_after_pings = 2;
  rule.min_length_m = 1.0;
  rule.min_height_m = 1.0;
  return rule;
}

// Four pings 2 m apart with a 4 × 6 block of members: one school, open from the first ping,
// growing, closed two pings after the last. Its volume is the block's area (4 · 6 · 0.25 m²)
// times 2 m for each ping after the first (the first has no slab behind it); its centroid the
// block's centre in the plane, between pings 2 and 4 along z.
TEST(SchoolDetection, ABlockAcrossPingsIsOneSchoolWithTheSlabsVolume) {
  SchoolDetector detector(written_rule());
  const io::PixelRect block{2, 4, 4, 6};
  SchoolEvents first = detector.add(cartesian_ping(1, 0.0, {block}), {0, 0, 20, 20}, {});
  EXPECT_EQ(first.opened, std::vector<std::uint64_t>{1});
  for (std::uint64_t i = 2; i <= 4; ++i) {
    const SchoolEvents e = detector.add(
        cartesian_ping(i, 2.0 * static_cast<double>(i - 1), {block}), {0, 0, 20, 20}, {});
    EXPECT_EQ(e.grown, std::vector<std::uint64_t>{1}) << "ping " << i;
    EXPECT_TRUE(e.opened.empty());
  }
  EXPECT_TRUE(detector.add(cartesian_ping(5, 8.0, {}), {0, 0, 20, 20}, {}).closed.empty());
  const SchoolEvents last = detector.add(cartesian_ping(6, 10.0, {}), {0, 0, 20, 20}, {});
  EXPECT_EQ(last.closed, std::vector<std::uint64_t>{1});
  const std::vector<School> schools = detector.schools();
  ASSERT_EQ(schools.size(), 1u);
  const School& s = schools[0];
  EXPECT_FALSE(s.open);
  EXPECT_NEAR(s.volume_m3, 4 * 6 * 0.25 * 2.0 * 3, 1e-9);
  EXPECT_NEAR(s.centroid_m.x, (2 + 2.0) * 0.5, 1e-9);  // columns 2–5: centres 1.25–2.75 m
  EXPECT_NEAR(s.centroid_m.y, (4 + 3.0) * 0.5, 1e-9);  // rows 4–9: 2.25–4.75 m
  EXPECT_NEAR(s.centroid_m.z, 4.0, 1e-9);              // pings at 2, 4, 6 m, equal slabs
  EXPECT_NEAR(s.bounds_min_m.z, 0.0, 1e-9);
  EXPECT_NEAR(s.bounds_max_m.z, 6.0, 1e-9);
  EXPECT_EQ(s.first_ping, 1u);
  EXPECT_EQ(s.last_ping, 4u);
  EXPECT_EQ(s.samples, 4u * 24u);
  EXPECT_NEAR(s.mean_intensity, 200.0 / 255.0, 1e-6);
  EXPECT_FALSE(s.mean_db) << "no dB scale, no dB";
}

// Regions under min_samples are speckle; samples at or below the seabed row are not members;
// a school too short is dropped when it closes.
TEST(SchoolDetection, SpeckleSeabedAndShortSchoolsAreLeftOut) {
  SchoolDetector detector(written_rule());
  const io::PixelRect speck{10, 10, 1, 3};  // 3 samples
  const io::PixelRect lying{0, 15, 20, 5};  // rows 15–19, under a seabed from row 15
  const std::vector<float> seabed(20, 15.0f);
  for (std::uint64_t i = 1; i <= 4; ++i) {
    const SchoolEvents e = detector.add(
        cartesian_ping(i, 2.0 * static_cast<double>(i), {speck, lying}), {0, 0, 20, 20}, seabed);
    EXPECT_TRUE(e.opened.empty()) << "ping " << i;
  }
  // A school in one ping only: 0.5 m along the track at most... it is 2 m long (its block) but
  // no slab lies behind its first ping, and it is dropped for want of volume and height.
  SchoolDetector single(written_rule());
  single.add(cartesian_ping(1, 0.0, {{4, 4, 2, 2}}), {0, 0, 20, 20}, {});
  single.add(cartesian_ping(2, 2.0, {}), {0, 0, 20, 20}, {});
  const SchoolEvents closing = single.add(cartesian_ping(3, 4.0, {}), {0, 0, 20, 20}, {});
  EXPECT_EQ(closing.dropped, std::vector<std::uint64_t>{1});
  EXPECT_TRUE(single.schools().empty());
}

// Two schools that a later ping's region joins become one: the older id stays, the other is
// reported merged, and the sums add.
TEST(SchoolDetection, ARegionJoiningTwoSchoolsMergesThem) {
  SchoolDetector detector(written_rule());
  const io::PixelRect left{1, 1, 3, 3}, right{14, 1, 3, 3}, bridge{1, 1, 16, 3};
  detector.add(cartesian_ping(1, 0.0, {left, right}), {0, 0, 20, 20}, {});
  const SchoolEvents second =
      detector.add(cartesian_ping(2, 1.0, {left, right}), {0, 0, 20, 20}, {});
  EXPECT_EQ(second.grown, (std::vector<std::uint64_t>{1, 2}));
  const SchoolEvents third = detector.add(cartesian_ping(3, 2.0, {bridge}), {0, 0, 20, 20}, {});
  EXPECT_EQ(third.merged, std::vector<std::uint64_t>{2});
  EXPECT_EQ(third.grown, std::vector<std::uint64_t>{1});
  detector.finish();
  const std::vector<School> schools = detector.schools();
  ASSERT_EQ(schools.size(), 1u);
  EXPECT_EQ(schools[0].id, 1u);
  EXPECT_NEAR(schools[0].volume_m3, (2 * 9 + 48) * 0.25 * 1.0, 1e-9);
}

// The number of points of the one school of `schools` that `pool` is, or 0 for a pool of two
// or more.
std::size_t unmatched_points(const std::vector<TruthVolume>& schools, const TruthVolume& pool) {
  for (const TruthVolume& s : schools) {
    if (s.points.size() == pool.points.size() && s.centroid_m == pool.centroid_m) {
      return s.points.size();
    }
  }
  return 0;
}

// The measure: synthetic surveys (seeds 1–3; straight, turn, zigzag), the default
// threshold (−50 dB Sv) and rule. Every school whose centre the swath covers is found once,
// its centroid within 0.3 × its largest semi-axis of the analytic in-swath centroid, its
// volume within ±35 % of the analytic above-threshold volume inside the swath; no false school
// of 50 m³ or more; no school on the bottom. The scenes place schools along the track, and
// some touch (their above-threshold parts within the linking distance): those the detector
// does not find one by one are pooled, and where it cut the pool elsewhere than the scene's
// parts meet, the detections inside the pool must hold its volume together. A detection
// whose centroid lies inside a school but matches none is a fragment, not a false school.
TEST(SchoolDetection, FindsEachSyntheticSchoolOnceWithItsVolume) {
  std::size_t truths = 0, found = 0;
  for (const io::SyntheticTrack track :
       {io::SyntheticTrack::Straight, io::SyntheticTrack::Turn, io::SyntheticTrack::Zigzag}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(::testing::Message() << "track " << io::to_string(track) << " seed " << seed);
      io::SyntheticOptions options;
      options.track = track;
      options.seed = seed;
      const io::SyntheticSurvey survey(options);
      ScanStore store(survey.size(), std::nullopt, 1, {NearField::Mode::Saturated},
                      {Seabed::Mode::Auto, 0.5, {}});
      std::vector<StoredPing> pings;
      // −50 dB Sv, the default for Sv data (render/core/view_defaults.hpp), on the scans' scale.
      const io::DbScale db = survey.scan(0).metadata.db.value();
      const double threshold = (-50.0 - db.at_zero_db) / (db.at_one_db - db.at_zero_db);
      SchoolDetection rule;
      rule.threshold = threshold;
      SchoolDetector detector(rule);
      for (std::uint32_t i = 0; i < survey.size(); ++i) {
        io::Scan scan = survey.scan(i);
        const LayerUpload upload = store.insert(scan);
        const StoredScan& stored = store.layer(upload.layer);
        detector.add(scan, stored.valid, stored.seabed_rows);
        pings.push_back({std::move(scan), stored.valid, stored.seabed_rows,
                         store.near_field().depth_in_force_m()});
      }
      detector.finish();
      const std::vector<School> detected = detector.schools();
      double start_time_s = 0.0;
      std::vector<bool> matched(detected.size(), false);
      std::vector<TruthVolume> truths_here;
      for (const TruthSchool& truth : truth_schools(survey, start_time_s)) {
        truths_here.push_back(truth_volume(survey, pings, truth, start_time_s, threshold));
      }
      const auto near = [&](const TruthVolume& t) {
        std::vector<std::size_t> out;
        for (std::size_t d = 0; d < detected.size(); ++d) {
          if (glm::distance(detected[d].centroid_m, t.centroid_m) <= 0.3 * t.largest_semi_axis_m) {
            out.push_back(d);
          }
        }
        return out;
      };
      const auto check = [&](const TruthVolume& expected,
                             const std::vector<std::size_t>& found_here) {
        ++truths;
        std::fprintf(stderr,
                     "%s seed %llu: school at (%.1f, %.1f, %.1f): truth %.0f m³; %zu detected "
                     "within 0.3 semi-axes (%.0f m³)\n",
                     io::to_string(track), static_cast<unsigned long long>(seed),
                     expected.centroid_m.x, expected.centroid_m.y, expected.centroid_m.z,
                     expected.volume_m3, found_here.size(),
                     found_here.empty() ? 0.0 : detected[found_here.front()].volume_m3);
        EXPECT_EQ(found_here.size(), 1u) << "found once";
        if (found_here.size() != 1) return;
        ++found;
        matched[found_here.front()] = true;
        EXPECT_NEAR(detected[found_here.front()].volume_m3, expected.volume_m3,
                    0.35 * expected.volume_m3);
      };
      // Each analytic school on its own; those no detection matches alone, pooled where they
      // touch (a detector sees touching schools as one).
      std::vector<TruthVolume> unmatched;
      for (const TruthVolume& t : truths_here) {
        if (t.volume_m3 < 50.0) continue;  // the swath misses it (or nearly)
        if (const std::vector<std::size_t> n = near(t); n.size() == 1) {
          check(t, n);
        } else {
          unmatched.push_back(t);
        }
      }
      for (const TruthVolume& t : pooled(unmatched, rule.link_distance_m)) {
        const std::vector<std::size_t> n = near(t);
        if (n.size() == 1 || t.points.size() == unmatched_points(unmatched, t)) {
          check(t, n);
          continue;
        }
        // Touching schools that the detector cut elsewhere than the scene's parts meet: the
        // detections inside the pool, together, are its volume.
        std::vector<std::size_t> inside;
        double volume = 0.0;
        for (std::size_t d = 0; d < detected.size(); ++d) {
          if (matched[d]) continue;
          for (std::size_t k = 0; k < t.points.size(); k += 64) {
            if (glm::distance(t.points[k], detected[d].centroid_m) <= 2.0) {
              inside.push_back(d);
              volume += detected[d].volume_m3;
              break;
            }
          }
        }
        ++truths;
        std::fprintf(stderr,
                     "%s seed %llu: touching schools at (%.1f, %.1f, %.1f): truth %.0f m³; %zu "
                     "detections inside them (%.0f m³ together)\n",
                     io::to_string(track), static_cast<unsigned long long>(seed), t.centroid_m.x,
                     t.centroid_m.y, t.centroid_m.z, t.volume_m3, inside.size(), volume);
        EXPECT_FALSE(inside.empty());
        EXPECT_NEAR(volume, t.volume_m3, 0.35 * t.volume_m3);
        if (inside.empty()) continue;
        ++found;
        for (const std::size_t d : inside) matched[d] = true;
      }
      for (std::size_t d = 0; d < detected.size(); ++d) {
        const School& s = detected[d];
        const io::SyntheticRegion at =
            survey.region(s.centroid_m - glm::dvec3(0, 0, 1.0), s.last_time_s);
        EXPECT_NE(at, io::SyntheticRegion::Seabed) << "school " << s.id << " on the bottom";
        EXPECT_NE(at, io::SyntheticRegion::SubBottom) << "school " << s.id << " on the bottom";
        const bool in_a_school =
            survey.region(s.centroid_m, s.last_time_s) == io::SyntheticRegion::School;
        if (!matched[d] && in_a_school) {
          std::fprintf(stderr, "  a fragment of a school: %.0f m³ at (%.1f, %.1f, %.1f)\n",
                       s.volume_m3, s.centroid_m.x, s.centroid_m.y, s.centroid_m.z);
        } else if (!matched[d]) {
          EXPECT_LT(s.volume_m3, 50.0) << "a false school " << s.id << " at (" << s.centroid_m.x
                                       << ", " << s.centroid_m.y << ", " << s.centroid_m.z << ")";
        }
      }
    }
  }
  EXPECT_GE(truths, 9u) << "each survey has at least one school in its swath";
  EXPECT_EQ(found, truths);
}

}  // namespace
}  // namespace echoslice::reconstruction
