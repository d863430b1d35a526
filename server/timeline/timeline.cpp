#include "timeline/timeline.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/check.hpp"

namespace stance {
namespace {

// Frame times within this many frames of a grid point count as on it.
constexpr double kFrameSnap = 1e-6;

std::vector<Action>::iterator find_by_id(Timeline& timeline, int id) {
  return std::find_if(timeline.actions.begin(), timeline.actions.end(),
                      [id](const Action& a) { return a.id == id; });
}

// Indices of the actions in (start, id) order.
std::vector<std::size_t> start_order(const Timeline& timeline) {
  std::vector<std::size_t> order(timeline.actions.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const Action& x = timeline.actions[a];
    const Action& y = timeline.actions[b];
    return x.start != y.start ? x.start < y.start : x.id < y.id;
  });
  return order;
}

}  // namespace

void validate_settings(const TimelineSettings& s, const std::string& path) {
  if (!std::isfinite(s.frame_rate) || s.frame_rate < 1.0 || s.frame_rate > 1000.0) {
    throw FieldError(path + ".frame_rate", "must be between 1 and 1000 Hz");
  }
}

void validate_timeline(const Model& model, const Timeline& timeline) {
  validate_settings(timeline.settings);
  for (std::size_t i = 0; i < timeline.actions.size(); ++i) {
    const std::string path = "actions[" + std::to_string(i) + "]";
    validate_action(model, timeline.actions[i], path);
    if (timeline.actions[i].id < 1) throw FieldError(path + ".id", "must be >= 1");
    for (std::size_t j = 0; j < i; ++j) {
      if (timeline.actions[j].id == timeline.actions[i].id) {
        throw FieldError(path + ".id", "duplicate id " + std::to_string(timeline.actions[i].id));
      }
    }
  }
}

int add_action(Timeline& timeline, const Model& model, Action action) {
  const std::vector<int> ids = add_actions(timeline, model, std::span(&action, 1));
  return ids.front();
}

std::vector<int> add_actions(Timeline& timeline, const Model& model,
                             std::span<const Action> actions) {
  // Validate all and choose the ids before anything is added.
  std::vector<int> ids;
  int next = timeline.next_id;
  for (std::size_t i = 0; i < actions.size(); ++i) {
    const std::string path = actions.size() == 1 ? "" : "[" + std::to_string(i) + "]";
    validate_action(model, actions[i], path);
    int id = actions[i].id;
    if (id == 0) {
      while (find_action(timeline, next) != nullptr ||
             std::find(ids.begin(), ids.end(), next) != ids.end()) {
        ++next;
      }
      id = next++;
    } else if (find_action(timeline, id) != nullptr ||
               std::find(ids.begin(), ids.end(), id) != ids.end()) {
      throw FieldError(path.empty() ? "id" : path + ".id",
                       "already used by another action: " + std::to_string(id));
    }
    ids.push_back(id);
  }
  for (std::size_t i = 0; i < actions.size(); ++i) {
    timeline.actions.push_back(actions[i]);
    timeline.actions.back().id = ids[i];
    timeline.next_id = std::max(timeline.next_id, ids[i] + 1);
  }
  return ids;
}

void modify_action(Timeline& timeline, const Model& model, const Action& action) {
  const auto it = find_by_id(timeline, action.id);
  if (it == timeline.actions.end() || action.id == 0) {
    throw FieldError("id", "unknown action " + std::to_string(action.id));
  }
  validate_action(model, action);
  *it = action;
}

void remove_action(Timeline& timeline, int id) {
  const auto it = find_by_id(timeline, id);
  if (it == timeline.actions.end()) throw FieldError("id", "unknown action " + std::to_string(id));
  timeline.actions.erase(it);
}

