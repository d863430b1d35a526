#include "kinematics/jacobian.hpp"

#include <gtest/gtest.h>

#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "support/finite_difference.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

// Checks every site Jacobian and the COM Jacobian against central differences at seeded random
// postures, under the given rootings.
void check_jacobians(const Model& model, const std::vector<int>& rootings, std::uint32_t seed,
                     int postures) {
  std::mt19937 rng(seed);
  Data data(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.ndofs());
  Eigen::Matrix3Xd J_com(3, model.ndofs());
  Eigen::Matrix3Xd J_point(3, model.ndofs());
  for (int root : rootings) {
    for (int trial = 0; trial < postures; ++trial) {
      data.q = testing::random_posture(model, rng);
      forward_kinematics(model, data);
      reroot(model, data, root);
      for (int site = 0; site < model.nsites(); ++site) {
        site_jacobian(model, data, site, J);
        const auto J_fd = testing::numeric_site_jacobian(model, data, site);
        EXPECT_LE(testing::relative_error(J, J_fd), 1e-6)
            << "site " << model.site_names[site] << " rooted at " << root;
        // A point Jacobian is the linear part of the site Jacobian at that point.
        point_jacobian(model, data, model.site_segment[site], site_pose(model, data, site).p,
                       J_point);
        EXPECT_LE((J_point - J.topRows<3>()).norm(), 1e-12);
      }
      forward_kinematics(model, data);
      center_of_mass(model, data);
      com_jacobian(model, data, J_com);
      const auto J_com_fd = testing::numeric_com_jacobian(model, data);
      EXPECT_LE(testing::relative_error(J_com, J_com_fd), 1e-6) << "rooted at " << root;
    }
  }
}

TEST(Jacobian, RandomFiguresMatchFiniteDifferencesUnderThreeRootings) {
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    const Model model = build_model(testing::make_random_figure(seed));
    check_jacobians(model, {-1, 0, model.nsites() / 2, model.nsites() - 1}, seed, 3);
  }
}

TEST(Jacobian, HumanFigureMatchesFiniteDifferencesUnderThreeRootings) {
  const Model model = testing::human_model();
  check_jacobians(model,
                  {model.site_id("left_ball"), model.site_id("right_ball"),
                   model.site_id("pelvis_centre"), model.site_id("right_fingertip")},
                  42, 2);
}

TEST(Jacobian, OnlyDofsBetweenTheRootAndTheSiteHaveColumns) {
  const Model model = testing::human_model();
  Data data(model);  // rooted at the left ball
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.ndofs());
  site_jacobian(model, data, model.site_id("right_fingertip"), J);
  // The right knee is not between the left foot and the right hand; the left knee is.
  EXPECT_EQ(J.col(model.dof_id("knee_right.flexion")).norm(), 0.0);
  EXPECT_GT(J.col(model.dof_id("knee_left.flexion")).norm(), 0.1);
  EXPECT_GT(J.col(model.dof_id("elbow_right.flexion")).norm(), 0.1);
  EXPECT_EQ(J.col(model.dof_id("elbow_left.flexion")).norm(), 0.0);
}

}  // namespace
}  // namespace stance
