// Macros: shifting the weight, stepping and turning in place keep the figure balanced at every
// 60 Hz frame and end with both feet flat on the floor; their output is ordinary, editable actions.
#include "timeline/macros.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "support/human.hpp"
#include "timeline/playback.hpp"
#include "timeline/timeline.hpp"

namespace stance {
namespace {

constexpr double kDeg = M_PI / 180.0;

class MacrosTest : public ::testing::Test {
 protected:
  MacrosTest() : model_(testing::human_model()), rest_(model_), ws_(model_) {
    base_ = behaviors_from_posture(model_, rest_, ws_.rig);
  }

  struct Run {
    double min_margin = INFINITY;  ///< smallest COM margin in the support polygon over all frames
    int frames = 0;
    int outside = 0;  ///< frames with the COM projection outside the polygon
  };

  // Plays the timeline at 60 Hz to its end plus `settle` seconds, checking balance every frame.
  Run play(const Timeline& tl, Playback& pb, double settle = 0.2) {
    Run run;
    const int last = frame_at(tl.settings, timeline_duration(tl) + settle);
    for (int k = 0; k <= last; ++k) {
      const TimelineFrame& f = evaluate_frame(pb, tl, k);
      run.min_margin = std::min(run.min_margin, f.report.support.margin);
      run.outside += f.report.support.com_inside ? 0 : 1;
      ++run.frames;
    }
    return run;
  }

  // Ball on the floor within 1 mm and sole flat within 0.5 degree.
  void expect_flat(const TimelineFrame& f, Foot foot) const {
    const Pose X = site_pose(model_, f.data, ws_.rig.ball[static_cast<int>(foot)]);
    EXPECT_NEAR(X.p.y(), base_.feet[static_cast<int>(foot)].ball.y(), 1e-3) << foot_name(foot);
    EXPECT_LE(std::acos(std::min(1.0, X.R.col(1).y())), 0.5 * kDeg) << foot_name(foot);
    for (const char* corner : {"heel_medial", "heel_lateral", "ball_medial", "ball_lateral"}) {
      const std::string name = std::string(foot_name(foot)) + "_" + corner;
      EXPECT_NEAR(site_pose(model_, f.data, model_.site_id(name)).p.y(), 0.0, 2e-3) << name;
    }
  }

