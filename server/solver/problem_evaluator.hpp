#pragma once
/// Internal to the solvers: evaluates the energy, residual stack and Jacobian stack of one solve
/// in the workspace, and the per-constraint reports. Not part of the public interface.

#include <chrono>
#include <span>

#include "solver/solver.hpp"

namespace stance::detail {

class ProblemEvaluator {
 public:
  /// Binds a validated problem; sizes the workspace rows and sets q0 from data.q (clamped).
  ProblemEvaluator(const Model& model, Data& data, std::span<const Constraint> constraints,
                   const SolverOptions& options, SolverWorkspace& ws);

  /// Sets data.q = q, runs forward kinematics (and CM if needed) and returns E(q) (residuals in
  /// ws.r_eval). Non-finite results return +infinity.
  double energy_at(const Eigen::VectorXd& q);
  /// Residual stack ws.r and Jacobian stack ws.J at the posture of the last energy_at (whose
  /// residuals it reuses), and marks the LM normal matrix ws.G stale.
  void linearize();
  /// Gradient of E at the linearized posture into `grad`: 2 J^T r + 2 mu rho^2 (q - q0).
  void gradient(const Eigen::VectorXd& q, Eigen::VectorXd& grad) const;
  /// Clamps q into the joint limits.
  void clamp(Eigen::VectorXd& q) const;
  /// Per-constraint reports at the linearized posture; true when every constraint is satisfied.
  bool report(SolveResult& result) const;
  /// The same at the posture of the last energy_at. When true, it also makes that posture the
  /// linearized one for reporting (ws.r_raw), without computing the Jacobian.
  bool report_trial(SolveResult& result);
  /// The checks at the top of every iteration: sets result.status and returns true when every
  /// goal is met (at the linearized posture), the iteration cap is reached or time is up.
  bool stop_before_iteration(SolveResult& result);
  /// Evaluates and linearizes at q (after a rejected trial left data elsewhere), refreshes the
  /// reports and returns E(q).
  double return_to(const Eigen::VectorXd& q, SolveResult& result);
  /// Whether the wall-clock cap is exceeded.
  bool out_of_time() const;
  double seconds() const;

  int rows() const { return rows_; }
  const Model& model() const { return model_; }
  Data& data() { return data_; }
  const SolverOptions& options() const { return options_; }
  SolverWorkspace& ws() { return ws_; }
  double posture_weight() const { return mu_; }
  int evaluations() const { return evaluations_; }

 private:
  bool fill_reports(const Eigen::VectorXd& residuals, SolveResult& result) const;

  const Model& model_;
  Data& data_;
  std::span<const Constraint> constraints_;
  const SolverOptions& options_;
  SolverWorkspace& ws_;
  std::chrono::steady_clock::time_point start_;
  int rows_ = 0;
  bool needs_com_ = false;
  double mu_ = 0.0;
  int evaluations_ = 0;
};

/// The two minimisers; each starts from ws.q (already clamped), leaves its best posture in ws.q
/// and in data (forward kinematics evaluated and linearized there), and sets status, iterations,
/// energies and nonfinite_recovered in `result`.
void minimize_levenberg_marquardt(ProblemEvaluator& ev, SolveResult& result);
void minimize_bfgs(ProblemEvaluator& ev, SolveResult& result);

}  // namespace stance::detail
