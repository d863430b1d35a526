#pragma once
/// The standing constraint set of the paper (§4): with one foot dominant (it roots the
/// hierarchy), the other foot held at its ball with the sole flat and twist free, the centre of
/// mass over a balance point between the feet, and the pelvis holding its orientation. Goals are
/// taken from the current posture, so installing them moves nothing.

#include <vector>

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "solver/constraint.hpp"

namespace stance {

/// Index of each standing constraint in the vector standing_constraints returns.
enum StandingIndex : int {
  kFreeFootBall = 0,
  kFreeFootFlat,
  kBalance,
  kPelvisHold,
  kStandingCount
};

/// The standing constraints for the figure rooted at one foot's ball (data.root_site must be
/// `left_ball` or `right_ball`; throws FieldError otherwise). The balance point is the midpoint
/// of the two `<side>_ankle_floor` sites, on the floor.
std::vector<Constraint> standing_constraints(const Model& model, const Data& data);

}  // namespace stance
