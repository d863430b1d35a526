#pragma once
/// The IK solve: find the posture q minimising
///     E(q) = sum_c w_c |r_c(q)|^2  +  mu sum_j rho_j^2 (q_j - q0_j)^2
/// subject to the joint limits lower <= q <= upper, starting from (and warm-started at) data.q.
/// The second term is the optional posture term preferring the starting pose q0; rho_j are the
/// per-DOF rigidities of Zhao & Badler (>= 1: a stiff DOF moves less).
///
/// Two methods behind this one interface: damped least squares (Levenberg-Marquardt) with a box
/// active set, and the paper's variable-metric method (BFGS with joint limits as bounds, after
/// Zhao & Badler). Both take options in and return a result with a status; neither allocates
/// once the workspace has grown to the problem's size.

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "solver/constraint.hpp"
#include "solver/residual.hpp"

namespace stance {

enum class SolverMethod { kLevenbergMarquardt, kBfgs };

/// Why a solve ended.
enum class SolveStatus {
  kConverged,       ///< every active constraint within tolerance
  kMinimum,         ///< a (possibly local) minimum with goals unmet: conflicting or unreachable
  kStalled,         ///< no further decrease could be made (numerical limit)
  kIterationLimit,  ///< max_iterations reached
  kTimeLimit,       ///< max_seconds reached
};

const char* to_string(SolveStatus status);
const char* to_string(SolverMethod method);

struct SolverOptions {
  SolverMethod method = SolverMethod::kLevenbergMarquardt;  ///< which minimiser
  int max_iterations = 200;              ///< outer iterations (LM steps or BFGS line searches)
  double max_seconds = 0.05;             ///< wall-clock cap, s
  double position_tolerance = 1e-4;      ///< a distance error counts as met below this, m
  double angle_tolerance = 1e-3;         ///< an angular error counts as met below this, rad
  double posture_weight = 0.0;           ///< mu >= 0, weight of the posture term, m^2 per rad^2
  std::vector<double> rigidity;          ///< rho_j > 0 per DOF; empty = all 1
  std::vector<std::uint8_t> frozen;      ///< per DOF, 1 = this solve must not move it; empty = none
  double initial_damping = 1e-4;         ///< LM damping lambda at the start, m^2 per rad^2
  double min_relative_decrease = 1e-10;  ///< a step decreasing E by less than this is "no progress"
};

/// Error of one constraint after the solve.
struct ConstraintReport {
  double position_error = 0.0;  ///< m
  double angle_error = 0.0;     ///< rad
  double energy = 0.0;          ///< w_c |r_c|^2
  bool satisfied = false;       ///< within both tolerances (or weight 0)
};

struct SolveResult {
  SolveStatus status = SolveStatus::kConverged;             ///< why it ended
  SolverMethod method = SolverMethod::kLevenbergMarquardt;  ///< which minimiser ran
  int iterations = 0;                                       ///< outer iterations taken
  int evaluations = 0;                                      ///< forward-kinematics evaluations
  double initial_energy = 0.0;  ///< E at the start (constraints + posture)
  double energy = 0.0;          ///< E at the returned posture
  double seconds = 0.0;         ///< wall time of the solve
  bool nonfinite_recovered =
      false;  ///< a non-finite value appeared and the last good pose was kept
  std::vector<ConstraintReport> constraints;  ///< one per constraint, in input order
};

/// Buffers of a solve, sized from the model and grown (never shrunk) to the largest problem.
struct SolverWorkspace {
  explicit SolverWorkspace(const Model& model, int max_rows = 48);
  /// Grows the row-sized buffers to at least `rows` (allocates only when growing).
  void reserve(int rows, int nconstraints);

  ResidualScratch scratch;    ///< site / COM Jacobians
  Eigen::VectorXd r;          ///< [rows] weighted residual stack sqrt(w) r
  Eigen::VectorXd r_raw;      ///< [rows] unweighted residuals at the linearized posture
  Eigen::VectorXd r_eval;     ///< [rows] unweighted residuals of the last energy evaluation
  Eigen::VectorXd J_storage;  ///< capacity for the weighted Jacobian stack
  /// The weighted Jacobian stack, rows x ndofs with no padding (leading dimension = rows), so
  /// that it is one contiguous block however many rows the problem has.
  Eigen::Map<Eigen::MatrixXd> jacobian(int rows) {
    return Eigen::Map<Eigen::MatrixXd>(J_storage.data(), rows, q.size());
  }
  Eigen::MatrixXd A;     ///< [rows x rows] LM normal matrix (dual form)
  Eigen::VectorXd y;     ///< [rows] LM dual variable
  Eigen::MatrixXd G;     ///< [rows x rows] J diag(1 / rho^2) J^T, lower triangle
  bool G_valid = false;  ///< whether G belongs to the current linearisation
  Eigen::MatrixXd JL;    ///< [rows x rows] G over the free DOFs of an LM step
  Eigen::VectorXd q0, q, q_trial, dq, dq_fixed, lambda_inv, rigidity2, grad, grad_trial, d;
  Eigen::MatrixXd H;                ///< [ndofs x ndofs] BFGS inverse-Hessian approximation
  Eigen::VectorXd Hy;               ///< [ndofs] BFGS scratch
  std::vector<std::uint8_t> fixed;  ///< [ndofs] DOF held at a bound in this step
  std::vector<int> row_of;          ///< [constraints] first residual row of each constraint
};

/// Checks every constraint (validate_constraint, with field "constraints[i]") and the options;
/// throws FieldError before anything is changed.
void validate_problem(const Model& model, std::span<const Constraint> constraints,
                      const SolverOptions& options);

/// Solves from data.q (clamped into the limits first) and leaves the best posture found in
/// data.q with forward kinematics and centre of mass up to date. Never produces NaN, never
/// leaves the joint limits, never runs past max_iterations or max_seconds (checked between
/// iterations, after the first: one iteration always runs). Throws FieldError for malformed input
/// (see validate_problem), changing nothing.
void solve(const Model& model, Data& data, std::span<const Constraint> constraints,
           const SolverOptions& options, SolverWorkspace& workspace, SolveResult& result);

/// Convenience form that allocates its own workspace and result.
SolveResult solve(const Model& model, Data& data, std::span<const Constraint> constraints,
                  const SolverOptions& options = {});

}  // namespace stance
