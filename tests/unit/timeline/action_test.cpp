// Actions: weight functions and goal profiles at their endpoints and midpoints, and validation.
#include "timeline/action.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/check.hpp"
#include "support/human.hpp"

namespace stance {
namespace {

TEST(WeightFunction, ConstantIsTheScaleThroughout) {
  const WeightFunction f{WeightKind::kConstant, 2.5, 0.0, 0.25};
  for (double u : {0.0, 0.25, 0.5, 1.0}) EXPECT_DOUBLE_EQ(evaluate_weight(f, u), 2.5) << u;
}

TEST(WeightFunction, IncreaseAndDecreaseRampLinearlyBetweenLowAndScale) {
  const WeightFunction up{WeightKind::kIncrease, 2.0, 0.25, 0.25};
  EXPECT_DOUBLE_EQ(evaluate_weight(up, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(evaluate_weight(up, 0.5), 1.25);
  EXPECT_DOUBLE_EQ(evaluate_weight(up, 1.0), 2.0);
  const WeightFunction down{WeightKind::kDecrease, 2.0, 0.0, 0.25};
  EXPECT_DOUBLE_EQ(evaluate_weight(down, 0.0), 2.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(down, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(down, 1.0), 0.0);
  // u is clamped into [0, 1].
  EXPECT_DOUBLE_EQ(evaluate_weight(down, -3.0), 2.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(down, 7.0), 0.0);
}

TEST(WeightFunction, EaseInOutRampsSmoothlyAtBothEnds) {
  const WeightFunction f{WeightKind::kEaseInOut, 1.0, 0.0, 0.2};
  EXPECT_DOUBLE_EQ(evaluate_weight(f, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(f, 0.1), 0.5);  // halfway up the first ramp
  EXPECT_DOUBLE_EQ(evaluate_weight(f, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(f, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(f, 0.9), 0.5);
  EXPECT_DOUBLE_EQ(evaluate_weight(f, 1.0), 0.0);
  // Zero slope where the ramps meet the ends and the plateau.
  const double h = 1e-6;
  for (double u : {h, 0.2 - h, 0.8 + h, 1.0 - h}) {
    const double slope = (evaluate_weight(f, u + h) - evaluate_weight(f, u - h)) / (2 * h);
    EXPECT_NEAR(slope, 0.0, 1e-3) << u;  // the slope is O(h) there: 6 h / ramp^2
  }
  const WeightFunction floor{WeightKind::kEaseInOut, 4.0, 0.5, 0.5};
  EXPECT_DOUBLE_EQ(evaluate_weight(floor, 0.0), 2.0);
  EXPECT_DOUBLE_EQ(evaluate_weight(floor, 0.5), 4.0);
}

TEST(Profile, LinearIsTheIdentity) {
  const Profile p{ProfileKind::kLinear, 0.25};
  for (double u : {0.0, 0.3, 0.5, 1.0}) EXPECT_DOUBLE_EQ(evaluate_profile(p, u), u);
}

TEST(Profile, EaseInOutIsATrapezoidalVelocityProfile) {
  for (double a : {0.1, 0.25, 0.5}) {
    const Profile p{ProfileKind::kEaseInOut, a};
    EXPECT_DOUBLE_EQ(evaluate_profile(p, 0.0), 0.0) << a;
    EXPECT_NEAR(evaluate_profile(p, 0.5), 0.5, 1e-15) << a;
    EXPECT_DOUBLE_EQ(evaluate_profile(p, 1.0), 1.0) << a;
    // Symmetric, monotone, zero velocity at both ends, peak velocity 1 / (1 - a) in between.
    const double h = 1e-6;
    EXPECT_NEAR(evaluate_profile(p, h) / h, 0.0, 1e-4);
    EXPECT_NEAR((1.0 - evaluate_profile(p, 1.0 - h)) / h, 0.0, 1e-4);
    const double v_mid = (evaluate_profile(p, 0.5 + h) - evaluate_profile(p, 0.5 - h)) / (2 * h);
    EXPECT_NEAR(v_mid, 1.0 / (1.0 - a), 1e-5);  // a corner of the triangle when a = 0.5
    double previous = 0.0;
    for (int i = 1; i <= 100; ++i) {
      const double u = i / 100.0;
      const double s = evaluate_profile(p, u);
      EXPECT_GE(s, previous);
      EXPECT_NEAR(s + evaluate_profile(p, 1.0 - u), 1.0, 1e-12);
      previous = s;
    }
  }
  // At the end of the acceleration phase: s = v_max a / 2.
  const Profile p{ProfileKind::kEaseInOut, 0.25};
  EXPECT_NEAR(evaluate_profile(p, 0.25), 0.5 * 0.25 / 0.75, 1e-15);
}

class ActionValidation : public ::testing::Test {
 protected:
  ActionValidation() : model_(testing::human_model()) {
    reach_.kind = ActionKind::kReach;
    reach_.site = "right_palm";
    reach_.start = 0.5;
    reach_.end = 1.5;
    reach_.target.position = Vec3(0.1, 1.2, 0.4);
  }

  void expect_field(const Action& a, const std::string& field) {
    try {
      validate_action(model_, a, "actions[3]");
      ADD_FAILURE() << "accepted, expected an error at " << field;
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  }

  Model model_;
  Action reach_;
};

TEST_F(ActionValidation, AGoodReachPasses) { EXPECT_NO_THROW(validate_action(model_, reach_)); }

TEST_F(ActionValidation, BadTimesNameTheirField) {
  Action a = reach_;
  a.end = a.start;
  expect_field(a, "actions[3].end");
  a.end = NAN;
  expect_field(a, "actions[3].end");
  a = reach_;
  a.start = -0.1;
  expect_field(a, "actions[3].start");
  a.start = INFINITY;
  expect_field(a, "actions[3].start");
}

TEST_F(ActionValidation, BadSitesAndTargetsNameTheirField) {
  Action a = reach_;
  a.site = "left_wing";
  expect_field(a, "actions[3].site");
  a = reach_;
  a.target.position.reset();
  expect_field(a, "actions[3].target");
  a.target.orientation = Quat(2.0, 0.0, 0.0, 0.0);
  expect_field(a, "actions[3].target.orientation");
  a = reach_;
  a.target.position = Vec3(NAN, 0, 0);
  expect_field(a, "actions[3].target.position");
  Action heel;
  heel.kind = ActionKind::kRaiseHeel;
  heel.target.angle = 1.5;
  expect_field(heel, "actions[3].target.angle");
  Action bend;
  bend.kind = ActionKind::kBendTorso;
  bend.target.bend.forward = 0.3;
  bend.distribution = "sideways";
  expect_field(bend, "actions[3].distribution");
  bend.distribution = "lower_back";
  EXPECT_NO_THROW(validate_action(model_, bend));
  Action pelvis;
  pelvis.kind = ActionKind::kRotatePelvis;
  expect_field(pelvis, "actions[3].target.orientation");
  Action com;
  com.kind = ActionKind::kMoveCom;
  com.target.position = Vec3(0, 0.05, 0);
  com.target.com_height = true;
  expect_field(com, "actions[3].target.position");
  Action dof;
  dof.kind = ActionKind::kConstraint;
  dof.goal.kind = ConstraintKind::kDofValue;
  dof.goal.dof = "knee_left.flexion";
  dof.target.value = -1.0;  // knees do not bend backwards
  expect_field(dof, "actions[3].target.value");
  dof.goal.dof = "knee_left.wiggle";
  expect_field(dof, "actions[3].goal.dof");
  Action aim;
  aim.kind = ActionKind::kConstraint;
  aim.goal.kind = ConstraintKind::kAim;
  aim.site = "eyes_midpoint";
  aim.goal.site_axis = Vec3(0, 0, 2);
  aim.target.position = Vec3(0, 1.6, 2);
  expect_field(aim, "actions[3].goal.site_axis");
}

TEST_F(ActionValidation, BadWeightsAndProfilesNameTheirField) {
  Action a = reach_;
  a.weight.scale = 0.0;
  expect_field(a, "actions[3].weight.scale");
  a = reach_;
  a.weight.low = 1.5;
  expect_field(a, "actions[3].weight.low");
  a = reach_;
  a.weight.ramp = 0.6;
  expect_field(a, "actions[3].weight.ramp");
  a = reach_;
  a.weight.kind = static_cast<WeightKind>(9);
  expect_field(a, "actions[3].weight.kind");
  a = reach_;
  a.profile.accel = 0.0;
  expect_field(a, "actions[3].profile.accel");
  a = reach_;
  a.kind = static_cast<ActionKind>(42);
  expect_field(a, "actions[3].kind");
}

TEST(ActionNames, RoundTrip) {
  for (int k = 0; k < 7; ++k) {
    const auto kind = static_cast<ActionKind>(k);
    EXPECT_EQ(action_kind_from_name(action_kind_name(kind)), kind);
  }
  EXPECT_FALSE(action_kind_from_name("jump").has_value());
  EXPECT_EQ(weight_kind_from_name("ease_in_out"), WeightKind::kEaseInOut);
  EXPECT_EQ(profile_kind_from_name("linear"), ProfileKind::kLinear);
  EXPECT_FALSE(profile_kind_from_name("bounce").has_value());
}

TEST(ActionChannels, SameQuantityOfTheSameBodyPart) {
  Action move;
  move.kind = ActionKind::kMoveFoot;
  move.foot = Foot::kRight;
  Action heel = move;
  heel.kind = ActionKind::kRaiseHeel;
  EXPECT_EQ(action_body_part(move), "right_foot");
  EXPECT_EQ(action_body_part(heel), "right_foot");
  EXPECT_NE(action_channel(move), action_channel(heel));
  Action reach;
  reach.site = "left_palm";
  Action constraint = reach;
  constraint.kind = ActionKind::kConstraint;
  EXPECT_EQ(action_channel(reach), action_channel(constraint));
  constraint.goal.kind = ConstraintKind::kComOverPoint;
  EXPECT_EQ(action_body_part(constraint), "com");
}

}  // namespace
}  // namespace stance
