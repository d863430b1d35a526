#pragma once
/// How the Stance server listens and what it allows: plain data with documented defaults, filled
/// by the program's command line and checked by validate() before the server starts.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace stance::net {

/// The WebSocket subprotocol a client must ask for (Sec-WebSocket-Protocol) at /ws.
inline constexpr const char* kSubprotocol = "stance.v1";

struct ServerConfig {
  /// IP address to listen on (IPv4 or IPv6 literal, no host names). The default keeps the
  /// server private to this machine; "0.0.0.0" or "::" listen on every interface.
  std::string bind_address = "127.0.0.1";
  /// TCP port; 0 picks any free port (Server::port() tells which after start()).
  std::uint16_t port = 8080;
  /// I/O threads running the connections (and the Service's on_request calls).
  int threads = 2;
  /// How long an idle network thread keeps polling for work before it sleeps in the kernel; 0 =
  /// it sleeps at once. Polling spends a core but saves the wake-up of a sleeping thread on each
  /// message (on a virtual machine, the wake-up of an idle vCPU), which is most of a lone
  /// client's round trip there (BENCHMARKS.md). At most 1 s.
  std::chrono::microseconds busy_poll{0};

  /// Directory served at `/` (index.html for directory paths); empty serves no files (404).
  std::filesystem::path static_dir;

  /// When non-empty, a WebSocket handshake must carry `Authorization: Bearer <token>` or the
  /// query parameter `?token=<token>`; otherwise it is answered 401.
  std::string token;
  /// When non-empty, a handshake carrying an Origin header (i.e. from a browser) must name one of
  /// these exactly (e.g. "http://localhost:8080"), otherwise it is answered 403. A handshake
  /// without Origin (a non-browser client) is always allowed.
  std::vector<std::string> allow_origins;

  /// Largest incoming WebSocket message, bytes; a larger one closes the connection with 1009.
  std::size_t max_message_bytes = std::size_t{1} << 20;
  /// Open WebSocket connections allowed at once; a handshake beyond is answered 503.
  std::size_t max_connections = 1024;
  /// Requests per second each connection may make (token bucket refill rate); 0 = unlimited.
  /// A request over the limit is answered -32006 rate_limited with data.retry_after_ms and is
  /// not passed to the Service (a notification over the limit is dropped).
  double rate_limit_per_second = 1000.0;
  /// Requests a connection may make at once after being quiet (bucket size, >= 1).
  double rate_limit_burst = 2000.0;
  /// A connection from which nothing arrives for this long is closed; a ping is sent halfway,
  /// and a pong (sent automatically by browsers and WebSocket libraries) counts as traffic.
  /// Also bounds how long a plain HTTP connection may sit idle.
  std::chrono::milliseconds idle_timeout{30000};
  /// Longest the WebSocket opening or closing handshake may take.
  std::chrono::milliseconds handshake_timeout{10000};
  /// Responses and notifications a connection may have waiting to be written; reaching 3/4 of
  /// this (or of max_queued_bytes) sends one `server.warning` {reason: "slow consumer"}, reaching
  /// it closes the connection with 1008. Frames are not counted: only the newest unsent frame of
  /// each subscription is kept.
  std::size_t max_queued_messages = 4096;
  /// Bytes of responses and notifications a connection may have waiting; as max_queued_messages.
  std::size_t max_queued_bytes = std::size_t{64} << 20;
  /// How long stop() waits for connections to finish their closing handshakes before it
  /// abandons them.
  std::chrono::milliseconds shutdown_timeout{3000};
  /// When true, SIGINT and SIGTERM make the server stop gracefully (for the program; tests leave
  /// it off).
  bool stop_on_signals = false;
};

/// Checks every field; throws FieldError (common/check.hpp) naming the first bad one, e.g.
/// `threads: must be at least 1`, `bind_address: not an IP address: 'localhost'`,
/// `static_dir: not a directory: /nope`.
void validate(const ServerConfig& config);

}  // namespace stance::net
