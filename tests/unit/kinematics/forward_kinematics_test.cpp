#include "kinematics/forward_kinematics.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "kinematics/data.hpp"
#include "kinematics/reroot.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

// World segment poses by a second, independent path: recursion over the spec's tree with Eigen's
// AngleAxis and Translation, rooted at the spec's root segment.
std::vector<Eigen::Isometry3d> reference_poses(const Model& model, const Eigen::VectorXd& q) {
  std::vector<Eigen::Isometry3d> X(model.nsegments());
  Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
  root.linear() = model.X_W_root_rest.R;
  root.translation() = model.X_W_root_rest.p;
  X[model.root_segment] = root;
  for (int j = 0; j < model.njoints(); ++j) {  // parents first
    Eigen::Isometry3d T = X[model.joint_parent[j]];
    T.translate(model.X_PJ[j].p);
    T.rotate(model.X_PJ[j].R);
    for (int k = model.dof_begin[j]; k < model.dof_begin[j] + model.dof_count[j]; ++k) {
      if (model.dof_kind[k] == DofKind::kRotation) {
        T.rotate(Eigen::AngleAxisd(q[k], model.dof_axis[k]));
      } else {
        T.translate(model.dof_axis[k] * q[k]);
      }
    }
    X[model.joint_child[j]] = T;
  }
  return X;
}

TEST(ForwardKinematics, MatchesAnIndependentPathOnRandomFigures) {
  std::mt19937 rng(7);
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const Model model = build_model(testing::make_random_figure(seed));
    Data data(model);
    set_root(model, data, -1, model.X_W_root_rest);
    for (int trial = 0; trial < 5; ++trial) {
      data.q = testing::random_posture(model, rng);
      forward_kinematics(model, data);
      const auto X = reference_poses(model, data.q);
      for (int s = 0; s < model.nsegments(); ++s) {
        EXPECT_LT((data.X_WS[s].p - X[s].translation()).norm(), 1e-12);
        EXPECT_LT((data.X_WS[s].R - X[s].linear()).norm(), 1e-12);
      }
    }
  }
}

TEST(ForwardKinematics, SiteRootingKeepsRelativePoses) {
  // Rooted at a leaf site, the relative pose of any two segments is that of the reference path.
  std::mt19937 rng(11);
  const Model model = build_model(testing::make_random_figure(3));
  Data data(model);  // rooted at the default (leaf) site
  data.q = testing::random_posture(model, rng);
  forward_kinematics(model, data);
  const auto X = reference_poses(model, data.q);
  const Pose X_W0 = data.X_WS[0];
  for (int s = 0; s < model.nsegments(); ++s) {
    const Pose rel = X_W0.inverse() * data.X_WS[s];
    const Eigen::Isometry3d rel_ref = X[0].inverse() * X[s];
    EXPECT_LT((rel.p - rel_ref.translation()).norm(), 1e-12);
    EXPECT_LT((rel.R - rel_ref.linear()).norm(), 1e-12);
  }
  // And the root site stays where it was put.
  const Pose X_root = site_pose(model, data, data.root_site);
  EXPECT_LT((X_root.p - data.X_W_root.p).norm(), 1e-12);
  EXPECT_LT((X_root.R - data.X_W_root.R).norm(), 1e-12);
}

TEST(ForwardKinematics, JointMotionComposesTheJointTransform) {
  std::mt19937 rng(5);
  const Model model = build_model(testing::make_random_figure(4));
  Data data(model);
  set_root(model, data, -1, model.X_W_root_rest);
  data.q = testing::random_posture(model, rng);
  forward_kinematics(model, data);
  for (int j = 0; j < model.njoints(); ++j) {
    const Pose X_WC =
        data.X_WS[model.joint_parent[j]] * model.X_PJ[j] * joint_motion(model, j, data.q);
    EXPECT_LT((X_WC.p - data.X_WS[model.joint_child[j]].p).norm(), 1e-12);
    EXPECT_LT((X_WC.R - data.X_WS[model.joint_child[j]].R).norm(), 1e-12);
  }
}

TEST(ForwardKinematics, RestPostureOfAChainIsWhereTheSpecSaysAndRotatesAsExpected) {
  FigureSpec spec;
  spec.root_segment = "base";
  spec.root_position = Vec3(0, 1, 0);
  spec.segments = {{"base", 1, Vec3::Zero()}, {"arm", 1, Vec3::Zero()}};
  spec.joints = {{"shoulder",
                  "base",
                  "arm",
                  Vec3(0, 0.5, 0),
                  Quat::Identity(),
                  {{"flex", DofKind::kRotation, -Vec3::UnitX(), -3, 3, 0}}}};
  spec.sites = {{"hand", "arm", Vec3(0, -0.6, 0), Quat::Identity()}};
  const Model model = build_model(spec);
  Data data(model);
  EXPECT_LT((site_pose(model, data, 0).p - Vec3(0, 0.9, 0)).norm(), 1e-15);
  // Flexion about -X by 90 degrees swings a hanging arm forward (+Z).
  data.q[0] = M_PI / 2;
  forward_kinematics(model, data);
  EXPECT_LT((site_pose(model, data, 0).p - Vec3(0, 1.5, 0.6)).norm(), 1e-12);
}

}  // namespace
}  // namespace stance
