// The Monheit & Badler spine distribution on the default human figure: totals, proportions to the
// joint ranges, clamp-and-redistribute, presets, initiator/spread/resistor, incremental bends, the
// linear basis against finite differences, invalid inputs, and no allocation.
#include "behavior/spine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "common/check.hpp"
#include "kinematics/data.hpp"
#include "support/allocation_counter.hpp"
#include "support/human.hpp"

namespace stance {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kSpineJoints = 18;

class SpineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new Model(testing::human_model());
    layout_ = new SpineLayout(spine_layout(*model_));
  }
  static void TearDownTestSuite() {
    delete layout_;
    delete model_;
  }

  const Model& model() const { return *model_; }
  const SpineLayout& layout() const { return *layout_; }
  int dof(int joint, int direction) const { return layout().dofs[joint][direction]; }
  double upper(int joint, int direction) const { return model().dof_upper[dof(joint, direction)]; }
  double lower(int joint, int direction) const { return model().dof_lower[dof(joint, direction)]; }

  // A posture with every non-spine DOF at a random value and the spine straight, so the tests can
  // see that nothing outside the spine moves.
  Eigen::VectorXd busy_posture() const {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    Eigen::VectorXd q = Data(model()).q;
    for (int k = 0; k < model().ndofs(); ++k) q[k] = u(rng);
    for (int i = 0; i < kSpineJoints; ++i) {
      for (int d = 0; d < 3; ++d) q[dof(i, d)] = 0.0;
    }
    return q;
  }

  // True when DOF k is one of the spine's.
  bool is_spine_dof(int k) const {
    for (const auto& joint : layout().dofs) {
      for (int id : joint) {
        if (id == k) return true;
      }
    }
    return false;
  }

  // Every non-spine DOF of `after` equals `before` exactly.
  void expect_non_spine_unchanged(const Eigen::VectorXd& before,
                                  const Eigen::VectorXd& after) const {
    for (int k = 0; k < model().ndofs(); ++k) {
      if (!is_spine_dof(k)) {
        EXPECT_EQ(after[k], before[k]) << model().dof_names[k];
      }
    }
  }

  // Every spine DOF of q lies within its limits.
  void expect_within_limits(const Eigen::VectorXd& q) const {
    for (int i = 0; i < kSpineJoints; ++i) {
      for (int d = 0; d < 3; ++d) {
        EXPECT_LE(q[dof(i, d)], upper(i, d)) << model().dof_names[dof(i, d)];
        EXPECT_GE(q[dof(i, d)], lower(i, d)) << model().dof_names[dof(i, d)];
      }
    }
  }

  double sum(const Eigen::VectorXd& q, int direction, int from, int to) const {
    double s = 0.0;
    for (int i = from; i <= to; ++i) s += q[dof(i, direction)];
    return s;
  }

  static Model* model_;
  static SpineLayout* layout_;
};

Model* SpineTest::model_ = nullptr;
SpineLayout* SpineTest::layout_ = nullptr;

// ---- invalid inputs first ----

