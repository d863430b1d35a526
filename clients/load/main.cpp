// stance-load: the Stance server's load tester. N connections over S scenes each drag a hand goal
// at R Hz on an open-loop schedule for D seconds (optionally with M passive subscribers), and the
// goal -> frame round trips and server-reported solve times are reported as percentiles, with
// frames, errors and the server's CPU and memory; or, with --idle-scenes K, the server's memory
// per idle scene. See clients/load/README.md.
#include <cstdio>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "load_run.hpp"

int main(int argc, char** argv) {
  stance::load::LoadConfig c;
  std::string json_path;
  bool quiet = false;

  CLI::App app{"stance-load: load tester of the Stance posing server"};
  app.add_option("--url", c.url, "the server's WebSocket endpoint (IP literal host)")
      ->capture_default_str();
  app.add_option("--token", c.token, "bearer token for the handshake");
  app.add_option("--connections,-n", c.connections, "dragging connections")->capture_default_str();
  app.add_option("--scenes,-s", c.scenes, "scenes created for the run (connection i drags i % S)")
      ->capture_default_str();
  app.add_flag("--use-default", c.use_default, "with --scenes 1, drag the scene 'default'");
  app.add_option("--rate,-r", c.rate, "goal.moves per second per connection, Hz")
      ->capture_default_str();
  app.add_option("--duration,-d", c.duration, "measured time, s")->capture_default_str();
  app.add_option("--warmup", c.warmup, "dragging before the measurement starts, s")
      ->capture_default_str();
  app.add_option("--subscribers", c.subscribers, "passive connections watching scene 0's frames")
      ->capture_default_str();
  app.add_option("--subscriber-hz", c.subscriber_hz, "their frames.subscribe max_hz")
      ->capture_default_str();
  app.add_option("--drag-hz", c.drag_hz, "the dragging connections' frames.subscribe max_hz")
      ->capture_default_str();
  app.add_option("--threads", c.threads, "client I/O threads")->capture_default_str();
  app.add_option("--radius", c.radius, "drag circle radius, m")->capture_default_str();
  app.add_option("--period", c.period, "s per revolution of the drag circle")
      ->capture_default_str();
  app.add_option("--spin-us", c.spin_us,
                 "busy-wait this many us before each send instead of trusting the timer")
      ->capture_default_str();
  app.add_flag("--busy-poll", c.busy_poll,
               "poll the sockets in a busy loop (each client thread keeps its core busy), so that "
               "the client's own wake-ups are not part of the round trips");
  app.add_option("--probe-interval", c.probe_interval,
                 "s between constraint.list anchors of one scene, at least")
      ->capture_default_str();
  app.add_option("--drain", c.drain, "s to wait for the last frames after the window")
      ->capture_default_str();
  app.add_option("--server-pid", c.server_pid, "the server's pid: report its CPU and memory");
  app.add_option("--idle-scenes", c.idle_scenes,
                 "instead of dragging: create K idle scenes and report server memory per scene");
  app.add_flag("--keep-scenes", c.keep_scenes, "leave the scenes the run created on the server");
  app.add_option("--setup-batch", c.setup_batch, "connections opened at once")
      ->capture_default_str();
  app.add_option("--json", json_path, "write the JSON report to this file ('-': stdout)");
  app.add_flag("--quiet,-q", quiet, "no progress messages");
  CLI11_PARSE(app, argc, argv);

  try {
    stance::load::validate(c);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "stance-load: %s\n", e.what());
    return 2;
  }
  nlohmann::json report;
  try {
    std::ofstream null_log;
    report = stance::load::run_load(c, quiet ? static_cast<std::ostream&>(null_log) : std::cerr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stance-load: %s\n", e.what());
    return 1;
  }
  if (json_path == "-") {
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << stance::load::summary_text(report);
    if (!json_path.empty()) {
      std::ofstream out(json_path);
      out << report.dump(2) << "\n";
      if (!out) {
        std::fprintf(stderr, "stance-load: cannot write %s\n", json_path.c_str());
        return 1;
      }
    }
  }
  // 0 for a clean run; 3 when it ran but saw errors or could not match every move.
  return stance::load::report_ok(report) ? 0 : 3;
}
