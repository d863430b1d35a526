#include "scene/scene_methods.hpp"

#include <algorithm>
#include <cmath>

#include "behavior/manipulations.hpp"
#include "common/check.hpp"
#include "export/bvh.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "net/rpc.hpp"
#include "scene/json_io.hpp"
#include "scene/json_writer.hpp"
#include "timeline/action_json.hpp"
#include "timeline/macros.hpp"

namespace stance {
namespace {

using io::member;
using nlohmann::json;

constexpr double kMaxAngle = 2.0 * M_PI;

Foot foot_param(const json& params) {
  const json* f = member(params, "foot");
  if (f == nullptr) throw FieldError("foot", "missing");
  const std::string s = io::string(*f, "foot");
  if (s == "left") return Foot::kLeft;
  if (s == "right") return Foot::kRight;
  throw FieldError("foot", "unknown foot '" + s + "' (left, right)");
}

// Finds a user constraint by params.constraint; rpc::Error unknown_constraint when absent.
template <typename State>
auto& constraint_param(State& state, const json& params) {
  const json* c = member(params, "constraint");
  if (c == nullptr) throw FieldError("constraint", "missing");
  const std::uint64_t id = io::count(*c, "constraint", UINT64_MAX);
  for (auto& uc : state.constraints) {
    if (uc.id == id) return uc;
  }
  throw rpc::Error{rpc::code::kUnknownConstraint, "unknown constraint " + std::to_string(id),
                   json{{"field", "constraint"}}};
}

json site_pose_json(const Model& model, const Data& data, int site) {
  const Pose X = site_pose(model, data, site);
  return json{{"position", io::to_json(X.p)}, {"orientation", io::quaternion_json(X.R)}};
}

// ---- reads ----

MethodResult get_scene(const Scene& scene, const json& params) {
  io::expect_object(params, "", {});
  return scene_json(scene);
}

MethodResult describe(const Scene& scene, const json& params) {
  io::expect_object(params, "", {});
  return describe_figure(*scene.figure);
}

MethodResult get_pose(const Scene& scene, const json& params) {
  io::expect_object(params, "", {"sites"});
  const Model& model = scene.figure->model;
  rpc::RawResult result{frame_text(scene, FrameFields{})};
  if (const json* sites = member(params, "sites")) {
    if (!sites->is_array()) throw FieldError("sites", "expected an array of site names");
    if (sites->size() > static_cast<std::size_t>(model.nsites())) {
      throw FieldError("sites", "more names than the figure has sites");
    }
    json out = json::object();
    for (std::size_t i = 0; i < sites->size(); ++i) {
      const std::string field = "sites[" + std::to_string(i) + "]";
      const std::string name = io::string((*sites)[i], field);
      const auto id = model.find_site(name);
      if (!id) throw FieldError(field, "unknown site '" + name + "'");
      out[name] = site_pose_json(model, scene.shown_data(), *id);
    }
    add_member(result.text, "sites", rpc::wire_text(out));
  }
  return result;
}

MethodResult list_constraints(const Scene& scene, const json& params) {
  io::expect_object(params, "", {});
  json out = json::array();
  for (const UserConstraint& c : scene.state.constraints) {
    out.push_back(constraint_to_json(scene.figure->model, c));
  }
  return json{{"constraints", out}, {"rev", scene.state.rev}};
}

MethodResult get_behaviors(const Scene& scene, const json& params) {
  io::expect_object(params, "", {});
  return behaviors_to_json(scene.state.behaviors);
}

// ---- edits ----

json set_pose(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"dofs"});
  const Model& model = ctx.scene.figure->model;
  const json* dofs = member(ctx.params, "dofs");
  if (dofs == nullptr || !dofs->is_object()) {
    throw FieldError("dofs", "expected an object of DOF name: value");
  }
  for (auto it = dofs->begin(); it != dofs->end(); ++it) {
    const std::string field = "dofs." + it.key();
    const auto k = model.find_dof(it.key());
    if (!k) throw FieldError(field, "unknown DOF '" + it.key() + "'");
    ctx.data.q[*k] = io::number(it.value(), field, model.dof_lower[*k], model.dof_upper[*k]);
  }
  forward_kinematics(model, ctx.data);
  center_of_mass(model, ctx.data);
  // The behaviours now hold the posture as placed: feet goals where the feet are, the balance
  // point under the centre of mass, held orientations as they are. Modes and weights stay.
  const Behaviors now = behaviors_from_posture(model, ctx.data, ctx.scene.figure->rig);
  Behaviors& b = ctx.next.behaviors;
  b.feet = now.feet;
  b.balance.point = now.balance.point;
  b.balance.height = now.balance.height;
  b.pelvis_orientation = now.pelvis_orientation;
  b.torso_orientation = now.torso_orientation;
  b.head_orientation = now.head_orientation;
  b.bend_active = false;
  ctx.solve = false;
  return json::object();
}