TEST_F(SpineTest, InvalidInputsNameTheFieldAndLeaveQUnchanged) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  struct Case {
    const char* field;
    SpineBend target;
    SpineDistribution distribution;
  };
  auto with = [&](auto change) {
    SpineDistribution d = whole;
    change(d);
    return d;
  };
  const SpineBend bend{0.3, 0.1, -0.1};
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {"target.forward", {nan, 0.1, 0.1}, whole},
      {"target.lateral", {0.1, inf, 0.1}, whole},
      {"target.axial", {0.1, 0.1, -inf}, whole},
      {"distribution.from", bend, with([](SpineDistribution& d) {
         d.from = 10;
         d.to = 5;
       })},
      {"distribution.from", bend, with([](SpineDistribution& d) { d.from = -1; })},
      {"distribution.to", bend, with([](SpineDistribution& d) { d.to = 18; })},
      {"distribution.initiator", bend, with([](SpineDistribution& d) { d.initiator = 17; })},
      {"distribution.resistor", bend, with([](SpineDistribution& d) { d.resistor = 18; })},
      {"distribution.resistor", bend, with([](SpineDistribution& d) { d.resistor = -2; })},
      {"distribution.resistance", bend, with([](SpineDistribution& d) { d.resistance = 2.0; })},
      {"distribution.resistance", bend, with([](SpineDistribution& d) { d.resistance = -0.1; })},
      {"distribution.resistance", bend, with([](SpineDistribution& d) { d.resistance = nan; })},
      {"distribution.spread", bend, with([](SpineDistribution& d) { d.spread = -1.0; })},
      {"distribution.spread", bend, with([](SpineDistribution& d) { d.spread = inf; })},
  };
  Eigen::VectorXd q = busy_posture();
  distribute_spine_bend(model(), layout(), {0.2, 0.1, 0.05}, whole, q);
  const Eigen::VectorXd before = q;
  for (const Case& c : cases) {
    try {
      distribute_spine_bend(model(), layout(), c.target, c.distribution, q);
      ADD_FAILURE() << c.field << ": no error";
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), c.field) << e.what();
    }
    EXPECT_TRUE(q == before) << c.field;
    Eigen::MatrixXd B(model().ndofs(), 3);
    EXPECT_THROW(spine_bend_basis(model(), layout(), c.target, c.distribution, q, B), FieldError)
        << c.field;
  }
  Eigen::VectorXd short_q = q.head(10);
  try {
    distribute_spine_bend(model(), layout(), bend, whole, short_q);
    ADD_FAILURE() << "q: no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "q");
  }
}

TEST_F(SpineTest, UnknownPresetIsAFieldError) {
  try {
    spine_distribution("cobra");
    ADD_FAILURE() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "distribution");
    EXPECT_STREQ(e.what(),
                 "distribution: unknown distribution 'cobra' (whole_spine, lower_back, "
                 "upper_back, neck_curl)");
  }
}

TEST_F(SpineTest, LayoutRequiresTheSpineGroupAndItsDofs) {
  Model no_group = model();
  no_group.groups.erase("spine_joints");
  try {
    spine_layout(no_group);
    ADD_FAILURE() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "groups.spine_joints");
  }
  Model bad_joint = model();
  bad_joint.groups["spine_joints"][3] = "shoulder_left";
  try {
    spine_layout(bad_joint);
    ADD_FAILURE() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "groups.spine_joints[3]");
  }
}

TEST_F(SpineTest, LayoutListsEachJointsThreeDofsInOrder) {
  ASSERT_EQ(layout().njoints(), kSpineJoints);
  for (int i = 0; i < kSpineJoints; ++i) {
    const std::string joint = "v" + std::to_string(i + 1);
    EXPECT_EQ(model().dof_names[dof(i, 0)], joint + ".flexion");
    EXPECT_EQ(model().dof_names[dof(i, 1)], joint + ".lateral_bend");
    EXPECT_EQ(model().dof_names[dof(i, 2)], joint + ".axial_rotation");
  }
}

// ---- totals and proportions ----

TEST_F(SpineTest, WholeSpineForwardBendIsProportionalToEachJointsRange) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  Eigen::VectorXd q = busy_posture();
  const Eigen::VectorXd before = q;
  const SpineBendResult r = distribute_spine_bend(model(), layout(), {45 * kDeg, 0, 0}, whole, q);
  EXPECT_NEAR(sum(q, 0, 0, 16), 45 * kDeg, 1e-12);
  EXPECT_NEAR(r.achieved.forward, 45 * kDeg, 1e-12);
  EXPECT_FALSE(r.saturated);
  // rho = 0 and no fall-off: every joint moves the same fraction of its own upper limit.
  double range = 0.0;
  for (int i = 0; i <= 16; ++i) range += upper(i, 0);
  for (int i = 0; i <= 16; ++i) {
    EXPECT_NEAR(q[dof(i, 0)] / upper(i, 0), 45 * kDeg / range, 1e-12) << i;
  }
  // Two joints' ratio is the ratio of their ranges (v2 has the most, v13 the least).
  EXPECT_NEAR(q[dof(1, 0)] / q[dof(12, 0)], upper(1, 0) / upper(12, 0), 1e-12);
  // Nothing lateral or axial, the neck not in the range, nothing else touched.
  for (int i = 0; i < kSpineJoints; ++i) {
    EXPECT_EQ(q[dof(i, 1)], 0.0);
    EXPECT_EQ(q[dof(i, 2)], 0.0);
  }
  EXPECT_EQ(q[dof(17, 0)], 0.0);
  EXPECT_EQ(r.achieved.lateral, 0.0);
  EXPECT_EQ(r.achieved.axial, 0.0);
  expect_non_spine_unchanged(before, q);
  const SpineBend total = spine_bend_of(layout(), q);
  EXPECT_NEAR(total.forward, 45 * kDeg, 1e-12);
  EXPECT_NEAR(spine_bend_of(layout(), q, whole).forward, 45 * kDeg, 1e-12);
}