  Model model_;
  Data rest_;
  PostureWorkspace ws_;
  Behaviors base_;
};

TEST_F(MacrosTest, ShiftWeightPutsTheCentreOfMassOverTheFoot) {
  Timeline tl;
  add_actions(tl, model_, shift_weight(base_, ws_.rig, Foot::kRight, 0.0, 0.8));
  Playback pb(model_, rest_, base_);
  const Run run = play(tl, pb);
  EXPECT_EQ(run.outside, 0);
  const TimelineFrame& end = pb.current;
  EXPECT_LE(
      (FloorPoint(end.report.com.x(), end.report.com.z()) - end.report.support.right_centre).norm(),
      3e-3);
}

struct StepCase {
  Foot foot;
  StepDirection direction;
  double distance;
};

class StepTest : public MacrosTest, public ::testing::WithParamInterface<StepCase> {};

TEST_P(StepTest, AStepStaysBalancedAtEveryFrameAndEndsWithBothFeetFlat) {
  const StepCase c = GetParam();
  Timeline tl;
  const std::vector<Action> actions =
      step(base_, ws_.rig, c.foot, c.direction, c.distance, 0.0, 1.5);
  ASSERT_EQ(actions.size(), 5u);
  add_actions(tl, model_, actions);
  Playback pb(model_, rest_, base_);
  const Run run = play(tl, pb);
  RecordProperty("min_margin_mm", std::to_string(run.min_margin * 1e3));
  std::printf("step %s %s %.2f m: %d frames, min COM margin %.1f mm\n", foot_name(c.foot),
              step_direction_name(c.direction), c.distance, run.frames, run.min_margin * 1e3);
  EXPECT_EQ(run.outside, 0);
  EXPECT_GT(run.min_margin, 0.005);
  const TimelineFrame& end = pb.current;
  expect_flat(end, Foot::kLeft);
  expect_flat(end, Foot::kRight);
  // The foot is where the step put it, the other where it was, the figure balanced between them.
  const int f = static_cast<int>(c.foot);
  const Vec3 placed = site_pose(model_, end.data, ws_.rig.ball[f]).p;
  EXPECT_LE((placed - *actions[3].target.position).norm(), 1e-3);
  EXPECT_NEAR((placed - base_.feet[f].ball).norm(), c.distance, 1e-3);
  const Vec3 other = site_pose(model_, end.data, ws_.rig.ball[1 - f]).p;
  EXPECT_LE((other - base_.feet[1 - f].ball).norm(), 1e-3);
  EXPECT_LE(end.report.balance_error, 2e-3);
  // The foot did leave the floor on the way.
  const TimelineFrame& swing = evaluate(pb, tl, 0.55 * 1.5);
  EXPECT_GT(site_pose(model_, swing.data, ws_.rig.ball[f]).p.y(), 0.03);
  EXPECT_FALSE(f == 0 ? swing.report.support.left_on_floor : swing.report.support.right_on_floor);
}

INSTANTIATE_TEST_SUITE_P(Steps, StepTest,
                         ::testing::Values(StepCase{Foot::kRight, StepDirection::kFront, 0.30},
                                           StepCase{Foot::kLeft, StepDirection::kFront, 0.25},
                                           StepCase{Foot::kRight, StepDirection::kBack, 0.20},
                                           StepCase{Foot::kLeft, StepDirection::kSide, 0.15}),
                         [](const auto& param_info) {
                           return std::string(foot_name(param_info.param.foot)) + "_" +
                                  step_direction_name(param_info.param.direction);
                         });

TEST_F(MacrosTest, TurningInPlaceStepsAndTwistsToTheNewHeading) {
  Timeline tl;
  const double angle = 60 * kDeg;  // two rounds of 30 degrees
  const std::vector<Action> actions = turn(base_, ws_.rig, angle, 0.0, 4.0);
  ASSERT_EQ(actions.size(), 2u * (5 + 5 + 1));
  add_actions(tl, model_, actions);
  Playback pb(model_, rest_, base_);
  const Run run = play(tl, pb);
  std::printf("turn 60 deg: %d frames, min COM margin %.1f mm\n", run.frames, run.min_margin * 1e3);
  EXPECT_EQ(run.outside, 0);
  const TimelineFrame& end = pb.current;
  expect_flat(end, Foot::kLeft);
  expect_flat(end, Foot::kRight);
  for (int f = 0; f < 2; ++f) {
    const Mat3 R = site_pose(model_, end.data, ws_.rig.ball[f]).R;
    EXPECT_NEAR(std::atan2(R(0, 2), R(2, 2)), base_.feet[f].heading + angle, 1 * kDeg) << f;
  }
  const Mat3 pelvis = site_pose(model_, end.data, ws_.rig.pelvis).R;
  const Mat3 expected =
      Eigen::AngleAxisd(angle, Vec3::UnitY()).toRotationMatrix() * base_.pelvis_orientation;
  EXPECT_LE(Eigen::AngleAxisd(pelvis.transpose() * expected).angle(), 2 * kDeg);
  // Turned about the point between the feet: it has not moved.
  const Vec3 centre0 = 0.5 * (base_.feet[0].ball + base_.feet[1].ball);
  const Vec3 centre1 = 0.5 * (site_pose(model_, end.data, ws_.rig.ball[0]).p +
                              site_pose(model_, end.data, ws_.rig.ball[1]).p);
  EXPECT_LE((centre1 - centre0).norm(), 2e-3);
}

TEST_F(MacrosTest, AMacrosActionsAreOrdinaryEditableActions) {
  Timeline tl;
  const std::vector<int> ids = add_actions(
      tl, model_, step(base_, ws_.rig, Foot::kRight, StepDirection::kFront, 0.2, 0.5, 1.5));
  ASSERT_EQ(ids.size(), 5u);
  // Lift the foot higher: edit the lift and the move.
  for (int id : {ids[1], ids[2]}) {
    Action a = *find_action(tl, id);
    a.target.position->y() += 0.05;
    modify_action(tl, model_, a);
  }
  Playback pb(model_, rest_, base_);
  const Run run = play(tl, pb);
  EXPECT_EQ(run.outside, 0);
  const double swing_height =
      site_pose(model_, evaluate(pb, tl, 0.5 + 0.575 * 1.5).data, ws_.rig.ball[1]).p.y();
  EXPECT_NEAR(swing_height, base_.feet[1].ball.y() + 0.10, 2e-3);
}

TEST_F(MacrosTest, BadParametersNameTheirField) {
  auto expect_field = [](auto f, const std::string& field) {
    try {
      f();
      ADD_FAILURE() << "accepted";
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  const BehaviorRig& rig = ws_.rig;
  expect_field([&] { step(base_, rig, Foot::kLeft, StepDirection::kFront, 0.0, 0, 1); },
               "distance");
  expect_field([&] { step(base_, rig, Foot::kLeft, StepDirection::kFront, 1.5, 0, 1); },
               "distance");
  expect_field([&] { step(base_, rig, Foot::kLeft, StepDirection::kBack, 0.2, -1, 1); }, "start");
  expect_field([&] { step(base_, rig, Foot::kLeft, StepDirection::kSide, 0.2, 0, 0); }, "duration");
  expect_field([&] { shift_weight(base_, rig, Foot::kLeft, 0, NAN); }, "duration");
  expect_field([&] { turn(base_, rig, 0.0, 0, 2); }, "angle");
  expect_field([&] { turn(base_, rig, 7.0, 0, 2); }, "angle");
  MacroOptions options;
  options.clearance = 0.0;
  expect_field([&] { step(base_, rig, Foot::kLeft, StepDirection::kFront, 0.2, 0, 1, options); },
               "clearance");
}

}  // namespace
}  // namespace stance
