// Forward kinematics, centre of mass and the Jacobians allocate nothing once Data is built:
// checked twice, by Eigen's run-time malloc guard and by counting operator new.
#include <gtest/gtest.h>

#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/jacobian.hpp"
#include "support/allocation_counter.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

TEST(KinematicsAllocation, NoHeapAllocationAfterDataIsBuilt) {
  const Model model = testing::human_model();
  Data data(model);
  std::mt19937 rng(1);
  const Eigen::VectorXd q = testing::random_posture(model, rng);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.ndofs());
  Eigen::Matrix3Xd J_com(3, model.ndofs());
  const int site = model.site_id("right_fingertip");
  const long before = testing::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 10; ++i) {
    data.q = q;
    forward_kinematics(model, data);
    center_of_mass(model, data);
    site_jacobian(model, data, site, J);
    com_jacobian(model, data, J_com);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace stance