TEST_F(SpineTest, ExtensionUsesTheLowerLimits) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r = distribute_spine_bend(model(), layout(), {-20 * kDeg, 0, 0}, whole, q);
  EXPECT_NEAR(r.achieved.forward, -20 * kDeg, 1e-12);
  double range = 0.0;
  for (int i = 0; i <= 16; ++i) range += -lower(i, 0);
  for (int i = 0; i <= 16; ++i) {
    EXPECT_NEAR(q[dof(i, 0)] / lower(i, 0), 20 * kDeg / range, 1e-12) << i;
  }
  // Extension ranges are not the flexion ranges scaled, so the pattern differs from a flexion.
  EXPECT_NE(lower(0, 0) / lower(1, 0), upper(0, 0) / upper(1, 0));
}

TEST_F(SpineTest, CombinedBendReachesEachDirectionIndependently) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  const SpineBend target{30 * kDeg, -15 * kDeg, 25 * kDeg};
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r = distribute_spine_bend(model(), layout(), target, whole, q);
  EXPECT_FALSE(r.saturated);
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(sum(q, d, 0, 16), target[d], 1e-12) << d;
    EXPECT_NEAR(r.achieved[d], target[d], 1e-12) << d;
  }
  // Each direction's pattern is the one it has alone.
  for (int d = 0; d < 3; ++d) {
    SpineBend alone;
    alone[d] = target[d];
    Eigen::VectorXd single = busy_posture();
    distribute_spine_bend(model(), layout(), alone, whole, single);
    for (int i = 0; i < kSpineJoints; ++i) EXPECT_EQ(q[dof(i, d)], single[dof(i, d)]) << d;
  }
}

// ---- limits: saturation and redistribution ----

TEST_F(SpineTest, BendBeyondTheRangeSaturatesEveryJointAtItsLimit) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  Eigen::VectorXd q = busy_posture();
  const SpineBend target{120 * kDeg, -150 * kDeg, 100 * kDeg};
  const SpineBendResult r = distribute_spine_bend(model(), layout(), target, whole, q);
  EXPECT_TRUE(r.saturated);
  SpineBend limits;
  for (int i = 0; i <= 16; ++i) {
    EXPECT_EQ(q[dof(i, 0)], upper(i, 0)) << i;
    EXPECT_EQ(q[dof(i, 1)], lower(i, 1)) << i;
    EXPECT_EQ(q[dof(i, 2)], upper(i, 2)) << i;
    limits.forward += upper(i, 0);
    limits.lateral += lower(i, 1);
    limits.axial += upper(i, 2);
  }
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(r.achieved[d], limits[d], 1e-12) << d;
  EXPECT_NEAR(limits.forward, 96.9 * kDeg, 1e-9);  // the figure's v1..v17 flexion range
}

