#pragma once
/// Model: the immutable, flat description of a figure that every algorithm reads. It is built once
/// by `build_model(spec)` and never changed; many `Data` (poses, undo snapshots, scenes) share one.
///
/// Layout: segments, joints, DOFs and sites are flat arrays indexed by id. Joints are ordered so
/// that a joint's parent segment is reached before its child from the spec's root segment; the
/// DOFs of joint j are `dof_begin[j] .. dof_begin[j] + dof_count[j] - 1`, in joint order.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kinematics/figure_spec.hpp"
#include "kinematics/pose.hpp"

namespace stance {

/// How a DOF axis lies in its frame, so forward kinematics can skip the general rotation formula.
enum class AxisClass : std::uint8_t { kX, kY, kZ, kGeneral };

struct Model {
  std::string name;  ///< figure name

  // ---- segments ----
  std::vector<std::string> segment_names;  ///< [nsegments]
  std::vector<int> segment_joint;          ///< [nsegments] joint whose child it is; -1 for the root
  std::vector<double> segment_mass;        ///< [nsegments] kg
  std::vector<Vec3> segment_com;           ///< [nsegments] centre of mass in segment frame, m
  int root_segment = 0;                    ///< segment at the top of the spec's tree
  Pose X_W_root_rest;                      ///< rest pose of the root segment in world
  double total_mass = 0.0;                 ///< kg, sum of segment masses (> 0)

  // ---- joints (parents before children) ----
  std::vector<std::string> joint_names;  ///< [njoints]
  std::vector<int> joint_parent;         ///< [njoints] parent segment id
  std::vector<int> joint_child;          ///< [njoints] child segment id
  std::vector<Pose> X_PJ;                ///< [njoints] joint frame in the parent segment frame
  std::vector<std::uint8_t> joint_offset_is_translation;  ///< [njoints] 1 when X_PJ.R == I
  std::vector<int> dof_begin;                             ///< [njoints] first DOF id of the joint
  std::vector<int> dof_count;                             ///< [njoints] number of DOFs of the joint
  std::vector<std::vector<int>> segment_adjacent_joints;  ///< [nsegments] joints touching it

  // ---- DOFs ----
  std::vector<std::string> dof_names;     ///< [ndofs] "joint.dof", e.g. "hip_left.flexion"
  std::vector<DofKind> dof_kind;          ///< [ndofs] rotation (rad) or translation (m)
  std::vector<Vec3> dof_axis;             ///< [ndofs] unit axis in the frame after preceding DOFs
  std::vector<AxisClass> dof_axis_class;  ///< [ndofs] which unit axis, if any, dof_axis is
  std::vector<double> dof_axis_sign;      ///< [ndofs] +1 or -1 when the axis is +-X/Y/Z, else 1
  std::vector<double> dof_lower;          ///< [ndofs] lower limit, rad or m
  std::vector<double> dof_upper;          ///< [ndofs] upper limit, rad or m
  std::vector<double> dof_rest;           ///< [ndofs] rest value, rad or m
  std::vector<int> dof_joint;             ///< [ndofs] owning joint id

  // ---- sites ----
  std::vector<std::string> site_names;  ///< [nsites]
  std::vector<int> site_segment;        ///< [nsites] segment id
  std::vector<Pose> X_SSite;            ///< [nsites] site frame in its segment frame
  int default_root_site = -1;  ///< site rooting the hierarchy by default; -1 = root segment

  // ---- groups (named lists of names, as in the spec) ----
  std::map<std::string, std::vector<std::string>> groups;
  std::map<std::string, std::string> metadata;  ///< provenance, carried from the spec

  int nsegments() const { return static_cast<int>(segment_names.size()); }
  int njoints() const { return static_cast<int>(joint_names.size()); }
  int ndofs() const { return static_cast<int>(dof_names.size()); }
  int nsites() const { return static_cast<int>(site_names.size()); }

  /// Id of the named segment / joint / DOF / site, or nullopt.
  std::optional<int> find_segment(const std::string& name) const;
  std::optional<int> find_joint(const std::string& name) const;
  std::optional<int> find_dof(const std::string& name) const;
  std::optional<int> find_site(const std::string& name) const;
  /// Like find_*, but throws FieldError(field, "unknown ... 'name'") when absent.
  int segment_id(const std::string& name, const std::string& field = "segment") const;
  int joint_id(const std::string& name, const std::string& field = "joint") const;
  int dof_id(const std::string& name, const std::string& field = "dof") const;
  int site_id(const std::string& name, const std::string& field = "site") const;
};

/// Largest coordinate of a position or centre of mass, and largest translation limit, that
/// build_model accepts, m; and largest segment mass, kg. Finite values beyond them could make the
/// sums of forward kinematics and the centre of mass overflow to infinity (1e308 + 1e308).
inline constexpr double kMaxFigureLength = 1e3;
inline constexpr double kMaxSegmentMass = 1e6;

/// Validates `spec` and builds its Model. Throws FieldError naming the offending field, e.g.
/// `joints[12].dofs[1].axis: not a unit vector`, `joints[3].parent: unknown segment 'x'`,
/// `segments[2].mass: negative`, `joints[5].dofs[0]: lower > upper`, `joints: cycle through 'x'`,
/// `segments[4].name: duplicate 'x'`, `segments: 'x' is not reached from the root segment`,
/// `joints[2].position: a coordinate beyond 1000 m`, `segments[1].mass: above 1e6 kg`.
Model build_model(const FigureSpec& spec);

}  // namespace stance
