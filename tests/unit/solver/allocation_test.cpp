// A warm solve allocates nothing once the workspace has grown to the problem: checked by
// Eigen's run-time malloc guard and by counting operator new, for both methods.
#include <gtest/gtest.h>

#include "behavior/standing.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "solver/solver.hpp"
#include "support/allocation_counter.hpp"
#include "support/human.hpp"

namespace stance {
namespace {

TEST(SolverAllocation, WarmSolvesAllocateNothing) {
  const Model model = testing::human_model();
  for (SolverMethod method : {SolverMethod::kLevenbergMarquardt, SolverMethod::kBfgs}) {
    Data data(model);
    std::vector<Constraint> cs = standing_constraints(model, data);
    Constraint reach;
    reach.site = model.site_id("right_palm");
    const Vec3 start = site_pose(model, data, reach.site).p;
    cs.push_back(reach);
    SolverOptions options;
    options.method = method;
    options.posture_weight = 1e-4;
    // What is checked is the allocations and that the solves converge, not their time: the
    // default 50 ms cap cuts short a BFGS solve under a sanitizer on a slow host.
    options.max_seconds = 10.0;
    SolverWorkspace workspace(model);
    SolveResult result;
    cs.back().target_position = start;
    solve(model, data, cs, options, workspace, result);  // grows the workspace and result
    const long before = testing::allocation_count();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int step = 1; step <= 20; ++step) {
      cs.back().target_position = start + Vec3(0.0, -0.004, 0.006) * step;
      solve(model, data, cs, options, workspace, result);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(testing::allocation_count() - before, 0) << to_string(method);
    EXPECT_EQ(result.status, SolveStatus::kConverged) << to_string(method);
  }
}

}  // namespace
}  // namespace stance
