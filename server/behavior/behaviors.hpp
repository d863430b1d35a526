#pragma once
/// The passive behaviours of Phillips & Badler (1991) §4 as plain data: which foot is dominant and
/// where both feet should be, how balance is kept, which orientations are held, and the torso bend.
/// posture_solver.hpp turns them into constraints and solves; manipulations.hpp changes them.

#include <array>
#include <cstdint>

#include "behavior/spine.hpp"
#include "kinematics/pose.hpp"

namespace stance {

enum class Foot : std::uint8_t { kLeft = 0, kRight = 1 };

/// "left" or "right".
const char* foot_name(Foot foot);
inline Foot other_foot(Foot foot) { return foot == Foot::kLeft ? Foot::kRight : Foot::kLeft; }

/// Largest heel raise a foot goal may hold, rad.
inline constexpr double kMaxHeelRaise = 1.2;

/// Where a foot should be: its ball on the floor, its heading and how far its heel is raised.
struct FootGoal {
  Vec3 ball = Vec3::Zero();  ///< world position of the ball of the foot (the `<side>_ball` site), m
  double heading = 0.0;      ///< rotation about +Y from facing +Z, rad
  bool heading_free =
      true;                 ///< true: the sole is held flat but free to twist (the paper's default)
  double heel_raise = 0.0;  ///< rotation about the ball's lateral axis, heel up, rad
                            ///< (0 ... kMaxHeelRaise)
};

/// How the centre of mass is kept over the support (paper §4, "The Center of Mass and Balance").
enum class BalanceMode : std::uint8_t {
  kOff,    ///< no balance constraint
  kFixed,  ///< the COM stays above `point`
  kFloat,  ///< the COM stays above a point between the feet set by `weight`
};

/// How the balance constraint is solved.
enum class BalanceMethod : std::uint8_t {
  kExact,       ///< the COM itself is the end effector, with its analytic Jacobian over all DOFs
  kFixedPoint,  ///< the paper's: the COM is a point fixed to the lower torso during a solve, moved
                ///< by the dominant leg only; recompute and solve again until it stops moving
};

struct BalanceSettings {
  BalanceMode mode = BalanceMode::kFixed;        ///< off, fixed or floating balance point
  BalanceMethod method = BalanceMethod::kExact;  ///< exact COM Jacobian or the paper's loop
  Vec3 point = Vec3::Zero();     ///< kFixed: the balance point on the floor (y ignored), m
  double weight = 0.5;           ///< kFloat: 0 = all weight on the left foot ... 1 = on the right
  bool hold_height = false;      ///< also hold the COM at `height` (squatting, rising)
  double height = 0.0;           ///< COM height goal when hold_height, m
  double tolerance = 1e-4;       ///< kFixedPoint: accept when the COM is this close to the
                                 ///< point of the lower torso the round held (a fixed point), m
  int max_outer_iterations = 8;  ///< kFixedPoint: cap on solve-recompute rounds
};

/// Relative importance of the behaviours' constraints (weights w_c of the energy). The feet and
/// balance dominate, so that a goal the figure cannot reach gives way before they do.
struct BehaviorWeights {
  double foot = 1000.0;    ///< free foot position and sole orientation
  double balance = 300.0;  ///< centre of mass over the balance point
  double hold = 1.0;       ///< pelvis, torso and head orientation holds
};

/// Everything the passive behaviours hold. Orientations are world rotations of the sites
/// `pelvis_centre`, `chest` and `eyes_midpoint`.
struct Behaviors {
  Foot dominant = Foot::kLeft;   ///< roots the hierarchy at its ball
  std::array<FootGoal, 2> feet;  ///< [Foot] goals of both feet; the dominant one places the root
  BalanceSettings balance;       ///< how balance is kept
  bool pelvis_hold = true;       ///< hold the pelvis orientation
  Mat3 pelvis_orientation = Mat3::Identity();
  bool torso_hold = false;  ///< hold the chest orientation (a tilted pelvis bends the spine)
  Mat3 torso_orientation = Mat3::Identity();
  bool head_hold = false;  ///< hold the head orientation, with the neck joints
  Mat3 head_orientation = Mat3::Identity();
  bool bend_active = false;        ///< the torso is bent by `bend` (the spine DOFs are set, held)
  SpineBend bend;                  ///< total bend of the spine, rad
  SpineDistribution distribution;  ///< how the bend is spread over the vertebrae
  BehaviorWeights weights;         ///< constraint weights
};

}  // namespace stance
