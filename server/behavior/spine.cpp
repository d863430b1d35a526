#include "behavior/spine.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/check.hpp"

namespace stance {
namespace {

constexpr const char* kDirectionNames[3] = {"forward", "lateral", "axial"};
constexpr const char* kDofSuffixes[3] = {".flexion", ".lateral_bend", ".axial_rotation"};

std::string number(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", x);
  return buffer;
}

void check_target(const SpineBend& target) {
  for (int d = 0; d < 3; ++d) {
    if (!std::isfinite(target[d])) {
      throw FieldError(std::string("target.") + kDirectionNames[d],
                       "must be finite, got " + number(target[d]));
    }
  }
}

void check_range(const SpineLayout& layout, const SpineDistribution& distribution) {
  const int n = layout.njoints();
  auto not_an_index = [n](int value) {
    return "must be a spine joint index in 0.." + std::to_string(n - 1) + ", got " +
           std::to_string(value);
  };
  if (distribution.from < 0 || distribution.from >= n) {
    throw FieldError("distribution.from", not_an_index(distribution.from));
  }
  if (distribution.to < 0 || distribution.to >= n) {
    throw FieldError("distribution.to", not_an_index(distribution.to));
  }
  if (distribution.from > distribution.to) {
    throw FieldError("distribution.from", "greater than distribution.to (" +
                                              std::to_string(distribution.from) + " > " +
                                              std::to_string(distribution.to) + ")");
  }
}

void check_distribution(const SpineLayout& layout, const SpineDistribution& distribution) {
  check_range(layout, distribution);
  const int n = layout.njoints();
  if (distribution.initiator < distribution.from || distribution.initiator > distribution.to) {
    throw FieldError("distribution.initiator", "must be in from..to (" +
                                                   std::to_string(distribution.from) + ".." +
                                                   std::to_string(distribution.to) + "), got " +
                                                   std::to_string(distribution.initiator));
  }
  if (distribution.resistor < -1 || distribution.resistor >= n) {
    throw FieldError("distribution.resistor", "must be -1 (none) or a spine joint index in 0.." +
                                                  std::to_string(n - 1) + ", got " +
                                                  std::to_string(distribution.resistor));
  }
  if (!(distribution.resistance >= 0.0 && distribution.resistance <= 1.0)) {
    throw FieldError("distribution.resistance",
                     "must be in [0, 1], got " + number(distribution.resistance));
  }
  if (!(distribution.spread >= 0.0 && std::isfinite(distribution.spread))) {
    throw FieldError("distribution.spread",
                     "must be finite and >= 0, got " + number(distribution.spread));
  }
}

void check_q_size(const Model& model, Eigen::Index size) {
  if (size != model.ndofs()) {
    throw FieldError("q", "has " + std::to_string(size) + " values, the model has " +
                              std::to_string(model.ndofs()) + " DOFs");
  }
}

// Sum of direction d over the spine joints from..to, rad.
double direction_sum(const SpineLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& q, int d,
                     int from, int to) {
  double sum = 0.0;
  for (int i = from; i <= to; ++i) {
    const int dof = layout.dofs[i][d];
    STANCE_ASSERT(dof >= 0 && dof < q.size());
    sum += q[dof];
  }
  return sum;
}

// Sum of |q| over the same joints: the scale of the rounding error of direction_sum.
double direction_magnitude(const SpineLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& q,
                           int d, int from, int to) {
  double sum = 0.0;
  for (int i = from; i <= to; ++i) sum += std::abs(q[layout.dofs[i][d]]);
  return sum;
}

// Initiator spread of joint i: 1 at the initiator, linearly to 0 at `spread` joints away.
double spread_factor(const SpineDistribution& distribution, int i) {
  if (distribution.spread == 0.0) return 1.0;
  const double distance = std::abs(i - distribution.initiator);
  return std::max(0.0, 1.0 - distance / distribution.spread);
}

// Resistor damping of joint i: 1 - resistance at the resistor, back to 1 at D_r joints away.
double damping_factor(const SpineDistribution& distribution, int i, int active) {
  if (distribution.resistor < 0) return 1.0;
  const double reach = distribution.spread > 0.0 ? distribution.spread : active;
  const double distance = std::abs(i - distribution.resistor);
  return 1.0 - distribution.resistance * std::max(0.0, 1.0 - distance / reach);
}

enum class JointState : unsigned char {
  kFree,     // takes its share of the bend
  kAtLimit,  // clamped at its limit in the sense of the bend
  kIdle,     // has no share (no room, or outside the spread) and keeps its start angle
};

// One direction of a bend laid out over the active joints (index k = joint from + k).
struct DirectionPlan {
  int count = 0;                              // active joints
  double sense = 1.0;                         // +1 or -1: the sense of the increment
  std::array<double, kMaxSpineJoints> start;  // angle the joint starts from, rad
  std::array<double, kMaxSpineJoints> limit;  // its limit in the sense of the bend, rad
  std::array<double, kMaxSpineJoints> room;   // how far it may turn in that sense, rad (>= 0)
  std::array<double, kMaxSpineJoints> alpha;  // its share of the bend (sums to 1, or all 0)
  std::array<JointState, kMaxSpineJoints> state;
  double free_share = 0.0;  // sum of the shares of the free joints
  double scale = 0.0;       // magnitude per unit share handed to each free joint, rad
  bool saturated = false;   // the increment could not all be placed

