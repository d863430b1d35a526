#include "scene/scene_state.hpp"

#include <cmath>

#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "scene/json_io.hpp"
#include "timeline/action_json.hpp"

namespace stance {

using io::join;
using io::member;
using nlohmann::json;

Posture posture_of(const Data& data) { return Posture{data.q, data.root_site, data.X_W_root}; }

void apply_posture(const Model& model, const Posture& posture, Data& data) {
  STANCE_ASSERT(posture.q.size() == model.ndofs());
  data.q = posture.q;
  if (data.root_site != posture.root_site)
    set_root(model, data, posture.root_site, posture.X_W_root);
  data.X_W_root = posture.X_W_root;
  forward_kinematics(model, data);
  center_of_mass(model, data);
}

// ---- behaviours ----

namespace {

const char* mode_name(BalanceMode m) {
  switch (m) {
    case BalanceMode::kOff:
      return "off";
    case BalanceMode::kFixed:
      return "fixed";
    case BalanceMode::kFloat:
      return "float";
  }
  return "fixed";
}

const char* method_name(BalanceMethod m) {
  return m == BalanceMethod::kExact ? "exact" : "fixed_point";
}

Foot foot_from_json(const json& v, const std::string& field) {
  const std::string s = io::string(v, field);
  if (s == "left") return Foot::kLeft;
  if (s == "right") return Foot::kRight;
  throw FieldError(field, "unknown foot '" + s + "' (left, right)");
}

}  // namespace

json distribution_to_json(const SpineDistribution& d) {
  return json{{"from", d.from},
              {"to", d.to},
              {"initiator", d.initiator},
              {"resistor", d.resistor},
              {"resistance", d.resistance},
              {"spread", d.spread},
              {"zero_interpolation", d.zero_interpolation}};
}

SpineDistribution distribution_from_json(const json& v, const std::string& field) {
  if (v.is_string()) {
    try {
      return spine_distribution(v.get<std::string>());
    } catch (const FieldError& e) {
      throw FieldError(field, e.problem());
    }
  }
  io::expect_object(v, field,
                    {"name", "from", "to", "initiator", "resistor", "resistance", "spread",
                     "zero_interpolation"});
  SpineDistribution d = spine_distribution("whole_spine");
  if (const json* n = member(v, "name")) {
    try {
      d = spine_distribution(io::string(*n, join(field, "name")));
    } catch (const FieldError& e) {
      throw FieldError(join(field, "name"), e.problem());
    }
  }
  auto index = [&](const char* key, int& out, int lo) {
    if (const json* x = member(v, key)) {
      out = static_cast<int>(io::number(*x, join(field, key), lo, kMaxSpineJoints - 1));
      if (std::floor(x->get<double>()) != x->get<double>()) {
        throw FieldError(join(field, key), "expected an integer");
      }
    }
  };
  index("from", d.from, 0);
  index("to", d.to, 0);
  index("initiator", d.initiator, 0);
  index("resistor", d.resistor, -1);
  d.resistance = io::number_at(v, "resistance", field, d.resistance, 0.0, 1.0);
  d.spread = io::number_at(v, "spread", field, d.spread, 0.0, 100.0);
  if (const json* z = member(v, "zero_interpolation")) {
    d.zero_interpolation = io::boolean(*z, join(field, "zero_interpolation"));
  }
  return d;
}

json behaviors_to_json(const Behaviors& b) {
  json feet = json::object();
  for (Foot f : {Foot::kLeft, Foot::kRight}) {
    const FootGoal& g = b.feet[static_cast<int>(f)];
    feet[foot_name(f)] = {{"position", io::to_json(g.ball)},
                          {"heading", g.heading},
                          {"heading_free", g.heading_free},
                          {"heel_raise", g.heel_raise}};
  }
  const BalanceSettings& s = b.balance;
  return json{
      {"dominant_foot", foot_name(b.dominant)},
      {"feet", feet},
      {"balance",
       {{"mode", mode_name(s.mode)},
        {"method", method_name(s.method)},
        {"point", io::to_json(s.point)},
        {"weight", s.weight},
        {"hold_height", s.hold_height},
        {"height", s.height},
        {"tolerance", s.tolerance},
        {"max_outer_iterations", s.max_outer_iterations}}},
      {"pelvis_hold", b.pelvis_hold},
      {"pelvis_orientation", io::quaternion_json(b.pelvis_orientation)},
      {"torso_hold", b.torso_hold},
      {"torso_orientation", io::quaternion_json(b.torso_orientation)},
      {"head_hold", b.head_hold},
      {"head_orientation", io::quaternion_json(b.head_orientation)},
      {"bend",
       {{"active", b.bend_active},
        {"forward", b.bend.forward},
        {"lateral", b.bend.lateral},
        {"axial", b.bend.axial},
        {"distribution", distribution_to_json(b.distribution)}}},
      {"weights",
       {{"foot", b.weights.foot}, {"balance", b.weights.balance}, {"hold", b.weights.hold}}}};
}

void patch_behaviors(const json& v, const std::string& prefix, Behaviors& out) {
  io::expect_object(
      v, prefix,
      {"dominant_foot", "feet", "balance", "pelvis_hold", "pelvis_orientation", "torso_hold",
       "torso_orientation", "head_hold", "head_orientation", "bend", "weights"});
  Behaviors b = out;  // all or nothing
  if (const json* x = member(v, "dominant_foot")) {
    b.dominant = foot_from_json(*x, join(prefix, "dominant_foot"));
  }
  if (const json* feet = member(v, "feet")) {
    const std::string fp = join(prefix, "feet");
    io::expect_object(*feet, fp, {"left", "right"});
    for (Foot f : {Foot::kLeft, Foot::kRight}) {
      const json* g = member(*feet, foot_name(f));
      if (g == nullptr) continue;
      const std::string gp = join(fp, foot_name(f));
      io::expect_object(*g, gp, {"position", "heading", "heading_free", "heel_raise"});
      FootGoal& goal = b.feet[static_cast<int>(f)];
      if (const json* p = member(*g, "position")) goal.ball = io::vec3(*p, join(gp, "position"));
      goal.heading = io::number_at(*g, "heading", gp, goal.heading, -4.0 * M_PI, 4.0 * M_PI);
      if (const json* h = member(*g, "heading_free")) {
        goal.heading_free = io::boolean(*h, join(gp, "heading_free"));
      }
      goal.heel_raise = io::number_at(*g, "heel_raise", gp, goal.heel_raise, 0.0, 1.2);
    }
  }
  if (const json* bal = member(v, "balance")) {
    const std::string bp = join(prefix, "balance");
    io::expect_object(*bal, bp,
                      {"mode", "method", "point", "weight", "hold_height", "height", "tolerance",
                       "max_outer_iterations"});
    BalanceSettings& s = b.balance;
    if (const json* m = member(*bal, "mode")) {
      const std::string mode = io::string(*m, join(bp, "mode"));
      if (mode == "off") {
        s.mode = BalanceMode::kOff;
      } else if (mode == "fixed") {
        s.mode = BalanceMode::kFixed;
      } else if (mode == "float") {
        s.mode = BalanceMode::kFloat;
      } else {
        throw FieldError(join(bp, "mode"), "unknown mode '" + mode + "' (off, fixed, float)");
      }
    }
    if (const json* m = member(*bal, "method")) {
      const std::string method = io::string(*m, join(bp, "method"));
      if (method == "exact") {
        s.method = BalanceMethod::kExact;
      } else if (method == "fixed_point") {
        s.method = BalanceMethod::kFixedPoint;
      } else {
        throw FieldError(join(bp, "method"),
                         "unknown method '" + method + "' (exact, fixed_point)");
      }
    }
    if (const json* p = member(*bal, "point")) {
      s.point = io::vec3(*p, join(bp, "point"));
      s.point.y() = 0.0;
    }
    s.weight = io::number_at(*bal, "weight", bp, s.weight, 0.0, 1.0);
    if (const json* h = member(*bal, "hold_height")) {
      s.hold_height = io::boolean(*h, join(bp, "hold_height"));
    }
    s.height = io::number_at(*bal, "height", bp, s.height, 0.0, 10.0);
    s.tolerance = io::number_at(*bal, "tolerance", bp, s.tolerance, 1e-9, 0.1);
    s.max_outer_iterations = static_cast<int>(
        io::number_at(*bal, "max_outer_iterations", bp, s.max_outer_iterations, 1, 100));
  }
  auto hold = [&](const char* flag, const char* orientation, bool& on, Mat3& R) {
    if (const json* x = member(v, flag)) on = io::boolean(*x, join(prefix, flag));
    if (const json* x = member(v, orientation)) R = io::quaternion(*x, join(prefix, orientation));
  };
  hold("pelvis_hold", "pelvis_orientation", b.pelvis_hold, b.pelvis_orientation);
  hold("torso_hold", "torso_orientation", b.torso_hold, b.torso_orientation);
  hold("head_hold", "head_orientation", b.head_hold, b.head_orientation);
  if (const json* bend = member(v, "bend")) {
    const std::string bp = join(prefix, "bend");
    io::expect_object(*bend, bp, {"active", "forward", "lateral", "axial", "distribution"});
    if (const json* a = member(*bend, "active"))
      b.bend_active = io::boolean(*a, join(bp, "active"));
    b.bend.forward = io::number_at(*bend, "forward", bp, b.bend.forward, -2 * M_PI, 2 * M_PI);
    b.bend.lateral = io::number_at(*bend, "lateral", bp, b.bend.lateral, -2 * M_PI, 2 * M_PI);
    b.bend.axial = io::number_at(*bend, "axial", bp, b.bend.axial, -2 * M_PI, 2 * M_PI);
    if (const json* d = member(*bend, "distribution")) {
      b.distribution = distribution_from_json(*d, join(bp, "distribution"));
    }
  }
  if (const json* w = member(v, "weights")) {
    const std::string wp = join(prefix, "weights");
    io::expect_object(*w, wp, {"foot", "balance", "hold"});
    b.weights.foot = io::number_at(*w, "foot", wp, b.weights.foot, 0.0, 1e6);
    b.weights.balance = io::number_at(*w, "balance", wp, b.weights.balance, 0.0, 1e6);
    b.weights.hold = io::number_at(*w, "hold", wp, b.weights.hold, 0.0, 1e6);
  }
  out = b;
}

// ---- constraints ----

namespace {

struct KindName {
  ConstraintKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {ConstraintKind::kPosition, "position"},
    {ConstraintKind::kOrientation, "orientation"},
    {ConstraintKind::kPose, "pose"},
    {ConstraintKind::kAxisAlign, "axis_align"},
    {ConstraintKind::kAim, "aim"},
    {ConstraintKind::kPointOnPlane, "point_on_plane"},
    {ConstraintKind::kPointOnLine, "point_on_line"},
    {ConstraintKind::kComOverPoint, "com_over_point"},
    {ConstraintKind::kComAtPoint, "com_at_point"},
    {ConstraintKind::kDofValue, "dof_value"},
};

bool uses_site(ConstraintKind k) {
  return k != ConstraintKind::kComOverPoint && k != ConstraintKind::kComAtPoint &&
         k != ConstraintKind::kDofValue;
}
bool uses_position(ConstraintKind k) {
  return k == ConstraintKind::kPosition || k == ConstraintKind::kPose ||
         k == ConstraintKind::kAim || k == ConstraintKind::kPointOnPlane ||
         k == ConstraintKind::kPointOnLine || k == ConstraintKind::kComOverPoint ||
         k == ConstraintKind::kComAtPoint;
}
bool uses_rotation(ConstraintKind k) {
  return k == ConstraintKind::kOrientation || k == ConstraintKind::kPose;
}
bool uses_axis(ConstraintKind k) {
  return k == ConstraintKind::kAxisAlign || k == ConstraintKind::kPointOnPlane ||
         k == ConstraintKind::kPointOnLine;
}

Vec3 unit(const json& v, const std::string& field) {
  const Vec3 a = io::vec3(v, field, 1e3);
  if (a.norm() < 1e-9) throw FieldError(field, "must not be zero");
  return a.normalized();
}

}  // namespace

const char* constraint_kind_name(ConstraintKind kind) {
  for (const KindName& k : kKinds) {
    if (k.kind == kind) return k.name;
  }
  return "position";
}

json constraint_to_json(const Model& model, const UserConstraint& uc) {
  const Constraint& c = uc.constraint;
  json target = json::object();
  if (uses_position(c.kind)) target["position"] = io::to_json(c.target_position);
  if (uses_rotation(c.kind)) target["orientation"] = io::quaternion_json(c.target_rotation);
  if (uses_axis(c.kind)) target["axis"] = io::to_json(c.target_axis);
  if (c.kind == ConstraintKind::kDofValue) target["value"] = c.dof_target;
  json out{{"id", uc.id},        {"kind", constraint_kind_name(c.kind)},
           {"name", c.name},     {"target", target},
           {"weight", c.weight}, {"length_scale", c.length_scale}};
  if (uses_site(c.kind)) {
    out["site"] = model.site_names[c.site];
    out["site_point"] = io::to_json(c.site_point);
  }
  if (c.kind == ConstraintKind::kAxisAlign || c.kind == ConstraintKind::kAim) {
    out["site_axis"] = io::to_json(c.site_axis);
  }
  if (c.kind == ConstraintKind::kDofValue) out["dof"] = model.dof_names[c.dof];
  if (!c.dof_mask.empty()) {
    json dofs = json::array();
    for (int k = 0; k < model.ndofs(); ++k) {
      if (c.dof_mask[k]) dofs.push_back(model.dof_names[k]);
    }
    out["dofs"] = dofs;
  }
  return out;
}

Constraint constraint_from_json(const Model& model, const json& v, const std::string& prefix,
                                const Constraint* base) {
  io::expect_object(v, prefix,
                    {"id", "kind", "name", "site", "site_point", "site_axis", "target", "weight",
                     "length_scale", "dofs", "dof"});
  Constraint c = base != nullptr ? *base : Constraint{};
  if (const json* k = member(v, "kind")) {
    const std::string name = io::string(*k, join(prefix, "kind"));
    bool found = false;
    for (const KindName& kn : kKinds) {
      if (name == kn.name) {
        c.kind = kn.kind;
        found = true;
      }
    }
    if (!found) {
      throw FieldError(join(prefix, "kind"),
                       "unknown kind '" + name +
                           "' (position, orientation, pose, axis_align, aim, point_on_plane, "
                           "point_on_line, com_over_point, com_at_point, dof_value)");
    }
  } else if (base == nullptr) {
    throw FieldError(join(prefix, "kind"), "missing");
  }
  if (const json* n = member(v, "name"))
    c.name = io::string(*n, join(prefix, "name"), kMaxNameLength);
  if (uses_site(c.kind)) {
    if (const json* s = member(v, "site")) {
      const std::string name = io::string(*s, join(prefix, "site"));
      const auto id = model.find_site(name);
      if (!id) throw FieldError(join(prefix, "site"), "unknown site '" + name + "'");
      c.site = *id;
    } else if (c.site < 0) {
      throw FieldError(join(prefix, "site"), "missing");
    }
    if (const json* p = member(v, "site_point")) {
      c.site_point = io::vec3(*p, join(prefix, "site_point"), 10.0);
    }
  } else {
    c.site = -1;
  }
  if (const json* a = member(v, "site_axis")) c.site_axis = unit(*a, join(prefix, "site_axis"));
  if (c.kind == ConstraintKind::kDofValue) {
    if (const json* d = member(v, "dof")) {
      const std::string name = io::string(*d, join(prefix, "dof"));
      const auto id = model.find_dof(name);
      if (!id) throw FieldError(join(prefix, "dof"), "unknown DOF '" + name + "'");
      c.dof = *id;
    } else if (c.dof < 0) {
      throw FieldError(join(prefix, "dof"), "missing");
    }
  }
  const json* t = member(v, "target");
  const std::string tp = join(prefix, "target");
  if (t != nullptr) io::expect_object(*t, tp, {"position", "orientation", "axis", "value"});
  const bool need = base == nullptr;
  auto target_member = [&](const char* key) -> const json* {
    const json* x = t != nullptr ? member(*t, key) : nullptr;
    if (x == nullptr && need) throw FieldError(join(tp, key), "missing");
    return x;
  };
  if (uses_position(c.kind)) {
    if (const json* p = target_member("position"))
      c.target_position = io::vec3(*p, join(tp, "position"));
  }
  if (uses_rotation(c.kind)) {
    if (const json* r = target_member("orientation")) {
      c.target_rotation = io::quaternion(*r, join(tp, "orientation"));
    }
  }
  if (uses_axis(c.kind)) {
    if (const json* a = target_member("axis")) c.target_axis = unit(*a, join(tp, "axis"));
  }
  if (c.kind == ConstraintKind::kDofValue) {
    if (const json* x = target_member("value")) c.dof_target = io::number(*x, join(tp, "value"));
  }
  c.weight = io::number_at(v, "weight", prefix, c.weight, 0.0, 1e6);
  c.length_scale = io::number_at(v, "length_scale", prefix, c.length_scale, 1e-3, 10.0);
  if (const json* d = member(v, "dofs")) {
    const std::string dp = join(prefix, "dofs");
    if (!d->is_array()) throw FieldError(dp, "expected an array of joint or DOF names");
    if (d->size() > static_cast<std::size_t>(model.ndofs())) throw FieldError(dp, "too many names");
    std::vector<std::uint8_t> mask(model.ndofs(), 0);
    for (std::size_t i = 0; i < d->size(); ++i) {
      const std::string f = dp + "[" + std::to_string(i) + "]";
      const std::string name = io::string((*d)[i], f);
      if (const auto dof = model.find_dof(name)) {
        mask[*dof] = 1;
      } else if (const auto j = model.find_joint(name)) {
        for (int k = 0; k < model.dof_count[*j]; ++k) mask[model.dof_begin[*j] + k] = 1;
      } else {
        throw FieldError(f, "unknown joint or DOF '" + name + "'");
      }
    }
    c.dof_mask = d->empty() ? std::vector<std::uint8_t>{} : std::move(mask);
  }
  return c;
}

// ---- posture, figure, state ----

json posture_to_json(const Model& model, const Posture& p) {
  return json{{"q", std::vector<double>(p.q.data(), p.q.data() + p.q.size())},
              {"root_site", p.root_site >= 0 ? json(model.site_names[p.root_site]) : json()},
              {"root_position", io::to_json(p.X_W_root.p)},
              {"root_orientation", io::quaternion_json(p.X_W_root.R)}};
}

Posture posture_from_json(const Model& model, const json& v, const std::string& prefix) {
  io::expect_object(v, prefix, {"q", "root_site", "root_position", "root_orientation"});
  Posture p;
  const json* q = member(v, "q");
  if (q == nullptr || !q->is_array() || q->size() != static_cast<std::size_t>(model.ndofs())) {
    throw FieldError(join(prefix, "q"), "expected " + std::to_string(model.ndofs()) + " numbers");
  }
  p.q.resize(model.ndofs());
  for (int k = 0; k < model.ndofs(); ++k) {
    p.q[k] = io::number((*q)[static_cast<std::size_t>(k)],
                        join(prefix, "q") + "[" + std::to_string(k) + "]", model.dof_lower[k],
                        model.dof_upper[k]);
  }
  p.root_site = -1;
  if (const json* r = member(v, "root_site")) {
    const std::string name = io::string(*r, join(prefix, "root_site"));
    const auto id = model.find_site(name);
    if (!id) throw FieldError(join(prefix, "root_site"), "unknown site '" + name + "'");
    p.root_site = *id;
  }
  const json* pos = member(v, "root_position");
  const json* rot = member(v, "root_orientation");
  if (pos == nullptr) throw FieldError(join(prefix, "root_position"), "missing");
  if (rot == nullptr) throw FieldError(join(prefix, "root_orientation"), "missing");
  p.X_W_root = Pose{io::quaternion(*rot, join(prefix, "root_orientation")),
                    io::vec3(*pos, join(prefix, "root_position"))};
  return p;
}

json figure_parameters_to_json(const HumanParameters& p) {
  return json{{"stature", p.stature_m}, {"mass", p.mass_kg}, {"sex", sex_name(p.sex)}};
}

HumanParameters figure_parameters_from_json(const json& v, const std::string& prefix) {
  io::expect_object(v, prefix, {"stature", "mass", "sex"});
  HumanParameters p;
  p.stature_m = io::number_at(v, "stature", prefix, p.stature_m, 1.0, 2.3);
  p.mass_kg = io::number_at(v, "mass", prefix, p.mass_kg, 25.0, 250.0);
  if (const json* s = member(v, "sex")) {
    const std::string sex = io::string(*s, join(prefix, "sex"));
    if (sex == "male") {
      p.sex = Sex::kMale;
    } else if (sex == "female") {
      p.sex = Sex::kFemale;
    } else {
      throw FieldError(join(prefix, "sex"), "unknown sex '" + sex + "' (male, female)");
    }
  }
  return p;
}

json state_to_json(const Model& model, const SceneState& s) {
  json constraints = json::array();
  for (const UserConstraint& c : s.constraints) constraints.push_back(constraint_to_json(model, c));
  return json{{"name", s.name},
              {"rev", s.rev},
              {"figure", figure_parameters_to_json(s.figure)},
              {"posture", posture_to_json(model, s.posture)},
              {"behaviors", behaviors_to_json(s.behaviors)},
              {"constraints", constraints},
              {"next_constraint_id", s.next_constraint_id},
              {"timeline", timeline_to_json(s.timeline)}};
}

SceneState state_from_json(const Model& model, const json& v) {
  io::expect_object(v, "",
                    {"name", "rev", "figure", "posture", "behaviors", "constraints",
                     "next_constraint_id", "timeline"});
  SceneState s;
  if (const json* n = member(v, "name")) s.name = io::string(*n, "name", kMaxNameLength);
  if (const json* r = member(v, "rev")) s.rev = io::count(*r, "rev", UINT64_MAX);
  if (const json* f = member(v, "figure")) s.figure = figure_parameters_from_json(*f, "figure");
  const json* p = member(v, "posture");
  if (p == nullptr) throw FieldError("posture", "missing");
  s.posture = posture_from_json(model, *p, "posture");
  if (const json* b = member(v, "behaviors")) patch_behaviors(*b, "behaviors", s.behaviors);
  if (const json* cs = member(v, "constraints")) {
    if (!cs->is_array()) throw FieldError("constraints", "expected an array");
    for (std::size_t i = 0; i < cs->size(); ++i) {
      const std::string f = "constraints[" + std::to_string(i) + "]";
      UserConstraint uc;
      const json* id = member((*cs)[i], "id");
      if (id == nullptr) throw FieldError(f + ".id", "missing");
      uc.id = io::count(*id, f + ".id", UINT64_MAX);
      uc.constraint = constraint_from_json(model, (*cs)[i], f);
      s.constraints.push_back(std::move(uc));
    }
  }
  if (const json* n = member(v, "next_constraint_id")) {
    s.next_constraint_id = io::count(*n, "next_constraint_id", UINT64_MAX);
  }
  if (const json* t = member(v, "timeline")) {
    s.timeline = timeline_from_json(*t, "timeline");
    validate_timeline(model, s.timeline);
  }
  return s;
}

}  // namespace stance
