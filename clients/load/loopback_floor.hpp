#pragma once
/// The loopback floor: what a goal -> frame round trip costs on this machine with no server code
/// in it. An echo process answers every request of `request_bytes` with `reply_bytes` at once; the
/// client sends the requests on an open-loop schedule at `rate` Hz and times each from its
/// intended send time to the last byte of its reply, as stance-load times a goal.move to its
/// frame. Plain TCP sockets on 127.0.0.1 with TCP_NODELAY, each side on a core of its own and
/// either sleeping in epoll_wait between messages (as the server and stance-load do by default)
/// or polling its socket (as with `stance-server --busy-poll` and `stance-load --busy-poll`).
/// No server can answer faster than this, so it is the yardstick for the round-trip targets.
///
///   stance::load::FloorConfig config;   // 60 Hz, 600 round trips, sizes of a move and a frame
///   config.echo_poll = true;
///   validate(config);                   // throws std::invalid_argument naming the flag
///   nlohmann::json report = run_floor(config);   // report["round_trip_us"]["p50"]

#include <string>

#include <nlohmann/json.hpp>

namespace stance::load {

struct FloorConfig {
  double rate = 60.0;        ///< round trips per second, Hz
  int count = 600;           ///< measured round trips
  int warmup = 60;           ///< round trips before the measured ones
  int request_bytes = 160;   ///< a goal.move notification in its WebSocket frame
  int reply_bytes = 2600;    ///< a frame notification with the default fields in its frame
  int echo_core = 0;         ///< CPU the echo process runs on (-1: wherever the kernel puts it)
  int client_core = 1;       ///< CPU the client thread runs on (-1: wherever the kernel puts it)
  bool echo_poll = false;    ///< the echo polls its socket instead of sleeping in epoll_wait
  bool client_poll = false;  ///< the client polls its socket instead of sleeping in epoll_wait
  double spin_us = 200.0;    ///< busy-wait this long before each intended send time
};

/// Checks every field; throws std::invalid_argument "<flag>: <problem>", e.g.
/// "--rate: must be > 0 and <= 10000", "--echo-core: no CPU 7 on this machine".
void validate(const FloorConfig& config);

/// Runs the round trips and returns {"mode": "floor", "config": {...}, "round_trip_us":
/// {count, p50, p90, p99, p999, max, min, mean}, "send_lag_us": {...}}. Throws
/// std::runtime_error when a socket call fails ("loopback floor: connect: ...").
nlohmann::json run_floor(const FloorConfig& config);

/// One line for people: the sides' modes and the round trip's percentiles.
std::string floor_summary_text(const nlohmann::json& report);

}  // namespace stance::load