json add_constraint(EditContext& ctx) {
  if (ctx.next.constraints.size() >= kMaxConstraints) {
    throw rpc::Error{rpc::code::kLimitExceeded,
                     "a scene holds at most " + std::to_string(kMaxConstraints) + " constraints",
                     json{{"limit", kMaxConstraints}}};
  }
  UserConstraint uc;
  uc.constraint = constraint_from_json(ctx.scene.figure->model, ctx.params, "");
  if (member(ctx.params, "id") != nullptr) throw FieldError("id", "is chosen by the server");
  uc.id = ctx.next.next_constraint_id++;
  if (uc.constraint.name.empty()) uc.constraint.name = "c" + std::to_string(uc.id);
  ctx.next.constraints.push_back(uc);
  return json{{"constraint", constraint_to_json(ctx.scene.figure->model, uc)}};
}

json update_constraint(EditContext& ctx) {
  UserConstraint& uc = constraint_param(ctx.next, ctx.params);
  json patch = ctx.params;
  patch.erase("constraint");
  uc.constraint = constraint_from_json(ctx.scene.figure->model, patch, "", &uc.constraint);
  return json{{"constraint", constraint_to_json(ctx.scene.figure->model, uc)}};
}

json remove_constraint(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"constraint"});
  const std::uint64_t id = constraint_param(ctx.next, ctx.params).id;
  std::erase_if(ctx.next.constraints, [id](const UserConstraint& c) { return c.id == id; });
  return json{{"removed", id}};
}

// All or nothing, and only ctx.next changes: the service applies a batch of goal moves to one
// state (and solves once) relying on a move that throws having changed nothing.
json move_goal(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"constraint", "position", "orientation"});
  UserConstraint& uc = constraint_param(ctx.next, ctx.params);
  const json* p = member(ctx.params, "position");
  const json* r = member(ctx.params, "orientation");
  const Vec3 position = p != nullptr ? io::vec3(*p, "position") : uc.constraint.target_position;
  const Mat3 rotation =
      r != nullptr ? io::quaternion(*r, "orientation") : uc.constraint.target_rotation;
  uc.constraint.target_position = position;
  uc.constraint.target_rotation = rotation;
  return json::object();
}

json set_behaviors(EditContext& ctx) {
  const Scene& scene = ctx.scene;
  const Model& model = scene.figure->model;
  const BehaviorRig& rig = scene.figure->rig;
  Behaviors b = ctx.next.behaviors;
  patch_behaviors(ctx.params, "", b);
  // Turning a hold on without an orientation holds the current one (the paper's passive hold).
  const auto capture = [&](const char* orientation, bool was, bool now, int site, Mat3& R) {
    if (now && !was && member(ctx.params, orientation) == nullptr) {
      R = site_pose(model, ctx.data, site).R;
    }
  };
  const Behaviors& old = ctx.next.behaviors;
  capture("pelvis_orientation", old.pelvis_hold, b.pelvis_hold, rig.pelvis, b.pelvis_orientation);
  capture("torso_orientation", old.torso_hold, b.torso_hold, rig.chest, b.torso_orientation);
  capture("head_orientation", old.head_hold, b.head_hold, rig.head, b.head_orientation);
  // Switching to a fixed balance point without giving one keeps the COM where it is.
  if (b.balance.mode == BalanceMode::kFixed && old.balance.mode != BalanceMode::kFixed) {
    const json* bal = member(ctx.params, "balance");
    if (bal == nullptr || member(*bal, "point") == nullptr) {
      b.balance.point = Vec3(ctx.data.p_W_com.x(), 0.0, ctx.data.p_W_com.z());
    }
  }
  if (b.dominant != old.dominant) {
    const Foot dominant = b.dominant;
    b.dominant = old.dominant;
    set_dominant_foot(model, ctx.data, rig, b, dominant);
    ctx.solve = member(ctx.params, "feet") != nullptr;  // re-rooting alone moves nothing
  }
  ctx.next.behaviors = b;
  return behaviors_to_json(b);
}

