#include "scene/scene.hpp"

#include <map>
#include <mutex>
#include <unordered_map>

#include "behavior/manipulations.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "scene/json_io.hpp"

namespace stance {

using nlohmann::json;

std::shared_ptr<const SceneFigure> scene_figure(const HumanParameters& params) {
  static std::mutex mutex;
  static std::map<std::tuple<double, double, int>, std::shared_ptr<const SceneFigure>> cache;
  const auto key = std::make_tuple(params.stature_m, params.mass_kg, static_cast<int>(params.sex));
  {
    std::lock_guard lock(mutex);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
  }
  auto figure = std::make_shared<SceneFigure>();
  figure->params = params;
  figure->model = build_model(build_human_figure(params));
  figure->rig = make_behavior_rig(figure->model);
  std::lock_guard lock(mutex);
  return cache.emplace(key, std::move(figure)).first->second;
}

void user_goals(const SceneState& state, std::vector<Constraint>& goals) {
  goals.clear();
  for (const UserConstraint& c : state.constraints) goals.push_back(c.constraint);
}

const PostureReport& solve_scene(const SceneFigure& figure, const SceneState& state, Data& data,
                                 const SolverOptions& options) {
  // Workspaces are per thread and per model: a scene costs no solver memory while idle.
  thread_local std::unordered_map<const Model*, std::unique_ptr<PostureWorkspace>> workspaces;
  thread_local std::vector<Constraint> goals;
  auto& ws = workspaces[&figure.model];
  if (!ws) ws = std::make_unique<PostureWorkspace>(figure.model);
  user_goals(state, goals);
  return solve_posture(figure.model, data, state.behaviors, goals, options, *ws);
}

SceneState initial_state(const SceneFigure& figure, std::string name) {
  SceneState s;
  s.name = std::move(name);
  s.figure = figure.params;
  Data data(figure.model);
  reset_posture(figure.model, data, figure.rig, s.behaviors);
  s.posture = posture_of(data);
  return s;
}

namespace {

json floor_points(const std::vector<FloorPoint>& points) {
  json out = json::array();
  for (const FloorPoint& p : points) out.push_back(json::array({p.x(), 0.0, p.y()}));
  return out;
}

}  // namespace

void update_shown(Scene& scene) {
  if (scene.clock.mode != ClockMode::kRunning) {
    scene.shown = nullptr;
    return;
  }
  const Model& model = scene.figure->model;
  if (!scene.playback) {
    scene.playback = std::make_unique<Playback>(model, scene.data, scene.state.behaviors);
  } else if (scene.playback->base.data.q != scene.data.q ||
             scene.playback->base.data.root_site != scene.data.root_site ||
             scene.playback->base.data.X_W_root.p != scene.data.X_W_root.p ||
             behaviors_to_json(scene.playback->base.behaviors) !=
                 behaviors_to_json(scene.state.behaviors)) {
    set_base(*scene.playback, scene.data, scene.state.behaviors);
  }
  scene.shown = &evaluate(*scene.playback, scene.state.timeline, scene.clock.t);
}

json frame_json(const Scene& scene, const FrameFields& fields) {
  const Model& model = scene.figure->model;
  const Data& d = scene.shown_data();
  const PostureReport& r = scene.shown_report();
  const double t = scene.clock.t;
  json f{{"scene", scene.id}, {"seq", scene.frame_seq}, {"t", t}, {"rev", scene.state.rev}};
  if (fields.root) {
    // The model's root segment in world: with q, all a client needs to place every segment.
    const Pose& X = d.X_WS[model.root_segment];
    f["root"] = {{"position", io::to_json(X.p)}, {"orientation", io::quaternion_json(X.R)}};
  }
  if (fields.segments) {
    json segments = json::array();
    for (int s = 0; s < model.nsegments(); ++s) {
      const Pose& X = d.X_WS[s];
      const json q = io::quaternion_json(X.R);
      segments.push_back(json::array({X.p.x(), X.p.y(), X.p.z(), q[0], q[1], q[2], q[3]}));
    }
    f["segments"] = std::move(segments);
  }
  if (fields.q) f["q"] = std::vector<double>(d.q.data(), d.q.data() + d.q.size());
  if (fields.com) f["com"] = io::to_json(d.p_W_com);
  if (fields.balance) {
    f["balance"] = {{"point", io::to_json(r.balance_point)},
                    {"inside", r.support.com_inside},
                    {"margin", std::isfinite(r.support.margin) ? r.support.margin : -1.0},
                    {"error", r.balance_error}};
  }
  if (fields.support_polygon) f["support_polygon"] = floor_points(r.support.vertices);
  if (fields.solve) {
    f["solve"] = {{"status", to_string(r.solve.status)},
                  {"iterations", r.solve.iterations},
                  {"outer_iterations", r.balance_iterations},
                  {"restart", !r.restarted     ? "none"
                              : r.restart_kept ? "kept"
                                               : "discarded"},
                  {"energy", r.solve.energy},
                  {"micros", r.solve.seconds * 1e6}};
  }
  return f;
}

}  // namespace stance
