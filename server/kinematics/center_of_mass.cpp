#include "kinematics/center_of_mass.hpp"

namespace stance {

const Vec3& center_of_mass(const Model& model, Data& data) {
  // Each segment's own mass moment, then sums toward the root, leaves first.
  for (int s = 0; s < model.nsegments(); ++s) {
    data.subtree_mc_W[s] = model.segment_mass[s] * (data.X_WS[s] * model.segment_com[s]);
  }
  for (int i = model.nsegments() - 1; i > 0; --i) {
    const int s = data.segment_order[i];
    const int j = data.segment_up_joint[s];
    const int proximal = data.joint_reversed[j] ? model.joint_child[j] : model.joint_parent[j];
    data.subtree_mc_W[proximal] += data.subtree_mc_W[s];
  }
  data.p_W_com = data.subtree_mc_W[data.root_segment] / model.total_mass;
  return data.p_W_com;
}

}  // namespace stance
