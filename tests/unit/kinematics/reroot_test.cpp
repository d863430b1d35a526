#include "kinematics/reroot.hpp"

#include <gtest/gtest.h>

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

double max_world_change(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  double worst = 0.0;
  for (std::size_t s = 0; s < a.size(); ++s) {
    worst = std::max(worst, (a[s].p - b[s].p).norm());
    worst = std::max(worst, (a[s].R - b[s].R).norm());
  }
  return worst;
}

TEST(Reroot, MovesNothingOnRandomFiguresAndPostures) {
  std::mt19937 rng(3);
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    const Model model = build_model(testing::make_random_figure(seed));
    Data data(model);
    data.q = testing::random_posture(model, rng);
    forward_kinematics(model, data);
    const std::vector<Pose> before = data.X_WS;
    for (int site = -1; site < model.nsites(); ++site) {
      reroot(model, data, site);
      EXPECT_LE(max_world_change(before, data.X_WS), 1e-12) << "rooted at site " << site;
    }
  }
}

TEST(Reroot, HumanFootSwitchMovesNoSegmentAndComesBack) {
  const Model model = testing::human_model();
  std::mt19937 rng(9);
  Data data(model);
  data.q = testing::random_posture(model, rng);
  forward_kinematics(model, data);
  const std::vector<Pose> before = data.X_WS;
  const Vec3 com_before = center_of_mass(model, data);
  // Left -> right -> pelvis -> left, then FK again under the new root: the second path.
  for (const char* site : {"right_ball", "pelvis_centre", "left_ball"}) {
    reroot(model, data, model.site_id(site));
    EXPECT_LE(max_world_change(before, data.X_WS), 1e-12) << site;
    EXPECT_LE((data.p_W_com - com_before).norm(), 1e-12) << site;
  }
  EXPECT_EQ(data.root_site, model.site_id("left_ball"));
}

TEST(Reroot, ChangesTheTraversalNotTheModel) {
  const Model model = testing::human_model();
  Data data(model);
  const int knee = model.joint_id("knee_left");
  const int knee_right = model.joint_id("knee_right");
  EXPECT_TRUE(data.joint_reversed[knee]);  // rooted at the left foot: walked shank -> thigh
  EXPECT_FALSE(data.joint_reversed[knee_right]);
  reroot(model, data, model.site_id("right_ball"));
  EXPECT_FALSE(data.joint_reversed[knee]);
  EXPECT_TRUE(data.joint_reversed[knee_right]);
  // The root's subtree is the whole figure.
  EXPECT_NEAR(data.subtree_mass[data.root_segment], model.total_mass, 1e-12);
}

TEST(Reroot, RejectsAnUnknownSite) {
  const Model model = testing::human_model();
  Data data(model);
  EXPECT_THROW(reroot(model, data, model.nsites()), FieldError);
  EXPECT_THROW(reroot(model, data, -2), FieldError);
}

}  // namespace
}  // namespace stance
