#pragma once
/// Forward kinematics over the current rooting: the world pose of every segment, joint centre and
/// DOF axis from `data.q`. Free functions over (const Model&, Data&); no allocation.

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance {

/// Fills data.X_WS, data.p_WJ, data.dof_axis_W and data.dof_anchor_W from data.q and the rooting
/// (data.root_site, data.X_W_root). Walks data.joint_order; a reversed joint applies the inverse
/// joint transform. Preconditions: data was built for `model`; q is finite.
void forward_kinematics(const Model& model, Data& data);

/// World pose of site `site` from the last forward_kinematics: X_WSite = X_WS * X_SSite.
Pose site_pose(const Model& model, const Data& data, int site);

/// Local transform of joint j's DOFs at values q: X_J,child = M(q_1) M(q_2) ... (parent to child).
Pose joint_motion(const Model& model, int joint, const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace stance
