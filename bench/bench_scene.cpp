// Issue #5: the server's own work for a drag, without the network.
//  - Writing a scene's `frame` notification, which the server does after every solve of a drag
//    (and once per tick for every distinct field set of its subscribers). frame_text writes the
//    JSON text directly; the baseline builds the same object as a nlohmann::json tree and dumps
//    it, as the server did before. The default fields (root, q, com, balance, support polygon,
//    solve), and with every segment's pose added (what the viewer asks for).
//  - A whole `goal.move` through the SceneService, as the transport hands it over, to the frame
//    handed to the subscriber: parsing its parameters, the solve, the commit, the frame. The
//    strands run on an io_context this thread runs (the server's default, solving on the network
//    threads), so the time is the server's part of a round trip minus the network's.
//  - Reading a scene: scene.get (the whole scene), constraint.list (the goals and the revision)
//    and pose.get (the frame), each answered with its reply's text.
#include <benchmark/benchmark.h>

#include <stdlib.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "behavior/manipulations.hpp"
#include "scene/json_io.hpp"
#include "scene/scene.hpp"
#include "scene/scene_service.hpp"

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

// A connection that keeps the last response and counts frames, noting when the last came.
class CountingPeer final : public net::Peer {
 public:
  std::uint64_t id() const override { return 1; }
  void send(std::string text) override { last = std::move(text); }
  void send_frame(std::uint64_t, std::shared_ptr<const std::string> text) override {
    ++frames;
    bytes = text->size();
    last_frame_at = std::chrono::steady_clock::now();
  }
  bool is_open() const override { return true; }
  std::string last;
  std::size_t frames = 0, bytes = 0;
  std::chrono::steady_clock::time_point last_frame_at;
};

// Runs the context until it has nothing ready.
void drain(boost::asio::io_context& context) {
  context.restart();
  while (context.poll() > 0) {
  }
}

