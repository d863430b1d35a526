#pragma once
/// What every session of one Server shares (internal to server/net): the configuration, the
/// Service and the Metrics, the process's session id, the connection count, the registries
/// stop() walks, and the guard that keeps Peer calls from posting into a destroyed io_context.
/// Free of Beast, so that the Peer implementation's users do not compile it.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <vector>

#include "net/metrics.hpp"
#include "net/server_config.hpp"
#include "net/service.hpp"

namespace stance::net {

class WebsocketSession;
class HttpSession;

/// Random per process (128 bits, hex), the same for every connection and every Server of it:
/// a client that sees it change knows the server restarted.
const std::string& process_session_id();

/// "stance <version>".
std::string server_name();

class ServerState {
 public:
  ServerState(ServerConfig config, Service& service, Metrics& metrics);

  const ServerConfig& config() const { return config_; }
  Service& service() const { return service_; }
  Metrics& metrics() const { return metrics_; }
  /// The transport's part of `server.hello` (protocol, server, session_id, capabilities, limits);
  /// the session adds `connection` and merges Service::hello().
  const Json& hello_base() const { return hello_base_; }

  /// A fresh peer id, never reused in the process.
  static std::uint64_t next_peer_id();

  /// Takes one of max_connections WebSocket slots (counted in Metrics::connections); false when
  /// all are taken. Each successful call is paired with one release_connection().
  bool try_reserve_connection();
  void release_connection();

  /// True once stop() began: no new WebSocket sessions.
  bool stopping() const { return stopping_.load(std::memory_order_acquire); }
  void set_stopping() { stopping_.store(true, std::memory_order_release); }

  /// Registries of live sessions, for stop(); sessions add themselves when they start and remove
  /// themselves when destroyed.
  void add(std::uint64_t id, std::weak_ptr<WebsocketSession> session);
  void remove_websocket(std::uint64_t id);
  std::uint64_t add(std::weak_ptr<HttpSession> session);  ///< returns its registry key
  void remove_http(std::uint64_t key);
  std::vector<std::shared_ptr<WebsocketSession>> websocket_sessions() const;
  std::vector<std::shared_ptr<HttpSession>> http_sessions() const;
  /// Sessions of either kind not yet destroyed.
  std::size_t live_sessions() const;

  /// Runs `f` only while the io_context is alive, holding it alive meanwhile: Peer calls from the
  /// Service's threads go through here. Returns false (without running f) after retire().
  template <typename F>
  bool while_alive(F&& f) const {
    std::shared_lock lock(alive_mutex_);
    if (retired_) return false;
    f();
    return true;
  }
  /// Called once the I/O threads have stopped, before the io_context is destroyed.
  void retire();

 private:
  ServerConfig config_;
  Service& service_;
  Metrics& metrics_;
  Json hello_base_;
  std::atomic<bool> stopping_{false};

  mutable std::mutex registry_mutex_;
  std::map<std::uint64_t, std::weak_ptr<WebsocketSession>> websockets_;
  std::map<std::uint64_t, std::weak_ptr<HttpSession>> https_;
  std::uint64_t next_http_key_ = 1;

  mutable std::shared_mutex alive_mutex_;
  bool retired_ = false;
};

}  // namespace stance::net
