#include "scene/scene.hpp"

#include <cmath>
#include <map>
#include <mutex>
#include <span>
#include <string>
#include <unordered_map>

#include "behavior/manipulations.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "scene/json_io.hpp"
#include "scene/json_writer.hpp"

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

std::string frame_text(const Scene& scene, const FrameFields& fields) {
  const Model& model = scene.figure->model;
  const Data& d = scene.shown_data();
  const PostureReport& r = scene.shown_report();
  const auto vec3 = [](JsonWriter& w, const Vec3& v) { w.numbers({v.x(), v.y(), v.z()}); };
  std::string text;
  text.reserve(fields.segments ? 8192 : 2048);
  JsonWriter w(text);
  // Members in name order, as nlohmann::json writes an object.
  w.begin_object();
  if (fields.balance) {
    w.key("balance");
    w.begin_object();
    w.key("error");
    w.number(r.balance_error);
    w.key("inside");
    w.boolean(r.support.com_inside);
    w.key("margin");
    w.number(std::isfinite(r.support.margin) ? r.support.margin : -1.0);
    w.key("point");
    vec3(w, r.balance_point);
    w.end_object();
  }
  if (fields.com) {
    w.key("com");
    vec3(w, d.p_W_com);
  }
  if (fields.q) {
    w.key("q");
    w.numbers(std::span<const double>(d.q.data(), static_cast<std::size_t>(d.q.size())));
  }
  w.key("rev");
  w.number(scene.state.rev);
  if (fields.root) {
    // The model's root segment in world: with q, all a client needs to place every segment.
    const Pose& X = d.X_WS[model.root_segment];
    const Eigen::Vector4d q = io::quaternion_xyzw(X.R);
    w.key("root");
    w.begin_object();
    w.key("orientation");
    w.numbers({q[0], q[1], q[2], q[3]});
    w.key("position");
    vec3(w, X.p);
    w.end_object();
  }
  w.key("scene");
  w.string(scene.id);
  if (fields.segments) {
    w.key("segments");
    w.begin_array();
    for (int s = 0; s < model.nsegments(); ++s) {
      const Pose& X = d.X_WS[s];
      const Eigen::Vector4d q = io::quaternion_xyzw(X.R);
      w.numbers({X.p.x(), X.p.y(), X.p.z(), q[0], q[1], q[2], q[3]});
    }
    w.end_array();
  }
  w.key("seq");
  w.number(scene.frame_seq);
  if (fields.solve) {
    w.key("solve");
    w.begin_object();
    w.key("energy");
    w.number(r.solve.energy);
    w.key("iterations");
    w.number(r.solve.iterations);
    w.key("micros");
    w.number(r.solve.seconds * 1e6);
    w.key("outer_iterations");
    w.number(r.balance_iterations);
    w.key("restart");
    w.plain_string(!r.restarted ? "none" : r.restart_kept ? "kept" : "discarded");
    w.key("status");
    w.plain_string(to_string(r.solve.status));
    w.end_object();
  }
  if (fields.support_polygon) {
    w.key("support_polygon");
    w.begin_array();
    for (const FloorPoint& p : r.support.vertices) w.numbers({p.x(), 0.0, p.y()});
    w.end_array();
  }
  w.key("t");
  w.number(scene.clock.t);
  w.end_object();
  return text;
}

}  // namespace stance