TEST_F(SpineTest, SaturatedJointsPassOnlyTheirExcessToTheOthers) {
  // An initiator fall-off makes the initiator's neighbours reach their limits first.
  SpineDistribution local = spine_distribution("whole_spine");
  local.initiator = 2;
  local.spread = 6.0;
  const double target = 60 * kDeg;  // below the 71.1 deg the joints v1..v8 can take together
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r = distribute_spine_bend(model(), layout(), {target, 0, 0}, local, q);
  EXPECT_FALSE(r.saturated);
  EXPECT_NEAR(sum(q, 0, 0, 16), target, 1e-12);
  expect_within_limits(q);
  int at_limit = 0;
  double free_scale = -1.0;
  for (int i = 0; i <= 7; ++i) {
    const double spread = 1.0 - std::abs(i - 2) / 6.0;
    const double weight = upper(i, 0) * spread;
    if (q[dof(i, 0)] == upper(i, 0)) {
      ++at_limit;
      continue;
    }
    // The free joints keep their proportions (in alpha), and each moves more than its own share
    // of the target would give, having taken on the clamped joints' excess.
    const double scale = q[dof(i, 0)] / weight;
    if (free_scale < 0) free_scale = scale;
    EXPECT_NEAR(scale, free_scale, 1e-12) << i;
    double total_weight = 0.0;
    for (int j = 0; j <= 7; ++j) total_weight += upper(j, 0) * (1.0 - std::abs(j - 2) / 6.0);
    EXPECT_GT(q[dof(i, 0)], weight / total_weight * target) << i;
  }
  EXPECT_GE(at_limit, 1);
  EXPECT_LE(at_limit, 6);
  for (int i = 8; i <= 16; ++i) EXPECT_EQ(q[dof(i, 0)], 0.0) << i;  // beyond the spread
}

// ---- presets ----

TEST_F(SpineTest, LowerBackMovesOnlyTheLumbarJoints) {
  const SpineDistribution lower_back = spine_distribution("lower_back");
  EXPECT_EQ(lower_back.from, 0);
  EXPECT_EQ(lower_back.to, 5);
  // From a posture with the thoracic spine and the neck bent, incrementally.
  Eigen::VectorXd q = busy_posture();
  distribute_spine_bend(model(), layout(), {0.2, 0.1, 0.2}, spine_distribution("upper_back"), q);
  q[dof(17, 0)] = 0.3;
  const Eigen::VectorXd before = q;
  SpineDistribution incremental = lower_back;
  incremental.zero_interpolation = false;
  const SpineBendResult r =
      distribute_spine_bend(model(), layout(), {30 * kDeg, 0, 0}, incremental, q);
  EXPECT_NEAR(r.achieved.forward, 30 * kDeg, 1e-12);
  for (int i = 0; i <= 5; ++i) EXPECT_GT(q[dof(i, 0)], 0.0) << i;
  for (int i = 6; i < kSpineJoints; ++i) {
    for (int d = 0; d < 3; ++d) EXPECT_EQ(q[dof(i, d)], before[dof(i, d)]) << i << " " << d;
  }
  expect_non_spine_unchanged(before, q);
  // From the zero posture, the joints outside the range are straightened instead.
  const SpineBendResult z =
      distribute_spine_bend(model(), layout(), {30 * kDeg, 0, 0}, lower_back, q);
  EXPECT_NEAR(z.achieved.forward, 30 * kDeg, 1e-12);
  for (int i = 6; i < kSpineJoints; ++i) {
    for (int d = 0; d < 3; ++d) EXPECT_EQ(q[dof(i, d)], 0.0) << i << " " << d;
  }
  expect_non_spine_unchanged(before, q);
}

TEST_F(SpineTest, UpperBackMovesOnlyTheThoracicJoints) {
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r = distribute_spine_bend(model(), layout(), {0, 20 * kDeg, 0},
                                                  spine_distribution("upper_back"), q);
  EXPECT_NEAR(r.achieved.lateral, 20 * kDeg, 1e-12);
  for (int i = 0; i < kSpineJoints; ++i) {
    if (i >= 6 && i <= 16) {
      EXPECT_GT(q[dof(i, 1)], 0.0) << i;
    } else {
      EXPECT_EQ(q[dof(i, 1)], 0.0) << i;
    }
  }
}

TEST_F(SpineTest, NeckCurlStartsInTheNeckAndTapersIntoTheUpperBack) {
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r = distribute_spine_bend(model(), layout(), {40 * kDeg, 0, 0},
                                                  spine_distribution("neck_curl"), q);
  EXPECT_NEAR(r.achieved.forward, 40 * kDeg, 1e-12);
  for (int i = 0; i < 14; ++i) EXPECT_EQ(q[dof(i, 0)], 0.0) << i;
  // The neck moves most, and each joint's fraction of its range falls off 1, 3/4, 1/2, 1/4.
  for (int i = 14; i < 17; ++i) EXPECT_GT(q[dof(17, 0)], q[dof(i, 0)]) << i;
  const double neck_fraction = q[dof(17, 0)] / upper(17, 0);
  for (int i = 14; i <= 17; ++i) {
    EXPECT_NEAR(q[dof(i, 0)] / upper(i, 0), neck_fraction * (1.0 - (17 - i) / 4.0), 1e-12) << i;
  }
}

