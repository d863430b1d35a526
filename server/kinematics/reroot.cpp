#include "kinematics/reroot.hpp"

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"

namespace stance {

void set_root(const Model& model, Data& data, int site, const Pose& X_W_root) {
  if (site < -1 || site >= model.nsites()) {
    throw FieldError("site", "unknown site id " + std::to_string(site));
  }
  if (!X_W_root.R.allFinite() || !X_W_root.p.allFinite()) {
    throw FieldError("root_pose", "not finite");
  }
  data.root_site = site;
  data.X_W_root = X_W_root;
  data.root_segment = site >= 0 ? model.site_segment[site] : model.root_segment;

  // Breadth-first walk of the undirected segment tree from the root segment: each joint met is
  // walked away from the root, forwards if we arrive at its parent, in reverse if at its child.
  data.joint_order.clear();
  data.segment_order.clear();
  data.segment_up_joint[data.root_segment] = -1;
  data.segment_order.push_back(data.root_segment);
  for (std::size_t head = 0; head < data.segment_order.size(); ++head) {
    const int s = data.segment_order[head];
    for (int j : model.segment_adjacent_joints[s]) {
      if (j == data.segment_up_joint[s]) continue;
      const bool reversed = model.joint_child[j] == s;
      const int other = reversed ? model.joint_parent[j] : model.joint_child[j];
      data.joint_reversed[j] = reversed ? 1 : 0;
      data.joint_distal[j] = other;
      data.segment_up_joint[other] = j;
      data.joint_order.push_back(j);
      data.segment_order.push_back(other);
    }
  }
  STANCE_ASSERT(static_cast<int>(data.segment_order.size()) == model.nsegments());

  // Subtree masses, leaves first.
  for (int s = 0; s < model.nsegments(); ++s) data.subtree_mass[s] = model.segment_mass[s];
  for (int i = model.nsegments() - 1; i > 0; --i) {
    const int s = data.segment_order[i];
    const int j = data.segment_up_joint[s];
    const int proximal = data.joint_reversed[j] ? model.joint_child[j] : model.joint_parent[j];
    data.subtree_mass[proximal] += data.subtree_mass[s];
  }

  forward_kinematics(model, data);
  center_of_mass(model, data);
}

void reroot(const Model& model, Data& data, int site) {
  if (site < -1 || site >= model.nsites()) {
    throw FieldError("site", "unknown site id " + std::to_string(site));
  }
  const Pose X_W_new = site >= 0 ? site_pose(model, data, site) : data.X_WS[model.root_segment];
  set_root(model, data, site, X_W_new);
}

}  // namespace stance
