// Issue #5: writing a scene's `frame` notification, which the server does after every solve of a
// drag (and once per tick for every distinct field set of its subscribers). frame_text writes the
// JSON text directly; the baseline builds the same object as a nlohmann::json tree and dumps it,
// as the server did before. The default fields (root, q, com, balance, support polygon, solve),
// and with every segment's pose added (what the viewer asks for).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "behavior/manipulations.hpp"
#include "scene/json_io.hpp"
#include "scene/scene.hpp"

namespace stance::bench {
namespace {

using nlohmann::json;

// A scene whose figure bends its torso (a posture that is not the rest one), solved.
Scene bent_scene() {
  const auto figure = scene_figure(HumanParameters{});
  Scene scene("default", figure, initial_state(*figure, "default"));
  apply_posture(figure->model, scene.state.posture, scene.data);
  bend_torso(scene.state.behaviors, SpineBend{0.3, 0.1, 0.05}, spine_distribution("whole_spine"));
  scene.report = solve_scene(*figure, scene.state, scene.data, SolverOptions{});
  scene.frame_seq = 1234;
  scene.state.rev = 567;
  return scene;
}

// The baseline: the frame as a nlohmann::json tree, dumped.
std::string frame_by_tree(const Scene& scene, const FrameFields& fields) {
  const Model& model = scene.figure->model;
  const Data& d = scene.shown_data();
  const PostureReport& r = scene.shown_report();
  json f{{"scene", scene.id},
         {"seq", scene.frame_seq},
         {"t", scene.clock.t},
         {"rev", scene.state.rev}};
  if (fields.root) {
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
                    {"margin", r.support.margin},
                    {"error", r.balance_error}};
  }
  if (fields.support_polygon) {
    json points = json::array();
    for (const FloorPoint& p : r.support.vertices)
      points.push_back(json::array({p.x(), 0.0, p.y()}));
    f["support_polygon"] = std::move(points);
  }
  if (fields.solve) {
    f["solve"] = {{"status", to_string(r.solve.status)},
                  {"iterations", r.solve.iterations},
                  {"outer_iterations", r.balance_iterations},
                  {"restart", "none"},
                  {"energy", r.solve.energy},
                  {"micros", r.solve.seconds * 1e6}};
  }
  return f.dump();
}

FrameFields fields_of(const benchmark::State& state) {
  FrameFields f;
  f.segments = state.range(0) != 0;
  return f;
}

// One frame written by `write` per iteration; reports its size.
template <std::string (*write)(const Scene&, const FrameFields&)>
void frame_benchmark(benchmark::State& state) {
  const Scene scene = bent_scene();
  const FrameFields fields = fields_of(state);
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string text = write(scene, fields);
    bytes = text.size();
    benchmark::DoNotOptimize(text);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

void BM_FrameText(benchmark::State& state) { frame_benchmark<frame_text>(state); }
BENCHMARK(BM_FrameText)->ArgName("segments")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_FrameJsonTree(benchmark::State& state) { frame_benchmark<frame_by_tree>(state); }
BENCHMARK(BM_FrameJsonTree)->ArgName("segments")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace stance::bench

BENCHMARK_MAIN();
