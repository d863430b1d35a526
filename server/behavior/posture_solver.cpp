#include "behavior/posture_solver.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "solver/residual.hpp"

namespace stance {
namespace {

Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }

// Flags, one per DOF, of the DOFs of the named joints.
std::vector<std::uint8_t> joint_mask(const Model& model,
                                     std::initializer_list<std::string> joints) {
  std::vector<std::uint8_t> mask(model.ndofs(), 0);
  for (const std::string& name : joints) {
    const int j = model.joint_id(name, "rig");
    for (int k = model.dof_begin[j]; k < model.dof_begin[j] + model.dof_count[j]; ++k) mask[k] = 1;
  }
  return mask;
}

Constraint make_constraint(ConstraintKind kind, int site, double weight, const char* name) {
  Constraint c;
  c.kind = kind;
  c.site = site;
  c.weight = weight;
  c.name = name;
  return c;
}

Constraint orientation_hold(int site, const Mat3& R, double weight, const char* name) {
  Constraint c = make_constraint(ConstraintKind::kOrientation, site, weight, name);
  c.target_rotation = R;
  return c;
}

}  // namespace

const char* foot_name(Foot foot) { return foot == Foot::kLeft ? "left" : "right"; }

BehaviorRig make_behavior_rig(const Model& model) {
  BehaviorRig rig;
  rig.ball = {model.site_id("left_ball", "rig"), model.site_id("right_ball", "rig")};
  rig.pelvis = model.site_id("pelvis_centre", "rig");
  rig.chest = model.site_id("chest", "rig");
  rig.head = model.site_id("eyes_midpoint", "rig");
  rig.leg_mask = {joint_mask(model, {"hip_left", "knee_left", "ankle_left"}),
                  joint_mask(model, {"hip_right", "knee_right", "ankle_right"})};
  rig.neck_mask = joint_mask(model, {"v18", "atlanto_axial", "atlanto_occipital"});
  rig.legs_mask = rig.leg_mask[0];
  for (int k = 0; k < model.ndofs(); ++k) rig.legs_mask[k] |= rig.leg_mask[1][k];
  // Legs and trunk up to the chest: the hips, knees, ankles and the joints between the pelvis and
  // the chest, so that keeping the balance neither nods the head nor swings an arm.
  rig.balance_mask = rig.legs_mask;
  for (int s = model.site_segment[rig.chest]; model.segment_joint[s] >= 0;
       s = model.joint_parent[model.segment_joint[s]]) {
    const int j = model.segment_joint[s];
    for (int k = model.dof_begin[j]; k < model.dof_begin[j] + model.dof_count[j]; ++k) {
      rig.balance_mask[k] = 1;
    }
  }
  rig.toe_dof = {model.dof_id("toes_left.extension", "rig"),
                 model.dof_id("toes_right.extension", "rig")};
  rig.spine = spine_layout(model);
  rig.rigidity.assign(static_cast<std::size_t>(model.ndofs()), 1.0);
  {
    const int thoracolumbar = std::min(17, rig.spine.njoints());  // v1..v17; v18 is the neck's
    for (int d = 0; d < 3; ++d) {
      double sum = 0.0;
      for (int i = 0; i < thoracolumbar; ++i) {
        const int k = rig.spine.dofs[i][d];
        sum += model.dof_upper[k] - model.dof_lower[k];
      }
      const double mean = sum / thoracolumbar;
      for (int i = 0; i < thoracolumbar; ++i) {
        const int k = rig.spine.dofs[i][d];
        const double range = model.dof_upper[k] - model.dof_lower[k];
        if (range > 0.0) rig.rigidity[k] = std::sqrt(mean / range);
      }
    }
  }
  {
    const Data rest(model);
    rig.ankle_from_ball =
        rest.p_WJ[model.joint_id("ankle_left", "rig")] - site_pose(model, rest, rig.ball[0]).p;
  }
  rig.contacts = foot_contacts(model);
  // Each foot's contact centroid in its ball frame, from the rest posture.
  const Data rest(model);
  for (Foot foot : {Foot::kLeft, Foot::kRight}) {
    const auto& sites = foot == Foot::kLeft ? rig.contacts.left : rig.contacts.right;
    const Pose X_ball = site_pose(model, rest, rig.ball[static_cast<int>(foot)]);
    Vec3 sum = Vec3::Zero();
    for (int s : sites) sum += site_pose(model, rest, s).p;
    rig.foot_centre[static_cast<int>(foot)] =
        X_ball.inverse() * (sum / static_cast<double>(std::max<std::size_t>(1, sites.size())));
    // The forefoot: the contacts at or in front of the ball's line, which carry a raised heel.
    Vec3 front = Vec3::Zero();
    int nfront = 0;
    for (int s : sites) {
      const Vec3 p_ball = X_ball.inverse() * site_pose(model, rest, s).p;
      if (p_ball.z() > -0.03) {
        front += p_ball;
        ++nfront;
      }
    }
    rig.forefoot_centre[static_cast<int>(foot)] = front / std::max(1, nfront);
  }
  return rig;
}

