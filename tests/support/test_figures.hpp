#pragma once
/// Figures for tests: seeded random trees that exercise every DOF kind, general and axis-aligned
/// axes, joint frame offsets and rotations; and the default human figure.

#include <cstdint>
#include <random>
#include <string>

#include "kinematics/figure_spec.hpp"

namespace stance::testing {

/// A random tree of `nsegments` segments (one root, the rest hung on random earlier ones), each
/// joint with 1-3 DOFs (mostly rotations about random or axis-aligned axes, some translations),
/// one site per segment, and limits wide enough for random poses.
inline FigureSpec make_random_figure(std::uint32_t seed, int nsegments = 14) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> mass(0.2, 5.0);
  auto random_unit = [&] {
    Vec3 v(u(rng), u(rng), u(rng));
    return Vec3(v.normalized());
  };
  auto random_quat = [&] { return Quat(Eigen::AngleAxisd(2.0 * u(rng), random_unit())); };
  FigureSpec spec;
  spec.name = "random" + std::to_string(seed);
  spec.root_segment = "s0";
  spec.root_position = Vec3(0.1, 1.0, -0.2);
  spec.root_orientation = random_quat();
  for (int i = 0; i < nsegments; ++i) {
    spec.segments.push_back(
        {"s" + std::to_string(i), mass(rng), Vec3(0.1 * u(rng), 0.2 * u(rng), 0.1 * u(rng))});
    spec.sites.push_back({"site" + std::to_string(i), "s" + std::to_string(i),
                          Vec3(0.2 * u(rng), 0.3 * u(rng), 0.2 * u(rng)), random_quat()});
    if (i == 0) continue;
    JointSpec joint;
    joint.name = "j" + std::to_string(i);
    joint.parent = "s" + std::to_string(std::uniform_int_distribution<int>(0, i - 1)(rng));
    joint.child = "s" + std::to_string(i);
    joint.position = Vec3(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    joint.orientation = random_quat();
    const int ndofs = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < ndofs; ++k) {
      DofSpec dof;
      dof.name = std::string("d").append(std::to_string(k));
      const unsigned pick = rng() % 8;
      if (pick == 0) {
        dof.kind = DofKind::kTranslation;
        dof.axis = random_unit();
        dof.lower = -0.5;
        dof.upper = 0.5;
      } else {
        dof.kind = DofKind::kRotation;
        dof.axis = pick < 5 ? random_unit() : Vec3(-Vec3::Unit(pick - 5));
        dof.lower = -2.5;
        dof.upper = 2.5;
      }
      joint.dofs.push_back(dof);
    }
    spec.joints.push_back(joint);
  }
  spec.default_root_site = "site" + std::to_string(nsegments - 1);
  return spec;
}

/// A random posture within the limits.
template <typename Model>
Eigen::VectorXd random_posture(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.ndofs());
  for (int k = 0; k < model.ndofs(); ++k) {
    std::uniform_real_distribution<double> in(model.dof_lower[k], model.dof_upper[k]);
    q[k] = in(rng);
  }
  return q;
}

}  // namespace stance::testing