json bend_torso_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"forward", "lateral", "axial", "distribution"});
  SpineBend bend;
  bend.forward = io::number_at(ctx.params, "forward", "", 0.0, -kMaxAngle, kMaxAngle);
  bend.lateral = io::number_at(ctx.params, "lateral", "", 0.0, -kMaxAngle, kMaxAngle);
  bend.axial = io::number_at(ctx.params, "axial", "", 0.0, -kMaxAngle, kMaxAngle);
  SpineDistribution d = ctx.next.behaviors.distribution;
  if (const json* dist = member(ctx.params, "distribution")) {
    d = distribution_from_json(*dist, "distribution");
  }
  bend_torso(ctx.next.behaviors, bend, d);
  return json::object();
}

json rotate_pelvis_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"forward", "lateral", "twist"});
  rotate_pelvis(ctx.next.behaviors,
                io::number_at(ctx.params, "forward", "", 0.0, -kMaxAngle, kMaxAngle),
                io::number_at(ctx.params, "lateral", "", 0.0, -kMaxAngle, kMaxAngle),
                io::number_at(ctx.params, "twist", "", 0.0, -kMaxAngle, kMaxAngle));
  return json::object();
}

// Exactly one of `position` and `delta`.
Vec3 position_or_delta(const json& params, const Vec3& current) {
  const json* p = member(params, "position");
  const json* d = member(params, "delta");
  if ((p == nullptr) == (d == nullptr)) {
    throw FieldError("position", "give exactly one of position and delta");
  }
  return p != nullptr ? io::vec3(*p, "position") - current : io::vec3(*d, "delta", 10.0);
}

json move_com_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"position", "delta"});
  const Vec3 com = ctx.data.p_W_com;
  const Behaviors& b = ctx.next.behaviors;
  Vec3 delta;
  if (const json* p = member(ctx.params, "position")) {
    if (member(ctx.params, "delta") != nullptr) {
      throw FieldError("position", "give exactly one of position and delta");
    }
    // Absolute: x, z the balance point, y the height, whatever the goals are now.
    const Vec3 goal = io::vec3(*p, "position");
    const Vec3 from = b.balance.mode == BalanceMode::kFixed ? b.balance.point : com;
    const double height = b.balance.hold_height ? b.balance.height : com.y();
    delta = Vec3(goal.x() - from.x(), goal.y() - height, goal.z() - from.z());
  } else {
    delta = position_or_delta(ctx.params, com);
  }
  if (std::abs(delta.y()) < 1e-9) delta.y() = 0.0;  // at the height held now
  try {
    move_com(ctx.next.behaviors, com, delta);
  } catch (const FieldError& e) {
    // Name the field the client sent.
    throw FieldError(member(ctx.params, "position") != nullptr ? "position" : "delta", e.problem());
  }
  return json::object();
}

json rise_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"rise"});
  rise_onto_toes(ctx.next.behaviors, ctx.scene.figure->rig, ctx.data.p_W_com,
                 io::number_at(ctx.params, "rise", "", std::nullopt, 0.0, 0.5));
  return json::object();
}

json move_foot_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"foot", "position", "delta", "heading"});
  const Foot foot = foot_param(ctx.params);
  const Vec3 ball = ctx.next.behaviors.feet[static_cast<int>(foot)].ball;
  const Vec3 target = ball + position_or_delta(ctx.params, ball);
  std::optional<double> heading;
  if (const json* h = member(ctx.params, "heading")) {
    heading = io::number(*h, "heading", -kMaxAngle, kMaxAngle);
  }
  move_foot(ctx.next.behaviors, foot, target, heading);
  return json::object();
}

json raise_heel_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"foot", "angle"});
  const Foot foot = foot_param(ctx.params);
  raise_heel(ctx.next.behaviors, foot,
             io::number_at(ctx.params, "angle", "", std::nullopt, 0.0, 1.2));
  return json::object();
}

json reset_method(EditContext& ctx) {
  io::expect_object(ctx.params, "", {});
  reset_posture(ctx.scene.figure->model, ctx.data, ctx.scene.figure->rig, ctx.next.behaviors);
  ctx.next.constraints.clear();
  return json::object();
}

// ---- actions, macros (edits of the timeline: the interactive posture does not move) ----

