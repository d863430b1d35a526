#pragma once
/// FigureSpec: the parsed, unvalidated description of an articulated figure, as plain data.
/// It is what a figure file says; `build_model(spec)` (model.hpp) validates it and turns it into
/// the flat, immutable `Model` the algorithms run on.
///
/// Frames. Every segment has a frame. A joint's frame J sits at `position`/`orientation` in its
/// parent segment's frame; at zero DOF values the child segment's frame coincides with J, and the
/// DOFs move the child relative to J in their listed order (R = R(dof1) R(dof2) ...). Segment
/// centres of mass and sites are given in their segment's frame.

#include <map>
#include <string>
#include <vector>

#include "kinematics/pose.hpp"

namespace stance {

/// What a degree of freedom does to the child segment.
enum class DofKind {
  kRotation,     ///< rotation about `axis` through the joint frame's origin, rad
  kTranslation,  ///< translation along `axis`, m
};

/// One degree of freedom of a joint.
struct DofSpec {
  std::string name;                   ///< unique within its joint, e.g. "flexion"
  DofKind kind = DofKind::kRotation;  ///< rotation or translation
  Vec3 axis = Vec3::UnitX();          ///< unit axis in the frame after the preceding DOFs
  double lower = 0.0;                 ///< lower limit, rad or m
  double upper = 0.0;                 ///< upper limit, rad or m (lower <= upper)
  double rest = 0.0;                  ///< value in the rest posture, within the limits
};

/// A rigid body of the figure.
struct SegmentSpec {
  std::string name;         ///< unique segment name
  double mass = 0.0;        ///< kg, >= 0
  Vec3 com = Vec3::Zero();  ///< centre of mass in the segment frame, m
};

/// A joint connecting a parent segment to a child segment.
struct JointSpec {
  std::string name;                     ///< unique joint name
  std::string parent;                   ///< parent segment name
  std::string child;                    ///< child segment name
  Vec3 position = Vec3::Zero();         ///< p_PJ: joint centre in the parent frame, m
  Quat orientation = Quat::Identity();  ///< R_PJ: joint frame in the parent frame (unit)
  std::vector<DofSpec> dofs;            ///< ordered DOFs; may be empty (a rigid weld)
};

/// A named frame on a segment: an end effector or a goal anchor (ball of foot, fingertip...).
struct SiteSpec {
  std::string name;                     ///< unique site name
  std::string segment;                  ///< segment it is fixed to
  Vec3 position = Vec3::Zero();         ///< p_SSite in the segment frame, m
  Quat orientation = Quat::Identity();  ///< R_SSite in the segment frame (unit)
};

/// A whole figure as read from a file.
struct FigureSpec {
  std::string name;                   ///< figure name, e.g. "human"
  std::string root_segment;           ///< segment at the top of the joint tree (the pelvis)
  Vec3 root_position = Vec3::Zero();  ///< p_W of the root segment's frame in the rest posture, m
  Quat root_orientation = Quat::Identity();  ///< R_W of the root segment in the rest posture
  std::string default_root_site;  ///< site that roots the hierarchy by default ("" = root segment)
  std::vector<SegmentSpec>
      segments;                   ///< all segments (the tree: one joint leads to each but the root)
  std::vector<JointSpec> joints;  ///< all joints
  std::vector<SiteSpec> sites;    ///< all sites
  /// Named lists of joint, segment or site names that behaviours look up ("spine", "left_leg"...).
  std::map<std::string, std::vector<std::string>> groups;
  /// Free-form provenance (stature, mass, sex, sources); carried, never interpreted.
  std::map<std::string, std::string> metadata;
};

}  // namespace stance
