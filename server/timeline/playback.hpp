#pragma once
/// Playback: the posture a timeline gives at any time, deterministically. The Model is never
/// changed; a Playback holds the base posture (the scene's rest of the timeline: Data + Behaviors
/// at t = 0), a cache of simulated frames (checkpoints) and its solver buffers.
///
/// Determinism. Time is simulated at the timeline's fixed frame rate from the base: frame k (time
/// k / frame_rate) is one posture solve warm-started from frame k - 1, so the posture of frame k
/// is a function of (timeline, base) only — the same, bit for bit, whether reached by playing
/// from 0, by seeking, or after edits elsewhere were undone. The posture at a time t is that of
/// frame_at(t) (held until the next frame); from one second (frame_rate frames) after the last
/// action's end frame on, the posture is that of that frame, so that a seek far past the end does
/// not simulate the idle time in between. Solves are capped by iterations, not by wall time
/// (PlaybackOptions::solver.max_seconds is raised to 1 s, a thousand times what a frame's solve
/// takes), so the load of the machine does not change a result: only a frame whose solve was
/// stalled for most of a second (and so cut short, or denied the retry from rest that a stuck
/// solve gets within what is left of the cap) could come out differently. Every
/// `checkpoint_interval` frames the whole state (Data, Behaviors, captured starts) is kept, so a
/// seek simulates at most that many frames from the nearest one; an edit drops the checkpoints from
/// the first frame the edited actions touch onwards.
///
/// How an action acts (paper §6: each action has its own constraints, its goal interpolated from
/// the value captured at its start; the passive behaviours keep running):
///  - Start capture: at its first frame an action records, from the posture of the previous frame,
///    the current value of what it drives: the end effector's position / orientation (kReach,
///    kConstraint: the site point, its orientation, the site axis in world, the COM, the DOF
///    value, or for kAim the point now aimed at, at the target's distance), or the behaviour's
///    current goal (bend: the held bend or the spine's current one; pelvis: the held orientation
///    or the current one; balance: the balance point and the COM height held or current; foot:
///    its ball goal and heading — the foot's actual heading while its twist is free; heel: the
///    heel raise). Its goal at normalised time u is lerp(start, target, s(u)), slerp for
///    orientations (and, for kAxisAlign, the direction turned about their common normal).
///  - Behaviour kinds (bend torso, rotate pelvis, move COM, move foot, raise heel) drive the goal
///    of the passive behaviour that holds the same quantity, since two constraints on one
///    quantity would only fight: its goal becomes the mean of the active actions' goals weighted
///    by their weights w(u) (cross-fade included; orientations by successive slerp), so a lone
///    action reaches its target exactly whatever its weight. When no action drives it (all weights
///    0, or the last one has ended), the behaviour holds where it is (paper §4: the pelvis "holds
///    its current orientation"). A rotate-pelvis action turns the pelvis hold on, a bend action
///    the bend (with the distribution of the strongest active bend, laid out from the current
///    posture: each frame spreads only the change of the total from the vertebrae as they are,
///    so a bend moves on from the spine's shape at its start, with no jump), a move-COM action
///    makes the balance fixed at its point (and holds the COM height with target.com_height), a
///    move-foot action with a heading fixes the foot's heading. A move-foot action on the dominant
///    foot first makes the other foot dominant (re-rooted without moving anything), so that the
///    moved foot is the free one.
///  - Site goals (kReach) and generic constraints (kConstraint) add their own constraint to the
///    solve at weight w(u) (weight.scale at full strength, skipped at 0); overlapping ones on one
///    site are several constraints on it, which the IK balances by their weights (position goals
///    on one site point are passed as their exact equivalent: one constraint of the summed
///    weight at the weighted mean of their goals).
///  - An action is active from its start frame to its end frame inclusive (timeline.hpp) and is
///    always applied at u = 1 in its end frame, so it reaches its target even between frames.

#include <span>
#include <utility>
#include <vector>

#include "behavior/behaviors.hpp"
#include "behavior/posture_solver.hpp"
#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "timeline/timeline.hpp"

