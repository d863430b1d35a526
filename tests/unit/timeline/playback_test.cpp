// Playback: how actions move the figure (start capture, profiles, weights, overlap, cross-fade),
// deterministic replay, seeking, looping, edits and deletion during playback.
#include "timeline/playback.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "support/human.hpp"
#include "timeline/clock.hpp"

namespace stance {
namespace {

class PlaybackTest : public ::testing::Test {
 protected:
  PlaybackTest() : model_(testing::human_model()), rest_(model_), ws_(model_) {
    base_ = behaviors_from_posture(model_, rest_, ws_.rig);
    palm_ = model_.site_id("right_palm");
    rest_palm_ = site_pose(model_, rest_, palm_).p;
  }

  Vec3 site_p(const TimelineFrame& f, int site) const { return site_pose(model_, f.data, site).p; }
  Vec3 site_p(const TimelineFrame& f, const char* name) const {
    return site_p(f, model_.site_id(name));
  }

  Action reach(double start, double end, const Vec3& target, double scale = 1.0) const {
    Action a;
    a.kind = ActionKind::kReach;
    a.site = "right_palm";
    a.start = start;
    a.end = end;
    a.target.position = target;
    a.weight.scale = scale;
    return a;
  }

  static Action bend_torso(double start, double end, const SpineBend& target) {
    Action a;
    a.kind = ActionKind::kBendTorso;
    a.start = start;
    a.end = end;
    a.target.bend = target;
    return a;
  }

  // A sequence using every kind, for the replay tests.
  Timeline busy_timeline() const {
    Timeline tl;
    add_action(tl, model_, reach(0.1, 1.2, rest_palm_ + Vec3(0.05, 0.25, 0.30)));
    add_action(tl, model_, reach(0.9, 2.4, rest_palm_ + Vec3(-0.10, 0.35, 0.20)));
    Action bend = bend_torso(0.3, 1.6, SpineBend{0.35, 0.1, 0.0});
    bend.profile.kind = ProfileKind::kEaseInOut;
    add_action(tl, model_, bend);
    Action com;
    com.kind = ActionKind::kMoveCom;
    com.start = 0.5;
    com.end = 2.0;
    com.target.position = base_.balance.point + Vec3(0.03, 0.0, 0.01);
    com.weight.kind = WeightKind::kEaseInOut;
    add_action(tl, model_, com);
    Action heel;
    heel.kind = ActionKind::kRaiseHeel;
    heel.foot = Foot::kRight;
    heel.start = 1.0;
    heel.end = 2.2;
    heel.target.angle = 0.25;
    add_action(tl, model_, heel);
    Action elbow;  // a generic constraint
    elbow.kind = ActionKind::kConstraint;
    elbow.goal.kind = ConstraintKind::kDofValue;
    elbow.goal.dof = "elbow_left.flexion";
    elbow.start = 0.2;
    elbow.end = 1.4;
    elbow.target.value = 0.9;
    add_action(tl, model_, elbow);
    Action foot;  // the dominant foot: the root is handed to the other one
    foot.kind = ActionKind::kMoveFoot;
    foot.foot = Foot::kLeft;
    foot.start = 1.6;
    foot.end = 1.95;
    foot.target.position = base_.feet[0].ball + Vec3(0.03, 0.0, 0.05);
    add_action(tl, model_, foot);
    Action pelvis;
    pelvis.kind = ActionKind::kRotatePelvis;
    pelvis.start = 2.0;
    pelvis.end = 2.9;
    pelvis.target.orientation =
        Quat(Eigen::AngleAxisd(0.2, Vec3::UnitY()).toRotationMatrix() * base_.pelvis_orientation);
    add_action(tl, model_, pelvis);
    return tl;
  }

  static double q_distance(const TimelineFrame& a, const TimelineFrame& b) {
    return (a.data.q - b.data.q).cwiseAbs().maxCoeff();
  }

