#pragma once
/// One load-test run against a Stance server: plain-data settings, the run, and its report.
///
///   stance::load::LoadConfig config;          // 1 connection, 1 scene, 60 Hz, 10 s
///   config.connections = config.scenes = 100;
///   validate(config);                         // throws std::invalid_argument naming the field
///   nlohmann::json report = run_load(config, std::cerr);
///   std::cout << summary_text(report);
///
/// A run: a control connection creates the scenes (scene.create; or uses "default"); every
/// dragging connection subscribes to its scene's frames, adds a position goal on right_palm at
/// the hand's current position and then sends goal.move notifications at `rate` Hz on an
/// open-loop schedule along a circle (drag_path.hpp); passive subscribers watch scene 0. Round
/// trips are matched conservatively (move_tracker.hpp) and recorded in log-linear histograms
/// (histogram.hpp) for moves meant to be sent during the measured window [warmup, warmup +
/// duration). Server counters come from GET /metrics and, with server_pid, /proc.

#include <iosfwd>
#include <string>

#include <nlohmann/json.hpp>

namespace stance::load {

struct LoadConfig {
  std::string url = "ws://127.0.0.1:8080/ws";  ///< the server's WebSocket endpoint
  std::string token;                           ///< bearer token, when the server wants one
  int connections = 1;          ///< dragging connections; connection i drags scene i % scenes
  int scenes = 1;               ///< scenes created for the run (deleted after it)
  bool use_default = false;     ///< with scenes == 1: drag the existing scene "default" instead
  double rate = 60.0;           ///< goal.moves per second per dragging connection, Hz
  double duration = 10.0;       ///< measured time, s
  double warmup = 1.0;          ///< dragging before the measured window, s
  int subscribers = 0;          ///< passive connections subscribed to scene 0's frames
  double subscriber_hz = 30.0;  ///< their frames.subscribe max_hz
  double drag_hz = 120.0;       ///< the dragging connections' frames.subscribe max_hz
  int threads = 2;              ///< client I/O threads
  double radius = 0.1;          ///< drag circle radius, m
  double period = 2.0;          ///< s per revolution of the drag circle
  double spin_us = 0.0;  ///< busy-wait this long before each intended send time (timer jitter)
  /// Poll the sockets in a busy loop instead of sleeping until one is ready: the client's own
  /// wake-up (of its thread, and of an idle core) is left out of the round trips it measures.
  /// Each client thread then keeps its core busy for the whole run.
  bool busy_poll = false;
  double probe_interval = 0.05;  ///< s between constraint.list anchors of one scene, at least
  double drain = 2.0;            ///< s after the window to wait for the last frames
  int server_pid = 0;            ///< the server's process, for CPU and memory (0: unknown)
  int idle_scenes = 0;  ///< > 0: instead of dragging, measure the server's memory per idle scene
  bool keep_scenes = false;  ///< leave the scenes created by the run on the server
  int setup_batch = 50;      ///< connections being opened at once
};

/// Checks every field; throws std::invalid_argument "<flag>: <problem>", e.g.
/// "--rate: must be > 0 and <= 1000", "--use-default: needs --scenes 1".
void validate(const LoadConfig& config);

/// Runs the load test (or the idle-scene measurement) and returns the report (README.md lists
/// its fields). Progress goes to `log`. Throws std::runtime_error when the run cannot be set up
/// (no server, handshake refused, a setup request failed); errors during the run are counted in
/// the report instead.
nlohmann::json run_load(const LoadConfig& config, std::ostream& log);

/// A few lines for people: the round trip and solve percentiles, frames, errors, server figures.
std::string summary_text(const nlohmann::json& report);

/// Whether the report shows a clean run: no errors, no association violations, every move of the
/// window matched.
bool report_ok(const nlohmann::json& report);

}  // namespace stance::load