int action_param(const Timeline& timeline, const json& params) {
  const json* a = member(params, "action");
  if (a == nullptr) throw FieldError("action", "missing");
  const int id = static_cast<int>(io::count(*a, "action", 1u << 30));
  if (find_action(timeline, id) == nullptr) {
    throw rpc::Error{rpc::code::kUnknownAction, "unknown action " + std::to_string(id),
                     json{{"field", "action"}}};
  }
  return id;
}

void check_action_room(const Timeline& timeline, std::size_t more) {
  if (timeline.actions.size() + more > kMaxActions) {
    throw rpc::Error{rpc::code::kLimitExceeded,
                     "a scene holds at most " + std::to_string(kMaxActions) + " actions",
                     json{{"limit", kMaxActions}}};
  }
}

json timeline_result(const Timeline& timeline) {
  return json{{"picture", picture_to_json(timeline_picture(timeline))},
              {"duration", timeline_duration(timeline)}};
}

json create_action(EditContext& ctx) {
  check_action_room(ctx.next.timeline, 1);
  if (member(ctx.params, "id") != nullptr) throw FieldError("id", "is chosen by the server");
  const Action a = action_from_json(ctx.params, "");
  const int id = add_action(ctx.next.timeline, ctx.scene.figure->model, a);
  ctx.solve = false;
  json out = timeline_result(ctx.next.timeline);
  out["action"] = action_to_json(*find_action(ctx.next.timeline, id));
  return out;
}

json update_action(EditContext& ctx) {
  const int id = action_param(ctx.next.timeline, ctx.params);
  json patch = ctx.params;
  patch.erase("action");
  Action a = action_from_json(patch, "", find_action(ctx.next.timeline, id));
  a.id = id;
  modify_action(ctx.next.timeline, ctx.scene.figure->model, a);
  ctx.solve = false;
  json out = timeline_result(ctx.next.timeline);
  out["action"] = action_to_json(*find_action(ctx.next.timeline, id));
  return out;
}

json delete_action(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"action"});
  const int id = action_param(ctx.next.timeline, ctx.params);
  remove_action(ctx.next.timeline, id);
  ctx.solve = false;
  json out = timeline_result(ctx.next.timeline);
  out["deleted"] = id;
  return out;
}

MethodResult list_actions(const Scene& scene, const json& params) {
  io::expect_object(params, "", {});
  json actions = json::array();
  for (const Action& a : scene.state.timeline.actions) actions.push_back(action_to_json(a));
  json out = timeline_result(scene.state.timeline);
  out["actions"] = std::move(actions);
  out["settings"] = settings_to_json(scene.state.timeline.settings);
  return out;
}

json set_timeline(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"settings"});
  const json* st = member(ctx.params, "settings");
  if (st == nullptr) throw FieldError("settings", "missing");
  const TimelineSettings settings = settings_from_json(*st, "settings", ctx.next.timeline.settings);
  validate_settings(settings, "settings");
  ctx.next.timeline.settings = settings;
  ctx.solve = false;
  return timeline_result(ctx.next.timeline);
}

// The behaviours at time `start` of the timeline, which a macro plans from.
Behaviors behaviors_at(const EditContext& ctx, double start) {
  if (ctx.next.timeline.actions.empty() || start <= 0.0) return ctx.next.behaviors;
  Playback playback(ctx.scene.figure->model, ctx.data, ctx.next.behaviors);
  return evaluate(playback, ctx.next.timeline, start).behaviors;
}

json add_macro(EditContext& ctx, std::vector<Action> actions) {
  check_action_room(ctx.next.timeline, actions.size());
  const std::vector<int> ids = add_actions(ctx.next.timeline, ctx.scene.figure->model, actions);
  ctx.solve = false;
  json out = timeline_result(ctx.next.timeline);
  json made = json::array();
  for (int id : ids) made.push_back(action_to_json(*find_action(ctx.next.timeline, id)));
  out["actions"] = std::move(made);
  return out;
}

double start_param(const json& params) {
  return io::number_at(params, "start", "", 0.0, 0.0, 3600.0);
}
double duration_param(const json& params, double fallback) {
  return io::number_at(params, "duration", "", fallback, 1e-3, 3600.0);
}

json shift_weight_macro(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"foot", "start", "duration"});
  const Foot foot = foot_param(ctx.params);
  const double start = start_param(ctx.params);
  return add_macro(ctx, shift_weight(behaviors_at(ctx, start), ctx.scene.figure->rig, foot, start,
                                     duration_param(ctx.params, 1.0)));
}

