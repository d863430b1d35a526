#pragma once
/// Solving a posture under the passive behaviours: the dominant foot roots the figure where its
/// goal says, the other foot is held at its ball with the sole flat, the centre of mass is kept
/// over the balance point (exact COM Jacobian, or the paper's fixed-point loop), the pelvis, torso
/// and head hold their orientations, and the torso bend is spread over the vertebrae — all solved
/// together with the caller's own goals (a hand reach, a dragged site).

#include <span>
#include <vector>

#include "behavior/behaviors.hpp"
#include "behavior/spine.hpp"
#include "behavior/support_polygon.hpp"
#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "solver/solver.hpp"

namespace stance {

/// The sites and DOF sets of the default figure that the behaviours use, looked up once.
struct BehaviorRig {
  std::array<int, 2> ball{};                          ///< [Foot] `<side>_ball` site
  int pelvis = -1;                                    ///< `pelvis_centre` site
  int chest = -1;                                     ///< `chest` site
  int head = -1;                                      ///< `eyes_midpoint` site
  std::array<std::vector<std::uint8_t>, 2> leg_mask;  ///< [Foot] hip, knee, ankle DOFs of that leg
  std::vector<std::uint8_t> legs_mask;                ///< hips, knees and ankles of both legs
  std::vector<std::uint8_t> neck_mask;                ///< v18 and the two head joints
  std::vector<std::uint8_t> balance_mask;  ///< legs and the joints from the pelvis to the chest
  std::array<Vec3, 2> foot_centre{};      ///< [Foot] centroid of the foot's contacts, ball frame, m
  std::array<Vec3, 2> forefoot_centre{};  ///< [Foot] centroid of ball and toe contacts, ball frame
  std::array<int, 2> toe_dof{};           ///< [Foot] toe extension DOF
  Vec3 ankle_from_ball = Vec3::Zero();    ///< left ankle centre seen from the left ball, rest, m
  SpineLayout spine;                      ///< the vertebral DOFs
  /// Per-DOF rigidity of the posture solve (SolverOptions::rigidity) when the caller gives none:
  /// each thoracolumbar vertebral DOF (v1..v17) is stiffer the smaller its range, rho^2 = the
  /// mean range of its direction over those joints / its own. The least-change step then spreads
  /// a turn of the trunk over the vertebrae in proportion to their ranges (minimising
  /// sum rho_v^2 dq_v^2 for a given sum of dq_v gives dq_v ~ range_v), as Monheit's whole-spine
  /// bend does (a twist goes to the thoracic joints, a forward bend to the lumbar ones), instead
  /// of the same angle at every joint; and the spine as a whole is as compliant as with every
  /// rho = 1 (that bend costs the same), so reaching leans on the trunk as much as before.
  /// 1 for every other DOF.
  std::vector<double> rigidity;
  FootContacts contacts;  ///< sole contact sites
};

/// Looks up the rig in `model`; throws FieldError naming a missing site, joint or group.
BehaviorRig make_behavior_rig(const Model& model);

/// What a posture solve did.
struct PostureReport {
  SolveResult solve;                  ///< the (last) IK solve; `seconds`: the whole solve's
  int balance_iterations = 0;         ///< solves of the balance loop (1 for the exact method)
  bool restarted = false;             ///< the solve was stuck and tried again (rest, then a draw)
  bool restart_kept = false;          ///< and the posture is the restart's
  Vec3 com = Vec3::Zero();            ///< centre of mass, world, m
  Vec3 balance_point = Vec3::Zero();  ///< where the COM should be above (on the floor), m
  double balance_error = 0.0;         ///< horizontal distance of the COM from the balance point, m
  SupportReport support;              ///< support polygon, COM projection and margin
  SpineBendResult bend;               ///< what the torso bend achieved (when one is active)
};

/// Buffers of posture solves for one model, grown once; no allocation in steady state.
struct PostureWorkspace {
  explicit PostureWorkspace(const Model& model);
  BehaviorRig rig;                      ///< lookups
  SolverWorkspace solver;               ///< IK buffers
  SolverOptions options;                ///< the caller's options plus the frozen spine
  std::vector<Constraint> constraints;  ///< behaviours' constraints, then the caller's goals
  PostureReport report;                 ///< the last report
  Data first_try;                       ///< the posture before the restarts
  PostureReport first_report;           ///< and its report
};

/// The behaviours that hold the current posture as it is: dominant foot as rooted (or left),
/// both feet goals where the feet are (a foot's pitch read as its heel raise, clamped to
/// 0 ... kMaxHeelRaise; a roll is not held), balance fixed at the current COM projection, pelvis
/// hold on at the current pelvis orientation, other holds off with their current orientations.
Behaviors behaviors_from_posture(const Model& model, const Data& data, const BehaviorRig& rig);

/// World pose the goal asks of a foot's ball site: R = Ry(heading) Rx(heel_raise), at goal.ball.
Pose foot_goal_pose(const FootGoal& goal);

/// The balance point the behaviours ask for (fixed point, or between the feet goals), on the
/// floor.
Vec3 balance_point(const Behaviors& behaviors, const BehaviorRig& rig);

/// Solves the posture: roots the figure at the dominant foot's goal, distributes the torso bend,
/// then minimises the behaviours' constraints together with `goals` (the caller's own, appended
/// after the behaviours' in report.solve.constraints). A solve that ends in a minimum or at the
/// iteration cap with a behaviour unmet (the feet, the balance, a hold) is tried again, within
/// what is left of the time cap: from the rest posture, then (if that did not help) from one
/// fixed posture drawn within the joint limits; a restart is kept when it halves the energy of
/// the feet and balance constraints if the first try left one of those unmet (standing comes
/// before a hold), and the whole energy, with the feet and balance met, otherwise.
/// After extreme goals the figure can be caught in a contorted minimum (a knee locked straight,
/// a foot off its goal) that a solve from elsewhere does not reach. With the paper's balance
/// loop, a loop that ends without a fixed point (at its round cap, or cut short by the time cap)
/// has its balance constraint judged where the COM is, not at the point of the lower torso its
/// last round held: in the report, for a restart and for the status, which is
/// kIterationLimit when that round converged with the COM still off the balance point.
/// Throws FieldError for malformed goals or options before anything changes.
const PostureReport& solve_posture(const Model& model, Data& data, const Behaviors& behaviors,
                                   std::span<const Constraint> goals, const SolverOptions& options,
                                   PostureWorkspace& ws);

}  // namespace stance
