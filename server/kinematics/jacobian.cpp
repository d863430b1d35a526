#include "kinematics/jacobian.hpp"

namespace stance {
namespace {

// Calls f(dof, sign) for every DOF between `segment` and the root: sign is -1 where the joint is
// walked in reverse (the moving side is its parent, so the DOF's motion is seen inverted).
template <typename F>
inline void for_each_dof_to_root(const Model& model, const Data& data, int segment, F&& f) {
  for (int s = segment; data.segment_up_joint[s] >= 0;) {
    const int j = data.segment_up_joint[s];
    const bool reversed = data.joint_reversed[j] != 0;
    const double sign = reversed ? -1.0 : 1.0;
    const int begin = model.dof_begin[j];
    for (int k = begin; k < begin + model.dof_count[j]; ++k) f(k, sign);
    s = reversed ? model.joint_child[j] : model.joint_parent[j];
  }
}

}  // namespace

void site_jacobian(const Model& model, const Data& data, int site,
                   Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J_WSite) {
  J_WSite.setZero();
  const int segment = model.site_segment[site];
  const Vec3 p_W = data.X_WS[segment] * model.X_SSite[site].p;
  for_each_dof_to_root(model, data, segment, [&](int k, double sign) {
    const Vec3 u = sign * data.dof_axis_W.col(k);
    if (model.dof_kind[k] == DofKind::kRotation) {
      J_WSite.col(k).head<3>() = u.cross(p_W - data.dof_anchor_W.col(k));
      J_WSite.col(k).tail<3>() = u;
    } else {
      J_WSite.col(k).head<3>() = u;
    }
  });
}

void point_jacobian(const Model& model, const Data& data, int segment, const Vec3& p_W,
                    Eigen::Ref<Eigen::Matrix3Xd> J_Wp) {
  J_Wp.setZero();
  for_each_dof_to_root(model, data, segment, [&](int k, double sign) {
    const Vec3 u = sign * data.dof_axis_W.col(k);
    J_Wp.col(k) =
        model.dof_kind[k] == DofKind::kRotation ? Vec3(u.cross(p_W - data.dof_anchor_W.col(k))) : u;
  });
}

void com_jacobian(const Model& model, const Data& data, Eigen::Ref<Eigen::Matrix3Xd> J_W_com) {
  const double inv_mass = 1.0 / model.total_mass;
  for (int j = 0; j < model.njoints(); ++j) {
    // Everything beyond joint j (away from the root) moves with its DOFs.
    const int distal = data.joint_distal[j];
    const double m = data.subtree_mass[distal];
    const Vec3& mc = data.subtree_mc_W[distal];
    const double sign = data.joint_reversed[j] ? -1.0 : 1.0;
    const int begin = model.dof_begin[j];
    for (int k = begin; k < begin + model.dof_count[j]; ++k) {
      const Vec3 u = sign * data.dof_axis_W.col(k);
      J_W_com.col(k) = model.dof_kind[k] == DofKind::kRotation
                           ? Vec3(u.cross(mc - m * data.dof_anchor_W.col(k)) * inv_mass)
                           : Vec3(u * (m * inv_mass));
    }
  }
}

}  // namespace stance