  Model model_;
  Data rest_;
  PostureWorkspace ws_;
  Behaviors base_;
  int palm_ = -1;
  Vec3 rest_palm_;
};

TEST_F(PlaybackTest, AReachMovesTheHandFromItsCapturedStartAlongTheProfile) {
  Timeline tl;
  Action a = reach(0.2, 1.2, rest_palm_ + Vec3(0.10, 0.20, 0.30));
  a.profile = Profile{ProfileKind::kEaseInOut, 0.25};
  add_action(tl, model_, a);
  Playback pb(model_, rest_, base_);
  // Nothing moves before the start; the start is captured from the frame before (frame 11).
  const Vec3 before = site_p(evaluate_frame(pb, tl, 11), palm_);
  EXPECT_LE((before - rest_palm_).norm(), 1e-3);
  for (double u : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const int frame = 12 + static_cast<int>(std::lround(u * 60));
    const TimelineFrame& f = evaluate_frame(pb, tl, frame);
    const double s = evaluate_profile(a.profile, u);
    const Vec3 expected = before + s * (*a.target.position - before);
    EXPECT_LE((site_p(f, palm_) - expected).norm(), 1e-3) << "u " << u;
    ASSERT_EQ(f.active.size(), 1u);
    EXPECT_NEAR(f.active[0].u, u, 1e-9);
    EXPECT_NEAR(f.active[0].s, s, 1e-9);
  }
  // After the end nothing holds the hand, and nothing moves it: it stays where the action left it.
  EXPECT_LE((site_p(evaluate(pb, tl, 2.0), palm_) - *a.target.position).norm(), 1e-3);
  EXPECT_TRUE(evaluate(pb, tl, 2.0).active.empty());
  // The feet and the balance held throughout.
  EXPECT_LE(evaluate(pb, tl, 2.0).report.balance_error, 1e-3);
}

TEST_F(PlaybackTest, AnOrientationReachTurnsTheHandBySlerp) {
  Timeline tl;
  Action a;
  a.kind = ActionKind::kReach;
  a.site = "right_palm";
  a.start = 0.0;
  a.end = 1.0;
  const Quat start(site_pose(model_, rest_, palm_).R);
  const Quat target = Quat(Eigen::AngleAxisd(0.8, Vec3(0.3, 0.2, 0.9).normalized())) * start;
  a.target.orientation = target.normalized();
  add_action(tl, model_, a);
  Playback pb(model_, rest_, base_);
  for (double u : {0.5, 1.0}) {
    const Quat hand(site_pose(model_, evaluate(pb, tl, u).data, palm_).R);
    EXPECT_LE(hand.angularDistance(start.slerp(u, *a.target.orientation)), 2e-3) << u;
  }
}

TEST_F(PlaybackTest, AnActionStartsFromWhereTheFigureIsWhenItStarts) {
  Timeline tl;
  const Vec3 t1 = rest_palm_ + Vec3(0.0, 0.25, 0.25);
  const Vec3 t2 = rest_palm_ + Vec3(-0.15, 0.30, 0.10);
  const int first = add_action(tl, model_, reach(0.0, 1.0, t1));
  add_action(tl, model_, reach(1.5, 2.5, t2));
  Playback pb(model_, rest_, base_);
  // Halfway through the second reach (linear), the hand is halfway from the first's target.
  EXPECT_LE((site_p(evaluate(pb, tl, 2.0), palm_) - 0.5 * (t1 + t2)).norm(), 2e-3);
  // Moving the first target moves the second's start with it.
  Action moved = *find_action(tl, first);
  moved.target.position = t1 + Vec3(0.0, -0.10, 0.0);
  modify_action(tl, model_, moved);
  EXPECT_LE((site_p(evaluate(pb, tl, 2.0), palm_) - 0.5 * (*moved.target.position + t2)).norm(),
            2e-3);
}

TEST_F(PlaybackTest, OverlappingActionsOnOneSiteAreSeveralConstraintsOnIt) {
  Timeline tl;
  tl.settings.cross_fade = false;
  const Vec3 t1 = rest_palm_ + Vec3(0.05, 0.25, 0.25);
  const Vec3 t2 = rest_palm_ + Vec3(-0.15, 0.15, 0.30);
  add_action(tl, model_, reach(0.0, 0.5, t1));
  add_action(tl, model_, reach(0.5, 2.0, t1, 1.0));  // holds t1 while the next one comes in
  add_action(tl, model_, reach(1.0, 2.0, t2, 3.0));  // stronger: 3 to 1
  Playback pb(model_, rest_, base_);
  // Both at their targets (the third one's goal reaches t2 at its end): the IK puts the hand at
  // the weighted mean of the goals, 1/4 t1 + 3/4 t2.
  const TimelineFrame& f = evaluate(pb, tl, 2.0);
  EXPECT_EQ(f.active.size(), 2u);
  EXPECT_LE((site_p(f, palm_) - (0.25 * t1 + 0.75 * t2)).norm(), 2e-3);
}

// The paper's discontinuity case: an action ending while another on the same part continues.
TEST_F(PlaybackTest, CrossFadeRemovesTheJumpWhenAnOverlappedActionEnds) {
  const Vec3 t1 = rest_palm_ + Vec3(0.10, 0.25, 0.25);
  const Vec3 t2 = rest_palm_ + Vec3(-0.15, 0.30, 0.30);
  auto worst_step = [&](bool cross_fade, double& elsewhere) {
    Timeline tl;
    tl.settings.cross_fade = cross_fade;
    add_action(tl, model_, reach(0.0, 1.0, t1));
    add_action(tl, model_, reach(0.5, 1.5, t2));
    Playback pb(model_, rest_, base_);
    double at_end = 0.0;
    elsewhere = 0.0;
    Vec3 previous = site_p(evaluate_frame(pb, tl, 0), palm_);
    for (int k = 1; k <= 100; ++k) {
      const Vec3 p = site_p(evaluate_frame(pb, tl, k), palm_);
      const double step = (p - previous).norm();
      if (k == 61) at_end = step;  // the first frame without action 1
      if (k != 61) elsewhere = std::max(elsewhere, step);
      previous = p;
    }
    return at_end;
  };
  double elsewhere_abrupt = 0.0, elsewhere_faded = 0.0;
  const double abrupt = worst_step(false, elsewhere_abrupt);
  const double faded = worst_step(true, elsewhere_faded);
  RecordProperty("jump_without_cross_fade_mm", std::to_string(abrupt * 1e3));
  RecordProperty("step_with_cross_fade_mm", std::to_string(faded * 1e3));
  // Without: the hand jumps by several centimetres in one frame, far more than it ever moves.
  EXPECT_GT(abrupt, 0.05);
  EXPECT_GT(abrupt, 4.0 * elsewhere_abrupt);
  // With: the frame after the end is an ordinary step of the motion.
  EXPECT_LT(faded, 0.012);
  EXPECT_LE(faded, 1.5 * elsewhere_faded);
}

TEST_F(PlaybackTest, BehaviourKindsDriveTheirBehaviourAndThenHold) {
  Timeline tl;
  add_action(tl, model_, bend_torso(0.0, 1.0, SpineBend{0.5, 0.0, 0.0}));
  const FloorPoint left_sole(base_.feet[0].ball.x(), base_.feet[0].ball.z());
  Action com;
  com.kind = ActionKind::kMoveCom;
  com.start = 0.0;
  com.end = 1.0;
  const Vec3 left_centre = foot_goal_pose(base_.feet[0]) * ws_.rig.foot_centre[0];
  com.target.position = Vec3(left_centre.x(), 0.0, left_centre.z());
  add_action(tl, model_, com);
  Action heel;
  heel.kind = ActionKind::kRaiseHeel;
  heel.foot = Foot::kRight;
  heel.start = 0.0;
  heel.end = 1.0;
  heel.target.angle = 0.3;
  add_action(tl, model_, heel);
  Action pelvis;
  pelvis.kind = ActionKind::kRotatePelvis;
  pelvis.start = 1.0;
  pelvis.end = 2.0;
  const Mat3 twisted =
      Eigen::AngleAxisd(0.25, Vec3::UnitY()).toRotationMatrix() * base_.pelvis_orientation;
  pelvis.target.orientation = Quat(twisted);
  add_action(tl, model_, pelvis);
  Playback pb(model_, rest_, base_);

  // Halfway (linear profiles): the behaviours' goals are halfway, exactly.
  const TimelineFrame& mid = evaluate(pb, tl, 0.5);
  EXPECT_TRUE(mid.behaviors.bend_active);
  EXPECT_NEAR(mid.behaviors.bend.forward, 0.25, 1e-12);
  EXPECT_NEAR(mid.behaviors.feet[1].heel_raise, 0.15, 1e-12);
  const Vec3 start_point = base_.balance.point;
  EXPECT_NEAR(mid.behaviors.balance.point.x(), 0.5 * (start_point.x() + left_centre.x()), 1e-12);
  // At the end: the COM is over the left sole, the right heel is up, the torso bent.
  const TimelineFrame& end = evaluate(pb, tl, 1.0);
  EXPECT_LE((FloorPoint(end.report.com.x(), end.report.com.z()) -
             FloorPoint(left_centre.x(), left_centre.z()))
                .norm(),
            2e-3);
  EXPECT_NEAR(end.report.bend.achieved.forward, 0.5, 1e-9);
  EXPECT_GT(site_p(end, "right_heel").y(), 0.03);
  // Orientations interpolate by slerp: halfway through the twist, half the angle.
  const Quat start_pelvis(evaluate(pb, tl, 1.0 - 1.0 / 60).behaviors.pelvis_orientation);
  const Quat half_twist(evaluate(pb, tl, 1.5).behaviors.pelvis_orientation);
  EXPECT_LE(half_twist.angularDistance(start_pelvis.slerp(0.5, Quat(twisted))), 1e-9);
  EXPECT_NEAR(half_twist.angularDistance(start_pelvis), 0.125, 1e-3);
  // The pelvis twists while the others hold where they ended.
  const TimelineFrame& later = evaluate(pb, tl, 2.5);
  EXPECT_NEAR(later.behaviors.bend.forward, 0.5, 1e-12);
  EXPECT_NEAR(later.behaviors.feet[1].heel_raise, 0.3, 1e-12);
  EXPECT_LE((later.behaviors.pelvis_orientation - twisted).norm(), 1e-12);
  const Mat3 pelvis_R = site_pose(model_, later.data, ws_.rig.pelvis).R;
  EXPECT_LE(Eigen::AngleAxisd(pelvis_R.transpose() * twisted).angle(), 0.02);
  EXPECT_LE(later.report.balance_error, 2e-3);
  (void)left_sole;
}

// A bend starts from the vertebrae as they are (Monheit's interpolation from the current posture):
// when a reach has turned the spine its own way, the bend that follows it moves on from that shape
// with no jump at its first frame, and reaches its total all the same. (Laid out from the zero
// posture, the spine snapped to the distributed shape at the bend's start: the chest moved 1.7 cm
// in one frame and the hand left its goal.)
TEST_F(PlaybackTest, ABendStartsFromTheSpineAsItIsWithNoJump) {
  const int chest = model_.site_id("chest");
  const Vec3 chest_rest = site_pose(model_, rest_, chest).p;
  const Vec3 target = chest_rest + Vec3(-0.22, 0.02, 0.40);  // the Python timeline example's
  Timeline tl;
  Action a = reach(0.0, 1.0, target);
  a.profile.kind = ProfileKind::kEaseInOut;
  add_action(tl, model_, a);
  Action bend = bend_torso(1.0, 2.0, SpineBend{0.5, 0.0, 0.0});
  bend.profile.kind = ProfileKind::kEaseInOut;
  add_action(tl, model_, bend);
  Playback pb(model_, rest_, base_);
  // The reach twisted the spine: its shape is not the whole-spine layout of its own totals.
  const TimelineFrame& reached = evaluate_frame(pb, tl, 59);
  Eigen::VectorXd laid_out = reached.data.q;
  distribute_spine_bend(model_, ws_.rig.spine, spine_bend_of(ws_.rig.spine, reached.data.q),
                        spine_distribution("whole_spine"), laid_out);
  ASSERT_GT((laid_out - reached.data.q).cwiseAbs().maxCoeff(), 0.01);
  // Both motions ease in and out, so around the hand-over (frame 60: the reach's end, the bend's
  // start) the chest moves slowest: under a millimetre a frame.
  for (int k = 59; k <= 62; ++k) {
    const double step =
        (site_p(evaluate_frame(pb, tl, k), chest) - site_p(evaluate_frame(pb, tl, k - 1), chest))
            .norm();
    EXPECT_LE(step, 1e-3) << "frame " << k;
  }
  // The hand is where the reach put it when the bend begins.
  EXPECT_LE((site_p(evaluate_frame(pb, tl, 60), palm_) - target).norm(), 2e-3);
  // The bend reaches its total, balanced.
  const TimelineFrame& end = evaluate_frame(pb, tl, 120);
  EXPECT_NEAR(end.report.bend.achieved.forward, 0.5, 1e-9);
  EXPECT_LE(end.report.balance_error, 2e-3);
}

TEST_F(PlaybackTest, OverlappingBehaviourActionsBlendByTheirWeights) {
  Timeline tl;
  tl.settings.cross_fade = false;
  Action a;
  a.kind = ActionKind::kMoveCom;
  a.start = 0.0;
  a.end = 0.5;
  a.target.position = base_.balance.point + Vec3(0.04, 0, 0);
  add_action(tl, model_, a);  // at its target from 0.5 s on...
  a.start = 0.5;
  a.end = 2.0;
  add_action(tl, model_, a);  // ...and held there by this one
  Action b = a;
  b.start = 1.0;
  b.end = 2.0;
  b.target.position = base_.balance.point + Vec3(-0.02, 0, 0.03);
  b.weight.scale = 3.0;
  add_action(tl, model_, b);
  Playback pb(model_, rest_, base_);
  const TimelineFrame& f = evaluate(pb, tl, 2.0);
  const Vec3 expected = 0.25 * *a.target.position + 0.75 * *b.target.position;
  EXPECT_NEAR(f.behaviors.balance.point.x(), expected.x(), 1e-12);
  EXPECT_NEAR(f.behaviors.balance.point.z(), expected.z(), 1e-12);
}

// Weight functions shape the motion where actions share a behaviour: a forward bend whose weight
// decreases and a lateral one whose weight increases over the same second hand the torso over
// from the one to the other (with constant weights it would end halfway between them).
TEST_F(PlaybackTest, WeightFunctionsHandOneBendOverToAnother) {
  Timeline tl;
  tl.settings.cross_fade = false;
  Action forward = bend_torso(0.0, 1.0, SpineBend{0.4, 0.0, 0.0});
  forward.weight.kind = WeightKind::kDecrease;
  add_action(tl, model_, forward);
  Action lateral = forward;
  lateral.target.bend = SpineBend{0.0, 0.3, 0.0};
  lateral.weight.kind = WeightKind::kIncrease;
  add_action(tl, model_, lateral);
  Playback pb(model_, rest_, base_);
  for (double u : {0.25, 0.5, 0.75, 1.0}) {
    const TimelineFrame& f = evaluate(pb, tl, u);
    const double s = evaluate_profile(forward.profile, u);
    const double wf = evaluate_weight(forward.weight, u), wl = evaluate_weight(lateral.weight, u);
    EXPECT_NEAR(f.behaviors.bend.forward, wf * s * 0.4 / (wf + wl), 1e-12) << u;
    EXPECT_NEAR(f.behaviors.bend.lateral, wl * s * 0.3 / (wf + wl), 1e-12) << u;
    EXPECT_NEAR(f.report.bend.achieved.forward, f.behaviors.bend.forward, 1e-6) << u;
    EXPECT_NEAR(f.report.bend.achieved.lateral, f.behaviors.bend.lateral, 1e-6) << u;
  }
  // At the end the lateral bend has it all; halfway the forward one still leads.
  EXPECT_NEAR(evaluate(pb, tl, 1.0).behaviors.bend.forward, 0.0, 1e-12);
  EXPECT_NEAR(evaluate(pb, tl, 1.0).behaviors.bend.lateral, 0.3, 1e-12);
  EXPECT_GT(evaluate(pb, tl, 0.25).behaviors.bend.forward,
            evaluate(pb, tl, 0.25).behaviors.bend.lateral);
}

TEST_F(PlaybackTest, MovingTheDominantFootHandsTheRootToTheOther) {
  Timeline tl;
  Action move;
  move.kind = ActionKind::kMoveFoot;
  move.foot = Foot::kLeft;  // dominant at rest
  move.start = 0.0;
  move.end = 1.0;
  move.target.position = base_.feet[0].ball + Vec3(0.05, 0.0, 0.15);
  add_action(tl, model_, move);
  Action com;
  com.kind = ActionKind::kMoveCom;  // keep the COM between the feet as the foot moves
  com.start = 0.0;
  com.end = 1.0;
  com.target.position = base_.balance.point + Vec3(0.025, 0.0, 0.075);
  add_action(tl, model_, com);
  Playback pb(model_, rest_, base_);
  const TimelineFrame& f = evaluate(pb, tl, 1.0);
  EXPECT_EQ(f.behaviors.dominant, Foot::kRight);
  EXPECT_LE((site_p(f, "left_ball") - *move.target.position).norm(), 1e-3);
  EXPECT_LE((site_p(f, "right_ball") - base_.feet[1].ball).norm(), 1e-3);
  EXPECT_TRUE(f.report.support.com_inside);
}

TEST_F(PlaybackTest, AGenericConstraintInterpolatesItsTarget) {
  Timeline tl;
  Action elbow;
  elbow.kind = ActionKind::kConstraint;
  elbow.goal.kind = ConstraintKind::kDofValue;
  elbow.goal.dof = "elbow_left.flexion";
  elbow.start = 0.0;
  elbow.end = 1.0;
  elbow.target.value = 1.2;
  add_action(tl, model_, elbow);
  Playback pb(model_, rest_, base_);
  const int dof = model_.dof_id("elbow_left.flexion");
  const double start = rest_.q[dof];
  EXPECT_NEAR(evaluate(pb, tl, 0.5).data.q[dof], start + 0.5 * (1.2 - start), 2e-3);
  EXPECT_NEAR(evaluate(pb, tl, 1.0).data.q[dof], 1.2, 2e-3);
}

TEST_F(PlaybackTest, AnAxisAlignmentTurnsTheAxisAboutTheirCommonPerpendicular) {
  // The palm's normal turned 70 degrees about the vertical: halfway it is 35 degrees along.
  const int palm = model_.site_id("right_palm");
  const Vec3 start = site_pose(model_, rest_, palm).R * Vec3::UnitZ();
  const Vec3 target = Eigen::AngleAxisd(1.22, Vec3::UnitY()) * start;
  Timeline tl;
  Action turn;
  turn.kind = ActionKind::kConstraint;
  turn.goal.kind = ConstraintKind::kAxisAlign;
  turn.goal.site_axis = Vec3::UnitZ();
  turn.site = "right_palm";
  turn.start = 0.0;
  turn.end = 1.0;
  turn.target.axis = target.normalized();
  add_action(tl, model_, turn);
  Playback pb(model_, rest_, base_);
  auto axis_at = [&](double t) {
    return (site_pose(model_, evaluate(pb, tl, t).data, palm).R * Vec3::UnitZ()).eval();
  };
  auto angle = [](const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); };
  const Vec3 mid = axis_at(0.5);
  EXPECT_NEAR(angle(start, mid), 0.61, 0.02);
  EXPECT_NEAR(angle(mid, target), 0.61, 0.02);
  EXPECT_NEAR(angle(axis_at(1.0), target), 0.0, 0.02);