const Action* find_action(const Timeline& timeline, int id) {
  for (const Action& a : timeline.actions) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

double timeline_duration(const Timeline& timeline) {
  double end = 0.0;
  for (const Action& a : timeline.actions) end = std::max(end, a.end);
  return end;
}

int frame_at(const TimelineSettings& settings, double t) {
  return static_cast<int>(std::floor(std::max(0.0, t) * settings.frame_rate + kFrameSnap));
}

int action_start_frame(const Action& action, const TimelineSettings& settings) {
  return static_cast<int>(std::ceil(action.start * settings.frame_rate - kFrameSnap));
}

int action_end_frame(const Action& action, const TimelineSettings& settings) {
  return std::max(action_start_frame(action, settings),
                  static_cast<int>(std::ceil(action.end * settings.frame_rate - kFrameSnap)));
}

std::vector<std::vector<FadeWindow>> cross_fade_windows(const Timeline& timeline) {
  const std::size_t n = timeline.actions.size();
  std::vector<std::vector<FadeWindow>> windows(n);
  if (!timeline.settings.cross_fade) return windows;
  std::vector<std::string> channels(n);
  for (std::size_t i = 0; i < n; ++i) channels[i] = action_channel(timeline.actions[i]);
  for (std::size_t i = 0; i < n; ++i) {
    const Action& a = timeline.actions[i];
    for (std::size_t j = 0; j < n; ++j) {
      const Action& b = timeline.actions[j];
      // a fades when b shares its channel, overlaps it and outlives it.
      if (i == j || channels[i] != channels[j] || !(b.end > a.end)) continue;
      const double begin = std::max(a.start, b.start);
      if (!(begin < a.end)) continue;
      windows[i].push_back(FadeWindow{begin, a.end});
    }
  }
  return windows;
}

double fade_factor(std::span<const FadeWindow> windows, double t) {
  double factor = 1.0;
  for (const FadeWindow& w : windows) {
    if (t <= w.begin) continue;
    if (t >= w.end) return 0.0;
    const double x = (t - w.begin) / (w.end - w.begin);
    factor *= 1.0 - x * x * (3.0 - 2.0 * x);
  }
  return factor;
}

double effective_weight(const Action& a, std::span<const FadeWindow> windows, double t) {
  if (t < a.start || t > a.end) return 0.0;
  return evaluate_weight(a.weight, (t - a.start) / (a.end - a.start)) * fade_factor(windows, t);
}

std::vector<int> active_actions(const Timeline& timeline, double t) {
  std::vector<int> ids;
  for (std::size_t i : start_order(timeline)) {
    const Action& a = timeline.actions[i];
    if (a.start <= t && t <= a.end) ids.push_back(a.id);
  }
  return ids;
}

TimelinePicture timeline_picture(const Timeline& timeline, int samples) {
  samples = std::max(2, samples);
  TimelinePicture picture;
  picture.duration = timeline_duration(timeline);
  picture.frame_rate = timeline.settings.frame_rate;
  picture.cross_fade = timeline.settings.cross_fade;
  const std::vector<std::vector<FadeWindow>> fades = cross_fade_windows(timeline);
  std::vector<std::vector<double>> lane_ends;  // [track][lane] end of the lane's last action
  for (std::size_t i : start_order(timeline)) {
    const Action& a = timeline.actions[i];
    const std::string part = action_body_part(a);
    auto track = std::find_if(picture.tracks.begin(), picture.tracks.end(),
                              [&](const PictureTrack& tr) { return tr.body_part == part; });
    if (track == picture.tracks.end()) {
      picture.tracks.push_back(PictureTrack{part, 0, {}});
      lane_ends.emplace_back();
      track = picture.tracks.end() - 1;
    }
    std::vector<double>& ends = lane_ends[static_cast<std::size_t>(track - picture.tracks.begin())];
    // The first lane that is free at this action's start.
    std::size_t lane = 0;
    while (lane < ends.size() && ends[lane] > a.start) ++lane;
    if (lane == ends.size()) ends.push_back(a.end);
    ends[lane] = a.end;
    track->lanes = static_cast<int>(ends.size());
    PictureItem item{a.id, a.kind, a.label, a.start, a.end, static_cast<int>(lane), fades[i], {}};
    for (int k = 0; k < samples; ++k) {
      const double t = a.start + (a.end - a.start) * k / (samples - 1);
      item.weight.push_back(effective_weight(a, fades[i], t));
    }
    track->items.push_back(std::move(item));
  }
  return picture;
}

}  // namespace stance