json step_macro(EditContext& ctx) {
  io::expect_object(ctx.params, "",
                    {"foot", "direction", "distance", "start", "duration", "clearance"});
  const Foot foot = foot_param(ctx.params);
  StepDirection direction = StepDirection::kFront;
  if (const json* d = member(ctx.params, "direction")) {
    const std::string name = io::string(*d, "direction");
    if (name == "front") {
      direction = StepDirection::kFront;
    } else if (name == "back") {
      direction = StepDirection::kBack;
    } else if (name == "side") {
      direction = StepDirection::kSide;
    } else {
      throw FieldError("direction", "unknown direction '" + name + "' (front, back, side)");
    }
  }
  MacroOptions options;
  options.clearance = io::number_at(ctx.params, "clearance", "", options.clearance, 1e-3, 0.3);
  const double start = start_param(ctx.params);
  return add_macro(ctx, step(behaviors_at(ctx, start), ctx.scene.figure->rig, foot, direction,
                             io::number_at(ctx.params, "distance", "", 0.3, 1e-3, 0.8), start,
                             duration_param(ctx.params, 2.0), options));
}

json turn_macro(EditContext& ctx) {
  io::expect_object(ctx.params, "", {"angle", "start", "duration"});
  const double start = start_param(ctx.params);
  return add_macro(
      ctx, turn(behaviors_at(ctx, start), ctx.scene.figure->rig,
                io::number_at(ctx.params, "angle", "", std::nullopt, -kMaxAngle, kMaxAngle), start,
                duration_param(ctx.params, 4.0)));
}

// ---- export ----

MethodResult export_scene(const Scene& scene, const json& params) {
  io::expect_object(params, "", {"format", "fps", "from", "to", "units"});
  const json* f = member(params, "format");
  const std::string format = f != nullptr ? io::string(*f, "format") : "bvh";
  if (format != "bvh") throw FieldError("format", "unknown format '" + format + "' (bvh)");
  BvhOptions options;
  options.fps = io::number_at(params, "fps", "", 30.0, 1.0, 240.0);
  if (const json* u = member(params, "units")) {
    const std::string units = io::string(*u, "units");
    if (units == "m") {
      options.units = BvhUnits::kMetres;
    } else if (units == "cm") {
      options.units = BvhUnits::kCentimetres;
    } else {
      throw FieldError("units", "unknown units '" + units + "' (m, cm)");
    }
  }
  const Model& model = scene.figure->model;
  const double duration = timeline_duration(scene.state.timeline);
  const double from = io::number_at(params, "from", "", 0.0, 0.0, 3600.0);
  const double to = io::number_at(params, "to", "", std::max(from, duration), 0.0, 3600.0);
  if (to < from) throw FieldError("to", "must not be before from");
  const double frames_wanted = std::floor((to - from) * options.fps + 1e-9) + 1.0;
  constexpr int kMaxFrames = 100000;
  if (frames_wanted > kMaxFrames) {
    throw rpc::Error{rpc::code::kLimitExceeded, "an export holds at most 100000 frames",
                     json{{"field", "to"}, {"limit", kMaxFrames}}};
  }
  std::vector<Data> frames;
  frames.reserve(static_cast<std::size_t>(frames_wanted));
  if (scene.state.timeline.actions.empty()) {
    frames.assign(static_cast<std::size_t>(frames_wanted), scene.data);
  } else {
    Playback playback(model, scene.data, scene.state.behaviors);
    for (int i = 0; i < static_cast<int>(frames_wanted); ++i) {
      frames.push_back(evaluate(playback, scene.state.timeline, from + i / options.fps).data);
    }
  }
  return json{{"format", "bvh"},
              {"fps", options.fps},
              {"frames", frames.size()},
              {"from", from},
              {"to", to},
              {"channels", bvh_rotation_channels(options.rotation_order)},
              {"text", bvh_string(model, frames, options)}};
}

