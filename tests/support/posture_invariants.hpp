#pragma once
/// What must hold after every posture solve, whatever the goals: every DOF and the root finite,
/// every DOF within its joint limits, a report that was filled in. Shared by the behaviour tests
/// and the seeded robustness driver; records GoogleTest failures and also returns what it found,
/// so that a driver can count and stop at the first bad step.

#include <gtest/gtest.h>

#include "behavior/posture_solver.hpp"
#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance::testing {

/// What expect_posture_invariants found wrong (all zero when the posture is sound).
struct InvariantViolations {
  int nonfinite = 0;         ///< non-finite DOF values, root pose entries or COM coordinates
  int limit_violations = 0;  ///< DOFs outside [lower - tolerance, upper + tolerance]
  int report_errors = 0;     ///< report inconsistencies (no solve round, missing rows, no polygon)

  bool ok() const { return nonfinite == 0 && limit_violations == 0 && report_errors == 0; }
};

/// Checks `data` (the posture solve_posture left) and `report` (its report, of a solve over
/// `constraint_count` constraints, e.g. PostureWorkspace::constraints.size()): q, the root pose
/// and the COM finite; each q[k] within the limits of DOF k to `limit_tolerance` (rad or m); at
/// least one balance round; one constraint report per constraint; with `feet_on_floor` (the
/// dominant foot's goal on the floor), a non-empty support polygon. Every violation is also an
/// EXPECT failure.
inline InvariantViolations expect_posture_invariants(const Model& model, const Data& data,
                                                     const PostureReport& report,
                                                     std::size_t constraint_count,
                                                     double limit_tolerance = 0.0,
                                                     bool feet_on_floor = true) {
  InvariantViolations v;
  for (int k = 0; k < model.ndofs(); ++k) {
    if (!std::isfinite(data.q[k])) {
      ++v.nonfinite;
      ADD_FAILURE() << "non-finite " << model.dof_names[k] << " = " << data.q[k];
    } else if (data.q[k] < model.dof_lower[k] - limit_tolerance ||
               data.q[k] > model.dof_upper[k] + limit_tolerance) {
      ++v.limit_violations;
      ADD_FAILURE() << model.dof_names[k] << " = " << data.q[k] << " outside ["
                    << model.dof_lower[k] << ", " << model.dof_upper[k] << "]";
    }
  }
  if (!data.X_W_root.p.allFinite() || !data.X_W_root.R.allFinite()) {
    ++v.nonfinite;
    ADD_FAILURE() << "non-finite root pose";
  }
  if (!report.com.allFinite() || !data.p_W_com.allFinite()) {
    ++v.nonfinite;
    ADD_FAILURE() << "non-finite centre of mass";
  }
  if (report.balance_iterations < 1) {
    ++v.report_errors;
    ADD_FAILURE() << "no balance round";
  }
  if (report.solve.constraints.size() != constraint_count) {
    ++v.report_errors;
    ADD_FAILURE() << report.solve.constraints.size() << " constraint reports for "
                  << constraint_count << " constraints";
  }
  if (feet_on_floor && report.support.vertices.empty()) {
    ++v.report_errors;
    ADD_FAILURE() << "empty support polygon";
  }
  return v;
}

}  // namespace stance::testing
