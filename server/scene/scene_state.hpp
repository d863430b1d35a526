#pragma once
/// SceneState: everything about a scene that an edit can change, as plain copyable data — the
/// figure's parameters, the posture, the passive behaviours, the user's constraints and the
/// timeline. An edit builds a new SceneState from the current one; the undo history, the journal
/// and the snapshots all store SceneStates, and their JSON form (state_to_json) is the on-disk
/// format. Conversions here check every field and name it in FieldError.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "behavior/behaviors.hpp"
#include "figure/human_figure.hpp"
#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "solver/constraint.hpp"
#include "timeline/timeline.hpp"

namespace stance {

/// A constraint the user added (a hand reach, a dragged site), solved with the behaviours.
struct UserConstraint {
  std::uint64_t id = 0;   ///< unique within the scene, never reused
  Constraint constraint;  ///< site and target resolved against the scene's model
};

/// Where the figure is: its DOF values and how it is rooted.
struct Posture {
  Eigen::VectorXd q;  ///< [ndofs]
  int root_site = -1;
  Pose X_W_root;
};

struct SceneState {
  std::string name;                         ///< shown to users; not necessarily unique
  HumanParameters figure;                   ///< what the scene's figure is built from
  Posture posture;                          ///< the solved posture
  Behaviors behaviors;                      ///< the passive behaviours and their goals
  std::vector<UserConstraint> constraints;  ///< in the order they were added
  std::uint64_t next_constraint_id = 1;
  /// The scene's actions. Their base (the posture at t = 0) is the interactive posture and
  /// behaviours above: posing the figure while the clock runs re-poses the start of the sequence.
  Timeline timeline;
  std::uint64_t rev = 0;  ///< revision: +1 per accepted edit
};

/// Limits of what a scene may hold (the protocol reports them in server.hello).
inline constexpr std::size_t kMaxConstraints = 64;
inline constexpr std::size_t kMaxActions = 1000;
inline constexpr std::size_t kMaxNameLength = 128;

Posture posture_of(const Data& data);
/// Sets data's q and rooting from `posture` and runs forward kinematics and the centre of mass.
void apply_posture(const Model& model, const Posture& posture, Data& data);

// ---- JSON forms (protocol and disk) ----

nlohmann::json behaviors_to_json(const Behaviors& b);
/// Overrides the fields of `b` present in `json` (a partial object is a patch); `prefix` starts
/// the field paths. Throws FieldError (nothing changed) for a bad or unknown field.
void patch_behaviors(const nlohmann::json& json, const std::string& prefix, Behaviors& b);

nlohmann::json distribution_to_json(const SpineDistribution& d);
/// A distribution by name ("whole_spine"...) or as an object of SpineDistribution's fields,
/// optionally {"name": ..., <overrides>}.
SpineDistribution distribution_from_json(const nlohmann::json& json, const std::string& field);

/// {"id", "kind", "site", "site_point", "site_axis", "target": {...}, "weight", "dofs"?, "name"}.
nlohmann::json constraint_to_json(const Model& model, const UserConstraint& c);
/// Reads a user constraint (kinds: position, orientation, pose, axis_align, aim, point_on_plane,
/// point_on_line, com_over_point, com_at_point, dof_value). Site and DOF names are resolved in
/// `model`; unknown ones throw FieldError whose problem starts with "unknown". `base` supplies
/// fields absent from `json` (constraint.update patches an existing constraint).
Constraint constraint_from_json(const Model& model, const nlohmann::json& json,
                                const std::string& prefix, const Constraint* base = nullptr);
const char* constraint_kind_name(ConstraintKind kind);

nlohmann::json posture_to_json(const Model& model, const Posture& p);
Posture posture_from_json(const Model& model, const nlohmann::json& json,
                          const std::string& prefix);

nlohmann::json figure_parameters_to_json(const HumanParameters& p);
/// {stature?, mass?, sex?} over the defaults; range-checked by build_human_figure's rules.
HumanParameters figure_parameters_from_json(const nlohmann::json& json, const std::string& prefix);

/// The whole state, exactly (doubles round-trip).
nlohmann::json state_to_json(const Model& model, const SceneState& s);
SceneState state_from_json(const Model& model, const nlohmann::json& json);

}  // namespace stance