constexpr SceneMethod kMethods[] = {
    {"action.create", nullptr, create_action},
    {"action.update", nullptr, update_action},
    {"action.delete", nullptr, delete_action},
    {"action.list", list_actions, nullptr},
    {"timeline.set", nullptr, set_timeline},
    {"macro.shift_weight", nullptr, shift_weight_macro},
    {"macro.step", nullptr, step_macro},
    {"macro.turn", nullptr, turn_macro},
    {"scene.export", export_scene, nullptr},
    {"scene.get", get_scene, nullptr},
    {"figure.describe", describe, nullptr},
    {"pose.get", get_pose, nullptr},
    {"pose.set", nullptr, set_pose},
    {"constraint.add", nullptr, add_constraint},
    {"constraint.update", nullptr, update_constraint},
    {"constraint.remove", nullptr, remove_constraint},
    {"constraint.list", list_constraints, nullptr},
    {"goal.move", nullptr, move_goal},
    {"behavior.get", get_behaviors, nullptr},
    {"behavior.set", nullptr, set_behaviors},
    {"manipulate.bend_torso", nullptr, bend_torso_method},
    {"manipulate.rotate_pelvis", nullptr, rotate_pelvis_method},
    {"manipulate.move_com", nullptr, move_com_method},
    {"manipulate.rise_onto_toes", nullptr, rise_method},
    {"manipulate.move_foot", nullptr, move_foot_method},
    {"manipulate.raise_heel", nullptr, raise_heel_method},
    {"manipulate.reset", nullptr, reset_method},
};

}  // namespace

const SceneMethod* find_scene_method(std::string_view name) {
  for (const SceneMethod& m : kMethods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

std::vector<std::string> scene_method_names() {
  std::vector<std::string> names;
  for (const SceneMethod& m : kMethods) names.emplace_back(m.name);
  return names;
}

json describe_figure(const SceneFigure& figure) {
  const Model& m = figure.model;
  json segments = json::array();
  for (int s = 0; s < m.nsegments(); ++s) {
    const int j = m.segment_joint[s];
    segments.push_back({{"name", m.segment_names[s]},
                        {"parent", j >= 0 ? json(m.segment_names[m.joint_parent[j]]) : json()},
                        {"joint", j >= 0 ? json(m.joint_names[j]) : json()},
                        {"mass", m.segment_mass[s]},
                        {"com", io::to_json(m.segment_com[s])}});
  }
  json joints = json::array();
  for (int j = 0; j < m.njoints(); ++j) {
    json dofs = json::array();
    for (int k = m.dof_begin[j]; k < m.dof_begin[j] + m.dof_count[j]; ++k) {
      dofs.push_back({{"name", m.dof_names[k]},
                      {"index", k},
                      {"kind", m.dof_kind[k] == DofKind::kRotation ? "rotation" : "translation"},
                      {"axis", io::to_json(m.dof_axis[k])},
                      {"lower", m.dof_lower[k]},
                      {"upper", m.dof_upper[k]},
                      {"rest", m.dof_rest[k]}});
    }
    joints.push_back({{"name", m.joint_names[j]},
                      {"parent", m.segment_names[m.joint_parent[j]]},
                      {"child", m.segment_names[m.joint_child[j]]},
                      {"offset", io::to_json(m.X_PJ[j].p)},
                      {"orientation", io::quaternion_json(m.X_PJ[j].R)},
                      {"dofs", dofs}});
  }
  json sites = json::array();
  for (int s = 0; s < m.nsites(); ++s) {
    sites.push_back({{"name", m.site_names[s]},
                     {"segment", m.segment_names[m.site_segment[s]]},
                     {"position", io::to_json(m.X_SSite[s].p)},
                     {"orientation", io::quaternion_json(m.X_SSite[s].R)}});
  }
  json order = json::array();
  for (const std::string& name : m.dof_names) order.push_back(name);
  return json{{"name", m.name},
              {"parameters", figure_parameters_to_json(figure.params)},
              {"total_mass", m.total_mass},
              {"root_segment", m.segment_names[m.root_segment]},
              {"segments", segments},
              {"joints", joints},
              {"sites", sites},
              {"dof_order", order},
              {"groups", m.groups}};
}

rpc::RawResult scene_json(const Scene& scene) {
  const Model& model = scene.figure->model;
  json out = state_to_json(model, scene.state);
  out["id"] = scene.id;
  out["undo"] = scene.undo.size();
  out["redo"] = scene.redo.size();
  return with_frame(out, scene);
}

rpc::RawResult with_frame(const json& result, const Scene& scene) {
  rpc::RawResult raw{rpc::wire_text(result)};
  add_member(raw.text, "frame", frame_text(scene, FrameFields{}));
  return raw;
}

}  // namespace stance
