#include "solver/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "solver/problem_evaluator.hpp"

namespace stance {

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged:
      return "converged";
    case SolveStatus::kMinimum:
      return "minimum";
    case SolveStatus::kStalled:
      return "stalled";
    case SolveStatus::kIterationLimit:
      return "iteration_limit";
    case SolveStatus::kTimeLimit:
      return "time_limit";
  }
  return "unknown";
}

const char* to_string(SolverMethod method) {
  switch (method) {
    case SolverMethod::kLevenbergMarquardt:
      return "lm";
    case SolverMethod::kBfgs:
      return "bfgs";
  }
  return "unknown";
}

SolverWorkspace::SolverWorkspace(const Model& model, int max_rows) : scratch(model) {
  const int n = model.ndofs();
  q0.setZero(n);
  q.setZero(n);
  q_trial.setZero(n);
  dq.setZero(n);
  dq_fixed.setZero(n);
  lambda_inv.setZero(n);
  rigidity2.setOnes(n);
  grad.setZero(n);
  grad_trial.setZero(n);
  d.setZero(n);
  H.setZero(n, n);
  Hy.setZero(n);
  fixed.assign(n, 0);
  reserve(max_rows, 16);
}

void SolverWorkspace::reserve(int rows, int nconstraints) {
  const int n = static_cast<int>(q.size());
  if (r.size() < rows) {
    r.setZero(rows);
    r_raw.setZero(rows);
    r_eval.setZero(rows);
    y.setZero(rows);
    J_storage.setZero(static_cast<Eigen::Index>(rows) * n);
    G.setZero(rows, rows);
    JL.setZero(rows, rows);
    A.setZero(rows, rows);
  }
  if (static_cast<int>(row_of.capacity()) < nconstraints) row_of.reserve(nconstraints);
}

void validate_problem(const Model& model, std::span<const Constraint> constraints,
                      const SolverOptions& options) {
  for (std::size_t i = 0; i < constraints.size(); ++i) {
    validate_constraint(model, constraints[i], "constraints", static_cast<int>(i));
  }
  if (options.max_iterations < 0) throw FieldError("max_iterations", "must be >= 0");
  if (!(options.max_seconds > 0.0) || !std::isfinite(options.max_seconds)) {
    throw FieldError("max_seconds", "must be a finite number > 0");
  }
  if (!(options.position_tolerance > 0.0) || !(options.angle_tolerance > 0.0)) {
    throw FieldError("tolerance", "must be > 0");
  }
  if (!std::isfinite(options.posture_weight) || options.posture_weight < 0.0) {
    throw FieldError("posture_weight", "must be a finite number >= 0");
  }
  if (!options.rigidity.empty()) {
    if (static_cast<int>(options.rigidity.size()) != model.ndofs()) {
      throw FieldError("rigidity", "needs one value per dof");
    }
    for (std::size_t k = 0; k < options.rigidity.size(); ++k) {
      if (!std::isfinite(options.rigidity[k]) || !(options.rigidity[k] > 0.0)) {
        throw FieldError("rigidity[" + std::to_string(k) + "]", "must be a finite number > 0");
      }
    }
  }
  if (!options.frozen.empty() && static_cast<int>(options.frozen.size()) != model.ndofs()) {
    throw FieldError("frozen", "needs one flag per dof");
  }
  if (!(options.initial_damping > 0.0) || !std::isfinite(options.initial_damping)) {
    throw FieldError("initial_damping", "must be a finite number > 0");
  }
}

