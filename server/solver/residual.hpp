#pragma once
/// Residuals of constraints and their Jacobians with respect to the DOFs: the Goal module of
/// Zhao & Badler, kept separate from the figure. Free functions; no allocation.

#include <string_view>

#include <Eigen/Core>

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "solver/constraint.hpp"

namespace stance {

/// Scratch the residual Jacobians need, sized from a model once.
struct ResidualScratch {
  explicit ResidualScratch(const Model& model) : J_com(3, model.ndofs()) {}
  Eigen::Matrix3Xd J_com;   ///< 3 x ndofs centre-of-mass Jacobian
  bool com_cached = false;  ///< whether J_com holds for the current posture
  /// Forgets the cached Jacobian; call whenever the posture (forward kinematics) changes.
  void invalidate() { com_cached = false; }
};

/// How far a constraint is from its goal, in natural units.
struct ConstraintError {
  double position = 0.0;  ///< distance error, m (0 for purely angular kinds)
  double angle = 0.0;     ///< angular error, rad (0 for purely positional kinds)
};

/// Throws FieldError if the constraint is malformed: unknown site or DOF id, non-finite target,
/// non-unit axis or rotation, negative or non-finite weight or length scale, or a dof_mask of the
/// wrong size. The field is `prefix.member`, or `prefix[index].member` when index >= 0
/// ("constraints[2].target"). Allocates nothing unless it throws.
void validate_constraint(const Model& model, const Constraint& c, std::string_view prefix,
                         int index = -1);

/// Unweighted residual r_c (residual_size(c.kind) rows) from the last forward_kinematics and
/// center_of_mass.
void constraint_residual(const Model& model, const Data& data, const Constraint& c,
                         Eigen::Ref<Eigen::VectorXd> r);

/// As constraint_residual_jacobian, for a J that is already zero: only the columns of DOFs the
/// constraint depends on are written (the solver zeroes its whole Jacobian stack at once).
void constraint_residual_jacobian_zeroed(const Model& model, const Data& data, const Constraint& c,
                                         ResidualScratch& scratch, Eigen::Ref<Eigen::VectorXd> r,
                                         Eigen::Ref<Eigen::MatrixXd> J, double scale = 1.0);

/// The Jacobian alone (times `scale`) into a J that is already zero, as above.
void constraint_jacobian_zeroed(const Model& model, const Data& data, const Constraint& c,
                                ResidualScratch& scratch, Eigen::Ref<Eigen::MatrixXd> J,
                                double scale = 1.0);

/// Unweighted residual and its Jacobian times `scale` (rows x ndofs, overwritten; columns
/// outside the constraint's DOF mask are zero). Needs forward_kinematics and center_of_mass.
/// Reuses the COM Jacobian cached in `scratch` (call scratch.invalidate() after the posture
/// changes). No allocation.
void constraint_residual_jacobian(const Model& model, const Data& data, const Constraint& c,
                                  ResidualScratch& scratch, Eigen::Ref<Eigen::VectorXd> r,
                                  Eigen::Ref<Eigen::MatrixXd> J, double scale = 1.0);

/// The error of a constraint given its unweighted residual.
ConstraintError constraint_error(const Model& model, const Constraint& c,
                                 const Eigen::Ref<const Eigen::VectorXd>& r);

}  // namespace stance