  // New angle of active joint k, rad.
  double angle(int k) const {
    switch (state[k]) {
      case JointState::kAtLimit:
        return limit[k];
      case JointState::kIdle:
        return start[k];
      case JointState::kFree:
        break;
    }
    const double value = start[k] + sense * alpha[k] * scale;
    // A free joint has room > 0; keep rounding from taking it a hair past its limit.
    return sense * (value - limit[k]) > 0.0 ? limit[k] : value;
  }
  // d angle(k) / d increment.
  double slope(int k) const { return state[k] == JointState::kFree ? alpha[k] / free_share : 0.0; }
};

// Lays out `increment` (rad) of direction d over the active joints, each starting from its angle
// in q (or from 0 when `from_zero`), by clamp-and-redistribute (DOMAIN.md §1.3 steps 1-5).
void plan_direction(const Model& model, const SpineLayout& layout,
                    const SpineDistribution& distribution, int d, double increment,
                    const Eigen::Ref<const Eigen::VectorXd>& q, bool from_zero,
                    DirectionPlan& plan) {
  plan.count = distribution.to - distribution.from + 1;
  plan.sense = increment >= 0.0 ? 1.0 : -1.0;
  const double magnitude = std::abs(increment);
  // Weights: the room in the sense of the bend, times the initiator spread and resistor damping.
  double total_weight = 0.0;
  for (int k = 0; k < plan.count; ++k) {
    const int i = distribution.from + k;
    const int dof = layout.dofs[i][d];
    STANCE_ASSERT(dof >= 0 && dof < model.ndofs());
    plan.start[k] = from_zero ? 0.0 : q[dof];
    plan.limit[k] = plan.sense > 0.0 ? model.dof_upper[dof] : model.dof_lower[dof];
    plan.room[k] = std::max(0.0, plan.sense * (plan.limit[k] - plan.start[k]));
    plan.alpha[k] =
        plan.room[k] * spread_factor(distribution, i) * damping_factor(distribution, i, plan.count);
    total_weight += plan.alpha[k];
  }
  // Shares: alpha_i = w_i / sum w; joints without a share stay where they are.
  for (int k = 0; k < plan.count; ++k) {
    if (total_weight > 0.0) plan.alpha[k] /= total_weight;
    plan.state[k] = plan.alpha[k] > 0.0 ? JointState::kFree : JointState::kIdle;
  }
  // Clamp and redistribute: the free joints share what the clamped ones could not take, in
  // proportion to alpha; clamp every joint that would pass its limit and repeat. Each pass only
  // raises the free joints' shares, so a clamped joint never comes free again.
  double placed = 0.0;  // magnitude taken by the clamped joints, rad (always < magnitude)
  plan.saturated = false;
  for (;;) {
    plan.free_share = 0.0;
    for (int k = 0; k < plan.count; ++k) {
      if (plan.state[k] == JointState::kFree) plan.free_share += plan.alpha[k];
    }
    if (plan.free_share <= 0.0) {
      plan.scale = 0.0;
      plan.saturated = magnitude > placed;
      return;
    }
    plan.scale = (magnitude - placed) / plan.free_share;
    bool clamped = false;
    for (int k = 0; k < plan.count; ++k) {
      if (plan.state[k] == JointState::kFree && plan.alpha[k] * plan.scale > plan.room[k]) {
        plan.state[k] = JointState::kAtLimit;
        placed += plan.room[k];
        clamped = true;
      }
    }
    if (!clamped) return;
  }
}

// The increment direction d lays out, and whether it starts from zero: T itself from the zero
// posture, or T minus the current total from q. An increment within the rounding of the current
// total counts as none, so re-applying the current total changes nothing.
double direction_increment(const SpineLayout& layout, const SpineBend& target,
                           const SpineDistribution& distribution,
                           const Eigen::Ref<const Eigen::VectorXd>& q, int d) {
  if (distribution.zero_interpolation) return target[d];
  const double current = direction_sum(layout, q, d, distribution.from, distribution.to);
  const double increment = target[d] - current;
  const double rounding =
      4.0 * (distribution.to - distribution.from + 2) * std::numeric_limits<double>::epsilon() *
      (direction_magnitude(layout, q, d, distribution.from, distribution.to) + std::abs(target[d]));
  return std::abs(increment) <= rounding ? 0.0 : increment;
}

}  // namespace

SpineDistribution spine_distribution(const std::string& name) {
  SpineDistribution distribution;
  if (name == "whole_spine") {
    distribution.from = 0;       // v1 L5-S1
    distribution.to = 16;        // v17 T1-T2
    distribution.initiator = 2;  // v3 L3-L4
  } else if (name == "lower_back") {
    distribution.from = 0;       // v1 L5-S1
    distribution.to = 5;         // v6 T12-L1
    distribution.initiator = 2;  // v3 L3-L4
  } else if (name == "upper_back") {
    distribution.from = 6;        // v7 T11-T12
    distribution.to = 16;         // v17 T1-T2
    distribution.initiator = 11;  // v12 T6-T7
  } else if (name == "neck_curl") {
    distribution.from = 14;       // v15 T3-T4
    distribution.to = 17;         // v18 C7-T1
    distribution.initiator = 17;  // v18, the lumped neck
    distribution.spread = 4.0;    // tapering 1, 3/4, 1/2, 1/4 down to v15
  } else {
    throw FieldError("distribution", "unknown distribution '" + name +
                                         "' (whole_spine, lower_back, upper_back, neck_curl)");
  }
  return distribution;
}

SpineLayout spine_layout(const Model& model) {
  const auto group = model.groups.find("spine_joints");
  if (group == model.groups.end()) {
    throw FieldError("groups.spine_joints", "missing: the figure has no spine");
  }
  const std::vector<std::string>& joints = group->second;
  if (joints.empty() || static_cast<int>(joints.size()) > kMaxSpineJoints) {
    throw FieldError("groups.spine_joints", "must list 1.." + std::to_string(kMaxSpineJoints) +
                                                " joints, has " + std::to_string(joints.size()));
  }
  SpineLayout layout;
  layout.dofs.resize(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string field = "groups.spine_joints[" + std::to_string(i) + "]";
    for (int d = 0; d < 3; ++d) {
      const std::string dof_name = joints[i] + kDofSuffixes[d];
      const std::optional<int> dof = model.find_dof(dof_name);
      if (!dof) throw FieldError(field, "joint '" + joints[i] + "' has no DOF '" + dof_name + "'");
      if (model.dof_kind[*dof] != DofKind::kRotation) {
        throw FieldError(field, "DOF '" + dof_name + "' is not a rotation");
      }
      layout.dofs[i][d] = *dof;
    }
  }
  return layout;
}

SpineBendResult distribute_spine_bend(const Model& model, const SpineLayout& layout,
                                      const SpineBend& target,
                                      const SpineDistribution& distribution,
                                      Eigen::Ref<Eigen::VectorXd> q) {
  // Validate everything before anything changes.
  check_target(target);
  check_distribution(layout, distribution);
  check_q_size(model, q.size());
  SpineBendResult result;
  DirectionPlan plan;
  for (int d = 0; d < 3; ++d) {
    // Zero interpolation: the joints outside the active range return to zero.
    if (distribution.zero_interpolation) {
      for (int i = 0; i < layout.njoints(); ++i) {
        if (i < distribution.from || i > distribution.to) q[layout.dofs[i][d]] = 0.0;
      }
    }
    // Lay out this direction's increment and write the active joints' new angles.
    const double increment = direction_increment(layout, target, distribution, q, d);
    if (distribution.zero_interpolation || increment != 0.0) {
      plan_direction(model, layout, distribution, d, increment, q, distribution.zero_interpolation,
                     plan);
      for (int k = 0; k < plan.count; ++k) {
        q[layout.dofs[distribution.from + k][d]] = plan.angle(k);
      }
      result.saturated = result.saturated || plan.saturated;
    }
    result.achieved[d] = direction_sum(layout, q, d, distribution.from, distribution.to);
  }
  return result;
}

SpineBend spine_bend_of(const SpineLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& q) {
  SpineBend bend;
  for (int d = 0; d < 3; ++d) bend[d] = direction_sum(layout, q, d, 0, layout.njoints() - 1);
  return bend;
}

SpineBend spine_bend_of(const SpineLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const SpineDistribution& distribution) {
  check_range(layout, distribution);
  SpineBend bend;
  for (int d = 0; d < 3; ++d) {
    bend[d] = direction_sum(layout, q, d, distribution.from, distribution.to);
  }
  return bend;
}

void spine_bend_basis(const Model& model, const SpineLayout& layout, const SpineBend& target,
                      const SpineDistribution& distribution,
                      const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> B) {
  check_target(target);
  check_distribution(layout, distribution);
  check_q_size(model, q.size());
  if (B.rows() != model.ndofs() || B.cols() != 3) {
    throw FieldError("B", "must be " + std::to_string(model.ndofs()) + " x 3, is " +
                              std::to_string(B.rows()) + " x " + std::to_string(B.cols()));
  }
  B.setZero();
  DirectionPlan plan;
  for (int d = 0; d < 3; ++d) {
    // The same plan distribute_spine_bend makes; each free joint moves alpha_i / free share.
    const double increment = direction_increment(layout, target, distribution, q, d);
    plan_direction(model, layout, distribution, d, increment, q, distribution.zero_interpolation,
                   plan);
    for (int k = 0; k < plan.count; ++k) {
      B(layout.dofs[distribution.from + k][d], d) = plan.slope(k);
    }
  }
}

Eigen::MatrixXd spine_bend_basis(const Model& model, const SpineLayout& layout,
                                 const SpineBend& target, const SpineDistribution& distribution) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.ndofs());
  Eigen::MatrixXd B(model.ndofs(), 3);
  spine_bend_basis(model, layout, target, distribution, zero, B);
  return B;
}

}  // namespace stance
