#include "kinematics/model.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <set>

#include "common/check.hpp"

namespace stance {
namespace {

std::string indexed(const std::string& array, std::size_t i) {
  return array + "[" + std::to_string(i) + "]";
}

template <typename Names>
std::optional<int> find_name(const Names& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

void check_name(const std::string& name, const std::string& field) {
  if (name.empty()) throw FieldError(field, "empty name");
}

// A position or centre of mass, m: finite and within kMaxFigureLength.
void check_finite_vec(const Vec3& v, const std::string& field) {
  if (!v.allFinite()) throw FieldError(field, "not a finite vector");
  if (v.cwiseAbs().maxCoeff() > kMaxFigureLength) {
    throw FieldError(field, "a coordinate beyond 1000 m");
  }
}

Mat3 checked_rotation(const Quat& q, const std::string& field) {
  if (!q.coeffs().allFinite()) throw FieldError(field, "not a finite quaternion");
  if (std::abs(q.norm() - 1.0) > 1e-6) throw FieldError(field, "not a unit quaternion");
  return q.normalized().toRotationMatrix();
}

// Classifies a unit axis as +-X, +-Y, +-Z (exactly) or general.
void classify_axis(const Vec3& axis, AxisClass& axis_class, double& sign) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(axis[k]) == 1.0) {
      axis_class = static_cast<AxisClass>(k);
      sign = axis[k];
      return;
    }
  }
  axis_class = AxisClass::kGeneral;
  sign = 1.0;
}

}  // namespace

std::optional<int> Model::find_segment(const std::string& n) const {
  return find_name(segment_names, n);
}
std::optional<int> Model::find_joint(const std::string& n) const {
  return find_name(joint_names, n);
}
std::optional<int> Model::find_dof(const std::string& n) const { return find_name(dof_names, n); }
std::optional<int> Model::find_site(const std::string& n) const { return find_name(site_names, n); }

int Model::segment_id(const std::string& n, const std::string& field) const {
  if (auto id = find_segment(n)) return *id;
  throw FieldError(field, "unknown segment '" + n + "'");
}
int Model::joint_id(const std::string& n, const std::string& field) const {
  if (auto id = find_joint(n)) return *id;
  throw FieldError(field, "unknown joint '" + n + "'");
}
int Model::dof_id(const std::string& n, const std::string& field) const {
  if (auto id = find_dof(n)) return *id;
  throw FieldError(field, "unknown dof '" + n + "'");
}
int Model::site_id(const std::string& n, const std::string& field) const {
  if (auto id = find_site(n)) return *id;
  throw FieldError(field, "unknown site '" + n + "'");
}