PostureWorkspace::PostureWorkspace(const Model& model)
    : rig(make_behavior_rig(model)), solver(model), first_try(model) {
  constraints.reserve(32);
  options.frozen.assign(model.ndofs(), 0);
}

Pose foot_goal_pose(const FootGoal& goal) {
  return Pose{rot_y(goal.heading) * rot_x(goal.heel_raise), goal.ball};
}

Behaviors behaviors_from_posture(const Model& model, const Data& data, const BehaviorRig& rig) {
  Behaviors b;
  b.dominant = data.root_site == rig.ball[1] ? Foot::kRight : Foot::kLeft;
  for (Foot foot : {Foot::kLeft, Foot::kRight}) {
    const Pose X = site_pose(model, data, rig.ball[static_cast<int>(foot)]);
    const Vec3 forward = X.R.col(2);
    FootGoal& g = b.feet[static_cast<int>(foot)];
    g.ball = X.p;
    g.heading = std::atan2(forward.x(), forward.z());
    // A foot pitched down further than a goal may hold (a leg stretched after a goal out of
    // reach) gives the largest raise, so that the behaviours stay valid.
    g.heel_raise = std::clamp(std::asin(std::clamp(-forward.y(), -1.0, 1.0)), 0.0, kMaxHeelRaise);
  }
  b.balance.point = Vec3(data.p_W_com.x(), 0.0, data.p_W_com.z());
  b.balance.height = data.p_W_com.y();
  b.pelvis_orientation = site_pose(model, data, rig.pelvis).R;
  b.torso_orientation = site_pose(model, data, rig.chest).R;
  b.head_orientation = site_pose(model, data, rig.head).R;
  b.distribution = spine_distribution("whole_spine");
  return b;
}

Vec3 balance_point(const Behaviors& behaviors, const BehaviorRig& rig) {
  const BalanceSettings& s = behaviors.balance;
  if (s.mode != BalanceMode::kFloat) return Vec3(s.point.x(), 0.0, s.point.z());
  // Between the feet goals: the centroid of each foot's contacts where its goal puts it.
  const Vec3 left = foot_goal_pose(behaviors.feet[0]) * rig.foot_centre[0];
  const Vec3 right = foot_goal_pose(behaviors.feet[1]) * rig.foot_centre[1];
  const Vec3 p = left + s.weight * (right - left);
  return Vec3(p.x(), 0.0, p.z());
}

