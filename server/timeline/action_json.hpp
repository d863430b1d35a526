#pragma once
/// JSON forms of actions, timelines, the timeline picture and the clock (protocol and disk).
/// Radians, metres, seconds; quaternions [x, y, z, w]; +Y up, +Z forward. Readers check types,
/// names and ranges that need no Model (validate_action does the rest), reject unknown fields,
/// and name the offending field in FieldError, e.g. "actions[3].weight.kind".
///
/// An action:
///   {"id": 3, "kind": "reach", "label": "...", "site": "right_palm", "foot": "left",
///    "start": 0.5, "end": 1.5,
///    "target": {"position": [x, y, z], "orientation": [x, y, z, w], "heading": 0.2,
///               "com_height": false, "angle": 0.3,
///               "bend": {"forward": 0.5, "lateral": 0, "axial": 0},
///               "axis": [x, y, z], "value": 0.1},
///    "weight": {"kind": "constant"|"increase"|"decrease"|"ease_in_out", "scale": 1, "low": 0,
///               "ramp": 0.25},
///    "profile": {"kind": "linear"|"ease_in_out", "accel": 0.25},
///    "distribution": "whole_spine",
///    "goal": {"kind": "position"|"orientation"|"pose"|"axis_align"|"aim"|"point_on_plane"|
///             "point_on_line"|"com_over_point"|"com_at_point"|"dof_value",
///             "site_point": [..], "site_axis": [..], "line_axis": [..], "dof": "...",
///             "length_scale": 0.2}}
/// Kinds: bend_torso, rotate_pelvis, move_com, move_foot, raise_heel, reach, constraint. Only
/// "kind" is required (without a base); the writer omits nothing but unset optional targets.

#include <string>

#include <nlohmann/json.hpp>

#include "timeline/action.hpp"
#include "timeline/clock.hpp"
#include "timeline/timeline.hpp"

namespace stance {

/// Reads an action. Fields absent from `json` come from `base` (action.modify patches an
/// existing action; a target member set to null clears an optional target) or, without a base,
/// from Action's defaults. `prefix` starts the field paths ("" gives "weight.kind"). Throws
/// FieldError for a bad type, an unknown name or field, a quaternion further than 1e-3 from unit
/// (closer ones are normalised), a non-finite number.
Action action_from_json(const nlohmann::json& json, const std::string& prefix = "",
                        const Action* base = nullptr);
nlohmann::json action_to_json(const Action& action);

/// {"frame_rate": 60, "cross_fade": true}; absent fields from `base`.
TimelineSettings settings_from_json(const nlohmann::json& json, const std::string& prefix = "",
                                    const TimelineSettings& base = {});
nlohmann::json settings_to_json(const TimelineSettings& settings);

/// {"settings": {...}, "actions": [...], "next_id": n}; errors name "actions[i]...". next_id,
/// when absent, is one past the largest id. (Checking against a Model: validate_timeline.)
Timeline timeline_from_json(const nlohmann::json& json, const std::string& prefix = "");
nlohmann::json timeline_to_json(const Timeline& timeline);

/// {"duration", "frame_rate", "cross_fade", "tracks": [{"body_part", "lanes", "items": [{"id",
/// "kind", "label", "start", "end", "lane", "fades": [[begin, end]...], "weight": [...]}]}]}.
nlohmann::json picture_to_json(const TimelinePicture& picture);

/// {"mode": "frozen"|"running", "t", "rate", "playing", "loop", "loop_begin", "loop_end"}.
nlohmann::json clock_to_json(const Clock& clock);

/// "position", "orientation", ... (as in the goal kinds above).
const char* goal_kind_name(ConstraintKind kind);

}  // namespace stance