Model build_model(const FigureSpec& spec) {
  Model model;
  model.name = spec.name;
  model.groups = spec.groups;
  model.metadata = spec.metadata;

  // Segments: unique names, finite non-negative masses, finite CMs.
  if (spec.segments.empty()) throw FieldError("segments", "a figure needs at least one segment");
  std::map<std::string, int> segment_index;
  for (std::size_t i = 0; i < spec.segments.size(); ++i) {
    const SegmentSpec& s = spec.segments[i];
    const std::string field = indexed("segments", i);
    check_name(s.name, field + ".name");
    if (!segment_index.emplace(s.name, static_cast<int>(i)).second) {
      throw FieldError(field + ".name", "duplicate segment '" + s.name + "'");
    }
    if (!std::isfinite(s.mass)) throw FieldError(field + ".mass", "not a finite number");
    if (s.mass < 0.0) throw FieldError(field + ".mass", "negative mass");
    if (s.mass > kMaxSegmentMass) throw FieldError(field + ".mass", "above 1e6 kg");
    check_finite_vec(s.com, field + ".com");
  }
  auto root_it = segment_index.find(spec.root_segment);
  if (root_it == segment_index.end()) {
    throw FieldError("root_segment", "unknown segment '" + spec.root_segment + "'");
  }
  check_finite_vec(spec.root_position, "root_position");
  const Mat3 R_W_root = checked_rotation(spec.root_orientation, "root_orientation");

  // Joints: names, endpoints, DOFs. Each segment but the root is the child of exactly one joint.
  std::set<std::string> joint_names;
  std::vector<int> child_of_joint(spec.joints.size());
  std::vector<int> parent_of_joint(spec.joints.size());
  std::vector<int> joint_into_segment(spec.segments.size(), -1);
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    const JointSpec& js = spec.joints[j];
    const std::string field = indexed("joints", j);
    check_name(js.name, field + ".name");
    if (!joint_names.insert(js.name).second) {
      throw FieldError(field + ".name", "duplicate joint '" + js.name + "'");
    }
    auto parent = segment_index.find(js.parent);
    if (parent == segment_index.end()) {
      throw FieldError(field + ".parent", "unknown segment '" + js.parent + "'");
    }
    auto child = segment_index.find(js.child);
    if (child == segment_index.end()) {
      throw FieldError(field + ".child", "unknown segment '" + js.child + "'");
    }
    if (parent->second == child->second) {
      throw FieldError(field + ".child",
                       "a joint cannot connect segment '" + js.child + "' to itself");
    }
    if (child->second == root_it->second) {
      throw FieldError(field + ".child", "the root segment '" + js.child + "' cannot be a child");
    }
    if (joint_into_segment[child->second] >= 0) {
      throw FieldError(field + ".child",
                       "segment '" + js.child + "' is already the child of joint '" +
                           spec.joints[joint_into_segment[child->second]].name + "'");
    }
    joint_into_segment[child->second] = static_cast<int>(j);
    parent_of_joint[j] = parent->second;
    child_of_joint[j] = child->second;
    check_finite_vec(js.position, field + ".position");
    checked_rotation(js.orientation, field + ".orientation");
    std::set<std::string> dof_names;
    for (std::size_t k = 0; k < js.dofs.size(); ++k) {
      const DofSpec& d = js.dofs[k];
      const std::string dfield = field + indexed(".dofs", k);
      check_name(d.name, dfield + ".name");
      if (!dof_names.insert(d.name).second) {
        throw FieldError(dfield + ".name", "duplicate dof '" + d.name + "'");
      }
      if (!d.axis.allFinite()) throw FieldError(dfield + ".axis", "not a finite vector");
      if (std::abs(d.axis.norm() - 1.0) > 1e-9) {
        throw FieldError(dfield + ".axis", "not a unit vector");
      }
      if (!std::isfinite(d.lower)) throw FieldError(dfield + ".lower", "not a finite number");
      if (!std::isfinite(d.upper)) throw FieldError(dfield + ".upper", "not a finite number");
      if (!std::isfinite(d.rest)) throw FieldError(dfield + ".rest", "not a finite number");
      if (d.lower > d.upper) throw FieldError(dfield, "lower > upper");
      if (d.rest < d.lower || d.rest > d.upper) {
        throw FieldError(dfield + ".rest", "outside [lower, upper]");
      }
      if (d.kind == DofKind::kRotation && (d.upper - d.lower) > 4.0 * M_PI) {
        throw FieldError(dfield, "rotation range wider than 4 pi");
      }
      if (d.kind == DofKind::kTranslation &&
          std::max(std::abs(d.lower), std::abs(d.upper)) > kMaxFigureLength) {
        throw FieldError(dfield, "translation limit beyond 1000 m");
      }
    }
  }

  // Order the joints parents-first by a breadth-first walk from the root; a segment that is never
  // reached hangs on a cycle or is disconnected.
  std::vector<std::vector<int>> joints_from_segment(spec.segments.size());
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    joints_from_segment[parent_of_joint[j]].push_back(static_cast<int>(j));
  }
  std::vector<int> joint_order;
  std::vector<char> reached(spec.segments.size(), 0);
  std::deque<int> frontier{root_it->second};
  reached[root_it->second] = 1;
  while (!frontier.empty()) {
    const int s = frontier.front();
    frontier.pop_front();
    for (int j : joints_from_segment[s]) {
      joint_order.push_back(j);
      reached[child_of_joint[j]] = 1;
      frontier.push_back(child_of_joint[j]);
    }
  }
  for (std::size_t s = 0; s < spec.segments.size(); ++s) {
    if (reached[s]) continue;
    // Walk up from s: if we come back to a visited segment, the joints form a cycle.
    std::set<int> seen;
    int at = static_cast<int>(s);
    while (joint_into_segment[at] >= 0 && seen.insert(at).second) {
      at = parent_of_joint[joint_into_segment[at]];
    }
    if (joint_into_segment[at] >= 0) {
      throw FieldError("joints", "cycle through segment '" + spec.segments[at].name + "'");
    }
    throw FieldError(indexed("segments", s),
                     "'" + spec.segments[s].name + "' is not reached from the root segment");
  }

  // Segments keep the spec's order; joints are stored parents-first.
  for (const SegmentSpec& s : spec.segments) {
    model.segment_names.push_back(s.name);
    model.segment_mass.push_back(s.mass);
    model.segment_com.push_back(s.com);
    model.total_mass += s.mass;
  }
  if (!(model.total_mass > 0.0)) throw FieldError("segments", "total mass must be positive");
  model.root_segment = root_it->second;
  model.X_W_root_rest = Pose{R_W_root, spec.root_position};
  model.segment_joint.assign(spec.segments.size(), -1);
  for (int j_spec : joint_order) {
    const JointSpec& js = spec.joints[j_spec];
    const int j = model.njoints();
    model.joint_names.push_back(js.name);
    model.joint_parent.push_back(parent_of_joint[j_spec]);
    model.joint_child.push_back(child_of_joint[j_spec]);
    model.segment_joint[child_of_joint[j_spec]] = j;
    model.X_PJ.push_back(Pose{js.orientation.normalized().toRotationMatrix(), js.position});
    model.joint_offset_is_translation.push_back(model.X_PJ.back().R == Mat3::Identity() ? 1 : 0);
    model.dof_begin.push_back(model.ndofs());
    model.dof_count.push_back(static_cast<int>(js.dofs.size()));
    for (const DofSpec& d : js.dofs) {
      model.dof_names.push_back(js.name + "." + d.name);
      model.dof_kind.push_back(d.kind);
      const Vec3 axis = d.axis.normalized();
      AxisClass axis_class;
      double sign;
      classify_axis(axis, axis_class, sign);
      model.dof_axis.push_back(axis);
      model.dof_axis_class.push_back(axis_class);
      model.dof_axis_sign.push_back(sign);
      model.dof_lower.push_back(d.lower);
      model.dof_upper.push_back(d.upper);
      model.dof_rest.push_back(d.rest);
      model.dof_joint.push_back(j);
    }
  }

  model.segment_adjacent_joints.resize(spec.segments.size());
  for (int j = 0; j < model.njoints(); ++j) {
    model.segment_adjacent_joints[model.joint_parent[j]].push_back(j);
    model.segment_adjacent_joints[model.joint_child[j]].push_back(j);
  }

  // Sites.
  std::set<std::string> site_names;
  for (std::size_t i = 0; i < spec.sites.size(); ++i) {
    const SiteSpec& site = spec.sites[i];
    const std::string field = indexed("sites", i);
    check_name(site.name, field + ".name");
    if (!site_names.insert(site.name).second) {
      throw FieldError(field + ".name", "duplicate site '" + site.name + "'");
    }
    auto seg = segment_index.find(site.segment);
    if (seg == segment_index.end()) {
      throw FieldError(field + ".segment", "unknown segment '" + site.segment + "'");
    }
    check_finite_vec(site.position, field + ".position");
    const Mat3 R = checked_rotation(site.orientation, field + ".orientation");
    model.site_names.push_back(site.name);
    model.site_segment.push_back(seg->second);
    model.X_SSite.push_back(Pose{R, site.position});
  }
  if (!spec.default_root_site.empty()) {
    auto site = model.find_site(spec.default_root_site);
    if (!site) {
      throw FieldError("default_root_site", "unknown site '" + spec.default_root_site + "'");
    }
    model.default_root_site = *site;
  }

  // Groups must name things that exist.
  for (const auto& [group, names] : spec.groups) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string& n = names[i];
      if (!model.find_joint(n) && !model.find_segment(n) && !model.find_site(n) &&
          !model.find_dof(n)) {
        throw FieldError(indexed("groups." + group, i), "unknown name '" + n + "'");
      }
    }
  }
  return model;
}

}  // namespace stance