namespace {

void validate_behaviors(const Behaviors& b) {
  for (int f = 0; f < 2; ++f) {
    const std::string field = std::string("feet.") + foot_name(static_cast<Foot>(f));
    if (!b.feet[f].ball.allFinite()) throw FieldError(field + ".position", "not finite");
    if (!std::isfinite(b.feet[f].heading)) throw FieldError(field + ".heading", "not finite");
    if (!std::isfinite(b.feet[f].heel_raise) || b.feet[f].heel_raise < 0.0 ||
        b.feet[f].heel_raise > kMaxHeelRaise) {
      throw FieldError(field + ".heel_raise", "must be between 0 and 1.2 rad");
    }
  }
  const BalanceSettings& s = b.balance;
  if (!s.point.allFinite()) throw FieldError("balance.point", "not finite");
  if (!std::isfinite(s.weight) || s.weight < 0.0 || s.weight > 1.0) {
    throw FieldError("balance.weight", "must be between 0 and 1");
  }
  if (!std::isfinite(s.height) || (s.hold_height && s.height <= 0.0)) {
    throw FieldError("balance.height", "must be a finite height above the floor");
  }
  if (!(s.tolerance > 0.0) || s.max_outer_iterations < 1) {
    throw FieldError("balance.tolerance", "must be > 0 with at least one iteration");
  }
  for (const Mat3* R : {&b.pelvis_orientation, &b.torso_orientation, &b.head_orientation}) {
    if (!R->allFinite() || !(R->transpose() * *R).isApprox(Mat3::Identity(), 1e-6)) {
      throw FieldError("orientation", "not a rotation");
    }
  }
}

// The behaviours' constraints for the current posture, in ws.constraints; the balance constraint
// (if any) is at `balance_index`.
void assemble(const Model& model, const Data& data, const Behaviors& b, PostureWorkspace& ws,
              const Vec3& target, int& balance_index) {
  const BehaviorRig& rig = ws.rig;
  const BehaviorWeights& w = b.weights;
  ws.constraints.clear();
  // The free foot: ball in place, sole flat (twist free) or fully oriented.
  const Foot free = other_foot(b.dominant);
  const FootGoal& goal = b.feet[static_cast<int>(free)];
  const int ball = rig.ball[static_cast<int>(free)];
  Constraint pos = make_constraint(ConstraintKind::kPosition, ball, w.foot, "free_foot");
  pos.target_position = goal.ball;
  ws.constraints.push_back(pos);
  if (goal.heading_free && goal.heel_raise == 0.0) {
    // Sole normal vertical, twist about it free.
    Constraint flat = make_constraint(ConstraintKind::kAxisAlign, ball, w.foot, "free_foot_sole");
    flat.site_axis = Vec3::UnitY();
    flat.target_axis = Vec3::UnitY();
    ws.constraints.push_back(flat);
  } else if (goal.heading_free) {
    // A raised heel with the heading free: R = Ry(any) Rx(heel_raise). Aligning the sole normal
    // with a tilted axis would leave the foot free to turn about that tilted axis, which rolls it
    // onto its edge; instead the ball's lateral axis is held level (a point `lever` to its side
    // at the ball's height) and its forward axis pitched down by the raise (a point `lever`
    // behind it, at the height the raise lifts it to), leaving only the turn about the vertical.
    const double lever = 0.2;  // m, as the angular residuals' length scale
    Constraint level =
        make_constraint(ConstraintKind::kPointOnPlane, ball, w.foot, "free_foot_sole");
    level.site_point = Vec3(lever, 0.0, 0.0);
    level.target_position = goal.ball;
    level.target_axis = Vec3::UnitY();
    ws.constraints.push_back(level);
    Constraint heel =
        make_constraint(ConstraintKind::kPointOnPlane, ball, w.foot, "free_foot_heel");
    heel.site_point = Vec3(0.0, 0.0, -lever);
    heel.target_position = goal.ball + Vec3(0.0, lever * std::sin(goal.heel_raise), 0.0);
    heel.target_axis = Vec3::UnitY();
    ws.constraints.push_back(heel);
  } else {
    ws.constraints.push_back(
        orientation_hold(ball, foot_goal_pose(goal).R, w.foot, "free_foot_sole"));
  }
  // Balance.
  balance_index = -1;
  if (b.balance.mode != BalanceMode::kOff) {
    balance_index = static_cast<int>(ws.constraints.size());
    // The exact method moves the COM with the legs and the trunk up to the chest; the paper's
    // method with the dominant leg's ankle, knee and hip only.
    Constraint bal;
    if (b.balance.method == BalanceMethod::kExact) {
      bal = make_constraint(
          b.balance.hold_height ? ConstraintKind::kComAtPoint : ConstraintKind::kComOverPoint, -1,
          w.balance, "balance");
      // A height goal is met by the legs: lowering the trunk instead would be a bow, not a squat.
      bal.dof_mask = b.balance.hold_height ? rig.legs_mask : rig.balance_mask;
    } else {
      // The paper's: the COM as a point fixed to the lower torso, moved by the dominant leg.
      bal = make_constraint(
          b.balance.hold_height ? ConstraintKind::kPosition : ConstraintKind::kPointOnLine,
          rig.pelvis, w.balance, "balance");
      bal.site_point = site_pose(model, data, rig.pelvis).inverse() * data.p_W_com;
      bal.target_axis = Vec3::UnitY();
      bal.dof_mask = rig.leg_mask[static_cast<int>(b.dominant)];
    }
    bal.target_position =
        Vec3(target.x(), b.balance.hold_height ? b.balance.height : 0.0, target.z());
    ws.constraints.push_back(std::move(bal));
  }
  // Orientation holds.
  if (b.pelvis_hold) {
    ws.constraints.push_back(orientation_hold(rig.pelvis, b.pelvis_orientation, w.hold, "pelvis"));
  }
  if (b.torso_hold) {
    ws.constraints.push_back(orientation_hold(rig.chest, b.torso_orientation, w.hold, "torso"));
  }
  if (b.head_hold) {
    Constraint head = orientation_hold(rig.head, b.head_orientation, w.hold, "head");
    head.dof_mask = rig.neck_mask;
    ws.constraints.push_back(std::move(head));
  }
}

// The paper's method gives the balance constraint the dominant leg's ankle, knee and hip; the
// caller's goals (a hand reach) move the rest of the body. Were they to move those joints too,
// a goal that pulls hard (an unreachable reach: its error is metres, the balance's millimetres)
// would drag the lower torso, and the COM point fixed to it, off the balance point round after
// round of the loop (18 cm for a 3 m reach, the loop never settling).
void reserve_dominant_leg_for_balance(const Model& model, const BehaviorRig& rig, Foot dominant,
                                      std::size_t first_goal, PostureWorkspace& ws) {
  const std::vector<std::uint8_t>& leg = rig.leg_mask[static_cast<int>(dominant)];
  for (std::size_t i = first_goal; i < ws.constraints.size(); ++i) {
    std::vector<std::uint8_t>& mask = ws.constraints[i].dof_mask;
    if (mask.empty()) mask.assign(static_cast<std::size_t>(model.ndofs()), 1);
    for (std::size_t d = 0; d < mask.size(); ++d) {
      if (leg[d] != 0) mask[d] = 0;
    }
  }
}

// The paper's loop that ran out of rounds (or time) without a fixed point has no balance to
// report in its last solve: that solve met the balance constraint for the point of the lower
// torso it held, while the COM had moved on. The constraint is judged again at the COM, so that
// the report, whether the solve is stuck and whether a restart is better all see the figure's
// real balance. (Judged by the held point, a first try that ended 187 mm off the balance point
// was kept over the restart from rest, which ends balanced: a step of the robustness walk,
// 2026-12-23, now ALoopWithoutAFixedPointIsJudgedByItsCentreOfMass.)
// A "converged" solve whose COM is off is at the loop's round cap: an iteration limit.
void judge_balance_at_com(const Model& model, const Data& data, const SolverOptions& options,
                          Constraint& balance, ConstraintReport& rep, SolveResult& solve) {
  balance.site_point = site_pose(model, data, balance.site).inverse() * data.p_W_com;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> r(residual_size(balance.kind));
  constraint_residual(model, data, balance, r);
  const double energy = balance.weight * r.squaredNorm();
  solve.energy += energy - rep.energy;
  rep.position_error = constraint_error(model, balance, r).position;
  rep.energy = energy;
  rep.satisfied = balance.weight == 0.0 || rep.position_error <= options.position_tolerance;
  if (!rep.satisfied && solve.status == SolveStatus::kConverged) {
    solve.status = SolveStatus::kIterationLimit;
  }
}

// Solves under the assembled behaviours and `goals` within `seconds`; the paper's method repeats
// with the COM recomputed until it stops moving, its rounds sharing the time (each gets what the
// ones before left; a loop the time cuts short with the COM still moving ends as a time limit).
// Fills ws.report's solve and balance_iterations; returns the seconds spent;
// `behaviour_constraints` is how many of the constraints are the behaviours'.
double solve_rounds(const Model& model, Data& data, const Behaviors& b,
                    std::span<const Constraint> goals, PostureWorkspace& ws,
                    std::size_t& behaviour_constraints, double seconds) {
  PostureReport& report = ws.report;
  const int rounds =
      b.balance.method == BalanceMethod::kFixedPoint && b.balance.mode != BalanceMode::kOff
          ? b.balance.max_outer_iterations
          : 1;
  report.balance_iterations = 0;
  double spent = 0.0;
  int balance_index = -1;
  bool settled = rounds == 1;
  for (int round = 0; round < rounds; ++round) {
    assemble(model, data, b, ws, report.balance_point, balance_index);
    behaviour_constraints = ws.constraints.size();
    ws.constraints.insert(ws.constraints.end(), goals.begin(), goals.end());
    if (rounds > 1) {
      reserve_dominant_leg_for_balance(model, ws.rig, b.dominant, behaviour_constraints, ws);
    }
    ws.options.max_seconds = seconds - spent;
    solve(model, data, ws.constraints, ws.options, ws.solver, report.solve);
    spent += report.solve.seconds;
    ++report.balance_iterations;
    center_of_mass(model, data);
    // A fixed point: the COM the round held (a point of the lower torso) is where the COM now
    // is. Were the test the COM's move since the last round instead, a round whose solve ends
    // short of its minimum (a goal still pulling the trunk one way as the legs carry the lower
    // torso the other) could stop with the COM still 4 mm off the balance point.
    if (rounds > 1) {
      const Constraint& bal = ws.constraints[static_cast<std::size_t>(balance_index)];
      const Vec3 held = site_pose(model, data, bal.site) * bal.site_point;
      if ((data.p_W_com - held).norm() < b.balance.tolerance) {
        settled = true;
        break;
      }
    }
    if (round + 1 < rounds && spent >= seconds) {
      report.solve.status = SolveStatus::kTimeLimit;
      break;
    }
  }
  if (!settled) {
    judge_balance_at_com(
        model, data, ws.options, ws.constraints[static_cast<std::size_t>(balance_index)],
        report.solve.constraints[static_cast<std::size_t>(balance_index)], report.solve);
  }
  return spent;
}

// A restart is kept when it at least halves the energy: two minima of about the same energy (an
// unreachable goal met either way) are not worth a jump of the figure. The energy compared is
// that of the feet and the balance when the first try left one of them unmet, and the whole
// energy otherwise: standing on both feet, balanced, comes before a hold. (Compared by the whole
// energy, a restart that met the feet and balance of a deep squat on raised heels was thrown
// away, as its holds were as far from their goals as the first try's, which had the free foot
// 1.15 mm off, pushed into the floor, on the ankles' limits; found by the long robustness run.)
constexpr double kRestartGain = 0.5;

// The energy of the feet and balance constraints, the first `holds_begin` of the behaviours'.
double stance_energy(const SolveResult& solve, std::size_t holds_begin) {
  double e = 0.0;
  for (std::size_t i = 0; i < holds_begin && i < solve.constraints.size(); ++i) {
    e += solve.constraints[i].energy;
  }
  return e;
}

// Whether the first `end` constraints of the solve are met.
bool all_met(const SolveResult& solve, std::size_t end) {
  for (std::size_t i = 0; i < end && i < solve.constraints.size(); ++i) {
    if (!solve.constraints[i].satisfied) return false;
  }
  return true;
}

// Whether the restart's solve `next` is better than the first try's `first` (see kRestartGain).
bool restart_is_better(const SolveResult& first, const SolveResult& next, std::size_t holds_begin) {
  if (!all_met(first, holds_begin)) {
    return stance_energy(next, holds_begin) < kRestartGain * stance_energy(first, holds_begin);
  }
  return all_met(next, holds_begin) && next.energy < kRestartGain * first.energy;
}

// How many restarts a stuck solve gets, and the share of the time cap that must be left for one.
constexpr int kRestarts = 2;
constexpr double kRestartTimeShare = 0.25;

// Where restart `attempt` starts (the DOFs the solve holds keep their values): first the rest
// posture; then a posture drawn uniformly within the joint limits from a fixed seed, the same at
// every call, so that results stay reproducible (a playback replays bit for bit). Rest shares
// the straight knees that some stuck postures are stuck on (bending a straight knee does not
// lower the hip, to first order); from a posture drawn within the limits most such solves reach
// their goals (measured on one: 95 of 100 draws balanced, the restart from rest did not).
void restart_posture(const Model& model, const std::vector<std::uint8_t>& frozen, int attempt,
                     Eigen::VectorXd& q) {
  if (attempt == 0) {
    for (int i = 0; i < model.ndofs(); ++i) {
      if (frozen[i] == 0) q[i] = model.dof_rest[i];
    }
    return;
  }
  std::mt19937_64 draw(0x5eed5eedULL);
  for (int i = 0; i < model.ndofs(); ++i) {
    const double u = std::uniform_real_distribution<double>(0.0, 1.0)(draw);
    if (frozen[i] == 0) q[i] = model.dof_lower[i] + u * (model.dof_upper[i] - model.dof_lower[i]);
  }
}

// Whether the solve starts at rest in every DOF it may move: then the restart from rest would
// only repeat the first try (the solve is deterministic), and is skipped.
bool at_rest(const Model& model, const std::vector<std::uint8_t>& frozen,
             const Eigen::VectorXd& q) {
  for (int i = 0; i < model.ndofs(); ++i) {
    if (frozen[i] == 0 && q[i] != model.dof_rest[i]) return false;
  }
  return true;
}

// A solve worth restarting: it ended in a minimum, or used all its iterations, with one of the
// behaviours' constraints unmet. (One the clock cut short has no time left for a restart.)
bool stuck(const SolveResult& solve, std::size_t behaviour_constraints) {
  if (solve.status == SolveStatus::kConverged || solve.status == SolveStatus::kTimeLimit) {
    return false;
  }
  return !all_met(solve, behaviour_constraints);
}

}  // namespace

