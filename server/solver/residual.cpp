#include "solver/residual.hpp"

#include <algorithm>
#include <cmath>

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/jacobian.hpp"

namespace stance {
namespace {

Mat3 skew(const Vec3& v) {
  Mat3 K;
  K << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return K;
}

// Two unit vectors orthogonal to the unit vector n (and to each other).
void orthonormal_basis(const Vec3& n, Vec3& b1, Vec3& b2) {
  const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  b1 = n.cross(helper).normalized();
  b2 = n.cross(b1);
}

// Quaternion error q_err = q_goal^-1 q_site with non-negative scalar part.
Quat orientation_error(const Mat3& R_W_goal, const Mat3& R_W_site) {
  Quat q_err(R_W_goal.transpose() * R_W_site);
  if (q_err.w() < 0.0) q_err.coeffs() = -q_err.coeffs();
  return q_err;
}

// The end effector's frame: the site's axes, at the constraint's point on the site.
Pose effector_pose(const Model& model, const Data& data, const Constraint& c) {
  Pose X = site_pose(model, data, c.site);
  X.p += X.R * c.site_point;
  return X;
}

bool uses_site(ConstraintKind kind) {
  return kind != ConstraintKind::kComOverPoint && kind != ConstraintKind::kComAtPoint &&
         kind != ConstraintKind::kDofValue;
}

bool uses_axis(ConstraintKind kind) {
  return kind == ConstraintKind::kAxisAlign || kind == ConstraintKind::kAim ||
         kind == ConstraintKind::kPointOnPlane || kind == ConstraintKind::kPointOnLine;
}

// 2 asin(min(1, x)): the angle whose chord (2 sin(angle / 2)) is 2x.
double chord_angle(double half_chord) { return 2.0 * std::asin(std::min(1.0, half_chord)); }

}  // namespace

void validate_constraint(const Model& model, const Constraint& c, std::string_view prefix,
                         int index) {
  auto fail = [&](const char* member, const std::string& problem) {
    std::string field(prefix);
    if (index >= 0) field += "[" + std::to_string(index) + "]";
    throw FieldError(field + "." + member, problem);
  };
  auto unit = [](const Vec3& v) { return v.allFinite() && std::abs(v.norm() - 1.0) <= 1e-6; };
  if (uses_site(c.kind) && (c.site < 0 || c.site >= model.nsites())) {
    fail("site", "unknown site id " + std::to_string(c.site));
  }
  if (c.kind == ConstraintKind::kDofValue) {
    if (c.dof < 0 || c.dof >= model.ndofs()) fail("dof", "unknown dof id " + std::to_string(c.dof));
    if (!std::isfinite(c.dof_target)) fail("target", "not a finite number");
  }
  if (!c.target_position.allFinite()) fail("target", "not finite");
  if (!c.site_point.allFinite()) fail("site_point", "not finite");
  if (!c.target_rotation.allFinite() ||
      !(c.target_rotation.transpose() * c.target_rotation).isApprox(Mat3::Identity(), 1e-6) ||
      c.target_rotation.determinant() < 0.0) {
    fail("orientation", "not a finite rotation");
  }
  if (uses_axis(c.kind) && !unit(c.target_axis)) fail("axis", "not a unit vector");
  if ((c.kind == ConstraintKind::kAxisAlign || c.kind == ConstraintKind::kAim) &&
      !unit(c.site_axis)) {
    fail("site_axis", "not a unit vector");
  }
  if (!std::isfinite(c.weight) || c.weight < 0.0) fail("weight", "must be a finite number >= 0");
  if (!std::isfinite(c.length_scale) || c.length_scale <= 0.0) {
    fail("length_scale", "must be a finite number > 0");
  }
  if (!c.dof_mask.empty() && static_cast<int>(c.dof_mask.size()) != model.ndofs()) {
    fail("dofs", "mask has " + std::to_string(c.dof_mask.size()) + " entries, the figure has " +
                     std::to_string(model.ndofs()) + " dofs");
  }
}

void constraint_residual(const Model& model, const Data& data, const Constraint& c,
                         Eigen::Ref<Eigen::VectorXd> r) {
  switch (c.kind) {
    case ConstraintKind::kComOverPoint:
      r[0] = data.p_W_com.x() - c.target_position.x();
      r[1] = data.p_W_com.z() - c.target_position.z();
      return;
    case ConstraintKind::kComAtPoint:
      r.head<3>() = data.p_W_com - c.target_position;
      return;
    case ConstraintKind::kDofValue:
      r[0] = data.q[c.dof] - c.dof_target;
      return;
    default:
      break;
  }
  const Pose X_WSite = effector_pose(model, data, c);
  switch (c.kind) {
    case ConstraintKind::kPosition:
      r.head<3>() = X_WSite.p - c.target_position;
      return;
    case ConstraintKind::kOrientation:
    case ConstraintKind::kPose: {
      const Quat q_err = orientation_error(c.target_rotation, X_WSite.R);
      const int at = c.kind == ConstraintKind::kPose ? 3 : 0;
      if (at == 3) r.head<3>() = X_WSite.p - c.target_position;
      r.segment<3>(at) = 2.0 * c.length_scale * q_err.vec();
      return;
    }
    case ConstraintKind::kAxisAlign:
      r.head<3>() = c.length_scale * (X_WSite.R * c.site_axis - c.target_axis);
      return;
    case ConstraintKind::kAim: {
      const Vec3 v = c.target_position - X_WSite.p;
      const double len = v.norm();
      if (len < 1e-9) {
        r.head<3>().setZero();  // the target is at the site: every direction points at it
        return;
      }
      r.head<3>() = c.length_scale * (v / len - X_WSite.R * c.site_axis);
      return;
    }
    case ConstraintKind::kPointOnPlane:
      r[0] = c.target_axis.dot(X_WSite.p - c.target_position);
      return;
    case ConstraintKind::kPointOnLine: {
      Vec3 b1, b2;
      orthonormal_basis(c.target_axis, b1, b2);
      const Vec3 d = X_WSite.p - c.target_position;
      r[0] = b1.dot(d);
      r[1] = b2.dot(d);
      return;
    }
    default:
      STANCE_ASSERT(false);
  }
}

namespace {

// Calls f(k, v, w) for every DOF k between the root and `segment`, with v the linear velocity of
// the world point p_W and w the angular velocity that a unit rate of DOF k gives the segment.
template <typename F>
inline void for_each_path_dof(const Model& model, const Data& data, int segment, const Vec3& p_W,
                              F&& f) {
  for (int s = segment; data.segment_up_joint[s] >= 0;) {
    const int j = data.segment_up_joint[s];
    const bool reversed = data.joint_reversed[j] != 0;
    const int begin = model.dof_begin[j];
    const double sign = reversed ? -1.0 : 1.0;
    for (int k = begin; k < begin + model.dof_count[j]; ++k) {
      const double* a = data.dof_axis_W.data() + 3 * k;
      const Vec3 u(sign * a[0], sign * a[1], sign * a[2]);
      if (model.dof_kind[k] == DofKind::kRotation) {
        const double* o = data.dof_anchor_W.data() + 3 * k;
        const double dx = p_W.x() - o[0], dy = p_W.y() - o[1], dz = p_W.z() - o[2];
        f(k, Vec3(u.y() * dz - u.z() * dy, u.z() * dx - u.x() * dz, u.x() * dy - u.y() * dx), u);
      } else {
        f(k, u, Vec3::Zero());
      }
    }
    s = reversed ? model.joint_child[j] : model.joint_parent[j];
  }
}

// J_k = Mv v_k (+ Mw w_k when Angular) for every DOF k on the path, with fixed-size M-row maps.
template <int M, bool Angular>
inline void fill_path_columns(const Model& model, const Data& data, int segment, const Vec3& p_W,
                              const Eigen::Matrix<double, 6, 3>& Mv,
                              const Eigen::Matrix<double, 6, 3>& Mw,
                              Eigen::Ref<Eigen::MatrixXd> J) {
  const Eigen::Matrix<double, M, 3> mv = Mv.topRows<M>();
  const Eigen::Matrix<double, M, 3> mw = Mw.topRows<M>();
  for_each_path_dof(model, data, segment, p_W, [&](int k, const Vec3& v, const Vec3& w) {
    Eigen::Matrix<double, M, 1> col = mv * v;
    if constexpr (Angular) col.noalias() += mw * w;
    for (int i = 0; i < M; ++i) J(i, k) = col[i];
  });
}

}  // namespace

void constraint_residual_jacobian(const Model& model, const Data& data, const Constraint& c,
                                  ResidualScratch& scratch, Eigen::Ref<Eigen::VectorXd> r,
                                  Eigen::Ref<Eigen::MatrixXd> J, double scale) {
  J.setZero();
  constraint_residual_jacobian_zeroed(model, data, c, scratch, r, J, scale);
}

void constraint_residual_jacobian_zeroed(const Model& model, const Data& data, const Constraint& c,
                                         ResidualScratch& scratch, Eigen::Ref<Eigen::VectorXd> r,
                                         Eigen::Ref<Eigen::MatrixXd> J, double scale) {
  constraint_residual(model, data, c, r);
  constraint_jacobian_zeroed(model, data, c, scratch, J, scale);
}

void constraint_jacobian_zeroed(const Model& model, const Data& data, const Constraint& c,
                                ResidualScratch& scratch, Eigen::Ref<Eigen::MatrixXd> J,
                                double scale) {
  const int m = residual_size(c.kind);
  switch (c.kind) {
    case ConstraintKind::kComOverPoint:
    case ConstraintKind::kComAtPoint:
      if (!scratch.com_cached) com_jacobian(model, data, scratch.J_com);
      scratch.com_cached = true;
      if (c.kind == ConstraintKind::kComAtPoint) {
        J.topRows<3>() = scale * scratch.J_com;
      } else {
        J.row(0) = scale * scratch.J_com.row(0);
        J.row(1) = scale * scratch.J_com.row(2);
      }
      break;
    case ConstraintKind::kDofValue:
      J(0, c.dof) = scale;
      break;
    default: {
      // Every site kind's Jacobian is J_k = Mv v_k + Mw w_k, column by column along the path,
      // with (v_k, w_k) the site's linear and angular velocity per unit rate of DOF k.
      const Pose X_WSite = effector_pose(model, data, c);
      Eigen::Matrix<double, 6, 3> Mv = Eigen::Matrix<double, 6, 3>::Zero();
      Eigen::Matrix<double, 6, 3> Mw = Eigen::Matrix<double, 6, 3>::Zero();
      switch (c.kind) {
        case ConstraintKind::kPosition:
          Mv.topRows<3>().setIdentity();
          break;
        case ConstraintKind::kOrientation:
        case ConstraintKind::kPose: {
          // d vec(q_err) = 1/2 (w I - [vec]x) R_goal^T omega.
          const Quat q_err = orientation_error(c.target_rotation, X_WSite.R);
          const int at = c.kind == ConstraintKind::kPose ? 3 : 0;
          if (at == 3) Mv.topRows<3>().setIdentity();
          Mw.middleRows<3>(at) = c.length_scale *
                                 (q_err.w() * Mat3::Identity() - skew(q_err.vec())) *
                                 c.target_rotation.transpose();
          break;
        }
        case ConstraintKind::kAxisAlign:
          // d(R a) = omega x (R a) = -[R a]x omega.
          Mw.topRows<3>() = -c.length_scale * skew(X_WSite.R * c.site_axis);
          break;
        case ConstraintKind::kAim: {
          const Vec3 v = c.target_position - X_WSite.p;
          const double len = v.norm();
          if (len < 1e-9) return;  // degenerate: the residual is zero, so is its Jacobian
          // d(v / |v|) = -(I - n n^T) / |v| d p;  d(R a) = -[R a]x omega.
          const Vec3 n = v / len;
          Mv.topRows<3>() = (Mat3::Identity() - n * n.transpose()) * (-c.length_scale / len);
          Mw.topRows<3>() = c.length_scale * skew(X_WSite.R * c.site_axis);
          break;
        }
        case ConstraintKind::kPointOnPlane:
          Mv.row(0) = c.target_axis.transpose();
          break;
        case ConstraintKind::kPointOnLine: {
          Vec3 b1, b2;
          orthonormal_basis(c.target_axis, b1, b2);
          Mv.row(0) = b1.transpose();
          Mv.row(1) = b2.transpose();
          break;
        }
        default:
          STANCE_ASSERT(false);
      }
      Mv *= scale;
      Mw *= scale;
      const int segment = model.site_segment[c.site];
      switch (m) {
        case 1:
          fill_path_columns<1, false>(model, data, segment, X_WSite.p, Mv, Mw, J);
          break;
        case 2:
          fill_path_columns<2, false>(model, data, segment, X_WSite.p, Mv, Mw, J);
          break;
        case 3:
          if (c.kind == ConstraintKind::kPosition) {  // the common case: J_k = scale v_k
            for_each_path_dof(model, data, segment, X_WSite.p,
                              [&](int k, const Vec3& v, const Vec3&) {
                                for (int i = 0; i < 3; ++i) J(i, k) = scale * v[i];
                              });
          } else {
            fill_path_columns<3, true>(model, data, segment, X_WSite.p, Mv, Mw, J);
          }
          break;
        case 6:
          fill_path_columns<6, true>(model, data, segment, X_WSite.p, Mv, Mw, J);
          break;
        default:
          STANCE_ASSERT(false);
      }
    }
  }
  if (!c.dof_mask.empty()) {
    for (int k = 0; k < model.ndofs(); ++k) {
      if (!c.dof_mask[k]) J.col(k).setZero();
    }
  }
}

ConstraintError constraint_error(const Model& model, const Constraint& c,
                                 const Eigen::Ref<const Eigen::VectorXd>& r) {
  ConstraintError e;
  const double rn = r.norm();
  switch (c.kind) {
    case ConstraintKind::kOrientation:
      e.angle = chord_angle(rn / (2.0 * c.length_scale));
      break;
    case ConstraintKind::kPose:
      e.position = r.head<3>().norm();
      e.angle = chord_angle(r.segment<3>(3).norm() / (2.0 * c.length_scale));
      break;
    case ConstraintKind::kAxisAlign:
    case ConstraintKind::kAim:
      e.angle = chord_angle(rn / (2.0 * c.length_scale));
      break;
    case ConstraintKind::kDofValue:
      (model.dof_kind[c.dof] == DofKind::kRotation ? e.angle : e.position) = rn;
      break;
    default:
      e.position = rn;
  }
  return e;
}

}  // namespace stance
