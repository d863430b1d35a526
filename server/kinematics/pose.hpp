#pragma once
/// A rigid transform as a rotation matrix and a translation, the one spatial type of the core.
///
/// Frame notation (written once, used everywhere): `X_AB` is the pose of frame B in frame A, so
/// `p_A = X_AB * p_B`; `R_AB` and `p_AB` are its rotation and the position of B's origin in A.
/// `X_AC = X_AB * X_BC`. W is the world, S a segment, J a joint frame, Site a site frame.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stance {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Rigid transform X_AB: `R` is R_AB (orthonormal, det +1), `p` is p_AB in metres.
struct Pose {
  Mat3 R = Mat3::Identity();  ///< rotation of B in A
  Vec3 p = Vec3::Zero();      ///< origin of B in A, m

  static Pose identity() { return Pose{}; }
  /// X_AB * X_BC = X_AC.
  Pose operator*(const Pose& X_BC) const { return Pose{R * X_BC.R, R * X_BC.p + p}; }
  /// p_A = X_AB * p_B.
  Vec3 operator*(const Vec3& p_B) const { return R * p_B + p; }
  /// X_BA.
  Pose inverse() const {
    Pose X_BA;
    X_BA.R = R.transpose();
    X_BA.p = -(X_BA.R * p);
    return X_BA;
  }
};

}  // namespace stance
