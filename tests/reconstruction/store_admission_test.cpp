// The store's admission rule (texture side, time order), stated once and applied ahead of the
// store in arrival order.

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/reconstruction/store_admission.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::reconstruction {
namespace {

using ::testing::HasSubstr;

io::Scan scan_at(std::uint64_t sequence, double timestamp_s, std::uint32_t side = 8) {
  io::Scan scan = testing::make_scan(side, side);
  scan.sequence = sequence;
  scan.timestamp_s = timestamp_s;
  return scan;
}

TEST(StoreAdmission, AScanLongerThanTheTextureSideIsRefusedAndSaysWhich) {
  const io::Status refused = admissible(scan_at(3, 1.0, 9), 8, std::nullopt);
  ASSERT_FALSE(refused);
  EXPECT_THAT(refused.error().message,
              HasSubstr("scan 3: 9×9 pixels exceed this OpenGL's largest 3D texture side, 8"));
  EXPECT_TRUE(admissible(scan_at(3, 1.0, 8), 8, std::nullopt));
}

TEST(StoreAdmission, OnlyAScanLaterThanTheNewestFollowsIt) {
  const NewestScan newest{7, 10.0};
  EXPECT_TRUE(admissible(scan_at(8, 10.5, 4), 8, newest));
  const io::Status same = admissible(scan_at(8, 10.0, 4), 8, newest);
  ASSERT_FALSE(same);
  EXPECT_THAT(same.error().message,
              HasSubstr("scan 8: timestamp 10 s is not later than 10 s of the newest stored "
                        "scan 7"));
  EXPECT_FALSE(admissible(scan_at(8, 9.0, 4), 8, newest));
  // Not a number compares false: refused, never stored out of order.
  EXPECT_FALSE(admissible(scan_at(8, std::nan(""), 4), 8, newest));
}

TEST(StoreAdmission, InArrivalOrderARefusedScanDoesNotBecomeTheNewest) {
  StoreAdmission admission(8);
  EXPECT_TRUE(admission.admit(scan_at(1, 1.0)));
  EXPECT_FALSE(admission.admit(scan_at(2, 3.0, 16)));  // too large: 3.0 is not the newest
  EXPECT_TRUE(admission.admit(scan_at(3, 2.0)));
  const io::Status back = admission.admit(scan_at(4, 1.5));
  ASSERT_FALSE(back);
  EXPECT_THAT(back.error().message, HasSubstr("newest stored scan 3"));
  EXPECT_TRUE(admission.admit(scan_at(5, 2.5)));
}

}  // namespace
}  // namespace echoslice::reconstruction
