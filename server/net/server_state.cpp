#include "net/server_state.hpp"

#include <random>
#include <utility>

#include <fmt/format.h>

#ifndef STANCE_VERSION
#error "STANCE_VERSION must be defined by the build (server/net/CMakeLists.txt)"
#endif

namespace stance::net {

const std::string& process_session_id() {
  static const std::string id = [] {
    std::random_device device;
    std::string text;
    for (int i = 0; i < 4; ++i) text += fmt::format("{:08x}", device());
    return text;
  }();
  return id;
}

std::string server_name() { return std::string("stance ") + STANCE_VERSION; }

ServerState::ServerState(ServerConfig config, Service& service, Metrics& metrics)
    : config_(std::move(config)), service_(service), metrics_(metrics) {
  hello_base_ = {
      {"protocol", kSubprotocol},
      {"server", server_name()},
      {"session_id", process_session_id()},
      {"capabilities", {{"batch", false}, {"binary", false}, {"frames", "latest_only"}}},
      {"limits",
       {{"max_message_bytes", config_.max_message_bytes},
        {"rate_limit",
         {{"per_second", config_.rate_limit_per_second}, {"burst", config_.rate_limit_burst}}},
        {"idle_timeout_ms", config_.idle_timeout.count()},
        {"max_queued_messages", config_.max_queued_messages},
        {"max_queued_bytes", config_.max_queued_bytes}}}};
}

std::uint64_t ServerState::next_peer_id() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

bool ServerState::try_reserve_connection() {
  const auto limit = static_cast<std::int64_t>(config_.max_connections);
  std::int64_t open = metrics_.connections.load(std::memory_order_relaxed);
  while (open < limit) {
    if (metrics_.connections.compare_exchange_weak(open, open + 1, std::memory_order_relaxed)) {
      return true;
    }
  }
  return false;
}

void ServerState::release_connection() {
  metrics_.connections.fetch_sub(1, std::memory_order_relaxed);
}

void ServerState::add(std::uint64_t id, std::weak_ptr<WebsocketSession> session) {
  std::lock_guard lock(registry_mutex_);
  websockets_.emplace(id, std::move(session));
}

void ServerState::remove_websocket(std::uint64_t id) {
  std::lock_guard lock(registry_mutex_);
  websockets_.erase(id);
}

std::uint64_t ServerState::add(std::weak_ptr<HttpSession> session) {
  std::lock_guard lock(registry_mutex_);
  const std::uint64_t key = next_http_key_++;
  https_.emplace(key, std::move(session));
  return key;
}

void ServerState::remove_http(std::uint64_t key) {
  std::lock_guard lock(registry_mutex_);
  https_.erase(key);
}

std::vector<std::shared_ptr<WebsocketSession>> ServerState::websocket_sessions() const {
  std::lock_guard lock(registry_mutex_);
  std::vector<std::shared_ptr<WebsocketSession>> out;
  for (const auto& [id, weak] : websockets_) {
    if (auto session = weak.lock()) out.push_back(std::move(session));
  }
  return out;
}

std::vector<std::shared_ptr<HttpSession>> ServerState::http_sessions() const {
  std::lock_guard lock(registry_mutex_);
  std::vector<std::shared_ptr<HttpSession>> out;
  for (const auto& [key, weak] : https_) {
    if (auto session = weak.lock()) out.push_back(std::move(session));
  }
  return out;
}

std::size_t ServerState::live_sessions() const {
  std::lock_guard lock(registry_mutex_);
  return websockets_.size() + https_.size();
}

void ServerState::retire() {
  std::unique_lock lock(alive_mutex_);
  retired_ = true;
}

}  // namespace stance::net
