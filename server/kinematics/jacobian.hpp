#pragma once
/// Jacobians of sites and of the centre of mass with respect to the DOFs, under the current
/// rooting. Column k is the world-frame velocity caused by a unit rate of DOF k, all other DOFs
/// held. Only DOFs between the root and the point have non-zero columns. No allocation.

#include <Eigen/Core>

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance {

/// 6 x ndofs Jacobian of site `site`: rows 0-2 the linear velocity of the site origin (m per unit
/// DOF), rows 3-5 the angular velocity of the site frame (rad per unit DOF), both in world axes.
/// Needs forward_kinematics. J_WSite must be 6 x ndofs; it is overwritten (zeros off the path).
void site_jacobian(const Model& model, const Data& data, int site,
                   Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J_WSite);

/// 3 x ndofs Jacobian of a point fixed to segment `segment` at world position p_W (linear rows).
void point_jacobian(const Model& model, const Data& data, int segment, const Vec3& p_W,
                    Eigen::Ref<Eigen::Matrix3Xd> J_Wp);

/// 3 x ndofs Jacobian of the whole-body centre of mass, analytic from subtree masses:
/// column k = sign (M_k / M) u_k x (c_k - a_k) for a rotation, sign (M_k / M) u_k for a
/// translation, with M_k, c_k the mass and CM beyond DOF k. Needs forward_kinematics and
/// center_of_mass. J_W_com must be 3 x ndofs; it is overwritten.
void com_jacobian(const Model& model, const Data& data, Eigen::Ref<Eigen::Matrix3Xd> J_W_com);

}  // namespace stance
