// stance-server: the posing service. Serves the viewer at /, the JSON-RPC WebSocket at /ws
// (subprotocol stance.v1), /healthz and /metrics on one port; restores its scenes from the data
// directory and creates the scene "default" with the default figure when there is none.
#include <cstdio>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>

#include "common/check.hpp"
#include "net/metrics.hpp"
#include "net/server.hpp"
#include "net/server_state.hpp"
#include "scene/scene_service.hpp"
#include "scene/scene_store.hpp"

namespace {

// A numeric flag's range, lo..hi inclusive. Unlike CLI::Range it refuses NaN (which compares
// false with both bounds) and values a conversion would wrap (-1 for a size).
CLI::Validator within(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& input) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(input, value) || !(value >= lo && value <= hi)) {
          return "Value " + input + " not in range " + CLI::detail::to_string(lo) + " to " +
                 CLI::detail::to_string(hi);
        }
        return {};
      },
      "in [" + CLI::detail::to_string(lo) + " - " + CLI::detail::to_string(hi) + "]");
}

}  // namespace

int main(int argc, char** argv) {
  stance::net::ServerConfig net;
  stance::SceneServiceConfig scenes;
  std::string data_dir = scenes.data_dir.string();
  std::string static_dir;
  std::string log_level = "info";
  int solver_threads = 0;
  long busy_poll_us = 0;
  double idle_seconds = 30.0;

  CLI::App app{"stance-server: interactive posing of human figures (Phillips & Badler 1991)"};
  app.add_option("--bind", net.bind_address, "address to listen on (IP literal)")
      ->capture_default_str();
  app.add_option("--port", net.port, "TCP port; 0 picks a free one")
      ->check(within(0, 65535))
      ->capture_default_str();
  app.add_option("--threads", net.threads,
                 "network threads (which also solve the scenes, unless --solver-threads)")
      ->check(within(1, 256))
      ->capture_default_str();
  app.add_option("--busy-poll", busy_poll_us,
                 "microseconds an idle network thread polls before it sleeps (0 = never polls): "
                 "spends a core to save the wake-up per message")
      ->check(within(0, 1e6))
      ->capture_default_str();
  app.add_option("--solver-threads", solver_threads,
                 "threads of their own solving the scenes; 0 = solve on the network threads, "
                 "with no hand-off between threads")
      ->check(within(0, 256))
      ->capture_default_str();
  app.add_option("--data-dir", data_dir, "where scenes are journaled (created if missing)")
      ->capture_default_str();
  app.add_option("--static-dir", static_dir, "viewer files served at / (default: none)");
  app.add_option("--token", net.token, "require this bearer token on the WebSocket handshake");
  app.add_option("--allow-origin", net.allow_origins,
                 "browser origins allowed to connect (repeatable); default: any");
  app.add_option("--max-message", net.max_message_bytes, "largest incoming message, bytes")
      ->check(within(1, 1 << 30))
      ->capture_default_str();
  app.add_option("--max-connections", net.max_connections, "open WebSocket connections")
      ->check(within(1, 1e6))
      ->capture_default_str();
  app.add_option("--rate-limit", net.rate_limit_per_second,
                 "requests per second per connection (0 = unlimited)")
      ->check(within(0, 1e6))
      ->capture_default_str();
  app.add_option("--rate-burst", net.rate_limit_burst, "requests a connection may burst")
      ->check(within(1, 1e6))
      ->capture_default_str();
  app.add_option("--max-queued-messages", net.max_queued_messages,
                 "responses and notifications waiting for a slow client before it is closed")
      ->check(within(1, 1e7))
      ->capture_default_str();
  app.add_option("--max-queued-bytes", net.max_queued_bytes,
                 "bytes of them waiting for a slow client before it is closed")
      ->check(within(1, 1e12))
      ->capture_default_str();
  app.add_option("--idle-timeout", idle_seconds, "close connections silent this long, s")
      ->check(within(1e-3, 86400))
      ->capture_default_str();
  app.add_option("--max-scenes", scenes.max_scenes, "scenes the server holds")
      ->check(within(1, 1e6))
      ->capture_default_str();
  app.add_option("--solve-time-cap", scenes.solve_seconds,
                 "wall-clock cap per solve, s; a solve it cuts short is continued in passes")
      ->check(within(1e-4, 10.0))
      ->capture_default_str();
  app.add_option("--tick-hz", scenes.tick_hz,
                 "frames per second of a scene whose clock plays (its clock advances each tick)")
      ->check(within(1, 1000))
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  spdlog::set_level(spdlog::level::from_str(log_level));
  net.static_dir = static_dir;
  net.idle_timeout = std::chrono::milliseconds(static_cast<long>(idle_seconds * 1000.0));
  net.stop_on_signals = true;
  net.busy_poll = std::chrono::microseconds(busy_poll_us);
  scenes.data_dir = data_dir;
  scenes.threads = solver_threads;

  try {
    stance::net::Metrics metrics;
    scenes.on_solve = [&metrics](double s) { metrics.solve_seconds.observe(s); };
    scenes.on_move = [&metrics](double s) { metrics.move_seconds.observe(s); };
    scenes.on_error = [&metrics](int code) { metrics.count_error(code); };
    // The network threads run on `context`; with no solver threads of their own, so do the scenes.
    boost::asio::io_context context;
    if (solver_threads == 0) scenes.io_context = &context;
    stance::SceneService service(scenes);
    // However this scope ends, the context is stopped (by then no thread runs it) before the
    // service goes, which then journals what is left itself instead of waiting for a thread.
    struct StopContext {
      boost::asio::io_context& context;
      ~StopContext() { context.stop(); }
    } stop_context{context};
    stance::net::Server server(net, service, metrics, context);
    server.start();
    spdlog::info(
        "{} listening on http://{}:{}/ (WebSocket ws://{}:{}/ws, subprotocol {}), data dir {}, "
        "{} scene(s), {} network thread(s){}{}",
        stance::net::server_name(), net.bind_address, server.port(), net.bind_address,
        server.port(), stance::net::kSubprotocol, data_dir, service.scene_count(), net.threads,
        solver_threads > 0 ? fmt::format(", {} solver thread(s)", solver_threads) : std::string(),
        net.busy_poll.count() > 0
            ? fmt::format(", polling {} us before sleeping", net.busy_poll.count())
            : std::string());
    std::printf("Stance is running: open http://%s:%u/ in a browser (Ctrl-C stops it)\n",
                net.bind_address.c_str(), server.port());
    std::fflush(stdout);
    server.wait();
    service.flush();
    spdlog::info("stance-server stopped");
  } catch (const stance::FieldError& e) {
    std::fprintf(stderr, "stance-server: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stance-server: %s\n", e.what());
    return 1;
  }
  return 0;
}
