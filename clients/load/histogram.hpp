#pragma once
/// An HDR-style log-linear histogram of non-negative integer values (the load tester records
/// durations in nanoseconds): values from 0 up to `highest` are counted in buckets whose width is
/// at most value / 2^(bits-1) with 2^bits >= 2 * 10^digits sub-buckets per power of two, so every
/// recorded value is known to `digits` significant decimal digits (3 digits: 0.1 % or better).
/// Fixed memory (sized by the constructor), no allocation after it, O(1) record. Not thread-safe.
///
///   LogLinearHistogram h(1'000, 60'000'000'000, 3);   // 1 us .. 60 s in ns, 3 digits
///   h.record(123'456);
///   h.percentile(99.0);   // upper end of the bucket holding the 99th-percentile sample
///
/// The layout is HdrHistogram's (Gil Tene): bucket 0 covers [0, 2^bits * unit) linearly in units
/// of `unit` = the largest power of two <= lowest; bucket b > 0 covers [2^(bits-1+b) unit,
/// 2^(bits+b) unit) in its upper half-sub-buckets of width 2^b unit.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace stance::load {

class LogLinearHistogram {
 public:
  /// `lowest` >= 1: the smallest value to be told apart from 0 (the resolution near 0);
  /// `highest` >= 2 * lowest: larger values are clamped to it (and counted in clamped());
  /// `digits` in 1..5: significant decimal digits kept. Throws std::invalid_argument otherwise.
  LogLinearHistogram(std::uint64_t lowest, std::uint64_t highest, int digits) {
    if (lowest < 1) throw std::invalid_argument("histogram: lowest must be >= 1");
    if (highest < 2 * lowest) throw std::invalid_argument("histogram: highest must be >= 2 lowest");
    if (digits < 1 || digits > 5) throw std::invalid_argument("histogram: digits must be 1..5");
    const auto largest_single_unit = static_cast<std::uint64_t>(2 * std::pow(10.0, digits));
    sub_bucket_bits_ =
        static_cast<int>(std::bit_width(largest_single_unit - 1));  // 2^bits >= 2 * 10^digits
    unit_shift_ = static_cast<int>(std::bit_width(lowest)) - 1;     // unit = 2^shift <= lowest
    sub_bucket_count_ = std::uint64_t{1} << sub_bucket_bits_;
    sub_bucket_half_ = sub_bucket_count_ / 2;
    highest_ = highest;
    // Buckets until the top one's range reaches `highest`.
    int buckets = 1;
    std::uint64_t smallest_untrackable = sub_bucket_count_ << unit_shift_;
    while (smallest_untrackable <= highest) {
      if (smallest_untrackable > (UINT64_MAX >> 1)) {
        ++buckets;
        break;
      }
      smallest_untrackable <<= 1;
      ++buckets;
    }
    bucket_count_ = buckets;
    counts_.assign(static_cast<std::size_t>(buckets + 1) * sub_bucket_half_, 0);
  }

  /// Counts `value` (clamped to highest) `times` times.
  void record(std::uint64_t value, std::uint64_t times = 1) {
    if (value > highest_) {
      value = highest_;
      clamped_ += times;
    }
    counts_[index_of(value)] += times;
    total_ += times;
    if (total_ == times || value < min_) min_ = value;
    max_ = std::max(max_, value);
  }

  /// Adds every count of `other`, which must have been built with the same arguments (throws
  /// std::invalid_argument otherwise).
  void merge(const LogLinearHistogram& other) {
    if (other.counts_.size() != counts_.size() || other.unit_shift_ != unit_shift_ ||
        other.sub_bucket_bits_ != sub_bucket_bits_) {
      throw std::invalid_argument("histogram: merging histograms of different layouts");
    }
    if (other.total_ == 0) return;
    for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
    min_ = total_ == 0 ? other.min_ : std::min(min_, other.min_);
    max_ = std::max(max_, other.max_);
    total_ += other.total_;
    clamped_ += other.clamped_;
  }