namespace stance {

/// The solver options of playback: the defaults, with the wall-clock cap (max_seconds) raised to
/// 1 s so that the iteration cap ends a solve and results never depend on the machine's load, and
/// that cap lowered to 12 iterations: a frame warm-starts from the previous one and needs 1 - 3
/// when its goals agree, while goals that conflict (two overlapping aims of the head, say) reach
/// their compromise within a few iterations but are not recognised as a minimum by the solver's
/// stop test and would otherwise cost the full 200 in every frame.
SolverOptions playback_solver_options();

struct PlaybackOptions {
  SolverOptions solver = playback_solver_options();  ///< every frame's posture solve
  int checkpoint_interval = 10;                      ///< frames between checkpoints, >= 1
};

/// What an action captured at its start (the fields its kind uses).
struct ActionStart {
  Vec3 position = Vec3::Zero();  ///< end-effector point, COM (balance point x, z and height y),
                                 ///< or foot ball, m
  Quat orientation = Quat::Identity();  ///< end-effector / pelvis orientation, world
  Vec3 axis = Vec3::UnitY();            ///< kAxisAlign: the site axis in world
  SpineBend bend;                       ///< the torso bend, rad
  double scalar = 0.0;                  ///< heel raise, foot heading (rad) or DOF value
};

/// An action active in a frame.
struct ActiveAction {
  int id = 0;           ///< action id
  double u = 0.0;       ///< normalised time, [0, 1]
  double s = 0.0;       ///< interpolation fraction s(u), [0, 1]
  double weight = 0.0;  ///< effective weight (weight function x cross-fade)
};

/// The full state of one frame: everything the next frame needs.
struct TimelineFrame {
  explicit TimelineFrame(const Model& model) : data(model) {}
  int frame = -1;                    ///< frame index; -1 is the base (before frame 0)
  double t = 0.0;                    ///< s, frame / frame_rate
  Data data;                         ///< the posture
  Behaviors behaviors;               ///< the behaviours' goals as the actions left them
  PostureReport report;              ///< this frame's solve (empty for the base)
  std::vector<ActionStart> starts;   ///< [action, in (start, id) order] captured start values
  std::vector<ActiveAction> active;  ///< actions active in this frame, in (start, id) order
};

/// An action of the timeline as playback uses it.
struct CompiledAction {
  Action action;                   ///< as in the timeline
  int start_frame = 0;             ///< first active frame
  int end_frame = 0;               ///< last active frame (u = 1)
  int site = -1;                   ///< resolved site id (kReach, kConstraint)
  int dof = -1;                    ///< resolved DOF id (kConstraint kDofValue)
  SpineDistribution distribution;  ///< resolved (kBendTorso)
  std::vector<FadeWindow> fades;   ///< cross-fade windows
};

/// A timeline's playback cache over one base posture. Copyable; reads the Model it was made with,
/// which must outlive it.
struct Playback {
  /// Takes the base posture and behaviours (copied) and checks them with one trial solve; throws
  /// FieldError (`behaviors...` as solve_posture does, `checkpoint_interval`) on bad input.
  Playback(const Model& model, const Data& base, const Behaviors& base_behaviors,
           PlaybackOptions options = {});

  const Model* model;                      ///< the figure
  PlaybackOptions options;                 ///< solver options, checkpoint interval
  PostureWorkspace ws;                     ///< posture-solve buffers
  bool compiled = false;                   ///< whether `actions` reflect a timeline yet
  TimelineSettings settings;               ///< of the compiled timeline
  std::vector<CompiledAction> actions;     ///< compiled timeline, (start, id) order
  std::vector<std::pair<int, int>> by_id;  ///< (id, index into actions), sorted by id
  TimelineFrame base;                      ///< frame -1: the base posture
  std::vector<TimelineFrame> checkpoints;  ///< [j] = frame j * checkpoint_interval, a prefix
  TimelineFrame current;                   ///< the last frame evaluated (frame -2: none)
  TimelineFrame prefill;                   ///< extend_checkpoints' progress (frame -2: none)
  std::vector<Constraint> goals;           ///< scratch: this frame's action constraints
  long frames_simulated = 0;               ///< frames solved since construction (statistics)
};

/// The frame at time t (s, >= 0): see frame_at. Brings the playback up to date with `timeline`
/// first (an edit is found by comparing with the compiled copy; the checkpoints from the first
/// frame it touches on are dropped). Throws FieldError("t") for a negative or non-finite t, or
/// what validate_timeline says for a bad timeline — the playback then unchanged. The reference is
/// valid until the next call on this playback.
const TimelineFrame& evaluate(Playback& playback, const Timeline& timeline, double t);

/// The same for a frame index (>= 0; FieldError("frame") otherwise). The returned frame's index
/// is min(frame, hold_frame(playback)) (see the file comment).
const TimelineFrame& evaluate_frame(Playback& playback, const Timeline& timeline, int frame);

/// The frame from which the posture holds: the last action's end frame plus one second of
/// frames (frame_rate frames after 0 for an empty timeline). Valid once the playback has seen
/// the timeline (after an evaluate).
int hold_frame(const Playback& playback);

/// Simulates up to `max_frames` frames beyond the last checkpoint to add checkpoints up to the
/// hold frame (idle-time work, so that later seeks are cheap). Returns true when the checkpoints
/// cover the whole timeline. Throws what evaluate throws for a bad timeline.
bool extend_checkpoints(Playback& playback, const Timeline& timeline, int max_frames);

/// Replaces the base posture and behaviours (checked as the constructor does); every frame is
/// recomputed from it.
void set_base(Playback& playback, const Data& base, const Behaviors& base_behaviors);

/// Drops every cached frame (they are recomputed on demand).
void invalidate(Playback& playback);

}  // namespace stance