// ---- initiator, spread and resistor ----

TEST_F(SpineTest, SmallSpreadMovesTheInitiatorMostAndNothingBeyondTheSpread) {
  SpineDistribution local = spine_distribution("whole_spine");
  local.initiator = 2;
  local.spread = 3.0;
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r = distribute_spine_bend(model(), layout(), {20 * kDeg, 0, 0}, local, q);
  EXPECT_NEAR(r.achieved.forward, 20 * kDeg, 1e-12);
  for (int i = 0; i <= 4; ++i) {
    EXPECT_GT(q[dof(i, 0)], 0.0) << i;
    if (i != 2) {
      EXPECT_GT(q[dof(2, 0)], q[dof(i, 0)]) << i;
    }
  }
  for (int i = 5; i < kSpineJoints; ++i) EXPECT_EQ(q[dof(i, 0)], 0.0) << i;
}

TEST_F(SpineTest, FullResistanceHoldsTheResistorStill) {
  SpineDistribution resisted = spine_distribution("whole_spine");
  resisted.resistor = 5;
  resisted.resistance = 1.0;
  Eigen::VectorXd q = busy_posture();
  const SpineBendResult r =
      distribute_spine_bend(model(), layout(), {20 * kDeg, 0, 0}, resisted, q);
  EXPECT_NEAR(r.achieved.forward, 20 * kDeg, 1e-12);
  EXPECT_EQ(q[dof(5, 0)], 0.0);
  // The neighbours are damped, less than the resistor: with no spread the damping reaches over
  // the 17 active joints, c_i = |i - 5| / 17, so the fractions of range go as |i - 5|.
  const double f16 = q[dof(16, 0)] / upper(16, 0);
  EXPECT_GT(f16, 0.0);
  for (int i = 0; i <= 16; ++i) {
    if (i == 5) continue;
    EXPECT_NEAR(q[dof(i, 0)] / upper(i, 0), f16 * std::abs(i - 5) / 11.0, 1e-12) << i;
  }
  // A bend that clamps the far joints is still taken by the others, never by the resistor.
  const SpineBendResult big =
      distribute_spine_bend(model(), layout(), {60 * kDeg, 0, 0}, resisted, q);
  EXPECT_FALSE(big.saturated);
  EXPECT_NEAR(big.achieved.forward, 60 * kDeg, 1e-12);
  EXPECT_EQ(q[dof(5, 0)], 0.0);
  EXPECT_EQ(q[dof(16, 0)], upper(16, 0));
  expect_within_limits(q);
}

TEST_F(SpineTest, PartialResistanceKeepsThatFractionOfTheShare) {
  SpineDistribution resisted = spine_distribution("whole_spine");
  resisted.resistor = 8;
  resisted.resistance = 0.5;
  resisted.spread = 4.0;
  resisted.initiator = 8;
  SpineDistribution free = resisted;
  free.resistor = -1;
  Eigen::VectorXd q = busy_posture();
  Eigen::VectorXd q_free = busy_posture();
  distribute_spine_bend(model(), layout(), {0, 0, 10 * kDeg}, resisted, q);
  distribute_spine_bend(model(), layout(), {0, 0, 10 * kDeg}, free, q_free);
  // q_i / q_free_i = c_i times a common factor, so its ratios between joints are those of the
  // damping c_i = 1 - 0.5 max(0, 1 - |i - 8| / 4): the resistor keeps half its share.
  const double c8 = 0.5, c7 = 1.0 - 0.5 * 0.75, c6 = 1.0 - 0.5 * 0.5;
  EXPECT_NEAR((q[dof(8, 2)] / q_free[dof(8, 2)]) / (q[dof(6, 2)] / q_free[dof(6, 2)]), c8 / c6,
              1e-12);
  EXPECT_NEAR((q[dof(7, 2)] / q_free[dof(7, 2)]) / (q[dof(6, 2)] / q_free[dof(6, 2)]), c7 / c6,
              1e-12);
  EXPECT_NEAR(sum(q, 2, 0, 16), 10 * kDeg, 1e-12);
}

