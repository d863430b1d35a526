#include "solver/solver.hpp"

#include <gtest/gtest.h>

#include "behavior/standing.hpp"
#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

const SolverMethod kMethods[] = {SolverMethod::kLevenbergMarquardt, SolverMethod::kBfgs};

// Every solve in this suite is checked for the invariants that hold whatever the goals.
void expect_invariants(const Model& model, const Data& data, const SolveResult& result,
                       std::size_t nconstraints) {
  ASSERT_TRUE(data.q.allFinite());
  for (int k = 0; k < model.ndofs(); ++k) {
    EXPECT_GE(data.q[k], model.dof_lower[k]) << model.dof_names[k];
    EXPECT_LE(data.q[k], model.dof_upper[k]) << model.dof_names[k];
  }
  EXPECT_TRUE(std::isfinite(result.energy));
  EXPECT_LE(result.energy, result.initial_energy + 1e-12);
  EXPECT_EQ(result.constraints.size(), nconstraints);
  EXPECT_GT(result.evaluations, 0);
}

class SolverMethods : public ::testing::TestWithParam<SolverMethod> {
 protected:
  SolverOptions options() const {
    SolverOptions o;
    o.method = GetParam();
    o.max_iterations = 5000;
    o.max_seconds = 2.0;
    o.position_tolerance = 1e-6;
    o.angle_tolerance = 1e-5;
    return o;
  }
};

TEST_P(SolverMethods, ReachesTargetsMadeByForwardKinematicsOfRandomPostures) {
  const Model model = testing::human_model();
  std::mt19937 rng(2024);
  const int sites[] = {model.site_id("right_palm"), model.site_id("left_fingertip"),
                       model.site_id("right_ball"), model.site_id("eyes_midpoint")};
  for (int trial = 0; trial < 12; ++trial) {
    // Goals: where the sites are at a random posture, moved halfway from the rest posture.
    Data goal(model);
    goal.q = 0.5 * testing::random_posture(model, rng);
    forward_kinematics(model, goal);
    std::vector<Constraint> cs;
    for (int site : sites) {
      Constraint c;
      c.kind = ConstraintKind::kPose;
      c.site = site;
      const Pose X = site_pose(model, goal, site);
      c.target_position = X.p;
      c.target_rotation = X.R;
      cs.push_back(c);
    }
    Data data(model);
    const SolveResult result = solve(model, data, cs, options());
    expect_invariants(model, data, result, cs.size());
    EXPECT_EQ(result.status, SolveStatus::kConverged) << to_string(result.status);
    for (const ConstraintReport& rep : result.constraints) {
      EXPECT_LE(rep.position_error, 1e-5);
      EXPECT_LE(rep.angle_error, 1e-4);
    }
  }
}

TEST_P(SolverMethods, ConflictingGoalsSettleAtTheWeightedCompromise) {
  const Model model = testing::human_model();
  Data data(model);
  const int hand = model.site_id("right_palm");
  const Vec3 p = site_pose(model, data, hand).p;
  // Two goals 10 cm apart pulling the same hand, weights 1 and 3: the minimum of
  // 1 |x - a|^2 + 3 |x - b|^2 is x = (a + 3 b) / 4.
  const Vec3 a = p + Vec3(0.0, 0.0, 0.05), b = p + Vec3(0.0, 0.0, 0.15);
  std::vector<Constraint> cs(2);
  for (Constraint& c : cs) {
    c.kind = ConstraintKind::kPosition;
    c.site = hand;
  }
  cs[0].target_position = a;
  cs[0].weight = 1.0;
  cs[1].target_position = b;
  cs[1].weight = 3.0;
  const SolveResult result = solve(model, data, cs, options());
  expect_invariants(model, data, result, cs.size());
  EXPECT_NE(result.status, SolveStatus::kConverged);
  EXPECT_LE((site_pose(model, data, hand).p - (a + 3.0 * b) / 4.0).norm(), 1e-4);
  EXPECT_NEAR(result.energy, 1.0 * 0.075 * 0.075 + 3.0 * 0.025 * 0.025, 1e-6);
}

