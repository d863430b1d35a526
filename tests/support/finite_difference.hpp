#pragma once
/// Central finite differences of site poses and the centre of mass, for checking Jacobians.

#include <Eigen/Geometry>

#include "kinematics/center_of_mass.hpp"
#include "kinematics/data.hpp"
#include "kinematics/forward_kinematics.hpp"

namespace stance::testing {

/// 6 x ndofs numerical Jacobian of a site (linear rows, then world angular velocity rows).
inline Eigen::Matrix<double, 6, Eigen::Dynamic> numeric_site_jacobian(const Model& model, Data data,
                                                                      int site, double h = 1e-6) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.ndofs());
  const Eigen::VectorXd q = data.q;
  for (int k = 0; k < model.ndofs(); ++k) {
    data.q = q;
    data.q[k] += h;
    forward_kinematics(model, data);
    const Pose plus = site_pose(model, data, site);
    data.q[k] = q[k] - h;
    forward_kinematics(model, data);
    const Pose minus = site_pose(model, data, site);
    J.col(k).head<3>() = (plus.p - minus.p) / (2 * h);
    const Eigen::AngleAxisd w(plus.R * minus.R.transpose());
    J.col(k).tail<3>() = w.axis() * w.angle() / (2 * h);
  }
  return J;
}

/// 3 x ndofs numerical Jacobian of the whole-body centre of mass.
inline Eigen::Matrix3Xd numeric_com_jacobian(const Model& model, Data data, double h = 1e-6) {
  Eigen::Matrix3Xd J(3, model.ndofs());
  const Eigen::VectorXd q = data.q;
  for (int k = 0; k < model.ndofs(); ++k) {
    data.q = q;
    data.q[k] += h;
    forward_kinematics(model, data);
    const Vec3 plus = center_of_mass(model, data);
    data.q[k] = q[k] - h;
    forward_kinematics(model, data);
    const Vec3 minus = center_of_mass(model, data);
    J.col(k) = (plus - minus) / (2 * h);
  }
  return J;
}

/// |A - B| / max(|B|, 1), Frobenius.
template <typename A, typename B>
double relative_error(const A& a, const B& b) {
  return (a - b).norm() / std::max(b.norm(), 1.0);
}

}  // namespace stance::testing
