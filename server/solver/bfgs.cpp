// The paper's minimiser: a variable-metric (BFGS) method with joint limits as bounds, after
// Zhao & Badler. DOFs at a bound whose gradient pushes outward form the active set and stay
// put; the inverse-Hessian approximation H acts on the free DOFs and is reset to its scaled
// diagonal diag(gamma / rho^2) when it stops giving descent; a DOF entering or leaving the active
// set only resets its own row and column. Each step is a projected backtracking Armijo line
// search along d = -H g.
#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/problem_evaluator.hpp"

namespace stance::detail {
namespace {

constexpr double kArmijo = 1e-4;
constexpr int kMaxBacktracks = 40;
constexpr double kBoundEps = 1e-12;

bool at_lower(const Model& m, const Eigen::VectorXd& q, int k) {
  return q[k] <= m.dof_lower[k] + kBoundEps;
}
bool at_upper(const Model& m, const Eigen::VectorXd& q, int k) {
  return q[k] >= m.dof_upper[k] - kBoundEps;
}

// H = gamma diag(1 / rho^2) on the free DOFs, 0 on the active ones.
void reset_inverse_hessian(SolverWorkspace& ws, double gamma) {
  ws.H.setZero();
  for (int k = 0; k < ws.H.rows(); ++k) {
    if (!ws.fixed[k]) ws.H(k, k) = gamma / ws.rigidity2[k];
  }
}

}  // namespace

void minimize_bfgs(ProblemEvaluator& ev, SolveResult& result) {
  SolverWorkspace& ws = ev.ws();
  const Model& model = ev.model();
  const SolverOptions& options = ev.options();
  const int n = model.ndofs();
  double energy = ev.energy_at(ws.q);
  ev.linearize();
  ev.gradient(ws.q, ws.grad);
  result.initial_energy = energy;
  result.iterations = 0;
  // First step: at most 0.1 rad on any DOF; then Shanno's scaling from the first curvature pair.
  double gamma = 0.1 / std::max(ws.grad.lpNorm<Eigen::Infinity>(), 1e-12);
  bool scaled = false;
  std::fill(ws.fixed.begin(), ws.fixed.end(), 0);
  reset_inverse_hessian(ws, gamma);
  bool data_at_q = true;
  int slow_steps = 0;
  for (;;) {
    if (ev.stop_before_iteration(result)) break;
    ++result.iterations;
    // Active set: DOFs at a bound with the descent direction pointing out of the box.
    // H keeps its block on the DOFs that stay free: a DOF joining the active set loses its row
    // and column, a released one restarts from its scaled diagonal.
    for (int k = 0; k < n; ++k) {
      const bool active = (!options.frozen.empty() && options.frozen[k]) ||
                          (at_lower(model, ws.q, k) && ws.grad[k] > 0.0) ||
                          (at_upper(model, ws.q, k) && ws.grad[k] < 0.0);
      if (active == static_cast<bool>(ws.fixed[k])) continue;
      ws.fixed[k] = active ? 1 : 0;
      ws.H.row(k).setZero();
      ws.H.col(k).setZero();
      if (!active) ws.H(k, k) = gamma / ws.rigidity2[k];
    }
    // Projected gradient; a constrained stationary point ends the solve.
    for (int k = 0; k < n; ++k) ws.grad_trial[k] = ws.fixed[k] ? 0.0 : ws.grad[k];
    if (ws.grad_trial.lpNorm<Eigen::Infinity>() <= 1e-14 * std::max(1.0, energy)) {
      result.status = SolveStatus::kMinimum;
      break;
    }
    // Search direction d = -H g on the free DOFs; fall back to the scaled gradient if not descent.
    ws.d.noalias() = -ws.H * ws.grad_trial;
    if (!(ws.d.dot(ws.grad_trial) < 0.0)) {
      reset_inverse_hessian(ws, gamma);
      ws.d.noalias() = -ws.H * ws.grad_trial;
    }
    // Projected backtracking line search: x(alpha) = clamp(x + alpha d), accepted on the
    // sufficient decrease E(x(alpha)) <= E + c g^T (x(alpha) - x) (Bertsekas). DOFs that reach a
    // bound stop there and join the active set at the next iteration.
    double trial_energy = std::numeric_limits<double>::infinity();
    bool accepted = false;
    for (int attempt = 0; attempt < 2 && !accepted; ++attempt) {
      if (attempt == 1) {  // H gave no acceptable step: restart from the scaled gradient
        reset_inverse_hessian(ws, gamma);
        ws.d.noalias() = -ws.H * ws.grad_trial;
      }
      double alpha = 1.0;
      for (int b = 0; b < kMaxBacktracks; ++b, alpha *= 0.5) {
        ws.q_trial = ws.q + alpha * ws.d;
        ev.clamp(ws.q_trial);
        trial_energy = ev.energy_at(ws.q_trial);
        data_at_q = false;
        if (!std::isfinite(trial_energy)) {
          result.nonfinite_recovered = true;
          continue;
        }
        const double predicted = ws.grad_trial.dot(ws.q_trial - ws.q);
        if (trial_energy < energy && trial_energy <= energy + kArmijo * predicted) {
          accepted = true;
          break;
        }
      }
    }
    if (!accepted) {
      // No decrease along a descent direction: a minimum to working precision.
      result.status = SolveStatus::kMinimum;
      break;
    }
    const double decrease = (energy - trial_energy) / std::max(energy, 1e-300);
    // Curvature pair s = dq, y = dg on the free DOFs.
    ws.dq = ws.q_trial - ws.q;
    ws.q = ws.q_trial;
    energy = trial_energy;
    ev.linearize();
    data_at_q = true;
    ws.grad_trial = ws.grad;
    ev.gradient(ws.q, ws.grad);
    ws.Hy = ws.grad - ws.grad_trial;  // y
    for (int k = 0; k < n; ++k) {
      if (ws.fixed[k]) ws.Hy[k] = 0.0;
    }
    const double sy = ws.dq.dot(ws.Hy);
    if (sy > 1e-12 * ws.dq.norm() * ws.Hy.norm()) {
      if (!scaled) {
        gamma = sy / ws.Hy.squaredNorm();
        reset_inverse_hessian(ws, gamma);
        scaled = true;
      }
      // H+ = H + (s^T y + y^T H y) / (s^T y)^2 s s^T - (H y s^T + s y^T H) / s^T y.
      ws.d.noalias() = ws.H * ws.Hy;  // H y (d is free again)
      const double yHy = ws.Hy.dot(ws.d);
      const double a = (sy + yHy) / (sy * sy);
      for (int col = 0; col < n; ++col) {  // column by column: no temporaries
        ws.H.col(col) += (a * ws.dq[col] - ws.d[col] / sy) * ws.dq - (ws.dq[col] / sy) * ws.d;
      }
    }
    slow_steps = decrease < options.min_relative_decrease ? slow_steps + 1 : 0;
    if (slow_steps >= 3) {
      result.status = SolveStatus::kMinimum;
      break;
    }
  }
  result.energy = data_at_q ? energy : ev.return_to(ws.q, result);
}

}  // namespace stance::detail