TEST_P(SolverMethods, UnreachableGoalStaysBoundedAndSaysSo) {
  const Model model = testing::human_model();
  Data data(model);
  // Standing goals weigh 100 times the reach, so they win where they conflict with it.
  std::vector<Constraint> cs = standing_constraints(model, data);
  for (Constraint& c : cs) c.weight = 100.0;
  Constraint reach;
  reach.kind = ConstraintKind::kPosition;
  reach.site = model.site_id("right_fingertip");
  reach.target_position = Vec3(0.0, 1.3, 3.0);  // 3 m in front
  cs.push_back(reach);
  SolverOptions o = options();
  o.max_seconds = 0.2;
  const SolveResult result = solve(model, data, cs, o);
  expect_invariants(model, data, result, cs.size());
  EXPECT_NE(result.status, SolveStatus::kConverged);
  EXPECT_LE(result.seconds, 0.2 + 0.05);
  EXPECT_GT(result.constraints.back().position_error, 1.5);
  EXPECT_LT(result.constraints.back().position_error, 3.0);
  for (int i = 0; i < kStandingCount; ++i) {  // feet and balance give way by centimetres at most
    EXPECT_LT(result.constraints[i].position_error, 0.05) << cs[i].name;
    EXPECT_LT(result.constraints[i].angle_error, 0.1) << cs[i].name;
  }
  // The hand got nearer than where it started (about 3 m).
  EXPECT_LT(site_pose(model, data, reach.site).p.z(), 3.0);
  EXPECT_GT(site_pose(model, data, reach.site).p.z(), 0.4);
}

TEST_P(SolverMethods, RespectsTheIterationAndTimeCaps) {
  const Model model = testing::human_model();
  Data data(model);
  Constraint reach;
  reach.site = model.site_id("right_fingertip");
  reach.target_position = Vec3(0.5, 1.0, 0.5);
  SolverOptions o = options();
  o.max_iterations = 1;
  SolveResult result = solve(model, data, std::span(&reach, 1), o);
  EXPECT_EQ(result.status, SolveStatus::kIterationLimit);
  EXPECT_EQ(result.iterations, 1);
  o.max_iterations = 100000;
  o.max_seconds = 1e-6;
  data = Data(model);
  result = solve(model, data, std::span(&reach, 1), o);
  EXPECT_EQ(result.status, SolveStatus::kTimeLimit);
  EXPECT_EQ(result.iterations, 1);  // one iteration, whatever the clock says
  expect_invariants(model, data, result, 1);
}

TEST_P(SolverMethods, JointLimitsHoldWhenGoalsPullPastThem) {
  const Model model = testing::human_model();
  Data data(model);
  // Ask the right elbow for 3 rad (limit 150 degrees) and the knee for hyperextension.
  std::vector<Constraint> cs(2);
  cs[0].kind = ConstraintKind::kDofValue;
  cs[0].dof = model.dof_id("elbow_right.flexion");
  cs[0].dof_target = 3.0;
  cs[1].kind = ConstraintKind::kDofValue;
  cs[1].dof = model.dof_id("knee_right.flexion");
  cs[1].dof_target = -0.5;
  const SolveResult result = solve(model, data, cs, options());
  expect_invariants(model, data, result, cs.size());
  EXPECT_DOUBLE_EQ(data.q[cs[0].dof], model.dof_upper[cs[0].dof]);
  EXPECT_DOUBLE_EQ(data.q[cs[1].dof], model.dof_lower[cs[1].dof]);
  EXPECT_EQ(result.status, SolveStatus::kMinimum);
}

TEST_P(SolverMethods, DofMaskRestrictsWhatAConstraintMoves) {
  const Model model = testing::human_model();
  Data data(model);
  Constraint reach;
  reach.site = model.site_id("right_fingertip");
  reach.target_position = site_pose(model, data, reach.site).p + Vec3(0.0, 0.1, 0.1);
  reach.dof_mask.assign(model.ndofs(), 0);
  for (const char* joint : {"shoulder_right", "elbow_right"}) {
    const int j = model.joint_id(joint);
    for (int k = model.dof_begin[j]; k < model.dof_begin[j] + model.dof_count[j]; ++k) {
      reach.dof_mask[k] = 1;
    }
  }
  const Eigen::VectorXd q0 = data.q;
  const SolveResult result = solve(model, data, std::span(&reach, 1), options());
  expect_invariants(model, data, result, 1);
  EXPECT_EQ(result.status, SolveStatus::kConverged);
  for (int k = 0; k < model.ndofs(); ++k) {
    if (!reach.dof_mask[k]) {
      EXPECT_EQ(data.q[k], q0[k]) << model.dof_names[k];
    }
  }
}

