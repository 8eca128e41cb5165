// The non-monotonic timestamp policy: strictly increasing within a stream; a scan that is
// not later than the newest accepted one is rejected, counted, and the stream goes on.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/core/timestamp_order.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;

TEST(TimestampOrder, AcceptsIncreasingTimestamps) {
  TimestampOrder order;
  EXPECT_TRUE(order.admit(0, 10.0).ok());
  EXPECT_TRUE(order.admit(1, 10.5).ok());
  EXPECT_TRUE(order.admit(2, 10.5000001).ok());
  EXPECT_EQ(order.rejected_count(), 0u);
  EXPECT_EQ(order.newest_timestamp_s(), 10.5000001);
}

TEST(TimestampOrder, RejectsDuplicateAndEarlierTimestampsAndKeepsGoing) {
  TimestampOrder order;
  ASSERT_TRUE(order.admit(0, 10.0).ok());
  ASSERT_TRUE(order.admit(1, 11.0).ok());

  const Status duplicate = order.admit(2, 11.0);
  ASSERT_FALSE(duplicate.ok());
  EXPECT_THAT(duplicate.error().message,
              HasSubstr("timestamp 11 s of scan 2 is not later than 11 s of the newest "
                        "accepted scan 1"));

  const Status backwards = order.admit(3, 10.5);  // later than scan 0, earlier than scan 1
  ASSERT_FALSE(backwards.ok());
  EXPECT_EQ(order.rejected_count(), 2u);

  // The newest accepted scan is still scan 1; the next later scan is accepted.
  EXPECT_EQ(order.newest_timestamp_s(), 11.0);
  EXPECT_TRUE(order.admit(4, 11.25).ok());
  EXPECT_EQ(order.newest_timestamp_s(), 11.25);
}

}  // namespace
}  // namespace echoslice::io
