#pragma once
/// The Monheit & Badler spine (DOMAIN.md §1.3): a total bend of the torso, three angles, spread
/// over the vertebral joints by range-of-motion weights shaped by an initiator, a spread and a
/// resistor, with clamp-and-redistribute at the joint limits. Free functions over an immutable
/// Model and a posture vector q; the SpineLayout is built once per Model and shared by every
/// posture.
///
/// Conventions: the spine joints are the model's `spine_joints` group in order, index 0 = v1
/// (L5-S1) … 17 = v18 (C7-T1); each has the DOFs `<joint>.flexion`, `<joint>.lateral_bend` and
/// `<joint>.axial_rotation`, in radians, whose positive senses are the figure's: forward flexion,
/// bending to the figure's left, turning to the left. A direction index d is 0 = flexion,
/// 1 = lateral bend, 2 = axial rotation throughout.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kinematics/model.hpp"

namespace stance {

/// Most spine joints a layout may have (the human figure has 18). Fixed so that a distribution
/// works in stack arrays and never allocates.
inline constexpr int kMaxSpineJoints = 64;

/// The three directions of a spine bend, radians: total flexion (+ forward), lateral bend (+ to the
/// figure's left), axial rotation (+ turning left), each the sum over the vertebral joints.
struct SpineBend {
  double forward = 0.0;  ///< total flexion, rad (+ forward, - extension)
  double lateral = 0.0;  ///< total lateral bend, rad (+ to the figure's left)
  double axial = 0.0;    ///< total axial rotation, rad (+ turning left)

  /// Direction d (0 forward, 1 lateral, 2 axial), rad.
  double operator[](int d) const { return d == 0 ? forward : d == 1 ? lateral : axial; }
  double& operator[](int d) { return d == 0 ? forward : d == 1 ? lateral : axial; }
};

/// How a total bend is spread over the spine (DOMAIN.md §1.3). For joint i of the active range
/// `from..to` and a bend of sign s in direction d, the weight is
///   w_i = room_i · spread_i · damping_i, with
///   room_i    = how far the joint can still turn in the sense s (upper limit or |lower| from 0),
///   spread_i  = max(0, 1 - |i - initiator| / spread), or 1 for every joint when spread = 0,
///   damping_i = 1 - resistance · max(0, 1 - |i - resistor| / D_r), D_r = spread, or the number of
///               active joints when spread = 0; 1 for every joint when resistor = -1,
/// and joint i takes the share w_i / Σ w of the bend.
struct SpineDistribution {
  int from = 0;             ///< first active joint, index into the spine (0 = v1 L5-S1)
  int to = 16;              ///< last active joint, inclusive (16 = v17 T1-T2; 17 = v18 C7-T1)
  int initiator = 2;        ///< joint where the motion begins, in from..to (2 = v3 L3-L4)
  int resistor = -1;        ///< joint that resists the motion, any spine index, or -1 for none
  double resistance = 0.0;  ///< in [0, 1]: the resistor keeps (1 - resistance) of its share
  /// Fall-off distance from the initiator, in joints (>= 0): joints `spread` or more away do not
  /// move. 0 means no fall-off: every active joint moves the same fraction of its range.
  double spread = 0.0;
  /// true: the bend is laid out from the zero posture (joints outside from..to are set to 0);
  /// false: only the increment from the current total is laid out, with the limits taken relative
  /// to the current angles (joints outside from..to keep their values).
  bool zero_interpolation = true;
};

/// The named distributions ("flavours" of the paper's §4 "The Spine and Torso"):
///  - "whole_spine": v1..v17 (L5-S1..T1-T2), initiator v3 (L3-L4), no fall-off — each joint moves
///    the same fraction of its range, so no joint saturates before the others.
///  - "lower_back": v1..v6 (the lumbar joints and T12-L1), initiator v3 (L3-L4), no fall-off.
///  - "upper_back": v7..v17 (the thoracic joints T12-T11..T1-T2), initiator v12 (T6-T7), no
///    fall-off.
///  - "neck_curl": v15..v18 (T4-T3..C7-T1), initiator v18 (the lumped neck), spread 4, so the curl
///    starts in the neck and tapers linearly into the upper back (weights 1, 3/4, 1/2, 1/4 of the
///    ranges of v18, v17, v16, v15).
/// Throws FieldError("distribution", "unknown distribution 'x' (whole_spine, lower_back,
/// upper_back, neck_curl)") for any other name.
SpineDistribution spine_distribution(const std::string& name);

/// The spine's place in a Model: the DOF ids of each vertebral joint's three directions.
struct SpineLayout {
  std::vector<std::array<int, 3>> dofs;  ///< [njoints][direction] DOF id (0 flex, 1 lat, 2 axial)