TEST_P(SolverMethods, FrozenDofsDoNotMoveAndTheOthersStillReach) {
  const Model model = testing::human_model();
  Data data(model);
  Constraint reach;
  reach.site = model.site_id("right_fingertip");
  reach.target_position = site_pose(model, data, reach.site).p + Vec3(0.0, 0.1, 0.15);
  SolverOptions o = options();
  o.frozen.assign(model.ndofs(), 0);
  for (int k = 0; k < 54; ++k) o.frozen[k] = 1;  // the whole spine, v1..v18
  const Eigen::VectorXd q0 = data.q;
  const SolveResult result = solve(model, data, std::span(&reach, 1), o);
  expect_invariants(model, data, result, 1);
  EXPECT_EQ(result.status, SolveStatus::kConverged);
  EXPECT_EQ(data.q.head(54), q0.head(54));
  o.frozen.assign(3, 1);
  EXPECT_THROW(solve(model, data, std::span(&reach, 1), o), FieldError);
}

TEST_P(SolverMethods, RigidDofsMoveLess) {
  const Model model = testing::human_model();
  Constraint reach;
  reach.site = model.site_id("right_fingertip");
  Data data(model);
  reach.target_position = site_pose(model, data, reach.site).p + Vec3(0.0, 0.05, 0.15);
  SolverOptions o = options();
  o.posture_weight = 1e-6;
  const SolveResult loose = solve(model, data, std::span(&reach, 1), o);
  const double spine_loose = data.q.segment(0, 51).norm();
  o.rigidity.assign(model.ndofs(), 1.0);
  for (int k = 0; k < 51; ++k) o.rigidity[k] = 30.0;  // v1..v17
  Data stiff(model);
  const SolveResult rigid = solve(model, stiff, std::span(&reach, 1), o);
  EXPECT_EQ(loose.status, SolveStatus::kConverged);
  EXPECT_EQ(rigid.status, SolveStatus::kConverged);
  EXPECT_LT(stiff.q.segment(0, 51).norm(), 0.5 * spine_loose);
}

TEST_P(SolverMethods, StandingSetIsSatisfiedAtRestAndStaysPut) {
  const Model model = testing::human_model();
  Data data(model);
  const std::vector<Constraint> cs = standing_constraints(model, data);
  const SolveResult result = solve(model, data, cs, options());
  expect_invariants(model, data, result, cs.size());
  EXPECT_EQ(result.status, SolveStatus::kConverged);
}

INSTANTIATE_TEST_SUITE_P(Solver, SolverMethods, ::testing::ValuesIn(kMethods),
                         [](const auto& param_info) {
                           return std::string(to_string(param_info.param));
                         });

TEST(Solver, NonFiniteGoalsAreRejectedBeforeAnythingMoves) {
  const Model model = testing::human_model();
  Data data(model);
  const Eigen::VectorXd q0 = data.q;
  Constraint c;
  c.site = model.site_id("right_palm");
  c.target_position = Vec3(0.0, std::numeric_limits<double>::infinity(), 0.0);
  try {
    solve(model, data, std::span(&c, 1));
    FAIL() << "expected FieldError";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "constraints[0].target");
  }
  EXPECT_EQ(data.q, q0);
  SolverOptions o;
  o.rigidity.assign(3, 1.0);
  c.target_position.setZero();
  EXPECT_THROW(solve(model, data, std::span(&c, 1), o), FieldError);
  // A rigidity is any finite positive weight (below 1: more supple than the default).
  for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.rigidity.assign(model.ndofs(), 1.0);
    o.rigidity[7] = bad;
    try {
      solve(model, data, std::span(&c, 1), o);
      FAIL() << "expected FieldError for " << bad;
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), "rigidity[7]");
    }
    EXPECT_EQ(data.q, q0);
  }
  o.rigidity[7] = 0.5;
  EXPECT_NO_THROW(solve(model, data, std::span(&c, 1), o));
}

TEST(Solver, NonFiniteStartingPostureIsRepaired) {
  const Model model = testing::human_model();
  Data data(model);
  data.q[5] = std::nan("");
  Constraint c;
  c.site = model.site_id("right_palm");
  c.target_position = site_pose(model, Data(model), c.site).p;
  const SolveResult result = solve(model, data, std::span(&c, 1));
  EXPECT_TRUE(data.q.allFinite());
  EXPECT_TRUE(result.nonfinite_recovered);
}

}  // namespace
}  // namespace stance
