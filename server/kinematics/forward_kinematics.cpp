#include "kinematics/forward_kinematics.hpp"

#include <cmath>

#include "kinematics/sincos.hpp"

namespace stance {
namespace {

// R <- R * Rot(axis, angle), given cos and sin of the angle; cheap for the +-X/Y/Z axes.
// Columns a, b of R become c a + s b and c b - s a: R <- R * (rotation about the third axis).
[[gnu::always_inline]] inline void rotate_columns(Mat3& R, int a, int b, double c, double s) {
  double* ca = R.data() + 3 * a;
  double* cb = R.data() + 3 * b;
  for (int i = 0; i < 3; ++i) {
    const double x = ca[i], y = cb[i];
    ca[i] = c * x + s * y;
    cb[i] = c * y - s * x;
  }
}

// R <- R * Rot(axis, angle), given cos and sin of the angle; cheap for the +-X/Y/Z axes.
[[gnu::always_inline]] inline void rotate_by(Mat3& R, AxisClass axis_class, double sign,
                                             const Vec3& axis, double c, double s) {
  s *= sign;
  switch (axis_class) {
    case AxisClass::kX:
      rotate_columns(R, 1, 2, c, s);
      return;  // Rx: y' = c y + s z
    case AxisClass::kY:
      rotate_columns(R, 2, 0, c, s);
      return;  // Ry: z' = c z + s x
    case AxisClass::kZ:
      rotate_columns(R, 0, 1, c, s);
      return;  // Rz: x' = c x + s y
    case AxisClass::kGeneral: {
      // Rodrigues: Rot = c I + s [a]x + (1 - c) a a^T (sign is 1 for a general axis).
      Mat3 K;
      K << 0.0, -axis.z(), axis.y(), axis.z(), 0.0, -axis.x(), -axis.y(), axis.x(), 0.0;
      const Mat3 rot = c * Mat3::Identity() + s * K + (1.0 - c) * axis * axis.transpose();
      R = R * rot;
      return;
    }
  }
}

// R (column-major 3 x 3) <- R * Rot(e_axis, angle) for a coordinate axis, given cos and the
// signed sin; the axis's own column is unchanged.
template <int Axis>
[[gnu::always_inline]] inline void rotate_about(double* R, double c, double s) {
  constexpr int a = (Axis + 1) % 3, b = (Axis + 2) % 3;
  for (int i = 0; i < 3; ++i) {
    const double x = R[3 * a + i], y = R[3 * b + i];
    R[3 * a + i] = c * x + s * y;
    R[3 * b + i] = c * y - s * x;
  }
}

// Walks joint j's DOFs from its world frame X_WJ: records each DOF's world axis and anchor and
// returns the child frame X_WC. Scalar code on a local frame, so that the axis written for a DOF
// is never re-read through a wider load than the one that stored it.
[[gnu::always_inline]] inline Pose walk_dofs(const Model& model, Data& data, int j,
                                             const Pose& X_WJ) {
  double R[9], p[3];
  for (int i = 0; i < 9; ++i) R[i] = X_WJ.R.data()[i];
  for (int i = 0; i < 3; ++i) p[i] = X_WJ.p[i];
  const int begin = model.dof_begin[j];
  const int end = begin + model.dof_count[j];
  for (int k = begin; k < end; ++k) {
    double* axis = data.dof_axis_W.data() + 3 * k;
    double* anchor = data.dof_anchor_W.data() + 3 * k;
    for (int i = 0; i < 3; ++i) anchor[i] = p[i];
    const AxisClass axis_class = model.dof_axis_class[k];
    const double sign = model.dof_axis_sign[k];
    const bool rotation = model.dof_kind[k] == DofKind::kRotation;
    const double c = data.dof_cos[k], s = sign * data.dof_sin[k];
    // Constant column indices in every branch keep R in registers.
    switch (axis_class) {
      case AxisClass::kX:
        for (int i = 0; i < 3; ++i) axis[i] = sign * R[i];
        if (rotation) rotate_about<0>(R, c, s);
        break;
      case AxisClass::kY:
        for (int i = 0; i < 3; ++i) axis[i] = sign * R[3 + i];
        if (rotation) rotate_about<1>(R, c, s);
        break;
      case AxisClass::kZ:
        for (int i = 0; i < 3; ++i) axis[i] = sign * R[6 + i];
        if (rotation) rotate_about<2>(R, c, s);
        break;
      case AxisClass::kGeneral: {
        const Vec3& a = model.dof_axis[k];
        for (int i = 0; i < 3; ++i) axis[i] = R[i] * a.x() + R[3 + i] * a.y() + R[6 + i] * a.z();
        if (rotation) {
          Mat3 Rm = Eigen::Map<const Mat3>(R);
          rotate_by(Rm, axis_class, 1.0, a, data.dof_cos[k], data.dof_sin[k]);
          for (int i = 0; i < 9; ++i) R[i] = Rm.data()[i];
        }
        break;
      }
    }
    if (!rotation) {
      for (int i = 0; i < 3; ++i) p[i] += axis[i] * data.q[k];
    }
  }
  Pose X_WC;
  for (int i = 0; i < 9; ++i) X_WC.R.data()[i] = R[i];
  for (int i = 0; i < 3; ++i) X_WC.p[i] = p[i];
  return X_WC;
}

}  // namespace

Pose joint_motion(const Model& model, int joint, const Eigen::Ref<const Eigen::VectorXd>& q) {
  Pose M;
  const int begin = model.dof_begin[joint];
  for (int k = begin; k < begin + model.dof_count[joint]; ++k) {
    if (model.dof_kind[k] == DofKind::kRotation) {
      rotate_by(M.R, model.dof_axis_class[k], model.dof_axis_sign[k], model.dof_axis[k],
                std::cos(q[k]), std::sin(q[k]));
    } else {
      M.p += M.R * model.dof_axis[k] * q[k];
    }
  }
  return M;
}

void forward_kinematics(const Model& model, Data& data) {
  // Sine and cosine of every DOF (unused for translations): the octant polynomials over the whole
  // vector, branch-free so that the compiler vectorises them, then the few angles beyond pi/4
  // again with the reduction.
  const int n = model.ndofs();
  const double* q = data.q.data();
  double* sn = data.dof_sin.data();
  double* cs = data.dof_cos.data();
  for (int k = 0; k < n; ++k) sin_cos_octant(q[k], sn[k], cs[k]);
  for (int k = 0; k < n; ++k) {
    if (!(std::fabs(q[k]) <= 0.785398163397448279)) sin_cos(q[k], sn[k], cs[k]);
  }
  // The root segment hangs from the fixed root site.
  const int root = data.root_segment;
  data.X_WS[root] =
      data.root_site >= 0 ? data.X_W_root * model.X_SSite[data.root_site].inverse() : data.X_W_root;
  // Away from the root, one joint at a time.
  for (int j : data.joint_order) {
    const int parent = model.joint_parent[j];
    const int child = model.joint_child[j];
    if (!data.joint_reversed[j]) {
      // Parent known: X_WC = X_WP X_PJ M(q).
      const Pose& X_WP = data.X_WS[parent];
      const Pose X_WJ = model.joint_offset_is_translation[j]
                            ? Pose{X_WP.R, X_WP.R * model.X_PJ[j].p + X_WP.p}
                            : X_WP * model.X_PJ[j];
      data.p_WJ[j] = X_WJ.p;
      data.X_WS[child] = walk_dofs(model, data, j, X_WJ);
    } else {
      // Child known: X_WJ = X_WC M(q)^-1, X_WP = X_WJ X_PJ^-1; the DOFs are walked from X_WJ.
      Pose M;
      const int begin = model.dof_begin[j];
      for (int k = begin; k < begin + model.dof_count[j]; ++k) {
        if (model.dof_kind[k] == DofKind::kRotation) {
          rotate_by(M.R, model.dof_axis_class[k], model.dof_axis_sign[k], model.dof_axis[k],
                    data.dof_cos[k], data.dof_sin[k]);
        } else {
          M.p += M.R * model.dof_axis[k] * data.q[k];
        }
      }
      const Pose X_WJ = data.X_WS[child] * M.inverse();
      data.p_WJ[j] = X_WJ.p;
      walk_dofs(model, data, j, X_WJ);
      data.X_WS[parent] = model.joint_offset_is_translation[j]
                              ? Pose{X_WJ.R, X_WJ.p - X_WJ.R * model.X_PJ[j].p}
                              : X_WJ * model.X_PJ[j].inverse();
    }
  }
}

Pose site_pose(const Model& model, const Data& data, int site) {
  return data.X_WS[model.site_segment[site]] * model.X_SSite[site];
}

}  // namespace stance
