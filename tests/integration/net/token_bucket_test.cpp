#include "net/token_bucket.hpp"

#include <gtest/gtest.h>

namespace stance::net {
namespace {

using std::chrono::milliseconds;

TEST(TokenBucketTest, AllowsABurstThenTheRate) {
  const auto t0 = TokenBucket::Clock::now();
  TokenBucket bucket(10.0, 3.0, t0);  // 10 per second, bursts of 3
  EXPECT_TRUE(bucket.try_take(t0));
  EXPECT_TRUE(bucket.try_take(t0));
  EXPECT_TRUE(bucket.try_take(t0));
  EXPECT_FALSE(bucket.try_take(t0));
  EXPECT_EQ(bucket.retry_after_ms(t0), 100);  // one token per 100 ms
  EXPECT_EQ(bucket.retry_after_ms(t0 + milliseconds(40)), 60);
  EXPECT_FALSE(bucket.try_take(t0 + milliseconds(99)));
  EXPECT_TRUE(bucket.try_take(t0 + milliseconds(100)));
  EXPECT_FALSE(bucket.try_take(t0 + milliseconds(100)));
  // A long pause refills only up to the burst.
  const auto later = t0 + std::chrono::seconds(60);
  EXPECT_EQ(bucket.retry_after_ms(later), 0);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(bucket.try_take(later)) << i;
  EXPECT_FALSE(bucket.try_take(later));
}

TEST(TokenBucketTest, ZeroRateIsUnlimited) {
  const auto t0 = TokenBucket::Clock::now();
  TokenBucket bucket(0.0, 1.0, t0);
  for (int i = 0; i < 10000; ++i) ASSERT_TRUE(bucket.try_take(t0));
  EXPECT_EQ(bucket.retry_after_ms(t0), 0);
}

TEST(TokenBucketTest, TimeGoingBackwardsAddsNothing) {
  const auto t0 = TokenBucket::Clock::now();
  TokenBucket bucket(1000.0, 1.0, t0);
  EXPECT_TRUE(bucket.try_take(t0));
  EXPECT_FALSE(bucket.try_take(t0 - milliseconds(500)));
}

}  // namespace
}  // namespace stance::net
