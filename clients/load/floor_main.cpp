// stance-loopback-floor: the round trip of a goal.move-sized request and a frame-sized reply over
// loopback TCP with no server code in it, the floor under stance-load's round trips on this
// machine. See clients/load/README.md and loopback_floor.hpp.
#include <cstdio>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "loopback_floor.hpp"

int main(int argc, char** argv) {
  stance::load::FloorConfig c;
  std::string json_path;

  CLI::App app{
      "stance-loopback-floor: loopback TCP round trips with no server code, the floor "
      "under stance-load's goal -> frame round trips"};
  app.add_option("--rate,-r", c.rate, "round trips per second, Hz")->capture_default_str();
  app.add_option("--count,-n", c.count, "measured round trips")->capture_default_str();
  app.add_option("--warmup", c.warmup, "round trips before the measured ones")
      ->capture_default_str();
  app.add_option("--request-bytes", c.request_bytes, "bytes sent per round trip (a goal.move)")
      ->capture_default_str();
  app.add_option("--reply-bytes", c.reply_bytes, "bytes answered per round trip (a frame)")
      ->capture_default_str();
  app.add_option("--echo-core", c.echo_core, "CPU of the echo process (-1: not pinned)")
      ->capture_default_str();
  app.add_option("--client-core", c.client_core, "CPU of the client thread (-1: not pinned)")
      ->capture_default_str();
  app.add_flag("--echo-poll", c.echo_poll,
               "the echo polls its socket in a busy loop instead of sleeping in epoll_wait");
  app.add_flag("--client-poll", c.client_poll,
               "the client polls its socket in a busy loop instead of sleeping in epoll_wait");
  app.add_option("--spin-us", c.spin_us, "busy-wait this many us before each send")
      ->capture_default_str();
  app.add_option("--json", json_path, "write the JSON report to this file ('-': stdout)");
  CLI11_PARSE(app, argc, argv);

  try {
    stance::load::validate(c);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "stance-loopback-floor: %s\n", e.what());
    return 2;
  }
  nlohmann::json report;
  try {
    report = stance::load::run_floor(c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stance-loopback-floor: %s\n", e.what());
    return 1;
  }
  if (json_path == "-") {
    std::cout << report.dump(2) << "\n";
    return 0;
  }
  std::cout << stance::load::floor_summary_text(report);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << report.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "stance-loopback-floor: cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}
