#pragma once
/// Whole-body and subtree centres of mass. Free functions over (const Model&, Data&).

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance {

/// Fills data.subtree_mc_W (mass-weighted CM of each rooted subtree) and data.p_W_com from the
/// segment poses of the last forward_kinematics. Returns data.p_W_com (m, world). No allocation.
const Vec3& center_of_mass(const Model& model, Data& data);

}  // namespace stance
