#include "kinematics/data.hpp"

#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"

namespace stance {

Data::Data(const Model& model) {
  const int nseg = model.nsegments();
  const int nj = model.njoints();
  const int nv = model.ndofs();
  q = Eigen::Map<const Eigen::VectorXd>(model.dof_rest.data(), nv);
  joint_order.reserve(nj);
  joint_reversed.assign(nj, 0);
  segment_up_joint.assign(nseg, -1);
  joint_distal.assign(nj, -1);
  segment_order.reserve(nseg);
  subtree_mass.assign(nseg, 0.0);
  X_WS.assign(nseg, Pose{});
  p_WJ.assign(nj, Vec3::Zero());
  dof_axis_W.setZero(3, nv);
  dof_anchor_W.setZero(3, nv);
  dof_cos.setOnes(nv);
  dof_sin.setZero(nv);
  subtree_mc_W.assign(nseg, Vec3::Zero());
  // Stand the rest posture where the spec puts it, then root at the default site in place.
  set_root(model, *this, -1, model.X_W_root_rest);
  if (model.default_root_site >= 0) reroot(model, *this, model.default_root_site);
}

}  // namespace stance
