#pragma once
/// GoogleTest helpers for the figure tests: field-by-field comparison of two FigureSpecs, and the
/// rest-pose world positions of a spec whose rest frames are all parallel to the world.

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "kinematics/figure_spec.hpp"

namespace stance::testing {

/// Expects |a - b| <= tol for every coefficient; `what` names the field in the failure.
inline void expect_near(const Vec3& a, const Vec3& b, double tol, const std::string& what) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol)
      << what << ": " << a.transpose() << " vs " << b.transpose();
}

/// Quaternions coefficient by coefficient (not up to sign: a file round trip keeps the sign).
inline void expect_near(const Quat& a, const Quat& b, double tol, const std::string& what) {
  EXPECT_LE((a.coeffs() - b.coeffs()).cwiseAbs().maxCoeff(), tol)
      << what << ": " << a.coeffs().transpose() << " vs " << b.coeffs().transpose();
}

/// Expects `a` and `b` to agree field by field, numbers within `tol` (0 = bitwise equal values).
inline void expect_specs_near(const FigureSpec& a, const FigureSpec& b, double tol) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.root_segment, b.root_segment);
  expect_near(a.root_position, b.root_position, tol, "root_position");
  expect_near(a.root_orientation, b.root_orientation, tol, "root_orientation");
  EXPECT_EQ(a.default_root_site, b.default_root_site);
  EXPECT_EQ(a.groups, b.groups);
  EXPECT_EQ(a.metadata, b.metadata);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    const std::string where = "segments[" + std::to_string(i) + "]";
    EXPECT_EQ(a.segments[i].name, b.segments[i].name) << where;
    EXPECT_NEAR(a.segments[i].mass, b.segments[i].mass, tol) << where;
    expect_near(a.segments[i].com, b.segments[i].com, tol, where + ".com");
  }
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    const JointSpec& ja = a.joints[i];
    const JointSpec& jb = b.joints[i];
    const std::string where = "joints[" + std::to_string(i) + "]";
    EXPECT_EQ(ja.name, jb.name) << where;
    EXPECT_EQ(ja.parent, jb.parent) << where;
    EXPECT_EQ(ja.child, jb.child) << where;
    expect_near(ja.position, jb.position, tol, where + ".position");
    expect_near(ja.orientation, jb.orientation, tol, where + ".orientation");
    ASSERT_EQ(ja.dofs.size(), jb.dofs.size()) << where;
    for (std::size_t k = 0; k < ja.dofs.size(); ++k) {
      const std::string dof = where + ".dofs[" + std::to_string(k) + "]";
      EXPECT_EQ(ja.dofs[k].name, jb.dofs[k].name) << dof;
      EXPECT_EQ(ja.dofs[k].kind, jb.dofs[k].kind) << dof;
      expect_near(ja.dofs[k].axis, jb.dofs[k].axis, tol, dof + ".axis");
      EXPECT_NEAR(ja.dofs[k].lower, jb.dofs[k].lower, tol) << dof;
      EXPECT_NEAR(ja.dofs[k].upper, jb.dofs[k].upper, tol) << dof;
      EXPECT_NEAR(ja.dofs[k].rest, jb.dofs[k].rest, tol) << dof;
    }
  }
  ASSERT_EQ(a.sites.size(), b.sites.size());
  for (std::size_t i = 0; i < a.sites.size(); ++i) {
    const std::string where = "sites[" + std::to_string(i) + "]";
    EXPECT_EQ(a.sites[i].name, b.sites[i].name) << where;
    EXPECT_EQ(a.sites[i].segment, b.sites[i].segment) << where;
    expect_near(a.sites[i].position, b.sites[i].position, tol, where + ".position");
    expect_near(a.sites[i].orientation, b.sites[i].orientation, tol, where + ".orientation");
  }
}

/// World rest-pose origin of every segment of a spec whose root and joint frames are all
/// world-aligned (identity orientations, all DOFs zero at rest): the root position plus the joint
/// offsets along the path from the root. Segments not reached from the root are absent.
inline std::map<std::string, Vec3> rest_segment_origins(const FigureSpec& spec) {
  std::map<std::string, Vec3> p_W_origin{{spec.root_segment, spec.root_position}};
  // Joints may be listed in any order: sweep until no joint adds a segment.
  for (bool grew = true; grew;) {
    grew = false;
    for (const JointSpec& joint : spec.joints) {
      const auto parent = p_W_origin.find(joint.parent);
      if (parent == p_W_origin.end() || p_W_origin.count(joint.child) != 0) continue;
      p_W_origin[joint.child] = parent->second + joint.position;
      grew = true;
    }
  }
  return p_W_origin;
}

}  // namespace stance::testing
