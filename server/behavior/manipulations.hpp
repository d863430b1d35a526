#pragma once
/// The paper's manipulations (§5) as edits of the behaviours' goals: bend torso, rotate pelvis,
/// move the centre of mass, move either foot, raise a heel, switch the dominant foot, reset. Each
/// validates its input and changes nothing when it throws FieldError; solve_posture then gives
/// the posture and its report.

#include <optional>

#include "behavior/behaviors.hpp"
#include "behavior/posture_solver.hpp"
#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance {

/// Bends the torso by total angles (rad; forward +, lateral + to the left, axial + turning left)
/// spread by `distribution`. Throws FieldError("forward" | "lateral" | "axial") if not finite.
void bend_torso(Behaviors& b, const SpineBend& bend, const SpineDistribution& distribution);

/// Sets the pelvis hold to the figure's facing direction (the mean heading of the feet goals)
/// rotated by `forward` (tilt forward, about the lateral axis), `lateral` (tilt to the left) and
/// `twist` (turn to the left about the vertical), rad; turns the pelvis hold on. Throws
/// FieldError("forward" | "lateral" | "twist") if not finite.
void rotate_pelvis(Behaviors& b, double forward, double lateral, double twist);

/// Moves the balance point by delta (x, z) and the centre-of-mass height by delta.y from
/// `current_com` (a vertical move holds the height: down squats, up rises). Fixed mode. Throws
/// FieldError("com" | "delta") if not finite, and FieldError("delta") when the height would be
/// 0.1 m or less.
void move_com(Behaviors& b, const Vec3& current_com, const Vec3& delta);

/// Rises onto the toes by `rise` (m, > 0): both heels are raised by the angle that lifts the
/// ankles by `rise` about the balls of the feet, the balance point moves between the forefeet, and
/// the centre of mass is held `rise` higher than `current_com`. Throws FieldError("rise") when
/// not finite, not positive or beyond what the feet allow (the ankle straight above the ball, or
/// a heel raise past kMaxHeelRaise), FieldError("com") when not finite or not more than 0.1 m
/// above the floor.
void rise_onto_toes(Behaviors& b, const BehaviorRig& rig, const Vec3& current_com, double rise);

/// Moves `foot`'s ball to `position` (its y is kept on the floor height given) and, if given, sets
/// its heading (rad, about +Y from facing +Z; otherwise the sole stays free to twist). Throws
/// FieldError("position" | "heading") if not finite.
void move_foot(Behaviors& b, Foot foot, const Vec3& position, std::optional<double> heading);

/// Raises `foot`'s heel by `angle` (rad, 0 ... 1.2): the foot rotates about its ball. Throws
/// FieldError("angle") if not finite or outside that range.
void raise_heel(Behaviors& b, Foot foot, double angle);

/// Makes `foot` dominant: re-roots the figure at its ball without moving anything and takes both
/// feet goals from where the feet are.
void set_dominant_foot(const Model& model, Data& data, const BehaviorRig& rig, Behaviors& b,
                       Foot foot);

/// The standing rest posture with the default behaviours holding it.
void reset_posture(const Model& model, Data& data, const BehaviorRig& rig, Behaviors& b);

}  // namespace stance
