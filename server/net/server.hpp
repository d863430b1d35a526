#pragma once
/// The Stance network server: one TCP port serving HTTP (GET /healthz, GET /metrics, the viewer's
/// static files at /) and the JSON-RPC 2.0 WebSocket endpoint /ws (subprotocol stance.v1), whose
/// requests go to a Service. Beast stays behind the pimpl: including this header costs nothing.
///
///   stance::net::Metrics metrics;
///   MyService service(metrics);                 // outlives the server
///   stance::net::Server server(config, service, metrics);
///   server.start();                             // throws if the port is taken
///   spdlog::info("listening on port {}", server.port());
///   server.wait();                              // until stop() or, with stop_on_signals, ^C

#include <cstdint>
#include <memory>
#include <string>

#include "net/metrics.hpp"
#include "net/server_config.hpp"
#include "net/service.hpp"

namespace boost::asio {
class io_context;
}

namespace stance::net {

class Server {
 public:
  /// Checks `config` (validate(): throws FieldError naming the bad field). `service` and
  /// `metrics` must outlive the Server.
  Server(ServerConfig config, Service& service, Metrics& metrics);
  /// The same on a context shared with the Service (which then runs its work on the server's
  /// threads: a request is handled where it was read, with no hand-off between threads). The
  /// server runs `config.threads` threads on `shared` and stops it when it stops; `shared` must
  /// outlive the Server, and is left for its owner to destroy.
  Server(ServerConfig config, Service& service, Metrics& metrics, boost::asio::io_context& shared);
  /// Stops (as stop()) if still running.
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds and listens, then runs the connections on `config.threads` threads of its own and
  /// returns. Throws std::runtime_error "cannot listen on 127.0.0.1:8080: bind: Address already
  /// in use" and the like. Call once.
  void start();
  /// The port listened on (the one picked when config.port was 0); 0 before start().
  std::uint16_t port() const;
  /// Blocks until the server has stopped: stop() from another thread, or SIGINT/SIGTERM with
  /// config.stop_on_signals.
  void wait();
  /// start() then wait().
  void run();
  /// Graceful stop: stops accepting, closes every WebSocket connection with 1001 "going away"
  /// after what is queued for it is written, waits up to config.shutdown_timeout for the closing
  /// handshakes (then abandons the rest; Service::on_disconnect is still called for each), and
  /// joins the threads. Idempotent. Called from one of the server's own threads (a Service
  /// handler), it only begins the stop and returns; wait() completes it.
  void stop();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stance::net
