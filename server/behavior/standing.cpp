#include "behavior/standing.hpp"

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"

namespace stance {

std::vector<Constraint> standing_constraints(const Model& model, const Data& data) {
  const int left_ball = model.site_id("left_ball");
  const int right_ball = model.site_id("right_ball");
  if (data.root_site != left_ball && data.root_site != right_ball) {
    throw FieldError("dominant_foot", "the figure must be rooted at left_ball or right_ball");
  }
  const int free_ball = data.root_site == left_ball ? right_ball : left_ball;
  const Pose X_free = site_pose(model, data, free_ball);
  std::vector<Constraint> cs(kStandingCount);

  // The free foot: ball of the foot held in place...
  cs[kFreeFootBall].kind = ConstraintKind::kPosition;
  cs[kFreeFootBall].site = free_ball;
  cs[kFreeFootBall].target_position = X_free.p;
  cs[kFreeFootBall].name = "free_foot_ball";
  // ...and the sole flat on the floor, twist about the vertical free.
  cs[kFreeFootFlat].kind = ConstraintKind::kAxisAlign;
  cs[kFreeFootFlat].site = free_ball;
  cs[kFreeFootFlat].site_axis = Vec3::UnitY();
  cs[kFreeFootFlat].target_axis = Vec3::UnitY();
  cs[kFreeFootFlat].name = "free_foot_flat";
  // Balance: the centre of mass above the point between the feet.
  const Vec3 left = site_pose(model, data, model.site_id("left_ankle_floor")).p;
  const Vec3 right = site_pose(model, data, model.site_id("right_ankle_floor")).p;
  cs[kBalance].kind = ConstraintKind::kComOverPoint;
  cs[kBalance].target_position = 0.5 * (left + right);
  cs[kBalance].name = "balance";
  // The pelvis holds its orientation.
  const int pelvis = model.site_id("pelvis_centre");
  cs[kPelvisHold].kind = ConstraintKind::kOrientation;
  cs[kPelvisHold].site = pelvis;
  cs[kPelvisHold].target_rotation = site_pose(model, data, pelvis).R;
  cs[kPelvisHold].name = "pelvis_hold";
  return cs;
}

}  // namespace stance
