#pragma once
/// The timeline: a movement sequence as plain data (paper §6: "create, modify, and delete actions
/// and get a global picture of a movement sequence"), its editing functions, the optional
/// automatic cross-fade of overlapping actions, and the picture a UI draws. Every edit validates
/// against the (never changed) Model first and changes nothing when it throws FieldError.
///
/// Cross-fade (beyond the paper, which leaves it to the user): when two actions on the same
/// channel (action_channel: the same quantity of the same body part) overlap in time and one ends
/// before the other, the one that ends first has its weight multiplied by a smooth decay from 1 at
/// the start of the overlap to 0 at its own end, so that its goal hands over to the other's
/// instead of vanishing abruptly (the paper's discontinuity case). Two actions ending together
/// are not faded.

#include <span>
#include <string>
#include <vector>

#include "kinematics/model.hpp"
#include "timeline/action.hpp"

namespace stance {

struct TimelineSettings {
  double frame_rate = 60.0;  ///< Hz, [1, 1000]: the fixed step playback simulates at
  bool cross_fade = true;    ///< automatic cross-fade of overlapping actions on one channel
};

struct Timeline {
  std::vector<Action> actions;  ///< in creation order; ids unique
  TimelineSettings settings;    ///< frame rate, cross-fade
  int next_id = 1;              ///< the id the next action created without one gets
};

/// Checks the settings; FieldError("<path>.frame_rate", ...) when outside [1, 1000] Hz.
void validate_settings(const TimelineSettings& settings, const std::string& path = "settings");

/// Checks every action (paths "actions[i]..."), unique ids ("actions[i].id": duplicate) and the
/// settings. Changes nothing.
void validate_timeline(const Model& model, const Timeline& timeline);

/// Adds an action after validating it; an id of 0 gets `next_id`. Returns its id. Throws
/// FieldError (`id`: already used, or what validate_action says) with the timeline unchanged.
int add_action(Timeline& timeline, const Model& model, Action action);

/// Adds several actions at once (e.g. a macro's): all are validated first (paths "[i]..."), then
/// all are added; nothing is added if one is bad. Returns their ids.
std::vector<int> add_actions(Timeline& timeline, const Model& model,
                             std::span<const Action> actions);

/// Replaces the action with `action.id`. Throws FieldError("id", "unknown action") or what
/// validate_action says, with the timeline unchanged.
void modify_action(Timeline& timeline, const Model& model, const Action& action);

/// Deletes the action `id`; FieldError("id", "unknown action") when there is none.
void remove_action(Timeline& timeline, int id);

/// The action `id`, or nullptr.
const Action* find_action(const Timeline& timeline, int id);

/// End of the last action, s (0 for an empty timeline).
double timeline_duration(const Timeline& timeline);

/// The frame index at time t (s, >= 0): floor(t * frame_rate), with t within 1e-6 of a frame
/// time snapped to it. Playback holds each frame's posture until the next.
int frame_at(const TimelineSettings& settings, double t);

/// First frame at which an action is active: the first frame time >= start (within 1e-6 frame).
int action_start_frame(const Action& action, const TimelineSettings& settings);
/// Last frame at which it is active: the first frame time >= end, so that it always reaches its
/// target (an action shorter than a frame is applied at u = 1 in one frame); >= the start frame.
int action_end_frame(const Action& action, const TimelineSettings& settings);

/// A window [begin, end] (s) over which an action's weight decays from 1 to 0 (cross-fade).
struct FadeWindow {
  double begin = 0.0;  ///< s, the start of the overlap
  double end = 0.0;    ///< s, the end of the fading action
};

/// The cross-fade windows of every action, [i] for timeline.actions[i] (empty vectors when
/// settings.cross_fade is off or an action overlaps nothing that outlives it).
std::vector<std::vector<FadeWindow>> cross_fade_windows(const Timeline& timeline);

/// The product of the decays of `windows` at t: 1 before a window, 1 - smoothstep inside it,
/// 0 after it.
double fade_factor(std::span<const FadeWindow> windows, double t);

/// The weight action `a` has at time t, cross-fade included:
/// evaluate_weight(a.weight, u(t)) * fade_factor(windows, t); 0 outside [start, end].
double effective_weight(const Action& a, std::span<const FadeWindow> windows, double t);

/// The ids of the actions active at t (start <= t <= end), in (start, id) order.
std::vector<int> active_actions(const Timeline& timeline, double t);

/// One action in the picture.
struct PictureItem {
  int id = 0;  ///< action id
  ActionKind kind = ActionKind::kReach;
  std::string label;              ///< the action's label
  double start = 0.0;             ///< s
  double end = 0.0;               ///< s
  int lane = 0;                   ///< row within its body part's track: overlapping actions stack
  std::vector<FadeWindow> fades;  ///< where the cross-fade decays its weight
  std::vector<double> weight;     ///< effective weight at `samples` evenly spaced times from
                                  ///< start to end (cross-fade included), for an envelope
};

/// The actions on one body part.
struct PictureTrack {
  std::string body_part;           ///< action_body_part
  int lanes = 0;                   ///< rows the track needs
  std::vector<PictureItem> items;  ///< in (start, id) order
};

/// The global picture of the sequence: what is active when, on which body part.
struct TimelinePicture {
  double duration = 0.0;             ///< s
  double frame_rate = 60.0;          ///< Hz
  bool cross_fade = true;            ///< whether fades apply
  std::vector<PictureTrack> tracks;  ///< in order of each track's first action
};

/// Builds the picture; each item's weight envelope has `samples` (>= 2) values. Lanes are
/// assigned greedily (first lane whose last action ended before this one starts).
TimelinePicture timeline_picture(const Timeline& timeline, int samples = 16);

}  // namespace stance
