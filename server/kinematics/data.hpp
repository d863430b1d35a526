#pragma once
/// Data: everything about one posture of a Model that changes — DOF values, the rooting, world
/// transforms, centre-of-mass caches. Built from a Model with every buffer sized once, so the
/// algorithms that fill it never allocate. Many Data can share one Model.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "kinematics/model.hpp"
#include "kinematics/pose.hpp"

namespace stance {

struct Data {
  /// Sizes every buffer from `model`, sets q to the rest values and roots the figure at the
  /// model's default root site with the rest posture standing where the spec places it. FK and
  /// centre of mass are computed, so the Data is ready to read.
  explicit Data(const Model& model);

  Eigen::VectorXd q;  ///< [ndofs] DOF values, rad or m (the posture)

  // ---- rooting: filled by set_root / reroot (reroot.hpp) ----
  int root_site = -1;            ///< site that is fixed in the world; -1 = the model's root segment
  Pose X_W_root;                 ///< world pose of the root site (or root segment when -1)
  int root_segment = 0;          ///< segment carrying the root site
  std::vector<int> joint_order;  ///< [njoints] joints in traversal order away from the root
  std::vector<std::uint8_t> joint_reversed;  ///< [njoints] 1 when walked child -> parent
  std::vector<int> segment_up_joint;  ///< [nsegments] joint toward the root; -1 for root_segment
  std::vector<int> joint_distal;      ///< [njoints] segment on the side away from the root
  std::vector<int> segment_order;     ///< [nsegments] segments in traversal order, root first
  std::vector<double> subtree_mass;   ///< [nsegments] mass of the segment and all beyond it, kg

  // ---- forward_kinematics (forward_kinematics.hpp) ----
  std::vector<Pose> X_WS;         ///< [nsegments] world pose of each segment frame
  std::vector<Vec3> p_WJ;         ///< [njoints] world position of each joint centre, m
  Eigen::Matrix3Xd dof_axis_W;    ///< [3 x ndofs] world direction of each DOF axis (unit)
  Eigen::Matrix3Xd dof_anchor_W;  ///< [3 x ndofs] world point the DOF's rotation axis passes, m
  Eigen::VectorXd dof_cos;        ///< [ndofs] cos(q) (scratch of forward_kinematics)
  Eigen::VectorXd dof_sin;        ///< [ndofs] sin(q) (scratch of forward_kinematics)

  // ---- center_of_mass (center_of_mass.hpp) ----
  std::vector<Vec3> subtree_mc_W;  ///< [nsegments] sum of mass * world CM over the subtree, kg m
  Vec3 p_W_com = Vec3::Zero();     ///< whole-body centre of mass in world, m
};

}  // namespace stance