  /// Number of vertebral joints (18 on the human figure).
  int njoints() const { return static_cast<int>(dofs.size()); }
};

/// Builds the layout from `model.groups["spine_joints"]`. Throws FieldError with field
/// `groups.spine_joints` when the group is missing, empty or longer than kMaxSpineJoints, and
/// `groups.spine_joints[i]` when joint i lacks one of the three DOFs or one is not a rotation.
SpineLayout spine_layout(const Model& model);

/// What distribute_spine_bend reached.
struct SpineBendResult {
  /// The total bend over the active joints from..to after the call, rad. It equals the target in
  /// each direction that did not saturate (to rounding).
  SpineBend achieved;
  /// True when a direction could not be reached: every joint that takes part in it is at its
  /// limit (or none can move), and `achieved` says how far it got.
  bool saturated = false;
};

/// Distributes `target` (rad) over the active spine joints and writes the vertebral DOFs of q
/// (size model.ndofs(); no other DOF is touched). Each direction is laid out independently: shares
/// alpha_i = w_i / Σ w (see SpineDistribution), theta_i = alpha_i · T; a joint that would pass its
/// limit is set at the limit and the remainder is handed to the others in proportion to alpha,
/// repeating until the bend is placed or every joint is at its limit (then `saturated`). The
/// weights use the limits in the sense of the bend: upper if positive, |lower| if negative.
/// With zero_interpolation false, T minus the current total is laid out from the current angles
/// (a call whose target is already the current total changes nothing).
/// Throws FieldError before changing anything, naming the field: `target.forward` /
/// `target.lateral` / `target.axial` (not finite), `distribution.from` (out of range or > to),
/// `distribution.to`, `distribution.initiator` (outside from..to), `distribution.resistor`
/// (neither -1 nor a spine index), `distribution.resistance` (outside [0, 1]),
/// `distribution.spread` (negative or not finite), `q` (wrong size). Allocates nothing.
SpineBendResult distribute_spine_bend(const Model& model, const SpineLayout& layout,
                                      const SpineBend& target,
                                      const SpineDistribution& distribution,
                                      Eigen::Ref<Eigen::VectorXd> q);

/// The current total bend of q, rad: per direction the sum over all the spine joints.
SpineBend spine_bend_of(const SpineLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& q);

/// The current total bend of q over the active joints distribution.from..to only, rad. Throws
/// FieldError (`distribution.from` / `distribution.to`) for a range outside the spine.
SpineBend spine_bend_of(const SpineLayout& layout, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const SpineDistribution& distribution);

/// The linear map of the distribution at `target`, so that IK can treat the spine as one 3-DOF
/// joint: B (ndofs x 3) with dq = B dT, the derivative of distribute_spine_bend(target) started
/// from q. Column d holds, for each active joint that is not at its limit at `target`, its share
/// alpha_i^d / Σ_free alpha^d; rows of other DOFs and of joints at their limits are 0, and a
/// saturated direction's column is 0. The shares use the weights of the sense of the bend: the sign
/// of target[d] (of the increment target[d] - current total with zero_interpolation false), a
/// positive one when it is zero. Writes B (resized by the caller to ndofs x 3, all of it written);
/// allocates nothing. Throws FieldError as distribute_spine_bend does, and `B` for a wrong size.
void spine_bend_basis(const Model& model, const SpineLayout& layout, const SpineBend& target,
                      const SpineDistribution& distribution,
                      const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> B);

/// As above, started from the zero posture (so zero_interpolation makes no difference), returned
/// as a new ndofs x 3 matrix.
Eigen::MatrixXd spine_bend_basis(const Model& model, const SpineLayout& layout,
                                 const SpineBend& target, const SpineDistribution& distribution);

}  // namespace stance