// ---- zero interpolation off: increments ----

TEST_F(SpineTest, IncrementalBendDistributesOnlyTheIncrement) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  SpineDistribution incremental = whole;
  incremental.zero_interpolation = false;
  Eigen::VectorXd q = busy_posture();
  distribute_spine_bend(model(), layout(), {30 * kDeg, 10 * kDeg, 0}, whole, q);
  q[dof(17, 0)] = 0.4;  // the neck, outside the range
  const Eigen::VectorXd start = q;
  const SpineBendResult r =
      distribute_spine_bend(model(), layout(), {40 * kDeg, 10 * kDeg, 0}, incremental, q);
  EXPECT_NEAR(r.achieved.forward, 40 * kDeg, 1e-12);
  EXPECT_EQ(q[dof(17, 0)], 0.4);
  // The increment goes by the room each joint has left: upper - current.
  double room = 0.0;
  for (int i = 0; i <= 16; ++i) room += upper(i, 0) - start[dof(i, 0)];
  for (int i = 0; i <= 16; ++i) {
    const double expected = (upper(i, 0) - start[dof(i, 0)]) / room * 10 * kDeg;
    EXPECT_NEAR(q[dof(i, 0)] - start[dof(i, 0)], expected, 1e-14) << i;
    // The lateral total was already reached: those joints do not move at all.
    EXPECT_EQ(q[dof(i, 1)], start[dof(i, 1)]) << i;
  }
  // The same target again changes nothing, bit for bit.
  const Eigen::VectorXd once = q;
  const SpineBendResult again =
      distribute_spine_bend(model(), layout(), {40 * kDeg, 10 * kDeg, 0}, incremental, q);
  EXPECT_TRUE(q == once);
  EXPECT_FALSE(again.saturated);
  // An increment back towards zero uses the room below: current - lower.
  distribute_spine_bend(model(), layout(), {-5 * kDeg, 10 * kDeg, 0}, incremental, q);
  EXPECT_NEAR(sum(q, 0, 0, 16), -5 * kDeg, 1e-12);
  expect_within_limits(q);
  expect_non_spine_unchanged(start, q);
}

TEST_F(SpineTest, IncrementalBendPastTheRangeSaturatesAtTheLimits) {
  SpineDistribution incremental = spine_distribution("lower_back");
  incremental.zero_interpolation = false;
  incremental.spread = 2.0;
  Eigen::VectorXd q = busy_posture();
  distribute_spine_bend(model(), layout(), {10 * kDeg, 0, 0}, incremental, q);
  const SpineBendResult r =
      distribute_spine_bend(model(), layout(), {90 * kDeg, 0, 0}, incremental, q);
  EXPECT_TRUE(r.saturated);
  // Spread 2 about v3: only v2..v4 have a share, and they end at their limits.
  for (int i = 1; i <= 3; ++i) EXPECT_EQ(q[dof(i, 0)], upper(i, 0)) << i;
  for (int i : {0, 4, 5}) EXPECT_EQ(q[dof(i, 0)], 0.0) << i;
  EXPECT_NEAR(r.achieved.forward, upper(1, 0) + upper(2, 0) + upper(3, 0), 1e-12);
}

// ---- the linear basis ----

// Central differences of distribute_spine_bend with respect to each direction of the target.
Eigen::MatrixXd numeric_basis(const Model& model, const SpineLayout& layout,
                              const SpineBend& target, const SpineDistribution& distribution,
                              const Eigen::VectorXd& q0) {
  const double h = 1e-7;
  Eigen::MatrixXd B(model.ndofs(), 3);
  for (int d = 0; d < 3; ++d) {
    SpineBend plus = target, minus = target;
    plus[d] += h;
    minus[d] -= h;
    Eigen::VectorXd qp = q0, qm = q0;
    distribute_spine_bend(model, layout, plus, distribution, qp);
    distribute_spine_bend(model, layout, minus, distribution, qm);
    B.col(d) = (qp - qm) / (2 * h);
  }
  return B;
}

