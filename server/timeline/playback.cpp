#include "timeline/playback.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "behavior/manipulations.hpp"
#include "common/check.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"

namespace stance {
namespace {

constexpr int kNoFrame = -2;

bool same_settings(const TimelineSettings& a, const TimelineSettings& b) {
  return a.frame_rate == b.frame_rate && a.cross_fade == b.cross_fade;
}

// Index into playback.actions of the action `id`, or -1.
int compiled_index(const Playback& pb, int id) {
  const auto it =
      std::lower_bound(pb.by_id.begin(), pb.by_id.end(), std::pair<int, int>(id, INT_MIN));
  return it != pb.by_id.end() && it->first == id ? it->second : -1;
}

// The first frame an edit touches: INT_MAX when `timeline` is what was compiled.
int first_changed_frame(const Playback& pb, const Timeline& timeline) {
  if (!pb.compiled || !same_settings(pb.settings, timeline.settings)) return 0;
  int changed = INT_MAX;
  std::size_t matched = 0;
  for (const Action& a : timeline.actions) {
    const int i = compiled_index(pb, a.id);
    if (i < 0) {
      changed = std::min(changed, action_start_frame(a, timeline.settings));
      continue;
    }
    ++matched;
    const CompiledAction& c = pb.actions[static_cast<std::size_t>(i)];
    if (!(c.action == a)) {
      changed = std::min({changed, c.start_frame, action_start_frame(a, timeline.settings)});
    }
  }
  if (matched != pb.actions.size() || timeline.actions.size() != pb.actions.size()) {
    // Some compiled action is gone (or ids repeat): it touched frames from its start on.
    for (const CompiledAction& c : pb.actions) {
      const bool present = std::any_of(timeline.actions.begin(), timeline.actions.end(),
                                       [&](const Action& a) { return a.id == c.action.id; });
      if (!present) changed = std::min(changed, c.start_frame);
    }
    // Repeated ids with nothing else changed: recompile everything (validation rejects them).
    if (changed == INT_MAX && timeline.actions.size() != pb.actions.size()) changed = 0;
  }
  return std::max(0, changed);
}

// The starts of `frame` re-indexed from the old compiled order to the new one (by id).
void remap_starts(TimelineFrame& frame, const std::vector<CompiledAction>& old_actions,
                  const std::vector<CompiledAction>& new_actions) {
  std::vector<ActionStart> starts(new_actions.size());
  for (std::size_t i = 0; i < new_actions.size(); ++i) {
    for (std::size_t j = 0; j < old_actions.size() && j < frame.starts.size(); ++j) {
      if (old_actions[j].action.id == new_actions[i].action.id) {
        starts[i] = frame.starts[j];
        break;
      }
    }
  }
  frame.starts = std::move(starts);
}

// Brings the compiled actions up to date with `timeline`; drops the frames the edit touches.
void sync(Playback& pb, const Timeline& timeline) {
  const int changed = first_changed_frame(pb, timeline);
  if (changed == INT_MAX) return;
  validate_timeline(*pb.model, timeline);  // throws before anything changes

  // Compile: (start, id) order, resolved names, frame range, cross-fade windows.
  const std::vector<std::vector<FadeWindow>> fades = cross_fade_windows(timeline);
  std::vector<CompiledAction> actions;
  actions.reserve(timeline.actions.size());
  for (std::size_t i = 0; i < timeline.actions.size(); ++i) {
    const Action& a = timeline.actions[i];
    CompiledAction c;
    c.action = a;
    c.start_frame = action_start_frame(a, timeline.settings);
    c.end_frame = action_end_frame(a, timeline.settings);
    const bool site_kind =
        a.kind == ActionKind::kReach ||
        (a.kind == ActionKind::kConstraint && a.goal.kind != ConstraintKind::kDofValue &&
         a.goal.kind != ConstraintKind::kComOverPoint &&
         a.goal.kind != ConstraintKind::kComAtPoint);
    if (site_kind) c.site = pb.model->site_id(a.site);
    if (a.kind == ActionKind::kConstraint && a.goal.kind == ConstraintKind::kDofValue) {
      c.dof = pb.model->dof_id(a.goal.dof);
    }
    if (a.kind == ActionKind::kBendTorso) c.distribution = spine_distribution(a.distribution);
    c.fades = fades[i];
    actions.push_back(std::move(c));
  }
  std::sort(actions.begin(), actions.end(), [](const CompiledAction& x, const CompiledAction& y) {
    return x.action.start != y.action.start ? x.action.start < y.action.start
                                            : x.action.id < y.action.id;
  });

  // Frames before `changed` stay valid: no edited action had started in them.
  const int interval = pb.options.checkpoint_interval;
  const std::size_t keep =
      changed == 0
          ? 0
          : static_cast<std::size_t>((static_cast<long>(changed) + interval - 1) / interval);
  if (pb.checkpoints.size() > keep) {
    pb.checkpoints.erase(pb.checkpoints.begin() + static_cast<std::ptrdiff_t>(keep),
                         pb.checkpoints.end());
  }
  for (TimelineFrame& f : pb.checkpoints) remap_starts(f, pb.actions, actions);
  for (TimelineFrame* f : {&pb.current, &pb.prefill}) {
    if (f->frame >= changed) f->frame = kNoFrame;
    if (f->frame != kNoFrame) remap_starts(*f, pb.actions, actions);
  }
  remap_starts(pb.base, pb.actions, actions);

  pb.actions = std::move(actions);
  pb.by_id.clear();
  for (std::size_t i = 0; i < pb.actions.size(); ++i) {
    pb.by_id.emplace_back(pb.actions[i].action.id, static_cast<int>(i));
  }
  std::sort(pb.by_id.begin(), pb.by_id.end());
  pb.settings = timeline.settings;
  pb.compiled = true;
}

Vec3 lerp(const Vec3& a, const Vec3& b, double s) { return a + s * (b - a); }
double lerp(double a, double b, double s) { return a + s * (b - a); }

// Heading of a foot's ball frame about +Y (as behaviors_from_posture reads it).
double heading_of(const Mat3& R) { return std::atan2(R(0, 2), R(2, 2)); }

// What action c captures from the state of the previous frame.
ActionStart capture(const Playback& pb, const CompiledAction& c, const TimelineFrame& s) {
  const Model& model = *pb.model;
  const BehaviorRig& rig = pb.ws.rig;
  const Behaviors& b = s.behaviors;
  const Action& a = c.action;
  ActionStart start;
  const int f = static_cast<int>(a.foot);
  switch (a.kind) {
    case ActionKind::kBendTorso:
      start.bend = b.bend_active ? b.bend : spine_bend_of(rig.spine, s.data.q, c.distribution);
      break;
    case ActionKind::kRotatePelvis:
      start.orientation =
          Quat(b.pelvis_hold ? b.pelvis_orientation : site_pose(model, s.data, rig.pelvis).R);
      break;
    case ActionKind::kMoveCom: {
      const Vec3 point = balance_point(b, rig);
      start.position =
          Vec3(point.x(), b.balance.hold_height ? b.balance.height : s.data.p_W_com.y(), point.z());
      break;
    }
    case ActionKind::kMoveFoot:
      start.position = b.feet[f].ball;
      start.scalar = b.feet[f].heading_free ? heading_of(site_pose(model, s.data, rig.ball[f]).R)
                                            : b.feet[f].heading;
      break;
    case ActionKind::kRaiseHeel:
      start.scalar = b.feet[f].heel_raise;
      break;
    case ActionKind::kReach:
    case ActionKind::kConstraint: {
      const ConstraintKind k = a.kind == ActionKind::kReach ? ConstraintKind::kPose : a.goal.kind;
      if (k == ConstraintKind::kDofValue) {
        start.scalar = s.data.q[c.dof];
      } else if (k == ConstraintKind::kComAtPoint || k == ConstraintKind::kComOverPoint) {
        start.position = s.data.p_W_com;
      } else {
        const Pose X = site_pose(model, s.data, c.site);
        const Vec3 point =
            X * (a.kind == ActionKind::kReach ? Vec3::Zero().eval() : a.goal.site_point);
        start.orientation = Quat(X.R);
        start.axis = X.R * a.goal.site_axis;
        start.position = point;
        if (k == ConstraintKind::kAim && a.target.position) {
          // The point aimed at now, as far away as the target.
          start.position = point + start.axis * (*a.target.position - point).norm();
        }
      }
      break;
    }
  }
  return start;
}

// The unit vector `from` turned toward `to` by the fraction s of the angle between them, about
// their common perpendicular (any perpendicular when they are opposite): the axis' slerp.
// (Quat::FromTwoVectors does the same through a quaternion slerp, at the price of instantiating
// Eigen's SVD for the opposite case: four seconds of this file's compile time.)
Vec3 turn_toward(const Vec3& from, const Vec3& to, double s) {
  const Vec3 a = from.normalized();
  const Vec3 b = to.normalized();
  Vec3 axis = a.cross(b);
  const double sin_angle = axis.norm();
  const double angle = std::atan2(sin_angle, a.dot(b));
  if (sin_angle > 1e-12) {
    axis /= sin_angle;
  } else if (a.dot(b) > 0.0) {
    return a;  // already there
  } else {
    axis = a.unitOrthogonal();
  }
  return (Eigen::AngleAxisd(s * angle, axis) * a).normalized();
}

// The constraint of a site-goal or generic action at interpolation fraction s and weight w.
Constraint goal_constraint(const CompiledAction& c, const ActionStart& start, double s, double w) {
  const Action& a = c.action;
  Constraint con;
  con.weight = w;
  con.site = c.site;
  if (a.kind == ActionKind::kReach) {
    con.kind = a.target.position && a.target.orientation ? ConstraintKind::kPose
               : a.target.position                       ? ConstraintKind::kPosition
                                                         : ConstraintKind::kOrientation;
  } else {
    con.kind = a.goal.kind;
    con.site_point = a.goal.site_point;
    con.site_axis = a.goal.site_axis;
    con.target_axis = a.goal.line_axis;
    con.length_scale = a.goal.length_scale;
    con.dof = c.dof;
    if (con.kind == ConstraintKind::kComAtPoint || con.kind == ConstraintKind::kComOverPoint) {
      con.site = -1;
    }
  }
  if (a.target.position) con.target_position = lerp(start.position, *a.target.position, s);
  if (a.target.orientation) {
    con.target_rotation = start.orientation.slerp(s, *a.target.orientation).toRotationMatrix();
  }
  if (con.kind == ConstraintKind::kAxisAlign && a.target.axis) {
    con.target_axis = turn_toward(start.axis, *a.target.axis, s);
  }
  if (con.kind == ConstraintKind::kDofValue) con.dof_target = lerp(start.scalar, a.target.value, s);
  return con;
}

// Adds `goal` to `goals`. Position goals on the same site point are several constraints on it:
// sum_i w_i |x - g_i|^2 = W |x - g|^2 + const with W = sum_i w_i and g their weighted mean, so they
// are added as that one equivalent constraint (the same minimiser, solved in fewer iterations,
// without the solver reporting the conflict as unmet goals).
void add_goal(std::vector<Constraint>& goals, const Constraint& goal) {
  if (goal.kind == ConstraintKind::kPosition && goal.dof_mask.empty()) {
    for (Constraint& other : goals) {
      if (other.kind == ConstraintKind::kPosition && other.site == goal.site &&
          other.site_point == goal.site_point && other.dof_mask.empty()) {
        const double weight = other.weight + goal.weight;
        other.target_position =
            (other.weight * other.target_position + goal.weight * goal.target_position) / weight;
        other.weight = weight;
        return;
      }
    }
  }
  goals.push_back(goal);
}

// Weighted means of the behaviour goals the active actions drive.
struct Blends {
  double bend_w = 0.0;
  SpineBend bend;
  double bend_strongest = -1.0;
  const SpineDistribution* distribution = nullptr;
  double pelvis_w = 0.0;
  Quat pelvis = Quat::Identity();
  double com_w = 0.0, height_w = 0.0, height = 0.0;
  Vec3 com = Vec3::Zero();
  double foot_w[2] = {0.0, 0.0}, heading_w[2] = {0.0, 0.0}, heading[2] = {0.0, 0.0};
  Vec3 ball[2] = {Vec3::Zero(), Vec3::Zero()};
  double heel_w[2] = {0.0, 0.0}, heel[2] = {0.0, 0.0};
};

// Frame state.frame + 1, from `state` in place.
void advance_frame(Playback& pb, TimelineFrame& state) {
  const Model& model = *pb.model;
  const BehaviorRig& rig = pb.ws.rig;
  const int k = state.frame + 1;
  const double t = k / pb.settings.frame_rate;
  Behaviors& b = state.behaviors;
  state.starts.resize(pb.actions.size());

  // Actions starting now: a foot move on the dominant foot hands the root to the other foot, then
  // every starting action captures its start from the previous frame's posture.
  for (const CompiledAction& c : pb.actions) {
    if (c.start_frame == k && c.action.kind == ActionKind::kMoveFoot &&
        c.action.foot == b.dominant) {
      set_dominant_foot(model, state.data, rig, b, other_foot(c.action.foot));
    }
  }
  for (std::size_t i = 0; i < pb.actions.size(); ++i) {
    if (pb.actions[i].start_frame == k) state.starts[i] = capture(pb, pb.actions[i], state);
  }

  // Goals of the active actions.
  Blends m;
  pb.goals.clear();
  state.active.clear();
  for (std::size_t i = 0; i < pb.actions.size(); ++i) {
    const CompiledAction& c = pb.actions[i];
    if (k < c.start_frame || k > c.end_frame) continue;
    const Action& a = c.action;
    const double duration = a.end - a.start;
    const double u = k == c.end_frame ? 1.0 : std::clamp((t - a.start) / duration, 0.0, 1.0);
    const double s = evaluate_profile(a.profile, u);
    const double w = evaluate_weight(a.weight, u) * fade_factor(c.fades, a.start + u * duration);
    state.active.push_back(ActiveAction{a.id, u, s, w});
    const ActionStart& start = state.starts[i];
    const int f = static_cast<int>(a.foot);
    if (!(w > 0.0)) continue;
    switch (a.kind) {
      case ActionKind::kBendTorso:
        m.bend_w += w;
        for (int d = 0; d < 3; ++d) m.bend[d] += w * lerp(start.bend[d], a.target.bend[d], s);
        if (w >= m.bend_strongest) {
          m.bend_strongest = w;
          m.distribution = &c.distribution;
        }
        break;
      case ActionKind::kRotatePelvis: {
        const Quat goal = start.orientation.slerp(s, *a.target.orientation);
        // Successive slerp: the running mean moves towards each goal by its share of the weight.
        m.pelvis = m.pelvis_w > 0.0 ? m.pelvis.slerp(w / (m.pelvis_w + w), goal) : goal;
        m.pelvis_w += w;
        break;
      }
      case ActionKind::kMoveCom: {
        const Vec3 goal = lerp(start.position, *a.target.position, s);
        m.com_w += w;
        m.com += w * goal;
        if (a.target.com_height) {
          m.height_w += w;
          m.height += w * goal.y();
        }
        break;
      }
      case ActionKind::kMoveFoot:
        m.foot_w[f] += w;
        m.ball[f] += w * lerp(start.position, *a.target.position, s);
        if (a.target.heading) {
          m.heading_w[f] += w;
          m.heading[f] += w * lerp(start.scalar, *a.target.heading, s);
        }
        break;
      case ActionKind::kRaiseHeel:
        m.heel_w[f] += w;
        m.heel[f] += w * lerp(start.scalar, a.target.angle, s);
        break;
      case ActionKind::kReach:
      case ActionKind::kConstraint:
        add_goal(pb.goals, goal_constraint(c, start, s, w));
        break;
    }
  }

  // The driven behaviours take the weighted means; the others hold where they are.
  if (m.bend_w > 0.0) {
    for (int d = 0; d < 3; ++d) b.bend[d] = m.bend[d] / m.bend_w;
    b.bend_active = true;
    // Monheit's interpolation from the current posture: each frame lays out only the change of
    // the total from the vertebrae as they are, so a bend moves on from the shape the spine has
    // when it starts (a reach before it may have turned it its own way) with no jump.
    b.distribution = *m.distribution;
    b.distribution.zero_interpolation = false;
  }
  if (m.pelvis_w > 0.0) {
    b.pelvis_orientation = m.pelvis.normalized().toRotationMatrix();
    b.pelvis_hold = true;
  }
  if (m.com_w > 0.0) {
    b.balance.mode = BalanceMode::kFixed;
    b.balance.point = Vec3(m.com.x() / m.com_w, 0.0, m.com.z() / m.com_w);
    if (m.height_w > 0.0) {
      b.balance.hold_height = true;
      b.balance.height = m.height / m.height_w;
    }
  }
  for (int f = 0; f < 2; ++f) {
    if (m.foot_w[f] > 0.0) b.feet[f].ball = m.ball[f] / m.foot_w[f];
    if (m.heading_w[f] > 0.0) {
      b.feet[f].heading = m.heading[f] / m.heading_w[f];
      b.feet[f].heading_free = false;
    }
    if (m.heel_w[f] > 0.0) b.feet[f].heel_raise = m.heel[f] / m.heel_w[f];
  }

  // Solve from the previous frame's posture.
  state.report = solve_posture(model, state.data, b, pb.goals, pb.options.solver, pb.ws);
  state.frame = k;
  state.t = t;
  ++pb.frames_simulated;
}

// Steps `state` up to frame `target`, keeping a checkpoint at every multiple of the interval
// that is the next one missing.
void run_to(Playback& pb, TimelineFrame& state, int target) {
  const int interval = pb.options.checkpoint_interval;
  while (state.frame < target) {
    advance_frame(pb, state);
    if (state.frame % interval == 0 &&
        static_cast<std::size_t>(state.frame / interval) == pb.checkpoints.size()) {
      pb.checkpoints.push_back(state);
    }
  }
}

// The state to continue from for frame `target`: the latest checkpoint at or before it.
const TimelineFrame& nearest_checkpoint(const Playback& pb, int target) {
  if (pb.checkpoints.empty()) return pb.base;
  const std::size_t j = std::min(static_cast<std::size_t>(target / pb.options.checkpoint_interval),
                                 pb.checkpoints.size() - 1);
  return pb.checkpoints[j];
}

void check_base(Playback& pb, const Data& base, const Behaviors& behaviors) {
  if (pb.options.checkpoint_interval < 1) {
    throw FieldError("checkpoint_interval", "must be >= 1 frame");
  }
  if (base.q.size() != pb.model->ndofs()) throw FieldError("base", "posture of another model");
  // A trial solve checks the behaviours and options as every frame will use them.
  Data trial = base;
  solve_posture(*pb.model, trial, behaviors, {}, pb.options.solver, pb.ws);
}

}  // namespace

SolverOptions playback_solver_options() {
  SolverOptions options;
  options.max_iterations = 12;
  options.max_seconds = 1.0;
  return options;
}

Playback::Playback(const Model& m, const Data& base_data, const Behaviors& base_behaviors,
                   PlaybackOptions opts)
    : model(&m), options(std::move(opts)), ws(m), base(m), current(m), prefill(m) {
  set_base(*this, base_data, base_behaviors);
}

void set_base(Playback& pb, const Data& base, const Behaviors& behaviors) {
  check_base(pb, base, behaviors);
  pb.base.frame = -1;
  pb.base.t = 0.0;
  pb.base.data = base;
  forward_kinematics(*pb.model, pb.base.data);
  center_of_mass(*pb.model, pb.base.data);
  pb.base.behaviors = behaviors;
  pb.base.report = PostureReport{};
  pb.base.starts.assign(pb.actions.size(), ActionStart{});
  pb.base.active.clear();
  invalidate(pb);
}

void invalidate(Playback& pb) {
  pb.checkpoints.clear();
  pb.current.frame = kNoFrame;
  pb.prefill.frame = kNoFrame;
}

int hold_frame(const Playback& pb) {
  int last = 0;
  for (const CompiledAction& c : pb.actions) last = std::max(last, c.end_frame);
  return last + static_cast<int>(std::ceil(pb.settings.frame_rate));
}

const TimelineFrame& evaluate_frame(Playback& pb, const Timeline& timeline, int frame) {
  if (frame < 0) throw FieldError("frame", "must be >= 0");
  sync(pb, timeline);
  frame = std::min(frame, hold_frame(pb));
  if (pb.current.frame == frame) return pb.current;
  const TimelineFrame& from = nearest_checkpoint(pb, frame);
  // Continue from the current frame when it is ahead of the checkpoint and not past the target.
  if (!(pb.current.frame != kNoFrame && pb.current.frame <= frame &&
        pb.current.frame > from.frame)) {
    pb.current = from;
  }
  run_to(pb, pb.current, frame);
  return pb.current;
}

const TimelineFrame& evaluate(Playback& pb, const Timeline& timeline, double t) {
  if (!std::isfinite(t) || t < 0.0) throw FieldError("t", "must be a finite time >= 0 s");
  validate_settings(timeline.settings);
  return evaluate_frame(pb, timeline, frame_at(timeline.settings, t));
}

bool extend_checkpoints(Playback& pb, const Timeline& timeline, int max_frames) {
  sync(pb, timeline);
  const int last = hold_frame(pb);
  const int interval = pb.options.checkpoint_interval;
  const int needed = last / interval + 1;  // checkpoints 0 .. last / interval
  if (static_cast<int>(pb.checkpoints.size()) >= needed) return true;
  const TimelineFrame& from = nearest_checkpoint(pb, last);
  if (!(pb.prefill.frame != kNoFrame && pb.prefill.frame > from.frame)) pb.prefill = from;
  const int target = std::min(last, pb.prefill.frame + std::max(0, max_frames));
  run_to(pb, pb.prefill, target);
  return static_cast<int>(pb.checkpoints.size()) >= needed;
}

}  // namespace stance