  std::uint64_t count() const { return total_; }
  std::uint64_t clamped() const { return clamped_; }            ///< values recorded above highest
  std::uint64_t min() const { return total_ == 0 ? 0 : min_; }  ///< exact (after clamping)
  std::uint64_t max() const { return max_; }                    ///< exact (after clamping)

  /// The value at percentile `p` (0..100): the rank-th smallest recorded value, rank =
  /// max(1, ceil(p / 100 * count)), reported as the highest value equivalent to it (the upper
  /// end of its bucket, never above max()), so it is >= the true sample and above it by less than
  /// one bucket width. 0 when empty.
  std::uint64_t percentile(double p) const {
    if (total_ == 0) return 0;
    p = std::clamp(p, 0.0, 100.0);
    auto rank = static_cast<std::uint64_t>(std::ceil(p / 100.0 * static_cast<double>(total_)));
    rank = std::clamp<std::uint64_t>(rank, 1, total_);
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      seen += counts_[i];
      if (seen >= rank) return std::min(highest_equivalent(value_at(i)), max_);
    }
    return max_;  // unreachable: the counts sum to total_
  }

  /// Mean of the bucket midpoints (exact to the bucket width). 0 when empty.
  double mean() const {
    if (total_ == 0) return 0.0;
    double sum = 0.0;
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      if (counts_[i] == 0) continue;
      const std::uint64_t lo = value_at(i);
      const double mid =
          0.5 * (static_cast<double>(lo) + static_cast<double>(highest_equivalent(lo)));
      sum += mid * static_cast<double>(counts_[i]);
    }
    return sum / static_cast<double>(total_);
  }

  /// Width of the bucket holding `value` (1 unit near 0, then doubling with each power of two).
  std::uint64_t bucket_width(std::uint64_t value) const {
    return std::uint64_t{1} << (unit_shift_ + bucket_of(value));
  }

  /// The largest value that falls in the same bucket as `value`.
  std::uint64_t highest_equivalent(std::uint64_t value) const {
    const std::uint64_t width = bucket_width(value);
    return (value & ~(width - 1)) + width - 1;
  }

 private:
  // Power-of-two bucket of `value`: 0 for values below 2^bits units.
  int bucket_of(std::uint64_t value) const {
    const std::uint64_t scaled = value >> unit_shift_;
    const auto magnitude =
        static_cast<int>(std::bit_width(scaled | (sub_bucket_count_ - 1)));  // >= bits
    return magnitude - sub_bucket_bits_;
  }

  std::size_t index_of(std::uint64_t value) const {
    const int b = bucket_of(value);
    const std::uint64_t sub =
        value >> (unit_shift_ + b);  // in [0, count) for b == 0, else upper half
    // Bucket 0 uses all sub-buckets; bucket b > 0 only its upper half, laid out after bucket b-1.
    return static_cast<std::size_t>((static_cast<std::uint64_t>(b) + 1) * sub_bucket_half_ +
                                    (sub - sub_bucket_half_));
  }

  std::uint64_t value_at(std::size_t index) const {
    auto b = static_cast<int>(index / sub_bucket_half_) - 1;
    std::uint64_t sub = index % sub_bucket_half_ + sub_bucket_half_;
    if (b < 0) {  // the lower half of bucket 0
      sub -= sub_bucket_half_;
      b = 0;
    }
    return sub << (unit_shift_ + b);
  }

  int sub_bucket_bits_ = 0;  ///< log2 of the sub-buckets per power of two
  int unit_shift_ = 0;       ///< log2 of the resolution near 0
  std::uint64_t sub_bucket_count_ = 0;
  std::uint64_t sub_bucket_half_ = 0;
  int bucket_count_ = 0;
  std::uint64_t highest_ = 0;
  std::vector<std::uint64_t> counts_;  ///< (bucket_count_ + 1) * half: bucket 0 takes two halves
  std::uint64_t total_ = 0;
  std::uint64_t clamped_ = 0;
  std::uint64_t min_ = 0;
  std::uint64_t max_ = 0;
};

}  // namespace stance::load