TEST_F(SpineTest, BasisMatchesFiniteDifferences) {
  SpineDistribution resisted = spine_distribution("whole_spine");
  resisted.spread = 7.0;
  resisted.initiator = 6;
  resisted.resistor = 10;
  resisted.resistance = 0.6;
  SpineDistribution clamping = spine_distribution("whole_spine");
  clamping.spread = 6.0;
  const struct {
    const char* name;
    SpineDistribution distribution;
    SpineBend target;
  } cases[] = {
      {"whole_spine", spine_distribution("whole_spine"), {30 * kDeg, -12 * kDeg, 20 * kDeg}},
      {"resisted", resisted, {-15 * kDeg, 8 * kDeg, -30 * kDeg}},
      {"neck_curl", spine_distribution("neck_curl"), {20 * kDeg, 25 * kDeg, -10 * kDeg}},
      {"some joints clamped", clamping, {60 * kDeg, 5 * kDeg, -5 * kDeg}},
  };
  for (const auto& c : cases) {
    const Eigen::VectorXd q0 = busy_posture();
    const Eigen::MatrixXd B = spine_bend_basis(model(), layout(), c.target, c.distribution);
    const Eigen::MatrixXd N = numeric_basis(model(), layout(), c.target, c.distribution, q0);
    EXPECT_LT((B - N).cwiseAbs().maxCoeff(), 1e-7) << c.name;
    // Unsaturated: each column spreads a unit bend over its direction's DOFs only.
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(B.col(d).sum(), 1.0, 1e-12) << c.name << " " << d;
      for (int i = 0; i < kSpineJoints; ++i) {
        for (int e = 0; e < 3; ++e) {
          if (e != d) {
            EXPECT_EQ(B(dof(i, e), d), 0.0) << c.name;
          }
        }
      }
    }
  }
}

TEST_F(SpineTest, BasisOfAnIncrementalBendMatchesFiniteDifferencesFromThePosture) {
  SpineDistribution incremental = spine_distribution("whole_spine");
  incremental.zero_interpolation = false;
  Eigen::VectorXd q0 = busy_posture();
  distribute_spine_bend(model(), layout(), {20 * kDeg, 5 * kDeg, -5 * kDeg},
                        spine_distribution("lower_back"), q0);
  const SpineBend target{35 * kDeg, -10 * kDeg, 15 * kDeg};
  Eigen::MatrixXd B(model().ndofs(), 3);
  spine_bend_basis(model(), layout(), target, incremental, q0, B);
  const Eigen::MatrixXd N = numeric_basis(model(), layout(), target, incremental, q0);
  EXPECT_LT((B - N).cwiseAbs().maxCoeff(), 1e-7);
}

TEST_F(SpineTest, BasisOfAZeroTargetUsesThePositiveWeightsAndOfASaturatedOneIsZero) {
  const SpineDistribution whole = spine_distribution("whole_spine");
  const Eigen::MatrixXd B = spine_bend_basis(model(), layout(), {}, whole);
  double range = 0.0;
  for (int i = 0; i <= 16; ++i) range += upper(i, 0);
  for (int i = 0; i <= 16; ++i) EXPECT_NEAR(B(dof(i, 0), 0), upper(i, 0) / range, 1e-15) << i;
  const Eigen::MatrixXd S = spine_bend_basis(model(), layout(), {2.0, 0, 0}, whole);
  EXPECT_EQ(S.col(0).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(S.col(1).sum(), 1.0, 1e-12);
}

// ---- no allocation ----

TEST_F(SpineTest, DistributionAndBasisAllocateNothing) {
  SpineDistribution incremental = spine_distribution("whole_spine");
  incremental.zero_interpolation = false;
  incremental.resistor = 4;
  incremental.resistance = 0.5;
  incremental.spread = 5.0;
  Eigen::VectorXd q = busy_posture();
  const SpineDistribution whole = spine_distribution("whole_spine");
  Eigen::MatrixXd B(model().ndofs(), 3);
  const long before = testing::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int step = 1; step <= 10; ++step) {
    const SpineBend target{step * 9 * kDeg, -step * 2 * kDeg, step * 3 * kDeg};
    distribute_spine_bend(model(), layout(), target, whole, q);
    distribute_spine_bend(model(), layout(), target, incremental, q);
    spine_bend_basis(model(), layout(), target, incremental, q, B);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace stance
