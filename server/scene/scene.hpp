#pragma once
/// A scene at run time: its state (scene_state.hpp), the posture solved from it, the undo and
/// redo histories, its store on disk and who is watching it. Plain data: the functions that
/// change it are the protocol methods (scene_methods.hpp), and SceneService runs all of them for
/// one scene on that scene's strand, so nothing here is locked.

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "behavior/posture_solver.hpp"
#include "net/service.hpp"
#include "scene/scene_state.hpp"
#include "scene/scene_store.hpp"
#include "timeline/clock.hpp"
#include "timeline/playback.hpp"

namespace stance {

/// A figure and the behaviours' lookups in it, shared by every scene built from the same
/// parameters (immutable).
struct SceneFigure {
  HumanParameters params;
  Model model;
  BehaviorRig rig;
};

/// The figure for `params`, built once per distinct parameters and cached for the process.
/// Throws FieldError for parameters out of range.
std::shared_ptr<const SceneFigure> scene_figure(const HumanParameters& params);

/// Which parts a frame carries (frames.subscribe's `fields`; all by default).
struct FrameFields {
  bool root = true, q = true, com = true, balance = true, support_polygon = true, solve = true;
  bool segments = false;  ///< every segment's world pose [px, py, pz, qx, qy, qz, qw] (viewers)
};

/// A client's subscription to a scene's frames.
struct Subscription {
  std::uint64_t id = 0;
  std::weak_ptr<net::Peer> peer;
  double min_interval = 0.0;  ///< s, 1 / max_hz
  FrameFields fields;
  std::chrono::steady_clock::time_point last_sent{};
  bool pending = false;  ///< a frame is due once min_interval has passed
};

struct Scene {
  std::string id;                             ///< "default", "s2", ...
  std::shared_ptr<const SceneFigure> figure;  ///< model and rig
  SceneState state;                           ///< the current state (rev = state.rev)
  Data data;                                  ///< state.posture, with FK and COM up to date
  PostureReport report;                       ///< the last solve's report
  bool solved = false;                        ///< report belongs to the current posture
  std::deque<SceneState> undo;                ///< older states, newest at the back
  std::deque<SceneState> redo;                ///< undone states, newest undone at the back
  std::string last_edit;              ///< what the last edit was, to fold a drag into one undo step
  std::shared_ptr<SceneStore> store;  ///< shared with the journal writer's jobs
  bool journal_dirty = false;  ///< state changed by goal.move notifications, not yet journaled
  std::vector<Subscription> subscriptions;
  std::map<std::uint64_t, std::weak_ptr<net::Peer>> members;  ///< peers that used the scene
  /// A drag's goal.move notifications not yet announced with scene.changed (they are, with the
  /// latest revision, when the drag is journaled), and the peer that sent them.
  bool change_pending = false;
  std::uint64_t change_editor = 0;
  std::uint64_t frame_seq = 0;
  /// The clock (not journaled: a restarted server comes back frozen at t = 0).
  Clock clock;
  /// The timeline's playback over the interactive posture, made when the clock first runs.
  std::unique_ptr<Playback> playback;
  /// While the clock runs: the timeline's frame at clock.t (owned by playback), else nullptr.
  const TimelineFrame* shown = nullptr;

  /// The posture and report on display: the timeline's frame while the clock runs, else the
  /// interactive posture.
  const Data& shown_data() const { return shown != nullptr ? shown->data : data; }
  const PostureReport& shown_report() const { return shown != nullptr ? shown->report : report; }

  Scene(std::string scene_id, std::shared_ptr<const SceneFigure> fig, SceneState s)
      : id(std::move(scene_id)), figure(std::move(fig)), state(std::move(s)), data(figure->model) {}
};

inline constexpr std::size_t kMaxUndo = 100;

/// The constraints the solver sees for the state's user constraints.
void user_goals(const SceneState& state, std::vector<Constraint>& goals);

/// Solves `data` (starting from its posture) under state's behaviours and user constraints with
/// a per-thread workspace; returns the report (valid until the next solve on this thread).
/// Throws FieldError for invalid goals before changing anything.
const PostureReport& solve_scene(const SceneFigure& figure, const SceneState& state, Data& data,
                                 const SolverOptions& options);

/// The `frame` notification's params (without `subscription`) for the posture on display, as
/// JSON text: an object whose members are in name order (as nlohmann::json writes them).
/// Responses that embed a frame splice this text in (scene_methods.hpp, with_frame).
std::string frame_text(const Scene& scene, const FrameFields& fields);

/// Brings what is shown up to date with the clock: while it runs, evaluates the timeline at
/// clock.t over the interactive posture (re-based when that changed); frozen, shows the
/// interactive posture. Throws FieldError when the timeline cannot be played.
void update_shown(Scene& scene);

/// A new scene's state: the figure standing at rest, default behaviours holding it.
SceneState initial_state(const SceneFigure& figure, std::string name);

}  // namespace stance
