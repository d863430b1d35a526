#include "solver/residual.hpp"

#include <gtest/gtest.h>

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "support/finite_difference.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

Vec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

// One constraint of every kind with random goals.
std::vector<Constraint> every_kind(const Model& model, std::mt19937& rng) {
  const int hand = model.site_id("right_palm");
  const Vec3 target(0.3, 1.2, 0.4);
  const Mat3 R = Eigen::AngleAxisd(1.0, random_unit(rng)).toRotationMatrix();
  std::vector<Constraint> cs;
  auto add = [&](ConstraintKind kind) {
    Constraint c;
    c.kind = kind;
    c.site = hand;
    c.target_position = target;
    c.target_rotation = R;
    c.site_axis = random_unit(rng);
    c.target_axis = random_unit(rng);
    c.dof = model.dof_id("elbow_right.flexion");
    c.dof_target = 0.4;
    c.length_scale = 0.3;
    c.site_point = Vec3(0.02, -0.03, 0.05);  // an end-effector point off the site's origin
    cs.push_back(c);
  };
  for (ConstraintKind k :
       {ConstraintKind::kPosition, ConstraintKind::kOrientation, ConstraintKind::kPose,
        ConstraintKind::kAxisAlign, ConstraintKind::kAim, ConstraintKind::kPointOnPlane,
        ConstraintKind::kPointOnLine, ConstraintKind::kComOverPoint, ConstraintKind::kComAtPoint,
        ConstraintKind::kDofValue}) {
    add(k);
  }
  return cs;
}

TEST(Residual, JacobiansOfEveryKindMatchFiniteDifferences) {
  const Model model = testing::human_model();
  std::mt19937 rng(17);
  Data data(model);
  ResidualScratch scratch(model);
  for (int root : {model.site_id("left_ball"), model.site_id("right_ball")}) {
    for (int trial = 0; trial < 3; ++trial) {
      data.q = testing::random_posture(model, rng);
      forward_kinematics(model, data);
      reroot(model, data, root);
      scratch.invalidate();
      for (const Constraint& c : every_kind(model, rng)) {
        const int m = residual_size(c.kind);
        Eigen::VectorXd r(m), rp(m), rm(m);
        Eigen::MatrixXd J(m, model.ndofs()), J_fd(m, model.ndofs());
        constraint_residual_jacobian(model, data, c, scratch, r, J);
        Data probe = data;
        const double h = 1e-6;
        for (int k = 0; k < model.ndofs(); ++k) {
          probe.q = data.q;
          probe.q[k] += h;
          forward_kinematics(model, probe);
          center_of_mass(model, probe);
          constraint_residual(model, probe, c, rp);
          probe.q[k] -= 2 * h;
          forward_kinematics(model, probe);
          center_of_mass(model, probe);
          constraint_residual(model, probe, c, rm);
          J_fd.col(k) = (rp - rm) / (2 * h);
        }
        EXPECT_LE(testing::relative_error(J, J_fd), 1e-6)
            << "kind " << static_cast<int>(c.kind) << " trial " << trial;
      }
    }
  }
}

TEST(Residual, ErrorsAreInNaturalUnits) {
  const Model model = testing::human_model();
  Data data(model);
  const int hand = model.site_id("right_palm");
  const Pose X = site_pose(model, data, hand);
  Constraint c;
  c.kind = ConstraintKind::kPose;
  c.site = hand;
  c.target_position = X.p + Vec3(0.03, 0.0, 0.04);  // 5 cm away
  c.target_rotation = X.R * Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  Eigen::VectorXd r(6);
  constraint_residual(model, data, c, r);
  const ConstraintError e = constraint_error(model, c, r);
  EXPECT_NEAR(e.position, 0.05, 1e-12);
  EXPECT_NEAR(e.angle, 0.3, 1e-12);

  c.kind = ConstraintKind::kAxisAlign;  // the palm's +Y against a world axis 0.4 rad away
  c.site_axis = Vec3::UnitY();
  c.target_axis = X.R * Eigen::AngleAxisd(0.4, Vec3::UnitX()).toRotationMatrix() * Vec3::UnitY();
  Eigen::VectorXd r3(3);
  constraint_residual(model, data, c, r3);
  EXPECT_NEAR(constraint_error(model, c, r3).angle, 0.4, 1e-12);
}

TEST(Residual, ValidationNamesTheBadField) {
  const Model model = testing::human_model();
  Constraint c;
  c.site = 9999;
  EXPECT_THROW(validate_constraint(model, c, "c"), FieldError);
  c.site = 0;
  c.target_position.x() = std::nan("");
  try {
    validate_constraint(model, c, "constraints", 3);
    FAIL();
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "constraints[3].target");
  }
  c.target_position.setZero();
  c.weight = -1;
  EXPECT_THROW(validate_constraint(model, c, "c"), FieldError);
  c.weight = 1;
  c.kind = ConstraintKind::kAxisAlign;
  c.target_axis = Vec3(0, 2, 0);
  EXPECT_THROW(validate_constraint(model, c, "c"), FieldError);
  c.target_axis = Vec3::UnitY();
  c.dof_mask.assign(3, 1);
  EXPECT_THROW(validate_constraint(model, c, "c"), FieldError);
  c.dof_mask.clear();
  EXPECT_NO_THROW(validate_constraint(model, c, "c"));
}

}  // namespace
}  // namespace stance
