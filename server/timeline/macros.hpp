#pragma once
/// Macros (the paper's "future work": macro-like control): editable action sequences for the
/// motions its introduction names — shift the weight onto a foot, take a step, turn in place.
/// A macro returns ordinary actions (ids 0, to be added with add_actions) that the user can then
/// edit; it plans from the behaviours the figure has at the macro's start time (for a timeline,
/// the Behaviors of playback's frame at `start`) and reads the Model only through the rig.
///
/// A step with foot F (the other foot S supports) is five actions, each starting where the one
/// before ended (start capture): move the COM over S's sole (0 - 30 % of the duration), lift F
/// by `clearance` (30 - 45 %), move it at that height to its new place (45 - 70 %), put it down
/// (70 - 80 %), move the COM back between the feet at their new places (80 - 100 %); all with
/// ease-in-out profiles, so the goals start and stop at rest. F leaves the floor only once the
/// COM is over S, so the figure stays statically balanced throughout.

#include <vector>

#include "behavior/behaviors.hpp"
#include "behavior/posture_solver.hpp"
#include "timeline/action.hpp"

namespace stance {

enum class StepDirection { kFront, kBack, kSide };

/// "front", "back", "side".
const char* step_direction_name(StepDirection direction);

/// Macro parameters beyond the motion itself.
struct MacroOptions {
  double clearance = 0.05;        ///< m, (0, 0.3]: how high a stepping foot is lifted
  double max_turn_step = 0.7854;  ///< rad, (0, pi/2]: largest turn of one pair of steps
};

/// One action moving the COM over `onto`'s sole (the centroid of its contacts where its goal puts
/// it) over [start, start + duration]. FieldError("start" | "duration") for a negative start or a
/// non-positive duration.
std::vector<Action> shift_weight(const Behaviors& behaviors, const BehaviorRig& rig, Foot onto,
                                 double start, double duration);

/// A step with `foot` (see the file comment) by `distance` (m, (0, 0.8]) in `direction` relative
/// to the figure's facing (the mean heading of the feet goals): front, back, or to the foot's
/// own side. FieldError("distance" | "start" | "duration" | "clearance").
std::vector<Action> step(const Behaviors& behaviors, const BehaviorRig& rig, Foot foot,
                         StepDirection direction, double distance, double start, double duration,
                         const MacroOptions& options = {});

/// A step placing `foot`'s ball at `ball` (m, world; y is the floor height there) with the foot
/// turned to `heading` (rad about +Y) — the building block of step and turn.
std::vector<Action> step_to(const Behaviors& behaviors, const BehaviorRig& rig, Foot foot,
                            const Vec3& ball, double heading, double start, double duration,
                            const MacroOptions& options = {});

/// Turns in place by `angle` (rad, + to the left, 0 < |angle| <= 2 pi) about the point between the
/// balls of the feet: ceil(|angle| / max_turn_step) rounds, each a step of the foot on the side of
/// the turn, then of the other foot, to their places rotated about that point, while the pelvis
/// twists by the round's share. FieldError("angle" | "start" | "duration").
std::vector<Action> turn(const Behaviors& behaviors, const BehaviorRig& rig, double angle,
                         double start, double duration, const MacroOptions& options = {});

}  // namespace stance
