#include "behavior/manipulations.hpp"

#include <cmath>

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"

namespace stance {
namespace {

void check_finite(double value, const char* field) {
  if (!std::isfinite(value)) throw FieldError(field, "not a finite number");
}

void check_finite(const Vec3& value, const char* field) {
  if (!value.allFinite()) throw FieldError(field, "not a finite vector");
}

}  // namespace

void bend_torso(Behaviors& b, const SpineBend& bend, const SpineDistribution& distribution) {
  check_finite(bend.forward, "forward");
  check_finite(bend.lateral, "lateral");
  check_finite(bend.axial, "axial");
  b.bend = bend;
  b.distribution = distribution;
  b.bend_active = true;
}

void rotate_pelvis(Behaviors& b, double forward, double lateral, double twist) {
  check_finite(forward, "forward");
  check_finite(lateral, "lateral");
  check_finite(twist, "twist");
  const double facing = 0.5 * (b.feet[0].heading + b.feet[1].heading);
  b.pelvis_orientation =
      (Eigen::AngleAxisd(facing + twist, Vec3::UnitY()) *
       Eigen::AngleAxisd(forward, Vec3::UnitX()) * Eigen::AngleAxisd(lateral, -Vec3::UnitZ()))
          .toRotationMatrix();
  b.pelvis_hold = true;
}

void move_com(Behaviors& b, const Vec3& current_com, const Vec3& delta) {
  check_finite(current_com, "com");
  check_finite(delta, "delta");
  // Checked before anything changes.
  const double height = (b.balance.hold_height ? b.balance.height : current_com.y()) + delta.y();
  if (delta.y() != 0.0 && height <= 0.1) {
    throw FieldError("delta", "would put the centre of mass below 0.1 m");
  }
  const Vec3 from = b.balance.mode == BalanceMode::kFixed ? b.balance.point : current_com;
  b.balance.mode = BalanceMode::kFixed;
  b.balance.point = Vec3(from.x() + delta.x(), 0.0, from.z() + delta.z());
  if (delta.y() != 0.0) {
    b.balance.hold_height = true;
    b.balance.height = height;
  }
}

void rise_onto_toes(Behaviors& b, const BehaviorRig& rig, const Vec3& current_com, double rise) {
  check_finite(current_com, "com");
  check_finite(rise, "rise");
  // Over the toes the body leans forward onto the forefeet, which costs it height: the heels
  // are raised by enough to make up for that too.
  const Vec3 forefeet = 0.5 * (foot_goal_pose(b.feet[0]) * rig.forefoot_centre[0] +
                               foot_goal_pose(b.feet[1]) * rig.forefoot_centre[1]);
  const double h = current_com.y();
  const double shift =
      Eigen::Vector2d(forefeet.x() - current_com.x(), forefeet.z() - current_com.z()).norm();
  const double lift = rise + h - std::sqrt(std::max(0.0, h * h - shift * shift));
  // The ankle turns about the ball on a circle of radius L from the elevation phi above it.
  // The raise is at most kMaxHeelRaise, and at most what puts the ankle straight above the ball.
  const double L = rig.ankle_from_ball.norm();
  const double phi = std::asin(rig.ankle_from_ball.y() / L);
  const double max_angle = std::min(kMaxHeelRaise, 0.5 * M_PI - phi);
  const double max_lift = L * (std::sin(phi + max_angle) - std::sin(phi));
  if (!(rise > 0.0)) throw FieldError("rise", "must be more than 0 m");
  if (!(h > 0.1)) throw FieldError("com", "must be more than 0.1 m above the floor");
  if (!(lift < max_lift)) {
    throw FieldError(
        "rise", "must be between 0 and about " + std::to_string(max_lift - (lift - rise)) + " m");
  }
  const double angle = std::clamp(std::asin(std::sin(phi) + lift / L) - phi, 0.0, max_angle);
  for (FootGoal& foot : b.feet) foot.heel_raise = angle;
  const Vec3& between_balls = forefeet;
  b.balance.mode = BalanceMode::kFixed;
  b.balance.point = Vec3(between_balls.x(), 0.0, between_balls.z());
  b.balance.hold_height = true;
  b.balance.height = current_com.y() + rise;
}

void move_foot(Behaviors& b, Foot foot, const Vec3& position, std::optional<double> heading) {
  check_finite(position, "position");
  if (heading) check_finite(*heading, "heading");
  FootGoal& goal = b.feet[static_cast<int>(foot)];
  goal.ball = position;
  if (heading) {
    goal.heading = *heading;
    goal.heading_free = false;
  }
}

void raise_heel(Behaviors& b, Foot foot, double angle) {
  check_finite(angle, "angle");
  if (angle < 0.0 || angle > kMaxHeelRaise) {
    throw FieldError("angle", "must be between 0 and 1.2 rad");
  }
  b.feet[static_cast<int>(foot)].heel_raise = angle;
}

void set_dominant_foot(const Model& model, Data& data, const BehaviorRig& rig, Behaviors& b,
                       Foot foot) {
  forward_kinematics(model, data);
  reroot(model, data, rig.ball[static_cast<int>(foot)]);
  const Behaviors now = behaviors_from_posture(model, data, rig);
  b.dominant = foot;
  b.feet = now.feet;
  for (int f = 0; f < 2; ++f) b.feet[f].heading_free = now.feet[f].heading_free;
}

void reset_posture(const Model& model, Data& data, const BehaviorRig& rig, Behaviors& b) {
  data = Data(model);
  reroot(model, data, rig.ball[0]);
  b = behaviors_from_posture(model, data, rig);
}

}  // namespace stance
