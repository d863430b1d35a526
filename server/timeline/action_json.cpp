#include "timeline/action_json.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <string_view>

#include "common/check.hpp"

namespace stance {
namespace {

using Json = nlohmann::json;

constexpr std::array<const char*, 10> kGoalKindNames = {
    "position",       "orientation",   "pose",           "axis_align",   "aim",
    "point_on_plane", "point_on_line", "com_over_point", "com_at_point", "dof_value"};

std::string member(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

double read_number(const Json& j, const std::string& path) {
  if (!j.is_number()) throw FieldError(path, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw FieldError(path, "not a finite number");
  return v;
}

template <int kSize>
Eigen::Matrix<double, kSize, 1> read_numbers(const Json& j, const std::string& path) {
  const std::string shape = "expected an array of " + std::to_string(kSize) + " numbers";
  if (!j.is_array() || j.size() != static_cast<std::size_t>(kSize)) throw FieldError(path, shape);
  Eigen::Matrix<double, kSize, 1> v;
  for (int i = 0; i < kSize; ++i) {
    v[i] = read_number(j[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]");
  }
  return v;
}

Quat read_quat(const Json& j, const std::string& path) {
  const Eigen::Vector4d c = read_numbers<4>(j, path);
  const Quat q(c[3], c[0], c[1], c[2]);
  if (std::abs(q.norm() - 1.0) > 1e-3) throw FieldError(path, "not a unit quaternion [x, y, z, w]");
  // Normalised unless already unit to rounding, so that writing and reading back is exact.
  return std::abs(q.norm() - 1.0) > 1e-12 ? q.normalized() : q;
}

Json vec_json(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }
Json quat_json(const Quat& q) { return Json::array({q.x(), q.y(), q.z(), q.w()}); }

// An object's members by name, with unknown keys rejected.
class Reader {
 public:
  Reader(const Json& j, std::string path, std::initializer_list<std::string_view> known)
      : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw FieldError(path_, "expected an object");
    for (const auto& item : j_.items()) {
      if (std::find(known.begin(), known.end(), item.key()) == known.end()) {
        throw FieldError(member(path_, item.key()), "unknown field");
      }
    }
  }
  std::string path(std::string_view key) const { return member(path_, key); }
  const Json* find(std::string_view key) const {
    const auto it = j_.find(std::string(key));
    return it == j_.end() ? nullptr : &*it;
  }
  void number(std::string_view key, double& out) const {
    if (const Json* v = find(key)) out = read_number(*v, path(key));
  }
  void boolean(std::string_view key, bool& out) const {
    if (const Json* v = find(key)) {
      if (!v->is_boolean()) throw FieldError(path(key), "expected true or false");
      out = v->get<bool>();
    }
  }
  void string(std::string_view key, std::string& out) const {
    if (const Json* v = find(key)) {
      if (!v->is_string()) throw FieldError(path(key), "expected a string");
      out = v->get<std::string>();
    }
  }
  void vec3(std::string_view key, Vec3& out) const {
    if (const Json* v = find(key)) out = read_numbers<3>(*v, path(key));
  }
  // An optional member: null clears it.
  template <typename T, typename Read>
  void optional(std::string_view key, std::optional<T>& out, Read read) const {
    if (const Json* v = find(key)) {
      if (v->is_null()) {
        out.reset();
      } else {
        out = read(*v, path(key));
      }
    }
  }
  const Json* object(std::string_view key) const {
    const Json* v = find(key);
    if (v != nullptr && !v->is_object()) throw FieldError(path(key), "expected an object");
    return v;
  }

 private:
  const Json& j_;
  std::string path_;
};

template <typename Enum, typename FromName>
void read_enum(const Reader& r, std::string_view key, Enum& out, FromName from_name,
               const char* choices) {
  std::string name;
  if (r.find(key) == nullptr) return;
  r.string(key, name);
  const std::optional<Enum> value = from_name(name);
  if (!value) throw FieldError(r.path(key), "unknown '" + name + "' (" + choices + ")");
  out = *value;
}

std::optional<ConstraintKind> goal_kind_from_name(const std::string& name) {
  for (std::size_t i = 0; i < kGoalKindNames.size(); ++i) {
    if (name == kGoalKindNames[i]) return static_cast<ConstraintKind>(i);
  }
  return std::nullopt;
}

std::optional<Foot> foot_from_name(const std::string& name) {
  if (name == "left") return Foot::kLeft;
  if (name == "right") return Foot::kRight;
  return std::nullopt;
}

void read_target(const Json& j, const std::string& path, ActionTarget& t) {
  const Reader r(
      j, path,
      {"position", "orientation", "heading", "com_height", "angle", "bend", "axis", "value"});
  r.optional("position", t.position,
             [](const Json& v, const std::string& p) { return read_numbers<3>(v, p).eval(); });
  r.optional("orientation", t.orientation, read_quat);
  r.optional("heading", t.heading, read_number);
  r.boolean("com_height", t.com_height);
  r.number("angle", t.angle);
  if (const Json* bend = r.object("bend")) {
    const Reader b(*bend, r.path("bend"), {"forward", "lateral", "axial"});
    b.number("forward", t.bend.forward);
    b.number("lateral", t.bend.lateral);
    b.number("axial", t.bend.axial);
  }
  r.optional("axis", t.axis, [](const Json& v, const std::string& p) {
    const Vec3 a = read_numbers<3>(v, p);
    if (!(a.norm() > 1e-9)) throw FieldError(p, "a zero axis");
    return Vec3(a.normalized());
  });
  r.number("value", t.value);
}

Json target_json(const ActionTarget& t) {
  Json j = Json::object();
  if (t.position) j["position"] = vec_json(*t.position);
  if (t.orientation) j["orientation"] = quat_json(*t.orientation);
  if (t.heading) j["heading"] = *t.heading;
  j["com_height"] = t.com_height;
  j["angle"] = t.angle;
  j["bend"] = {{"forward", t.bend.forward}, {"lateral", t.bend.lateral}, {"axial", t.bend.axial}};
  if (t.axis) j["axis"] = vec_json(*t.axis);
  j["value"] = t.value;
  return j;
}

}  // namespace

const char* goal_kind_name(ConstraintKind kind) {
  return kGoalKindNames[static_cast<std::size_t>(kind)];
}

Action action_from_json(const Json& json, const std::string& prefix, const Action* base) {
  const Reader r(json, prefix,
                 {"id", "kind", "label", "site", "foot", "start", "end", "target", "weight",
                  "profile", "distribution", "goal"});
  Action a = base != nullptr ? *base : Action{};
  if (base == nullptr && r.find("kind") == nullptr) throw FieldError(r.path("kind"), "missing");
  if (const Json* id = r.find("id")) {
    if (!id->is_number_integer() || id->get<long long>() < 0 || id->get<long long>() > INT32_MAX) {
      throw FieldError(r.path("id"), "expected an integer >= 0");
    }
    a.id = static_cast<int>(id->get<long long>());
  }
  read_enum(r, "kind", a.kind, action_kind_from_name,
            "bend_torso, rotate_pelvis, move_com, move_foot, raise_heel, reach, constraint");
  r.string("label", a.label);
  r.string("site", a.site);
  read_enum(r, "foot", a.foot, foot_from_name, "left, right");
  r.number("start", a.start);
  r.number("end", a.end);
  if (const Json* target = r.find("target")) read_target(*target, r.path("target"), a.target);
  if (const Json* weight = r.object("weight")) {
    const Reader w(*weight, r.path("weight"), {"kind", "scale", "low", "ramp"});
    read_enum(w, "kind", a.weight.kind, weight_kind_from_name,
              "constant, increase, decrease, ease_in_out");
    w.number("scale", a.weight.scale);
    w.number("low", a.weight.low);
    w.number("ramp", a.weight.ramp);
  }
  if (const Json* profile = r.object("profile")) {
    const Reader p(*profile, r.path("profile"), {"kind", "accel"});
    read_enum(p, "kind", a.profile.kind, profile_kind_from_name, "linear, ease_in_out");
    p.number("accel", a.profile.accel);
  }
  r.string("distribution", a.distribution);
  if (const Json* goal = r.object("goal")) {
    const Reader g(*goal, r.path("goal"),
                   {"kind", "site_point", "site_axis", "line_axis", "dof", "length_scale"});
    read_enum(g, "kind", a.goal.kind, goal_kind_from_name,
              "position, orientation, pose, axis_align, aim, point_on_plane, point_on_line, "
              "com_over_point, com_at_point, dof_value");
    g.vec3("site_point", a.goal.site_point);
    g.vec3("site_axis", a.goal.site_axis);
    g.vec3("line_axis", a.goal.line_axis);
    g.string("dof", a.goal.dof);
    g.number("length_scale", a.goal.length_scale);
  }
  return a;
}

Json action_to_json(const Action& a) {
  Json j = {{"id", a.id},
            {"kind", action_kind_name(a.kind)},
            {"label", a.label},
            {"site", a.site},
            {"foot", foot_name(a.foot)},
            {"start", a.start},
            {"end", a.end},
            {"target", target_json(a.target)},
            {"weight",
             {{"kind", weight_kind_name(a.weight.kind)},
              {"scale", a.weight.scale},
              {"low", a.weight.low},
              {"ramp", a.weight.ramp}}},
            {"profile", {{"kind", profile_kind_name(a.profile.kind)}, {"accel", a.profile.accel}}},
            {"distribution", a.distribution}};
  j["goal"] = {{"kind", goal_kind_name(a.goal.kind)},
               {"site_point", vec_json(a.goal.site_point)},
               {"site_axis", vec_json(a.goal.site_axis)},
               {"line_axis", vec_json(a.goal.line_axis)},
               {"dof", a.goal.dof},
               {"length_scale", a.goal.length_scale}};
  return j;
}

TimelineSettings settings_from_json(const Json& json, const std::string& prefix,
                                    const TimelineSettings& base) {
  const Reader r(json, prefix, {"frame_rate", "cross_fade"});
  TimelineSettings s = base;
  r.number("frame_rate", s.frame_rate);
  r.boolean("cross_fade", s.cross_fade);
  validate_settings(s, prefix.empty() ? "settings" : prefix);
  return s;
}

Json settings_to_json(const TimelineSettings& s) {
  return {{"frame_rate", s.frame_rate}, {"cross_fade", s.cross_fade}};
}

Timeline timeline_from_json(const Json& json, const std::string& prefix) {
  const Reader r(json, prefix, {"settings", "actions", "next_id"});
  Timeline timeline;
  if (const Json* settings = r.find("settings")) {
    timeline.settings = settings_from_json(*settings, r.path("settings"));
  }
  if (const Json* actions = r.find("actions")) {
    if (!actions->is_array()) throw FieldError(r.path("actions"), "expected an array");
    for (std::size_t i = 0; i < actions->size(); ++i) {
      timeline.actions.push_back(
          action_from_json((*actions)[i], r.path("actions") + "[" + std::to_string(i) + "]"));
      timeline.next_id = std::max(timeline.next_id, timeline.actions.back().id + 1);
    }
  }
  if (const Json* next = r.find("next_id")) {
    if (!next->is_number_integer() || next->get<long long>() < 1 ||
        next->get<long long>() > INT32_MAX) {
      throw FieldError(r.path("next_id"), "expected an integer >= 1");
    }
    timeline.next_id = std::max(timeline.next_id, static_cast<int>(next->get<long long>()));
  }
  return timeline;
}

Json timeline_to_json(const Timeline& timeline) {
  Json actions = Json::array();
  for (const Action& a : timeline.actions) actions.push_back(action_to_json(a));
  return {{"settings", settings_to_json(timeline.settings)},
          {"actions", std::move(actions)},
          {"next_id", timeline.next_id}};
}

Json picture_to_json(const TimelinePicture& picture) {
  Json tracks = Json::array();
  for (const PictureTrack& track : picture.tracks) {
    Json items = Json::array();
    for (const PictureItem& item : track.items) {
      Json fades = Json::array();
      for (const FadeWindow& f : item.fades) fades.push_back(Json::array({f.begin, f.end}));
      items.push_back({{"id", item.id},
                       {"kind", action_kind_name(item.kind)},
                       {"label", item.label},
                       {"start", item.start},
                       {"end", item.end},
                       {"lane", item.lane},
                       {"fades", std::move(fades)},
                       {"weight", item.weight}});
    }
    tracks.push_back(
        {{"body_part", track.body_part}, {"lanes", track.lanes}, {"items", std::move(items)}});
  }
  return {{"duration", picture.duration},
          {"frame_rate", picture.frame_rate},
          {"cross_fade", picture.cross_fade},
          {"tracks", std::move(tracks)}};
}

Json clock_to_json(const Clock& c) {
  return {{"mode", c.mode == ClockMode::kFrozen ? "frozen" : "running"},
          {"t", c.t},
          {"rate", c.rate},
          {"playing", c.playing},
          {"loop", c.loop},
          {"loop_begin", c.loop_begin},
          {"loop_end", c.loop_end}};
}

}  // namespace stance
