#pragma once
/// The load tools' durations: recorded in nanoseconds in a log-linear histogram (histogram.hpp)
/// and reported in microseconds as {count, p50, p90, p99, p999, max, min, mean} (nulls when
/// nothing was recorded).
///
///   LogLinearHistogram h = duration_histogram();
///   h.record(elapsed_ns);
///   nlohmann::json j = histogram_json(h);   // j["p50"]: microseconds

#include <cstdint>

#include <nlohmann/json.hpp>

#include "histogram.hpp"

namespace stance::load {

inline constexpr std::uint64_t kNsPerUs = 1000;

/// 1 ns resolution, 3 significant digits, up to 60 s.
inline LogLinearHistogram duration_histogram() { return LogLinearHistogram(1, 60'000'000'000, 3); }

inline nlohmann::json histogram_json(const LogLinearHistogram& h) {
  const auto us = [](std::uint64_t v) { return static_cast<double>(v) / kNsPerUs; };
  if (h.count() == 0) {
    return {{"count", 0},      {"p50", nullptr}, {"p90", nullptr}, {"p99", nullptr},
            {"p999", nullptr}, {"max", nullptr}, {"min", nullptr}, {"mean", nullptr}};
  }
  return {{"count", h.count()},
          {"p50", us(h.percentile(50.0))},
          {"p90", us(h.percentile(90.0))},
          {"p99", us(h.percentile(99.0))},
          {"p999", us(h.percentile(99.9))},
          {"max", us(h.max())},
          {"min", us(h.min())},
          {"mean", h.mean() / kNsPerUs}};
}

}  // namespace stance::load
