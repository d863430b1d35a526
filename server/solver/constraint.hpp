#pragma once
/// Constraint: one weighted goal of the IK problem, as plain data. Its residual r_c(q) and
/// Jacobian are computed by residual.hpp; the solver minimises E(q) = sum_c w_c |r_c(q)|^2.
///
/// Every residual is in metres, so weights compare like with like: orientation-type residuals
/// are scaled by `length_scale` (Zhao & Badler's characteristic length), making an angular error
/// of theta cost about (length_scale * theta)^2.

#include <cstdint>
#include <string>
#include <vector>

#include "kinematics/pose.hpp"

namespace stance {

/// The kinds of goal a constraint expresses; each has a fixed residual size.
enum class ConstraintKind : std::uint8_t {
  kPosition,      ///< site origin at `target_position` (3 rows)
  kOrientation,   ///< site frame at `target_rotation` (3 rows)
  kPose,          ///< both of the above (6 rows)
  kAxisAlign,     ///< site axis `site_axis` along world `target_axis`, twist free (3 rows)
  kAim,           ///< site axis `site_axis` points at `target_position` (3 rows)
  kPointOnPlane,  ///< site origin on the plane through `target_position`, normal `target_axis` (1)
  kPointOnLine,  ///< site origin on the line through `target_position`, direction `target_axis` (2)
  kComOverPoint,  ///< centre of mass vertically above `target_position` (x, z: 2 rows)
  kComAtPoint,    ///< centre of mass at `target_position` (3 rows)
  kDofValue,      ///< DOF `dof` at `dof_target` (1 row)
};

/// Residual rows of a constraint kind.
constexpr int residual_size(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::kPosition:
      return 3;
    case ConstraintKind::kOrientation:
      return 3;
    case ConstraintKind::kPose:
      return 6;
    case ConstraintKind::kAxisAlign:
      return 3;
    case ConstraintKind::kAim:
      return 3;
    case ConstraintKind::kPointOnPlane:
      return 1;
    case ConstraintKind::kPointOnLine:
      return 2;
    case ConstraintKind::kComOverPoint:
      return 2;
    case ConstraintKind::kComAtPoint:
      return 3;
    case ConstraintKind::kDofValue:
      return 1;
  }
  return 0;
}

/// Whether a kind's error is an angle (reported in rad) rather than a distance (m).
constexpr bool is_angular(ConstraintKind kind) {
  return kind == ConstraintKind::kOrientation || kind == ConstraintKind::kAxisAlign ||
         kind == ConstraintKind::kAim;
}

/// One goal. Fields a kind does not use are ignored.
struct Constraint {
  ConstraintKind kind = ConstraintKind::kPosition;  ///< what the goal is
  int site = -1;                            ///< end-effector site id (all but COM and DOF kinds)
  Vec3 site_point = Vec3::Zero();           ///< end-effector point in the site frame, m
  Vec3 target_position = Vec3::Zero();      ///< goal point in world, m
  Mat3 target_rotation = Mat3::Identity();  ///< goal frame R_W_goal (kOrientation, kPose)
  Vec3 site_axis = Vec3::UnitY();           ///< unit axis in the site frame (kAxisAlign, kAim)
  Vec3 target_axis = Vec3::UnitY();         ///< unit world axis: direction, plane normal, line dir
  int dof = -1;                             ///< DOF id (kDofValue)
  double dof_target = 0.0;                  ///< goal DOF value, rad or m (kDofValue)
  double weight = 1.0;                      ///< w_c >= 0; 0 disables the constraint
  double length_scale = 0.2;                ///< m per rad for the angular part of the residual
  /// DOFs the constraint may move, one flag per DOF (1 = may move). Empty: every DOF between the
  /// root and the end effector (for the COM: all DOFs). The paper's balance constraint, for
  /// instance, moves only the dominant leg.
  std::vector<std::uint8_t> dof_mask;
  std::string name;  ///< label for reports ("left_foot", "balance"...)
};

}  // namespace stance
