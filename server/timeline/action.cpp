#include "timeline/action.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "common/check.hpp"

namespace stance {
namespace {

constexpr std::array<const char*, 7> kActionKindNames = {
    "bend_torso", "rotate_pelvis", "move_com", "move_foot", "raise_heel", "reach", "constraint"};
constexpr std::array<const char*, 4> kWeightKindNames = {"constant", "increase", "decrease",
                                                         "ease_in_out"};
constexpr std::array<const char*, 2> kProfileKindNames = {"linear", "ease_in_out"};

template <typename Enum, std::size_t N>
std::optional<Enum> from_name(const std::array<const char*, N>& names, const std::string& name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (name == names[i]) return static_cast<Enum>(i);
  }
  return std::nullopt;
}

double clamp01(double u) { return std::isnan(u) ? 0.0 : std::clamp(u, 0.0, 1.0); }

// 3x^2 - 2x^3 on [0, 1].
double smoothstep(double x) { return x * x * (3.0 - 2.0 * x); }

std::string member(const std::string& path, const char* key) {
  return path.empty() ? std::string(key) : path + "." + key;
}

void check_finite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw FieldError(field, "not a finite number");
}

void check_finite(const Vec3& v, const std::string& field) {
  if (!v.allFinite()) throw FieldError(field, "not a finite vector");
}

void check_unit(const Vec3& v, const std::string& field) {
  check_finite(v, field);
  if (std::abs(v.norm() - 1.0) > 1e-6) throw FieldError(field, "not a unit vector");
}

void check_unit(const Quat& q, const std::string& field) {
  if (!q.coeffs().allFinite()) throw FieldError(field, "not a finite quaternion");
  if (std::abs(q.norm() - 1.0) > 1e-6) throw FieldError(field, "not a unit quaternion");
}

bool is_com_kind(ConstraintKind k) {
  return k == ConstraintKind::kComOverPoint || k == ConstraintKind::kComAtPoint;
}

// Constraint kinds whose goal is target_position.
bool uses_position(ConstraintKind k) {
  return k == ConstraintKind::kPosition || k == ConstraintKind::kPose ||
         k == ConstraintKind::kAim || k == ConstraintKind::kPointOnPlane ||
         k == ConstraintKind::kPointOnLine || is_com_kind(k);
}

bool uses_orientation(ConstraintKind k) {
  return k == ConstraintKind::kOrientation || k == ConstraintKind::kPose;
}

template <typename T>
bool same_optional(const std::optional<T>& a, const std::optional<T>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || *a == *b;
}

bool same_quat(const std::optional<Quat>& a, const std::optional<Quat>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || a->coeffs() == b->coeffs();
}

}  // namespace

const char* action_kind_name(ActionKind kind) {
  return kActionKindNames[static_cast<std::size_t>(kind)];
}
std::optional<ActionKind> action_kind_from_name(const std::string& name) {
  return from_name<ActionKind>(kActionKindNames, name);
}
const char* weight_kind_name(WeightKind kind) {
  return kWeightKindNames[static_cast<std::size_t>(kind)];
}
std::optional<WeightKind> weight_kind_from_name(const std::string& name) {
  return from_name<WeightKind>(kWeightKindNames, name);
}
const char* profile_kind_name(ProfileKind kind) {
  return kProfileKindNames[static_cast<std::size_t>(kind)];
}
std::optional<ProfileKind> profile_kind_from_name(const std::string& name) {
  return from_name<ProfileKind>(kProfileKindNames, name);
}

double evaluate_weight(const WeightFunction& f, double u) {
  u = clamp01(u);
  double shape = 1.0;  // 0 at the low end of a ramp, 1 at full strength
  switch (f.kind) {
    case WeightKind::kConstant:
      shape = 1.0;
      break;
    case WeightKind::kIncrease:
      shape = u;
      break;
    case WeightKind::kDecrease:
      shape = 1.0 - u;
      break;
    case WeightKind::kEaseInOut:
      // Up over [0, ramp], down over [1 - ramp, 1]; the nearer ramp decides.
      shape = smoothstep(std::min(1.0, std::min(u, 1.0 - u) / f.ramp));
      break;
  }
  return f.scale * (f.low + (1.0 - f.low) * shape);
}

