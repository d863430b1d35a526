#pragma once
// A Peer that records what the service sends it, for driving SceneService without a network.

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "net/service.hpp"

namespace stance::testing {

class FakePeer final : public net::Peer {
 public:
  explicit FakePeer(std::uint64_t id) : id_(id) {}
  std::uint64_t id() const override { return id_; }
  void send(std::string text) override { push(std::move(text)); }
  void send_frame(std::uint64_t, std::shared_ptr<const std::string> text) override { push(*text); }
  bool is_open() const override { return open_; }
  void close() { open_ = false; }

  /// The next message, or null JSON after `timeout`.
  nlohmann::json next(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return !messages_.empty(); })) return nullptr;
    auto j = nlohmann::json::parse(messages_.front());
    messages_.pop_front();
    return j;
  }
  /// The next message that is the response to `id` (others are kept in `skipped`).
  nlohmann::json response(const nlohmann::json& id,
                          std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto m = next(std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now()));
      if (m.is_null()) break;
      if (m.contains("id") && m["id"] == id) return m;
      skipped.push_back(std::move(m));
    }
    return nullptr;
  }
  /// The next notification named `method` (others are kept in `skipped`).
  nlohmann::json notification(const std::string& method,
                              std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto m = next(std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now()));
      if (m.is_null()) break;
      if (m.value("method", "") == method) return m;
      skipped.push_back(std::move(m));
    }
    return nullptr;
  }
  std::size_t pending() {
    std::lock_guard lock(mutex_);
    return messages_.size();
  }
  std::vector<nlohmann::json> skipped;

 private:
  void push(std::string text) {
    {
      std::lock_guard lock(mutex_);
      messages_.push_back(std::move(text));
    }
    cv_.notify_all();
  }
  std::uint64_t id_;
  bool open_ = true;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::string> messages_;
};

}  // namespace stance::testing
