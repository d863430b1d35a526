// Forward kinematics, centre of mass and the Jacobian stack of the 88-DOF figure.
#include <benchmark/benchmark.h>

#include <random>

#include "kinematics/center_of_mass.hpp"
#include "kinematics/jacobian.hpp"
#include "scenarios.hpp"
#include "solver/problem_evaluator.hpp"

namespace stance::bench {
namespace {

Eigen::VectorXd random_posture(const Model& model, unsigned seed) {
  std::mt19937 rng(seed);
  Eigen::VectorXd q(model.ndofs());
  for (int k = 0; k < model.ndofs(); ++k) {
    q[k] =
        std::uniform_real_distribution<double>(model.dof_lower[k], model.dof_upper[k])(rng) * 0.5;
  }
  return q;
}

// Postures alternate between two, so every DOF's sine and cosine are recomputed each call.
void BM_ForwardKinematics(benchmark::State& state) {
  const Model& model = human();
  Data data(model);
  const Eigen::VectorXd q[2] = {random_posture(model, 1), random_posture(model, 2)};
  int i = 0;
  for (auto _ : state) {
    data.q = q[i ^= 1];
    forward_kinematics(model, data);
    benchmark::DoNotOptimize(data.X_WS.data());
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_ForwardKinematicsAndCom(benchmark::State& state) {
  const Model& model = human();
  Data data(model);
  const Eigen::VectorXd q[2] = {random_posture(model, 1), random_posture(model, 2)};
  int i = 0;
  for (auto _ : state) {
    data.q = q[i ^= 1];
    forward_kinematics(model, data);
    benchmark::DoNotOptimize(center_of_mass(model, data));
  }
}
BENCHMARK(BM_ForwardKinematicsAndCom);

void BM_ComJacobian(benchmark::State& state) {
  const Model& model = human();
  Data data(model);
  Eigen::Matrix3Xd J(3, model.ndofs());
  for (auto _ : state) {
    com_jacobian(model, data, J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_ComJacobian);

void BM_SiteJacobian(benchmark::State& state) {
  const Model& model = human();
  Data data(model);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.ndofs());
  const int site = model.site_id("right_fingertip");
  for (auto _ : state) {
    site_jacobian(model, data, site, J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_SiteJacobian);

// FK + centre of mass + the weighted residual and Jacobian stack of 6 constraints (the four
// standing constraints and both hands): one linearisation of the solver.
void BM_FkAndJacobianStack6(benchmark::State& state) {
  const Model& model = human();
  Data data(model);
  std::vector<Constraint> cs = standing_with_hand(model, data);
  Constraint left = cs.back();
  left.site = model.site_id("left_palm");
  cs.push_back(left);
  SolverWorkspace ws(model);
  SolverOptions options;
  detail::ProblemEvaluator ev(model, data, cs, options, ws);
  const Eigen::VectorXd q[2] = {random_posture(model, 1), random_posture(model, 2)};
  int i = 0;
  long allocations = 0;
  for (auto _ : state) {
    const long before = g_allocations.load(std::memory_order_relaxed);
    benchmark::DoNotOptimize(ev.energy_at(q[i ^= 1]));
    ev.linearize();
    allocations += g_allocations.load(std::memory_order_relaxed) - before;
    benchmark::DoNotOptimize(ws.J_storage.data());
  }
  state.counters["rows"] = ev.rows();
  state.counters["constraints"] = static_cast<double>(cs.size());
  state.counters["allocs"] = static_cast<double>(allocations);
}
BENCHMARK(BM_FkAndJacobianStack6);

}  // namespace
}  // namespace stance::bench

BENCHMARK_MAIN();