namespace detail {

ProblemEvaluator::ProblemEvaluator(const Model& model, Data& data,
                                   std::span<const Constraint> constraints,
                                   const SolverOptions& options, SolverWorkspace& ws)
    : model_(model),
      data_(data),
      constraints_(constraints),
      options_(options),
      ws_(ws),
      start_(std::chrono::steady_clock::now()),
      mu_(options.posture_weight) {
  for (const Constraint& c : constraints) {
    rows_ += residual_size(c.kind);
    needs_com_ = needs_com_ || c.kind == ConstraintKind::kComOverPoint ||
                 c.kind == ConstraintKind::kComAtPoint;
  }
  ws.reserve(rows_, static_cast<int>(constraints.size()));
  ws.row_of.clear();
  for (int i = 0, row = 0; i < static_cast<int>(constraints.size()); ++i) {
    ws.row_of.push_back(row);
    row += residual_size(constraints[i].kind);
  }
  for (int k = 0; k < model.ndofs(); ++k) {
    const double rho = options.rigidity.empty() ? 1.0 : options.rigidity[k];
    ws.rigidity2[k] = rho * rho;
  }
  // Start from the current posture, made finite and feasible.
  ws.q0 = data.q;
  for (int k = 0; k < model.ndofs(); ++k) {
    if (!std::isfinite(ws.q0[k])) ws.q0[k] = model.dof_rest[k];
  }
  clamp(ws.q0);
  ws.q = ws.q0;
}

double ProblemEvaluator::energy_at(const Eigen::VectorXd& q) {
  data_.q = q;
  forward_kinematics(model_, data_);
  if (needs_com_) center_of_mass(model_, data_);
  ++evaluations_;
  double energy = 0.0;
  for (std::size_t i = 0; i < constraints_.size(); ++i) {
    const Constraint& c = constraints_[i];
    auto r = ws_.r_eval.segment(ws_.row_of[i], residual_size(c.kind));
    constraint_residual(model_, data_, c, r);
    energy += c.weight * r.squaredNorm();
  }
  if (mu_ > 0.0) {
    energy += mu_ * (ws_.rigidity2.array() * (q - ws_.q0).array().square()).sum();
  }
  return std::isfinite(energy) ? energy : std::numeric_limits<double>::infinity();
}

void ProblemEvaluator::linearize() {
  ws_.scratch.invalidate();  // the posture changed since the cached Jacobians were made
  auto J = ws_.jacobian(rows_);
  J.setZero();  // one contiguous clear; each constraint then writes its path columns
  for (std::size_t i = 0; i < constraints_.size(); ++i) {
    const Constraint& c = constraints_[i];
    const int at = ws_.row_of[i];
    const int m = residual_size(c.kind);
    const double sw = std::sqrt(c.weight);
    constraint_jacobian_zeroed(model_, data_, c, ws_.scratch, J.middleRows(at, m), sw);
    ws_.r.segment(at, m) = sw * ws_.r_eval.segment(at, m);
  }
  // The residuals are those energy_at computed at this same posture.
  ws_.r_raw.head(rows_) = ws_.r_eval.head(rows_);
  ws_.G_valid = false;
}

void ProblemEvaluator::gradient(const Eigen::VectorXd& q, Eigen::VectorXd& grad) const {
  grad.noalias() = 2.0 * ws_.jacobian(rows_).transpose() * ws_.r.head(rows_);
  if (mu_ > 0.0) {
    grad.array() += 2.0 * mu_ * ws_.rigidity2.array() * (q - ws_.q0).array();
  }
}

void ProblemEvaluator::clamp(Eigen::VectorXd& q) const {
  for (int k = 0; k < model_.ndofs(); ++k) {
    q[k] = std::clamp(q[k], model_.dof_lower[k], model_.dof_upper[k]);
  }
}

bool ProblemEvaluator::report_trial(SolveResult& result) {
  if (!fill_reports(ws_.r_eval, result)) return false;
  ws_.r_raw.head(rows_) = ws_.r_eval.head(rows_);
  return true;
}

bool ProblemEvaluator::report(SolveResult& result) const { return fill_reports(ws_.r_raw, result); }

bool ProblemEvaluator::fill_reports(const Eigen::VectorXd& residuals, SolveResult& result) const {
  bool all = true;
  for (std::size_t i = 0; i < constraints_.size(); ++i) {
    const Constraint& c = constraints_[i];
    const auto r = residuals.segment(ws_.row_of[i], residual_size(c.kind));
    const ConstraintError e = constraint_error(model_, c, r);
    ConstraintReport& rep = result.constraints[i];
    rep.position_error = e.position;
    rep.angle_error = e.angle;
    rep.energy = c.weight * r.squaredNorm();
    rep.satisfied = c.weight == 0.0 || (e.position <= options_.position_tolerance &&
                                        e.angle <= options_.angle_tolerance);
    all = all && rep.satisfied;
  }
  return all;
}

bool ProblemEvaluator::stop_before_iteration(SolveResult& result) {
  if (report(result)) {
    result.status = SolveStatus::kConverged;
  } else if (result.iterations >= options_.max_iterations) {
    result.status = SolveStatus::kIterationLimit;
  } else if (result.iterations > 0 && out_of_time()) {
    // At least one iteration whatever the clock says: a solve continued in capped passes (the
    // scene's settling) then always gets somewhere.
    result.status = SolveStatus::kTimeLimit;
  } else {
    return false;
  }
  return true;
}

double ProblemEvaluator::return_to(const Eigen::VectorXd& q, SolveResult& result) {
  const double energy = energy_at(q);
  linearize();
  report(result);
  return energy;
}

bool ProblemEvaluator::out_of_time() const { return seconds() >= options_.max_seconds; }

double ProblemEvaluator::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace detail

void solve(const Model& model, Data& data, std::span<const Constraint> constraints,
           const SolverOptions& options, SolverWorkspace& workspace, SolveResult& result) {
  validate_problem(model, constraints, options);
  detail::ProblemEvaluator ev(model, data, constraints, options, workspace);
  result.constraints.resize(constraints.size());
  result.method = options.method;
  result.nonfinite_recovered = !data.q.allFinite();
  if (options.method == SolverMethod::kBfgs) {
    detail::minimize_bfgs(ev, result);
  } else {
    detail::minimize_levenberg_marquardt(ev, result);
  }
  // The minimisers leave data at their best posture, linearized there.
  STANCE_ASSERT(data.q.allFinite());
  ev.report(result);
  result.evaluations = ev.evaluations();
  result.seconds = ev.seconds();
}

SolveResult solve(const Model& model, Data& data, std::span<const Constraint> constraints,
                  const SolverOptions& options) {
  SolverWorkspace workspace(model);
  SolveResult result;
  solve(model, data, constraints, options, workspace, result);
  return result;
}

}  // namespace stance