// A SceneService on this thread's io_context (the server's default: solving on the network
// threads), with a fresh data directory and one connected peer. ok() is false, with the reason
// in error(), when the directory could not be made.
class LocalService {
 public:
  explicit LocalService(SceneServiceConfig config) {
    char dir_template[] = "/tmp/stance-bench-service.XXXXXX";
    if (mkdtemp(dir_template) == nullptr) return;
    dir_ = dir_template;
    config.data_dir = dir_;
    config.threads = 0;
    config.io_context = &context_;
    service_.emplace(config);
    service_->on_connect(peer);
  }
  ~LocalService() {
    if (service_) {
      service_->on_disconnect(peer);
      drain(context_);
      context_.stop();  // the service, going, journals what is left itself
      service_.reset();
    }
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  LocalService(const LocalService&) = delete;
  LocalService& operator=(const LocalService&) = delete;

  bool ok() const { return service_.has_value(); }
  static const char* error() { return "cannot make a data directory under /tmp"; }

  /// Hands a request (or, with a null id, a notification) over and runs what it queued.
  void send(const json& id, const std::string& method, json params) {
    service_->on_request(peer, net::Request{id, id.is_null(), method, std::move(params)});
    drain(context_);
  }
  /// A request's result; throws with the response when it is an error.
  json call(const std::string& method, json params) {
    send(1, method, std::move(params));
    const json response = json::parse(peer->last);
    if (!response.contains("result")) throw std::runtime_error(method + ": " + peer->last);
    return response["result"];
  }

  const std::shared_ptr<CountingPeer> peer = std::make_shared<CountingPeer>();

 private:
  boost::asio::io_context context_;
  std::filesystem::path dir_;
  std::optional<SceneService> service_;
};

// What the thread does for `pause` between two moves: 0 sleeps (as the server's threads do
// between the moves of a 60 Hz drag), 1 polls the clock (as --busy-poll polls the sockets), 2
// computes (a chain of multiplications that touches no memory and makes no system call; about
// the same time).
void between_moves(std::chrono::milliseconds pause, int between) {
  if (between == 0) {
    std::this_thread::sleep_for(pause);
  } else if (between == 1) {
    const auto until = std::chrono::steady_clock::now() + pause;
    while (std::chrono::steady_clock::now() < until) {
    }
  } else {
    volatile double x = 1.0;
    for (long i = 0; i < 250000L * pause.count(); ++i) x = x * 1.0000001;
  }
}

// A hand goal on the default scene, dragged round a 10 cm circle by goal.move notifications; a
// subscriber with the default fields gets the frame of every move. Each iteration is one move,
// timed from handing it to the service to its frame reaching the subscriber (the server's part of
// a round trip, without the network): back to back, or one every `pause_ms` with the thread
// doing `between` (between_moves) in between. Counters: the median and p90 of the moves, us.
void BM_ServiceGoalMove(benchmark::State& state) {
  SceneServiceConfig config;
  config.max_frame_hz = 1e9;  // every move's frame is sent, none waits for a rate
  LocalService service(config);
  if (!service.ok()) {
    state.SkipWithError(LocalService::error());
    return;
  }
  const auto& peer = service.peer;
  const json palm = service.call(
      "pose.get",
      {{"scene", "default"}, {"sites", {"right_palm"}}})["sites"]["right_palm"]["position"];
  const Vec3 centre(palm[0].get<double>(), palm[1].get<double>() + 0.15,
                    palm[2].get<double>() + 0.15);
  const json added = service.call(
      "constraint.add", {{"scene", "default"},
                         {"kind", "position"},
                         {"site", "right_palm"},
                         {"target", {{"position", {centre.x(), centre.y(), centre.z()}}}}});
  const std::uint64_t constraint = added["constraint"]["id"];
  service.call("frames.subscribe", {{"scene", "default"}, {"max_hz", 1e9}});
  const auto move = [&](int step) {
    const double a = 2.0 * M_PI * (step % 120) / 120.0;
    const Vec3 p = centre + 0.1 * Vec3(std::cos(a), std::sin(a), 0.0);
    service.send(
        nullptr, "goal.move",
        {{"scene", "default"}, {"constraint", constraint}, {"position", {p.x(), p.y(), p.z()}}});
  };
  for (int step = 0; step < 120; ++step) move(step);  // onto the circle, and once round it
  const auto pause = std::chrono::milliseconds(state.range(0));
  const int between = static_cast<int>(state.range(1));
  std::vector<double> micros;
  int step = 0;
  bool framed = true;
  for (auto _ : state) {
    if (pause.count() > 0) between_moves(pause, between);
    const std::size_t frames = peer->frames;
    const auto start = std::chrono::steady_clock::now();
    move(step++);
    framed = framed && peer->frames > frames;
    const double seconds = std::chrono::duration<double>(peer->last_frame_at - start).count();
    state.SetIterationTime(seconds);
    micros.push_back(seconds * 1e6);
  }
  if (!framed) state.SkipWithError("a move got no frame");
  std::sort(micros.begin(), micros.end());
  if (!micros.empty()) {
    state.counters["median_us"] = micros[micros.size() / 2];
    state.counters["p90_us"] = micros[micros.size() * 9 / 10];
  }
  state.counters["frame_bytes"] = static_cast<double>(peer->bytes);
}
BENCHMARK(BM_ServiceGoalMove)
    ->ArgNames({"pause_ms", "between"})
    ->Args({0, 0})
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ServiceGoalMove)
    ->ArgNames({"pause_ms", "between"})
    ->Args({16, 0})
    ->Args({16, 1})
    ->Args({16, 2})
    ->Iterations(300)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

// Reading a scene: the default scene with a hand goal, one request answered per iteration (the
// reply's text included, as the transport gets it). scene.get builds the whole scene (state,
// frame); constraint.list only the goals and the revision, which is what stance-load's anchor
// needs; pose.get the frame.
void BM_ServiceRead(benchmark::State& state) {
  static const char* const kMethods[] = {"scene.get", "constraint.list", "pose.get"};
  const std::string method = kMethods[state.range(0)];
  LocalService service(SceneServiceConfig{});
  if (!service.ok()) {
    state.SkipWithError(LocalService::error());
    return;
  }
  service.call("constraint.add", {{"scene", "default"},
                                  {"kind", "position"},
                                  {"site", "right_palm"},
                                  {"target", {{"position", {-0.25, 1.3, 0.45}}}}});
  for (auto _ : state) service.send(7, method, {{"scene", "default"}});
  const std::string& reply = service.peer->last;
  if (reply.find("\"result\"") == std::string::npos) state.SkipWithError(reply.c_str());
  state.SetLabel(method);
  state.counters["bytes"] = static_cast<double>(reply.size());
}
BENCHMARK(BM_ServiceRead)->ArgName("method")->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace stance::bench

BENCHMARK_MAIN();
