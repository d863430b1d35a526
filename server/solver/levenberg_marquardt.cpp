// Damped least squares (Levenberg-Marquardt) with a box active set, in the dual form: the normal
// system is rows x rows (about 15 for standing), not ndofs x ndofs (88), because the problem is
// highly redundant. Each step minimises
//     |r + J dq|^2 + sum_j [ mu rho_j^2 (q_j - q0_j + dq_j)^2 + lambda rho_j^2 dq_j^2 ]
// over the DOFs that are not held at a bound, with r and J the weighted stacks.
#include <algorithm>
#include <cmath>

#include "solver/dense_cholesky.hpp"
#include "solver/problem_evaluator.hpp"

namespace stance::detail {
namespace {

constexpr double kMinDamping = 1e-12;
constexpr double kMaxDamping = 1e10;
constexpr int kMaxClampPasses = 6;
constexpr double kMaxStep = 0.2;  // rad (or m) per DOF and iteration

// G -= w J_k J_k^T on the lower triangle (removes DOF k from the normal matrix; w < 0 adds it).
inline void remove_column(const Eigen::Ref<const Eigen::MatrixXd>& J, int k, double w,
                          Eigen::Ref<Eigen::MatrixXd> G) {
  const int m = static_cast<int>(J.rows());
  for (int j = 0; j < m; ++j) {
    const double wj = w * J(j, k);
    if (wj == 0.0) continue;
    for (int i = j; i < m; ++i) G(i, j) -= wj * J(i, k);
  }
}

// The damped step from ws.q into ws.dq, with DOFs that would leave their limits held at the
// bound and the rest re-solved. With s = 1 / (mu + lambda) the normal matrix is s G_free + I,
// G = J diag(1 / rho^2) J^T over the free DOFs: G is made once per linearization, and holding a
// DOF only removes its rank-one term. Returns false if the matrix could not be factored.
bool damped_step(ProblemEvaluator& ev, double lambda) {
  SolverWorkspace& ws = ev.ws();
  const Model& model = ev.model();
  const int n = model.ndofs();
  const int m = ev.rows();
  const double mu = ev.posture_weight();
  const double s = 1.0 / (mu + lambda);
  const std::vector<std::uint8_t>& frozen = ev.options().frozen;
  const auto J = ws.jacobian(m);
  auto G = ws.JL.topLeftCorner(m, m);  // G over the free DOFs of this step
  auto A = ws.A.topLeftCorner(m, m);
  auto e = ws.y.head(m);
  if (!ws.G_valid) {
    // G = J diag(1 / rho^2) J^T, one rank-one term per DOF (lower triangle), once per
    // linearisation: every damping and clamp pass below reuses it.
    auto G_full = ws.G.topLeftCorner(m, m);
    G_full.setZero();
    for (int k = 0; k < n; ++k) remove_column(J, k, -1.0 / ws.rigidity2[k], G_full);
    ws.G_valid = true;
  }
  G.triangularView<Eigen::Lower>() = ws.G.topLeftCorner(m, m);
  // Frozen DOFs, and DOFs at a bound that the descent direction -J^T r pushes outward, start
  // held where they are.
  ws.grad.noalias() = J.transpose() * ws.r.head(m);
  ws.dq_fixed.setZero();
  for (int k = 0; k < n; ++k) {
    const bool held = (!frozen.empty() && frozen[k]) ||
                      (ws.q[k] <= model.dof_lower[k] && ws.grad[k] > 0.0) ||
                      (ws.q[k] >= model.dof_upper[k] && ws.grad[k] < 0.0);
    ws.fixed[k] = held ? 1 : 0;
    if (held) remove_column(J, k, 1.0 / ws.rigidity2[k], G);
  }
  for (int pass = 0; pass < kMaxClampPasses; ++pass) {
    // The step's known part c: the held DOFs' moves and the posture pull -s mu (q - q0).
    bool c_is_zero = true;
    for (int k = 0; k < n; ++k) {
      ws.dq[k] = ws.fixed[k] ? ws.dq_fixed[k] : -s * mu * (ws.q[k] - ws.q0[k]);
      c_is_zero = c_is_zero && ws.dq[k] == 0.0;
    }
    // e = r + J c;  A = s G + I;  y = A^-1 e;  dq = c - s rho^-2 J^T y on the free DOFs.
    e = ws.r.head(m);
    if (!c_is_zero) e.noalias() += J * ws.dq;
    A.triangularView<Eigen::Lower>() = s * G;
    A.diagonal().array() += 1.0;
    if (!cholesky_in_place(A, m)) return false;
    cholesky_solve_in_place(A, m, e);
    ws.grad.noalias() = J.transpose() * e;
    // Hold any DOF the step pushes past a limit at that limit, and solve again for the others.
    bool clipped = false;
    for (int k = 0; k < n; ++k) {
      if (ws.fixed[k]) continue;
      ws.dq[k] -= s / ws.rigidity2[k] * ws.grad[k];
      const double target = ws.q[k] + ws.dq[k];
      if (target < model.dof_lower[k] || target > model.dof_upper[k]) {
        ws.fixed[k] = 1;
        ws.dq_fixed[k] = std::clamp(target, model.dof_lower[k], model.dof_upper[k]) - ws.q[k];
        remove_column(J, k, 1.0 / ws.rigidity2[k], G);
        clipped = true;
      }
    }
    if (!clipped) break;
  }
  return ws.dq.allFinite();
}

}  // namespace

void minimize_levenberg_marquardt(ProblemEvaluator& ev, SolveResult& result) {
  SolverWorkspace& ws = ev.ws();
  const SolverOptions& options = ev.options();
  double energy = ev.energy_at(ws.q);
  ev.linearize();
  result.initial_energy = energy;
  result.iterations = 0;
  double lambda = options.initial_damping;
  bool data_at_q = true;  // data holds the kinematics of ws.q (not of a rejected trial)
  int slow_steps = 0;
  for (;;) {
    if (ev.stop_before_iteration(result)) break;
    ++result.iterations;
    // Far from the goal the linearisation is poor and long steps only slam joints into their
    // limits: while the step moves some DOF by more than kMaxStep, damp harder (Levenberg's
    // trust region), and as a last resort scale it down (the box is convex, so it stays inside).
    bool factored = damped_step(ev, lambda);
    for (int tries = 0; factored && tries < 8; ++tries) {
      const double longest = ws.dq.lpNorm<Eigen::Infinity>();
      if (longest <= kMaxStep) break;
      lambda *= std::min(100.0, 2.0 * (longest / kMaxStep) * (longest / kMaxStep));
      factored = damped_step(ev, lambda);
    }
    if (factored) {
      const double longest = ws.dq.lpNorm<Eigen::Infinity>();
      if (longest > kMaxStep) ws.dq *= kMaxStep / longest;
    }
    if (!factored) {
      result.nonfinite_recovered = result.nonfinite_recovered || !ws.dq.allFinite();
      lambda *= 10.0;
      if (lambda > kMaxDamping) {
        result.status = SolveStatus::kStalled;
        break;
      }
      continue;
    }
    if (ws.dq.lpNorm<Eigen::Infinity>() < 1e-15) {
      result.status = SolveStatus::kMinimum;  // nothing left to move: a constrained minimum
      break;
    }
    ws.q_trial = ws.q + ws.dq;
    ev.clamp(ws.q_trial);
    const double trial_energy = ev.energy_at(ws.q_trial);
    data_at_q = false;
    if (!std::isfinite(trial_energy)) result.nonfinite_recovered = true;
    if (trial_energy < energy) {
      const double decrease = (energy - trial_energy) / std::max(energy, 1e-300);
      ws.q = ws.q_trial;
      energy = trial_energy;
      data_at_q = true;
      if (ev.report_trial(result)) {  // met: no need to linearize again
        result.status = SolveStatus::kConverged;
        break;
      }
      ev.linearize();
      lambda = std::max(lambda * 0.2, kMinDamping);
      slow_steps = decrease < options.min_relative_decrease ? slow_steps + 1 : 0;
      if (slow_steps >= 3) {
        result.status = SolveStatus::kMinimum;
        break;
      }
    } else {
      lambda *= 10.0;
      if (lambda > kMaxDamping) {
        result.status = SolveStatus::kMinimum;  // no descent left at any damping
        break;
      }
    }
  }
  result.energy = data_at_q ? energy : ev.return_to(ws.q, result);
}

}  // namespace stance::detail
