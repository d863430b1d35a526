#pragma once
/// Actions (Phillips & Badler 1991, §6): a scripted change to a constraint controlling the body,
/// as plain data. An action has a start and an end time, a target, a weight that is a function of
/// its normalised time u = (t - start) / (end - start) in [0, 1], and a goal-velocity profile s(u)
/// that interpolates its goal from the value captured when it starts (the end effector's current
/// position / orientation, or the behaviour's current goal) to the target:
///     goal(u) = lerp(start_value, target, s(u))      (orientations by slerp).
/// One kind per manipulation of §5 — bend torso, rotate pelvis, move the centre of mass, move a
/// foot, raise a heel — plus a site goal (a reach) and a generic constraint. How each kind acts on
/// the posture is stated in playback.hpp. Units: seconds, metres, radians; world +Y up, +Z forward.
/// The Model is never changed; validate_action only reads it to resolve names.

#include <cstdint>
#include <optional>
#include <string>

#include "behavior/behaviors.hpp"
#include "behavior/spine.hpp"
#include "kinematics/model.hpp"
#include "kinematics/pose.hpp"
#include "solver/constraint.hpp"

namespace stance {

/// What an action changes.
enum class ActionKind : std::uint8_t {
  kBendTorso,     ///< the torso's total bend (target.bend), spread by `distribution`
  kRotatePelvis,  ///< the pelvis hold's world orientation (target.orientation)
  kMoveCom,       ///< the balance point (target.position x, z) and, with target.com_height,
                  ///< the centre-of-mass height (target.position y)
  kMoveFoot,      ///< `foot`'s ball position (target.position) and, if given, heading
  kRaiseHeel,     ///< `foot`'s heel raise angle (target.angle)
  kReach,         ///< `site` to target.position and/or target.orientation (a site goal)
  kConstraint,    ///< a generic constraint (`goal` says which) whose target is interpolated
};

/// "bend_torso", "rotate_pelvis", "move_com", "move_foot", "raise_heel", "reach", "constraint".
const char* action_kind_name(ActionKind kind);
/// Inverse of action_kind_name; nullopt for an unknown name.
std::optional<ActionKind> action_kind_from_name(const std::string& name);

/// The weight of an action's constraint as a function of its normalised time u in [0, 1]
/// (paper §6: "may increase, decrease, ease in and then ease out, or remain constant").
enum class WeightKind : std::uint8_t {
  kConstant,   ///< w = scale
  kIncrease,   ///< w = scale (low + (1 - low) u)
  kDecrease,   ///< w = scale (low + (1 - low) (1 - u))
  kEaseInOut,  ///< from scale*low up to scale over [0, ramp], scale, down to scale*low over
               ///< [1 - ramp, 1]; each ramp a smoothstep (zero slope at both of its ends)
};

/// "constant", "increase", "decrease", "ease_in_out".
const char* weight_kind_name(WeightKind kind);
std::optional<WeightKind> weight_kind_from_name(const std::string& name);

struct WeightFunction {
  WeightKind kind = WeightKind::kConstant;  ///< shape
  double scale = 1.0;  ///< peak weight (> 0, <= 1e6): the constraint weight w_c at full strength
  double low = 0.0;    ///< [0, 1]: the fraction of scale at the low end of a ramp
  double ramp = 0.25;  ///< (0, 0.5]: kEaseInOut, fraction of the lifetime each ramp takes
};

/// The weight at normalised time u (clamped into [0, 1]), in [scale*low, scale].
double evaluate_weight(const WeightFunction& f, double u);

/// How the goal moves from its start value to the target over the lifetime (goal velocity).
enum class ProfileKind : std::uint8_t {
  kLinear,     ///< s = u: constant goal velocity
  kEaseInOut,  ///< trapezoidal goal velocity: accelerates over [0, accel], constant, decelerates
               ///< over [1 - accel, 1]; s is C1 with zero velocity at both ends
};

/// "linear", "ease_in_out".
const char* profile_kind_name(ProfileKind kind);
std::optional<ProfileKind> profile_kind_from_name(const std::string& name);

struct Profile {
  ProfileKind kind = ProfileKind::kLinear;  ///< shape
  double accel = 0.25;  ///< (0, 0.5]: kEaseInOut, fraction of the lifetime spent accelerating
                        ///< (and as much decelerating); 0.5 is a pure quadratic ease
};

/// The interpolation fraction s(u) in [0, 1] at normalised time u (clamped into [0, 1]);
/// s(0) = 0, s(1) = 1, s(0.5) = 0.5 for both shapes.
double evaluate_profile(const Profile& p, double u);

/// What an action moves towards. Which fields a kind reads is listed on each.
struct ActionTarget {
  std::optional<Vec3> position;     ///< m, world: kReach, kMoveCom, kMoveFoot (the ball; y > 0
                                    ///< lifts the foot), kConstraint (position-type kinds)
  std::optional<Quat> orientation;  ///< world, unit: kReach, kRotatePelvis (the pelvis_centre
                                    ///< site), kConstraint (kOrientation, kPose)
  std::optional<double> heading;    ///< rad about +Y from facing +Z: kMoveFoot (else twist free)
  bool com_height = false;          ///< kMoveCom: position.y is also a centre-of-mass height goal
  double angle = 0.0;               ///< rad, [0, 1.2]: kRaiseHeel
  SpineBend bend;                   ///< rad, each in [-pi, pi]: kBendTorso
  std::optional<Vec3> axis;         ///< unit world direction: kConstraint kAxisAlign
  double value = 0.0;               ///< rad or m: kConstraint kDofValue
};

/// The fixed part of a generic constraint (kConstraint): what is constrained, not where to.
struct GoalSpec {
  ConstraintKind kind = ConstraintKind::kPosition;  ///< any kind of solver/constraint.hpp
  Vec3 site_point = Vec3::Zero();                   ///< end-effector point in the site frame, m
  Vec3 site_axis = Vec3::UnitZ();                   ///< unit site axis (kAxisAlign, kAim)
  Vec3 line_axis = Vec3::UnitY();  ///< unit world plane normal / line direction (kPointOnPlane,
                                   ///< kPointOnLine)
  std::string dof;                 ///< DOF name (kDofValue)
  double length_scale = 0.2;       ///< m per rad for angular residuals (> 0)
};

/// One action.
struct Action {
  int id = 0;                            ///< >= 1, unique in a timeline; 0 = assign one when added
  ActionKind kind = ActionKind::kReach;  ///< what it changes
  std::string label;                     ///< free text for a UI
  std::string site;         ///< kReach, kConstraint (except the COM and DOF kinds): site name
  Foot foot = Foot::kLeft;  ///< kMoveFoot, kRaiseHeel
  double start = 0.0;       ///< s, >= 0
  double end = 1.0;         ///< s, > start
  ActionTarget target;      ///< where to
  WeightFunction weight;    ///< w(u)
  Profile profile;          ///< s(u)
  std::string distribution = "whole_spine";  ///< kBendTorso: a named spine distribution
  GoalSpec goal;                             ///< kConstraint
};

/// Field-by-field equality (used to find what an edit changed).
bool operator==(const ActionTarget& a, const ActionTarget& b);
bool operator==(const GoalSpec& a, const GoalSpec& b);
bool operator==(const Action& a, const Action& b);

/// Checks `action` against `model` and the rules above; throws FieldError with the field's path
/// under `path` (e.g. "actions[3]" gives "actions[3].weight.kind", "" gives "weight.kind"):
/// `id` (< 0), `start` (negative or not finite), `end` (not after start, not finite, or past one
/// hour), `site` (missing or unknown), `target.*` (missing for the kind, not finite, not unit,
/// out of range), `weight.scale|low|ramp`, `profile.accel`, `distribution` (unknown),
/// `goal.kind|dof|site_axis|line_axis|length_scale`. Changes nothing.
void validate_action(const Model& model, const Action& action, const std::string& path = "");

/// The body part an action works on, for a UI and for cross-fading: "torso", "pelvis", "com",
/// "left_foot" / "right_foot", or the site name (kReach, kConstraint; "com" or the DOF name for
/// the COM and DOF kinds of kConstraint).
std::string action_body_part(const Action& action);

/// The quantity an action drives, finer than the body part: actions with equal channels blend
/// (and cross-fade); e.g. "left_foot.position" and "left_foot.heel" are both the left foot.
std::string action_channel(const Action& action);

}  // namespace stance