  // Opposite axes have no common perpendicular: the goal turns about some perpendicular and
  // stays a unit vector all the way (no NaN), halfway at a right angle to both.
  turn.target.axis = -start.normalized();
  Timeline opposite;
  add_action(opposite, model_, turn);
  Playback pb2(model_, rest_, base_);
  const TimelineFrame& f = evaluate(pb2, opposite, 0.5);
  EXPECT_TRUE(f.data.q.allFinite());
  int axis_goals = 0;
  for (const Constraint& g : pb2.goals) {
    if (g.kind != ConstraintKind::kAxisAlign) continue;
    ++axis_goals;
    EXPECT_NEAR(g.target_axis.norm(), 1.0, 1e-12);
    EXPECT_NEAR(g.target_axis.dot(start.normalized()), 0.0, 1e-9);
  }
  EXPECT_EQ(axis_goals, 1);
}

TEST_F(PlaybackTest, ReplayIsDeterministicWhetherPlayedSeekedOrEditedAndUndone) {
  const Timeline tl = busy_timeline();
  Playback played(model_, rest_, base_);
  std::vector<Eigen::VectorXd> q;
  for (int k = 0; k <= 180; ++k) q.push_back(evaluate_frame(played, tl, k).data.q);

  Playback seeker(model_, rest_, base_);
  for (int k : {179, 60, 121, 7, 180, 100, 0}) {
    EXPECT_LE((evaluate_frame(seeker, tl, k).data.q - q[k]).cwiseAbs().maxCoeff(), 1e-9) << k;
  }
  // An edit of the last action (from 2.0 s): frames before it are untouched, later ones change,
  // and undoing it gives back the same postures.
  Timeline edited = tl;
  edited.actions.back().target.orientation = Quat::Identity();
  EXPECT_LE((evaluate_frame(seeker, edited, 100).data.q - q[100]).cwiseAbs().maxCoeff(), 1e-9);
  const long before = seeker.frames_simulated;
  EXPECT_GT((evaluate_frame(seeker, edited, 170).data.q - q[170]).cwiseAbs().maxCoeff(), 1e-4);
  // Re-simulated from the checkpoint before 2.0 s (frame 110: frame 120 is the edited action's
  // first), not from zero.
  EXPECT_EQ(seeker.frames_simulated - before, 170 - 110);
  for (int k : {170, 121, 150, 180}) {
    EXPECT_LE((evaluate_frame(seeker, tl, k).data.q - q[k]).cwiseAbs().maxCoeff(), 1e-9) << k;
  }
  // A copy of the playback and an edit elsewhere undone before it is ever played also agree.
  Timeline other = tl;
  other.actions[0].end = 1.5;
  Playback copy = seeker;
  evaluate_frame(copy, other, 90);
  EXPECT_LE((evaluate_frame(copy, tl, 175).data.q - q[175]).cwiseAbs().maxCoeff(), 1e-9);
}

TEST_F(PlaybackTest, SeekingAndLoopingGiveThePostureOfTheTime) {
  const Timeline tl = busy_timeline();
  Playback reference(model_, rest_, base_);
  Playback pb(model_, rest_, base_);
  Clock clock = set_loop(run_from(Clock{}, 0.8), true, 0.8, 1.6);
  for (int i = 0; i < 40; ++i) {
    clock = advance(clock, 0.05, timeline_duration(tl));  // two laps of the loop
    ASSERT_GE(clock.t, 0.8);
    ASSERT_LT(clock.t, 1.6);
    const TimelineFrame& f = evaluate(pb, tl, clock.t);
    EXPECT_EQ(f.frame, frame_at(tl.settings, clock.t));
    EXPECT_LE(q_distance(f, evaluate(reference, tl, clock.t)), 1e-9) << clock.t;
  }
  // Holding between frames: any time within a frame gives that frame.
  EXPECT_EQ(evaluate(pb, tl, 1.0 + 0.5 / 60).frame, 60);
  // Far past the end the posture is that of one second after the last action's end (2.9 s).
  const long before = pb.frames_simulated;
  const TimelineFrame& late = evaluate(pb, tl, 3600.0);
  EXPECT_EQ(late.frame, 174 + 60);
  EXPECT_LE(pb.frames_simulated - before, 174 + 60);
  EXPECT_LE(q_distance(late, evaluate(reference, tl, 3.9)), 1e-9);
}

TEST_F(PlaybackTest, DeletingAnActionDuringPlaybackPlaysOnAsIfItNeverWas) {
  Timeline tl;
  const int gone = add_action(tl, model_, reach(0.5, 1.5, rest_palm_ + Vec3(0, 0.3, 0.3)));
  Action bend;
  bend.kind = ActionKind::kBendTorso;
  bend.start = 0.0;
  bend.end = 2.0;
  bend.target.bend = SpineBend{0.3, 0.0, 0.0};
  add_action(tl, model_, bend);
  Playback pb(model_, rest_, base_);
  for (int k = 0; k <= 60; ++k) evaluate_frame(pb, tl, k);  // mid-reach
  EXPECT_GT((site_p(pb.current, palm_) - rest_palm_).norm(), 0.1);
  remove_action(tl, gone);
  const TimelineFrame& after = evaluate_frame(pb, tl, 61);
  EXPECT_EQ(after.active.size(), 1u);
  for (int k = 62; k <= 120; ++k) evaluate_frame(pb, tl, k);
  Playback fresh(model_, rest_, base_);
  EXPECT_LE(q_distance(pb.current, evaluate_frame(fresh, tl, 120)), 1e-9);
}

TEST_F(PlaybackTest, BadInputThrowsAndChangesNothing) {
  const Timeline tl = busy_timeline();
  Playback pb(model_, rest_, base_);
  const Eigen::VectorXd q60 = evaluate_frame(pb, tl, 60).data.q;
  const std::size_t checkpoints = pb.checkpoints.size();
  EXPECT_THROW(evaluate(pb, tl, -1.0), FieldError);
  EXPECT_THROW(evaluate(pb, tl, NAN), FieldError);
  EXPECT_THROW(evaluate_frame(pb, tl, -3), FieldError);
  Timeline bad = tl;
  bad.actions[2].weight.ramp = 0.9;
  try {
    evaluate(pb, bad, 1.0);
    ADD_FAILURE() << "accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "actions[2].weight.ramp");
  }
  EXPECT_EQ(pb.checkpoints.size(), checkpoints);
  const long simulated = pb.frames_simulated;
  EXPECT_EQ(evaluate_frame(pb, tl, 60).data.q, q60);
  EXPECT_EQ(pb.frames_simulated, simulated);
  Behaviors broken = base_;
  broken.feet[0].heel_raise = -1.0;
  EXPECT_THROW(Playback(model_, rest_, broken), FieldError);
  PlaybackOptions options;
  options.checkpoint_interval = 0;
  EXPECT_THROW(Playback(model_, rest_, base_, options), FieldError);
}

TEST_F(PlaybackTest, PrefilledCheckpointsMakeSeeksShort) {
  const Timeline tl = busy_timeline();
  Playback pb(model_, rest_, base_);
  int calls = 0;
  while (!extend_checkpoints(pb, tl, 40)) ++calls;
  EXPECT_GE(calls, 5);  // to frame 234 (hold_frame: 174 + 60), 40 per call
  EXPECT_EQ(pb.checkpoints.size(), 234u / 10 + 1);
  const long before = pb.frames_simulated;
  evaluate_frame(pb, tl, 170);
  EXPECT_LE(pb.frames_simulated - before, 9);
  Playback reference(model_, rest_, base_);
  EXPECT_LE(q_distance(pb.current, evaluate_frame(reference, tl, 170)), 1e-9);
}

}  // namespace
}  // namespace stance