double evaluate_profile(const Profile& p, double u) {
  u = clamp01(u);
  if (p.kind == ProfileKind::kLinear) return u;
  // Trapezoidal velocity: v rises linearly to v_max over [0, a], stays, falls over [1 - a, 1];
  // the area under v is 1, so v_max = 1 / (1 - a).
  const double a = p.accel;
  const double v_max = 1.0 / (1.0 - a);
  const auto rising = [&](double x) { return 0.5 * v_max * x * x / a; };  // s over [0, a]
  if (u <= a) return rising(u);
  if (u >= 1.0 - a) return 1.0 - rising(1.0 - u);
  return rising(a) + v_max * (u - a);
}

bool operator==(const ActionTarget& a, const ActionTarget& b) {
  return same_optional(a.position, b.position) && same_quat(a.orientation, b.orientation) &&
         same_optional(a.heading, b.heading) && a.com_height == b.com_height &&
         a.angle == b.angle && a.bend.forward == b.bend.forward &&
         a.bend.lateral == b.bend.lateral && a.bend.axial == b.bend.axial &&
         same_optional(a.axis, b.axis) && a.value == b.value;
}

bool operator==(const GoalSpec& a, const GoalSpec& b) {
  return a.kind == b.kind && a.site_point == b.site_point && a.site_axis == b.site_axis &&
         a.line_axis == b.line_axis && a.dof == b.dof && a.length_scale == b.length_scale;
}

bool operator==(const Action& a, const Action& b) {
  return a.id == b.id && a.kind == b.kind && a.label == b.label && a.site == b.site &&
         a.foot == b.foot && a.start == b.start && a.end == b.end && a.target == b.target &&
         a.weight.kind == b.weight.kind && a.weight.scale == b.weight.scale &&
         a.weight.low == b.weight.low && a.weight.ramp == b.weight.ramp &&
         a.profile.kind == b.profile.kind && a.profile.accel == b.profile.accel &&
         a.distribution == b.distribution && a.goal == b.goal;
}