const PostureReport& solve_posture(const Model& model, Data& data, const Behaviors& b,
                                   std::span<const Constraint> goals, const SolverOptions& options,
                                   PostureWorkspace& ws) {
  validate_behaviors(b);
  validate_problem(model, goals, options);
  PostureReport& report = ws.report;
  const BehaviorRig& rig = ws.rig;

  // The dominant foot roots the figure where its goal puts it.
  const int root = rig.ball[static_cast<int>(b.dominant)];
  if (data.root_site != root) reroot(model, data, root);
  data.X_W_root = foot_goal_pose(b.feet[static_cast<int>(b.dominant)]);

  // The torso bend sets the vertebral DOFs it spreads over, which the solve then holds.
  ws.options.method = options.method;
  ws.options.max_iterations = options.max_iterations;
  ws.options.max_seconds = options.max_seconds;
  ws.options.position_tolerance = options.position_tolerance;
  ws.options.angle_tolerance = options.angle_tolerance;
  ws.options.posture_weight = options.posture_weight;
  ws.options.rigidity = options.rigidity.empty() ? rig.rigidity : options.rigidity;
  ws.options.initial_damping = options.initial_damping;
  ws.options.min_relative_decrease = options.min_relative_decrease;
  if (options.frozen.empty()) {
    std::fill(ws.options.frozen.begin(), ws.options.frozen.end(), 0);
  } else {
    ws.options.frozen = options.frozen;
  }
  // A raised heel keeps the toes flat on the floor: the toe joint extends by the heel's angle.
  for (int f = 0; f < 2; ++f) {
    const int toe = rig.toe_dof[f];
    data.q[toe] = std::clamp(b.feet[f].heel_raise, model.dof_lower[toe], model.dof_upper[toe]);
    ws.options.frozen[toe] = 1;
  }
  report.bend = SpineBendResult{};
  if (b.bend_active) {
    report.bend = distribute_spine_bend(model, rig.spine, b.bend, b.distribution, data.q);
    for (int i = b.distribution.from; i <= b.distribution.to; ++i) {
      for (int dof : rig.spine.dofs[i]) ws.options.frozen[dof] = 1;
    }
  }
  forward_kinematics(model, data);
  center_of_mass(model, data);

  report.balance_point = balance_point(b, rig);
  report.restarted = report.restart_kept = false;
  std::size_t behaviour_constraints = 0;
  const bool started_at_rest = at_rest(model, ws.options.frozen, data.q);
  // The holds are the last of the behaviours' constraints; the feet and balance come first.
  const std::size_t holds =
      (b.pelvis_hold ? 1u : 0u) + (b.torso_hold ? 1u : 0u) + (b.head_hold ? 1u : 0u);
  const double spent =
      solve_rounds(model, data, b, goals, ws, behaviour_constraints, options.max_seconds);
  double left = options.max_seconds - spent;
  const std::size_t holds_begin = behaviour_constraints - holds;
  if (stuck(report.solve, behaviour_constraints) &&
      left > kRestartTimeShare * options.max_seconds) {
    ws.first_try = data;
    ws.first_report = report;
    bool kept = false;
    for (int attempt = started_at_rest ? 1 : 0;
         attempt < kRestarts && !kept && left > kRestartTimeShare * options.max_seconds;
         ++attempt) {
      restart_posture(model, ws.options.frozen, attempt, data.q);
      forward_kinematics(model, data);
      center_of_mass(model, data);
      left -= solve_rounds(model, data, b, goals, ws, behaviour_constraints, left);
      kept = restart_is_better(ws.first_report.solve, report.solve, holds_begin);
      if (!kept) {
        data = ws.first_try;
        report = ws.first_report;
      }
    }
    report.restarted = true;
    report.restart_kept = kept;
  }
  ws.options.max_seconds = options.max_seconds;
  // The time of the whole solve (every round, every restart), which the cap bounds.
  report.solve.seconds = options.max_seconds - left;
  report.com = data.p_W_com;
  report.balance_error = b.balance.mode == BalanceMode::kOff
                             ? 0.0
                             : Eigen::Vector2d(report.com.x() - report.balance_point.x(),
                                               report.com.z() - report.balance_point.z())
                                   .norm();
  compute_support(model, data, rig.contacts, report.support);
  return report;
}

}  // namespace stance
