#include "kinematics/center_of_mass.hpp"

#include <gtest/gtest.h>

#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

TEST(CenterOfMass, IsTheMassWeightedMeanOfTheSegmentsUnderAnyRooting) {
  std::mt19937 rng(21);
  const Model model = build_model(testing::make_random_figure(5));
  Data data(model);
  for (int site = -1; site < model.nsites(); site += 3) {
    data.q = testing::random_posture(model, rng);
    forward_kinematics(model, data);
    reroot(model, data, site);
    Vec3 sum = Vec3::Zero();
    for (int s = 0; s < model.nsegments(); ++s) {
      sum += model.segment_mass[s] * (data.X_WS[s] * model.segment_com[s]);
    }
    EXPECT_LE((center_of_mass(model, data) - sum / model.total_mass).norm(), 1e-12);
  }
}

TEST(CenterOfMass, HumanRestPostureIsAtTypicalHeight) {
  const Model model = testing::human_model();
  Data data(model);
  EXPECT_NEAR(model.total_mass, 73.0, 0.1);
  EXPECT_NEAR(data.p_W_com.y(), 0.563 * 1.75, 0.02);
  EXPECT_NEAR(data.p_W_com.x(), 0.0, 1e-9);  // left-right symmetric
}

}  // namespace
}  // namespace stance