void validate_action(const Model& model, const Action& a, const std::string& path) {
  if (a.id < 0) throw FieldError(member(path, "id"), "must be >= 0 (0 assigns one)");
  if (static_cast<std::size_t>(a.kind) >= kActionKindNames.size()) {
    throw FieldError(member(path, "kind"), "unknown action kind");
  }
  // Times.
  check_finite(a.start, member(path, "start"));
  if (a.start < 0.0) throw FieldError(member(path, "start"), "must be >= 0 s");
  check_finite(a.end, member(path, "end"));
  if (!(a.end > a.start)) throw FieldError(member(path, "end"), "must be after start");
  if (a.end > 3600.0) throw FieldError(member(path, "end"), "must be within one hour (3600 s)");
  // Weight and profile.
  const std::string weight = member(path, "weight");
  if (static_cast<std::size_t>(a.weight.kind) >= kWeightKindNames.size()) {
    throw FieldError(member(weight, "kind"), "unknown weight function");
  }
  if (!std::isfinite(a.weight.scale) || !(a.weight.scale > 0.0) || a.weight.scale > 1e6) {
    throw FieldError(member(weight, "scale"), "must be > 0 and <= 1e6");
  }
  if (!std::isfinite(a.weight.low) || a.weight.low < 0.0 || a.weight.low > 1.0) {
    throw FieldError(member(weight, "low"), "must be between 0 and 1");
  }
  if (!std::isfinite(a.weight.ramp) || !(a.weight.ramp > 0.0) || a.weight.ramp > 0.5) {
    throw FieldError(member(weight, "ramp"), "must be > 0 and <= 0.5");
  }
  const std::string profile = member(path, "profile");
  if (static_cast<std::size_t>(a.profile.kind) >= kProfileKindNames.size()) {
    throw FieldError(member(profile, "kind"), "unknown profile");
  }
  if (!std::isfinite(a.profile.accel) || !(a.profile.accel > 0.0) || a.profile.accel > 0.5) {
    throw FieldError(member(profile, "accel"), "must be > 0 and <= 0.5");
  }
  if (a.foot != Foot::kLeft && a.foot != Foot::kRight) {
    throw FieldError(member(path, "foot"), "must be left or right");
  }
  // The target the kind needs.
  const std::string target = member(path, "target");
  const ActionTarget& t = a.target;
  const auto need_position = [&] {
    if (!t.position) throw FieldError(member(target, "position"), "required for this kind");
    check_finite(*t.position, member(target, "position"));
  };
  const auto need_orientation = [&] {
    if (!t.orientation) throw FieldError(member(target, "orientation"), "required for this kind");
    check_unit(*t.orientation, member(target, "orientation"));
  };
  switch (a.kind) {
    case ActionKind::kBendTorso: {
      for (int d = 0; d < 3; ++d) {
        const char* name = d == 0 ? "bend.forward" : d == 1 ? "bend.lateral" : "bend.axial";
        check_finite(t.bend[d], member(target, name));
        if (std::abs(t.bend[d]) > M_PI) throw FieldError(member(target, name), "beyond pi rad");
      }
      try {
        spine_distribution(a.distribution);
      } catch (const FieldError& e) {
        throw FieldError(member(path, "distribution"), e.problem());
      }
      break;
    }
    case ActionKind::kRotatePelvis:
      need_orientation();
      break;
    case ActionKind::kMoveCom:
      need_position();
      if (t.com_height && t.position->y() <= 0.1) {
        throw FieldError(member(target, "position"), "a centre-of-mass height must be > 0.1 m");
      }
      break;
    case ActionKind::kMoveFoot:
      need_position();
      if (t.heading) check_finite(*t.heading, member(target, "heading"));
      break;
    case ActionKind::kRaiseHeel:
      if (!std::isfinite(t.angle) || t.angle < 0.0 || t.angle > 1.2) {
        throw FieldError(member(target, "angle"), "must be between 0 and 1.2 rad");
      }
      break;
    case ActionKind::kReach:
      if (a.site.empty()) throw FieldError(member(path, "site"), "required for a reach");
      model.site_id(a.site, member(path, "site"));
      if (!t.position && !t.orientation) {
        throw FieldError(target, "a reach needs a position, an orientation or both");
      }
      if (t.position) check_finite(*t.position, member(target, "position"));
      if (t.orientation) check_unit(*t.orientation, member(target, "orientation"));
      break;
    case ActionKind::kConstraint: {
      const std::string goal = member(path, "goal");
      const ConstraintKind k = a.goal.kind;
      if (static_cast<int>(k) > static_cast<int>(ConstraintKind::kDofValue)) {
        throw FieldError(member(goal, "kind"), "unknown constraint kind");
      }
      if (!std::isfinite(a.goal.length_scale) || !(a.goal.length_scale > 0.0)) {
        throw FieldError(member(goal, "length_scale"), "must be > 0");
      }
      if (k == ConstraintKind::kDofValue) {
        const int dof = model.dof_id(a.goal.dof, member(goal, "dof"));
        if (!std::isfinite(t.value) || t.value < model.dof_lower[dof] ||
            t.value > model.dof_upper[dof]) {
          throw FieldError(member(target, "value"), "outside the DOF's limits");
        }
        break;
      }
      if (!is_com_kind(k)) {
        if (a.site.empty()) throw FieldError(member(path, "site"), "required for this kind");
        model.site_id(a.site, member(path, "site"));
        check_finite(a.goal.site_point, member(goal, "site_point"));
      }
      if (k == ConstraintKind::kAxisAlign || k == ConstraintKind::kAim) {
        check_unit(a.goal.site_axis, member(goal, "site_axis"));
      }
      if (k == ConstraintKind::kPointOnPlane || k == ConstraintKind::kPointOnLine) {
        check_unit(a.goal.line_axis, member(goal, "line_axis"));
      }
      if (uses_position(k)) need_position();
      if (uses_orientation(k)) need_orientation();
      if (k == ConstraintKind::kAxisAlign) {
        if (!t.axis) throw FieldError(member(target, "axis"), "required for axis_align");
        check_unit(*t.axis, member(target, "axis"));
      }
      break;
    }
  }
}

std::string action_body_part(const Action& a) {
  switch (a.kind) {
    case ActionKind::kBendTorso:
      return "torso";
    case ActionKind::kRotatePelvis:
      return "pelvis";
    case ActionKind::kMoveCom:
      return "com";
    case ActionKind::kMoveFoot:
    case ActionKind::kRaiseHeel:
      return std::string(foot_name(a.foot)) + "_foot";
    case ActionKind::kReach:
      return a.site;
    case ActionKind::kConstraint:
      if (is_com_kind(a.goal.kind)) return "com";
      if (a.goal.kind == ConstraintKind::kDofValue) return a.goal.dof;
      return a.site;
  }
  return "";
}

std::string action_channel(const Action& a) {
  const std::string part = action_body_part(a);
  switch (a.kind) {
    case ActionKind::kBendTorso:
      return part + ".bend";
    case ActionKind::kRotatePelvis:
      return part + ".orientation";
    case ActionKind::kMoveCom:
      return part + ".balance";
    case ActionKind::kMoveFoot:
      return part + ".position";
    case ActionKind::kRaiseHeel:
      return part + ".heel";
    case ActionKind::kReach:
    case ActionKind::kConstraint:
      return part + ".goal";
  }
  return part;
}

}  // namespace stance
