#include "histogram.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace stance::load {
namespace {

// The rank-th smallest sample for percentile p, as LogLinearHistogram::percentile defines it.
std::uint64_t sorted_percentile(const std::vector<std::uint64_t>& sorted, double p) {
  auto rank = static_cast<std::uint64_t>(std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
  rank = std::clamp<std::uint64_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

TEST(LogLinearHistogram, RejectsBadLayouts) {
  EXPECT_THROW(LogLinearHistogram(0, 100, 3), std::invalid_argument);
  EXPECT_THROW(LogLinearHistogram(100, 150, 3), std::invalid_argument);
  EXPECT_THROW(LogLinearHistogram(1, 1000, 0), std::invalid_argument);
  EXPECT_THROW(LogLinearHistogram(1, 1000, 6), std::invalid_argument);
}

TEST(LogLinearHistogram, EmptyReportsZeros) {
  LogLinearHistogram h(1000, 60'000'000'000, 3);
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.percentile(50), 0u);
  EXPECT_EQ(h.max(), 0u);
  EXPECT_EQ(h.min(), 0u);
  EXPECT_EQ(h.mean(), 0.0);
}

TEST(LogLinearHistogram, SmallValuesAreExact) {
  // With a resolution of 1, every value below 2^11 has a bucket of its own (3 digits).
  LogLinearHistogram h(1, 1'000'000, 3);
  for (std::uint64_t v = 0; v < 2048; ++v) EXPECT_EQ(h.highest_equivalent(v), v) << v;
  h.record(7);
  h.record(3);
  h.record(2047);
  EXPECT_EQ(h.percentile(0), 3u);
  EXPECT_EQ(h.percentile(50), 7u);
  EXPECT_EQ(h.percentile(100), 2047u);
  EXPECT_EQ(h.min(), 3u);
  EXPECT_EQ(h.max(), 2047u);
}

TEST(LogLinearHistogram, BucketsKeepThreeSignificantDigits) {
  // 1 ns resolution: from 1024 ns up every bucket is narrower than 1 / 1024 of its values.
  LogLinearHistogram h(1, 60'000'000'000, 3);
  for (std::uint64_t v : {1'024ull, 1'000'000ull / 7, 123'456ull, 999'999ull, 1'048'576ull,
                          7'777'777'777ull, 60'000'000'000ull}) {
    const std::uint64_t top = h.highest_equivalent(v);
    EXPECT_GE(top, v);
    EXPECT_LE(static_cast<double>(h.bucket_width(v)) / static_cast<double>(v), 1.0 / 1024) << v;
    EXPECT_EQ(h.highest_equivalent(top), top);
    EXPECT_EQ(h.highest_equivalent(top + 1), top + h.bucket_width(top + 1)) << v;
  }
}

TEST(LogLinearHistogram, LowestSetsTheResolutionNearZero) {
  // lowest 1000: units of 512 ns (the power of two below), linear up to 2048 units.
  LogLinearHistogram h(1000, 60'000'000'000, 3);
  EXPECT_EQ(h.bucket_width(0), 512u);
  EXPECT_EQ(h.bucket_width(1'000'000), 512u);
  EXPECT_EQ(h.bucket_width(2048u * 512), 1024u);
  EXPECT_EQ(h.highest_equivalent(1000), 1023u);
}

TEST(LogLinearHistogram, PercentilesMatchSortedSamples) {
  std::mt19937_64 rng(42);
  // Log-uniform over 1 us .. 10 s, in ns, plus a cluster around 100 us.
  std::uniform_real_distribution<double> exponent(3.0, 10.0);
  std::normal_distribution<double> cluster(100'000.0, 5'000.0);
  LogLinearHistogram h(1, 60'000'000'000, 3);
  std::vector<std::uint64_t> samples;
  for (int i = 0; i < 200'000; ++i) {
    const double x = i % 2 == 0 ? std::pow(10.0, exponent(rng)) : std::max(1000.0, cluster(rng));
    const auto v = static_cast<std::uint64_t>(x);
    samples.push_back(v);
    h.record(v);
  }
  std::sort(samples.begin(), samples.end());
  EXPECT_EQ(h.count(), samples.size());
  EXPECT_EQ(h.min(), samples.front());
  EXPECT_EQ(h.max(), samples.back());
  for (double p : {0.0, 0.1, 1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 99.0, 99.9, 99.99, 100.0}) {
    const std::uint64_t truth = sorted_percentile(samples, p);
    const std::uint64_t got = h.percentile(p);
    // Never below the sample, and within its bucket: less than 0.1 % above it.
    EXPECT_GE(got, truth) << "p" << p;
    EXPECT_LE(got, h.highest_equivalent(truth)) << "p" << p;
    EXPECT_LE(static_cast<double>(got - truth) / static_cast<double>(truth), 1.0 / 1024) << p;
  }
  // The mean of bucket midpoints is within the bucket precision of the exact mean.
  double exact = 0;
  for (auto v : samples) exact += static_cast<double>(v);
  exact /= static_cast<double>(samples.size());
  EXPECT_NEAR(h.mean(), exact, exact * 1e-3);
}

TEST(LogLinearHistogram, PercentileRanksOnSmallCounts) {
  // Ten distinct values: p50 is the 5th, p90 the 9th, p99 and p99.9 the 10th.
  LogLinearHistogram h(1, 1'000'000, 3);
  for (std::uint64_t v = 10; v <= 100; v += 10) h.record(v);
  EXPECT_EQ(h.percentile(50), 50u);
  EXPECT_EQ(h.percentile(90), 90u);
  EXPECT_EQ(h.percentile(91), 100u);
  EXPECT_EQ(h.percentile(99.9), 100u);
  EXPECT_EQ(h.percentile(10), 10u);
  EXPECT_EQ(h.percentile(10.1), 20u);
}

TEST(LogLinearHistogram, ClampsAboveHighestAndCountsIt) {
  LogLinearHistogram h(1000, 1'000'000'000, 3);
  h.record(5'000'000'000);
  h.record(2'000);
  EXPECT_EQ(h.clamped(), 1u);
  EXPECT_EQ(h.max(), 1'000'000'000u);
  EXPECT_EQ(h.percentile(100), 1'000'000'000u);
}

TEST(LogLinearHistogram, MergeEqualsRecordingEverything) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::uint64_t> value(0, 50'000'000);
  LogLinearHistogram a(1000, 60'000'000'000, 3), b(1000, 60'000'000'000, 3),
      all(1000, 60'000'000'000, 3);
  for (int i = 0; i < 10'000; ++i) {
    const auto v = value(rng);
    (i % 3 == 0 ? a : b).record(v);
    all.record(v);
  }
  a.merge(b);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_EQ(a.min(), all.min());
  EXPECT_EQ(a.max(), all.max());
  for (double p : {1.0, 50.0, 99.0, 99.9}) EXPECT_EQ(a.percentile(p), all.percentile(p));
  LogLinearHistogram other(1, 1000, 2);
  EXPECT_THROW(a.merge(other), std::invalid_argument);
}

TEST(LogLinearHistogram, RecordsRepeatedValues) {
  LogLinearHistogram h(1000, 60'000'000'000, 3);
  h.record(150'000, 99);
  h.record(9'000'000, 1);
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.percentile(99), h.highest_equivalent(150'000));
  EXPECT_EQ(h.percentile(99.5), 9'000'000u);  // the top sample, capped at the exact max
}

}  // namespace
}  // namespace stance::load
