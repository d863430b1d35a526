#include "timeline/macros.hpp"

#include <cmath>
#include <string>

#include "common/check.hpp"

namespace stance {
namespace {

void check_timing(double start, double duration) {
  if (!std::isfinite(start) || start < 0.0) throw FieldError("start", "must be a time >= 0 s");
  if (!std::isfinite(duration) || !(duration > 0.0) || start + duration > 3600.0) {
    throw FieldError("duration", "must be > 0 s and end within one hour");
  }
}

void check_options(const MacroOptions& o) {
  if (!std::isfinite(o.clearance) || !(o.clearance > 0.0) || o.clearance > 0.3) {
    throw FieldError("clearance", "must be > 0 and <= 0.3 m");
  }
  if (!std::isfinite(o.max_turn_step) || !(o.max_turn_step > 0.0) ||
      o.max_turn_step > M_PI / 2 + 1e-12) {
    throw FieldError("max_turn_step", "must be > 0 and <= pi/2 rad");
  }
}

Profile ease() { return Profile{ProfileKind::kEaseInOut, 0.3}; }

// Centre of a foot's sole where its goal puts it, on the floor.
Vec3 sole_centre(const FootGoal& goal, const BehaviorRig& rig, Foot foot) {
  const Vec3 p = foot_goal_pose(goal) * rig.foot_centre[static_cast<int>(foot)];
  return Vec3(p.x(), 0.0, p.z());
}

Action com_action(const Vec3& point, double start, double end, std::string label) {
  Action a;
  a.kind = ActionKind::kMoveCom;
  a.label = std::move(label);
  a.start = start;
  a.end = end;
  a.target.position = point;
  a.profile = ease();
  return a;
}

Action foot_action(Foot foot, const Vec3& ball, double heading, double start, double end,
                   std::string label) {
  Action a;
  a.kind = ActionKind::kMoveFoot;
  a.label = std::move(label);
  a.foot = foot;
  a.start = start;
  a.end = end;
  a.target.position = ball;
  a.target.heading = heading;
  a.profile = ease();
  return a;
}

// The heading a foot goal has (or, with its twist free, the one it was given last).
double facing(const Behaviors& b) { return 0.5 * (b.feet[0].heading + b.feet[1].heading); }

}  // namespace

const char* step_direction_name(StepDirection direction) {
  switch (direction) {
    case StepDirection::kFront:
      return "front";
    case StepDirection::kBack:
      return "back";
    case StepDirection::kSide:
      return "side";
  }
  return "";
}

std::vector<Action> shift_weight(const Behaviors& b, const BehaviorRig& rig, Foot onto,
                                 double start, double duration) {
  check_timing(start, duration);
  const Vec3 point = sole_centre(b.feet[static_cast<int>(onto)], rig, onto);
  return {com_action(point, start, start + duration,
                     std::string("shift weight onto the ") + foot_name(onto) + " foot")};
}

std::vector<Action> step_to(const Behaviors& b, const BehaviorRig& rig, Foot foot, const Vec3& ball,
                            double heading, double start, double duration,
                            const MacroOptions& options) {
  check_timing(start, duration);
  check_options(options);
  if (!ball.allFinite()) throw FieldError("ball", "not a finite vector");
  if (!std::isfinite(heading)) throw FieldError("heading", "not a finite number");
  const int f = static_cast<int>(foot);
  const Foot support = other_foot(foot);
  const std::string side = foot_name(foot);
  const auto at = [&](double fraction) { return start + fraction * duration; };
  const FootGoal& from = b.feet[f];
  const Vec3 up(0.0, options.clearance, 0.0);
  // Where the COM goes back to: between the sole centres with the foot at its new place.
  FootGoal placed = from;
  placed.ball = ball;
  placed.heading = heading;
  const Vec3 between =
      0.5 * (sole_centre(placed, rig, foot) + sole_centre(b.feet[1 - f], rig, support));
  const double start_heading = from.heading;
  return {
      com_action(sole_centre(b.feet[1 - f], rig, support), at(0.0), at(0.30),
                 "step " + side + ": weight onto the " + foot_name(support) + " foot"),
      foot_action(foot, from.ball + up, start_heading, at(0.30), at(0.45),
                  "step " + side + ": lift"),
      foot_action(foot, ball + up, heading, at(0.45), at(0.70), "step " + side + ": move"),
      foot_action(foot, ball, heading, at(0.70), at(0.80), "step " + side + ": place"),
      com_action(between, at(0.80), at(1.0), "step " + side + ": re-centre"),
  };
}

std::vector<Action> step(const Behaviors& b, const BehaviorRig& rig, Foot foot,
                         StepDirection direction, double distance, double start, double duration,
                         const MacroOptions& options) {
  if (!std::isfinite(distance) || !(distance > 0.0) || distance > 0.8) {
    throw FieldError("distance", "must be > 0 and <= 0.8 m");
  }
  const double h = facing(b);
  const Vec3 forward(std::sin(h), 0.0, std::cos(h));
  const Vec3 left(std::cos(h), 0.0, -std::sin(h));  // the figure's left (+X when facing +Z)
  Vec3 offset = Vec3::Zero();
  switch (direction) {
    case StepDirection::kFront:
      offset = distance * forward;
      break;
    case StepDirection::kBack:
      offset = -distance * forward;
      break;
    case StepDirection::kSide:
      offset = (foot == Foot::kLeft ? distance : -distance) * left;
      break;
  }
  const FootGoal& goal = b.feet[static_cast<int>(foot)];
  return step_to(b, rig, foot, goal.ball + offset, goal.heading, start, duration, options);
}

std::vector<Action> turn(const Behaviors& b, const BehaviorRig& rig, double angle, double start,
                         double duration, const MacroOptions& options) {
  check_timing(start, duration);
  check_options(options);
  if (!std::isfinite(angle) || std::abs(angle) < 1e-6 || std::abs(angle) > 2.0 * M_PI + 1e-12) {
    throw FieldError("angle", "must be nonzero and within 2 pi rad");
  }
  const int rounds = static_cast<int>(std::ceil(std::abs(angle) / options.max_turn_step - 1e-9));
  const double share = angle / rounds;
  const double round_time = duration / rounds;
  // The foot on the side of the turn opens it; the other closes it.
  const Foot lead = angle > 0.0 ? Foot::kLeft : Foot::kRight;
  Behaviors plan = b;  // the feet goals as the steps planned so far leave them
  const Vec3 centre = 0.5 * (b.feet[0].ball + b.feet[1].ball);
  const Mat3 pelvis0 = b.pelvis_orientation;
  std::vector<Action> actions;
  for (int r = 0; r < rounds; ++r) {
    const double t0 = start + r * round_time;
    const Mat3 R = Eigen::AngleAxisd(share * (r + 1), Vec3::UnitY()).toRotationMatrix();
    for (int half = 0; half < 2; ++half) {
      const Foot foot = half == 0 ? lead : other_foot(lead);
      const int f = static_cast<int>(foot);
      const FootGoal& start_goal = b.feet[f];
      const Vec3 ball = centre + R * (start_goal.ball - centre);
      const double heading = start_goal.heading + share * (r + 1);
      std::vector<Action> s = step_to(plan, rig, foot, ball, heading, t0 + half * 0.5 * round_time,
                                      0.5 * round_time, options);
      actions.insert(actions.end(), s.begin(), s.end());
      plan.feet[f].ball = ball;
      plan.feet[f].heading = heading;
    }
    // The pelvis twists with the round.
    Action twist;
    twist.kind = ActionKind::kRotatePelvis;
    twist.label = "turn: twist the pelvis";
    twist.start = t0;
    twist.end = t0 + round_time;
    twist.target.orientation = Quat(R * pelvis0).normalized();
    twist.profile = ease();
    actions.push_back(twist);
  }
  return actions;
}

}  // namespace stance
