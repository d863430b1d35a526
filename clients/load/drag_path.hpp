#pragma once
/// The path a load-test client drags its hand goal along: a circle of `radius` m in the figure's
/// sagittal plane (y up, z forward) that starts at the hand's position and swings forward and up
/// (its centre is `radius` in front of the start), once every `period` s at `rate` moves per
/// second. Each move also carries its index k as a tag in x, x = start.x + k * kTagMetres (a
/// nanometre per move, far below the solver's 0.1 mm tolerance), so the goal target a server
/// reports (constraint.list) names exactly the last move it has applied: index_of() inverts
/// position().

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>

namespace stance::load {

using Vec3 = std::array<double, 3>;  ///< [x, y, z], m, world

struct DragPath {
  static constexpr double kTagMetres = 1e-9;  ///< x offset per move index

  Vec3 start{};         ///< the hand's position when the drag starts (move 0), m
  double radius = 0.1;  ///< m
  double period = 2.0;  ///< s per revolution
  double rate = 60.0;   ///< moves per second

  /// The goal of move k (k = 0 is `start` exactly).
  Vec3 position(std::uint64_t k) const {
    const double theta = 2.0 * std::numbers::pi * static_cast<double>(k) / (rate * period);  // rad
    return {start[0] + kTagMetres * static_cast<double>(k), start[1] + radius * std::sin(theta),
            start[2] + radius * (1.0 - std::cos(theta))};
  }

  /// The index k whose position() is exactly `p` (bit for bit), or nullopt when none is.
  std::optional<std::uint64_t> index_of(const Vec3& p) const {
    const double guess = std::round((p[0] - start[0]) / kTagMetres);
    if (!(guess >= 0.0) || guess > 9e15) return std::nullopt;
    const auto centre = static_cast<std::int64_t>(guess);
    for (std::int64_t k = centre - 2; k <= centre + 2; ++k) {
      if (k < 0) continue;
      if (position(static_cast<std::uint64_t>(k)) == p) return static_cast<std::uint64_t>(k);
    }
    return std::nullopt;
  }
};

}  // namespace stance::load
