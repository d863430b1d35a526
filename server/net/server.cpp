#include "net/server.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>

#include "net/http_session.hpp"
#include "net/listener.hpp"
#include "net/websocket_session.hpp"

namespace stance::net {

namespace asio = boost::asio;

namespace {

// Runs `ioc` on this thread until it stops. With a busy-poll time, an idle thread polls for ready
// handlers (the reactor without blocking) until that long has passed since the last one ran, then
// blocks until the next.
void run_context(asio::io_context& ioc, std::chrono::microseconds busy_poll) {
  if (busy_poll.count() == 0) {
    ioc.run();
    return;
  }
  using Clock = std::chrono::steady_clock;
  Clock::time_point last = Clock::now();
  while (!ioc.stopped()) {
    if (ioc.poll() > 0) {
      last = Clock::now();
    } else if (Clock::now() - last >= busy_poll) {
      ioc.run_one();
      last = Clock::now();
    }
  }
}

}  // namespace

class Server::Impl {
 public:
  Impl(ServerConfig config, Service& service, Metrics& metrics, asio::io_context* shared)
      : state_(std::make_shared<ServerState>(std::move(config), service, metrics)) {
    if (shared == nullptr) own_.emplace();
    ioc_ = shared != nullptr ? shared : &*own_;
  }

  ~Impl() { stop(); }

  void start() {
    const ServerConfig& config = state_->config();
    std::lock_guard lock(mutex_);
    if (started_) throw std::logic_error("Server::start: already started");
    if (stop_begun_) throw std::logic_error("Server::start: the server was stopped");
    // Bind first, so that a taken port is an exception here, before any thread exists.
    const asio::ip::tcp::endpoint endpoint(asio::ip::make_address(config.bind_address),
                                           config.port);
    listener_ = std::make_shared<Listener>(*ioc_, endpoint, state_);
    listener_->run();
    if (config.stop_on_signals) {
      signals_.emplace(*ioc_, SIGINT, SIGTERM);
      signals_->async_wait([this](boost::system::error_code ec, int signal) {
        if (ec) return;
        spdlog::info("signal {}: stopping", signal);
        begin_stop();
      });
    }
    started_ = true;
    threads_.reserve(static_cast<std::size_t>(config.threads));
    for (int i = 0; i < config.threads; ++i) {
      threads_.emplace_back([this, busy_poll = config.busy_poll] {
        try {
          run_context(*ioc_, busy_poll);
        } catch (const std::exception& e) {
          spdlog::critical("server thread ended by an exception: {}", e.what());
        }
      });
    }
    // The program's own startup line (main.cpp) says where and with what; this one is for
    // whoever embeds the server.
    spdlog::debug("{} listening on {}:{} (WebSocket /ws, subprotocol {}), {} thread(s){}",
                  server_name(), config.bind_address, listener_->port(), kSubprotocol,
                  config.threads,
                  config.busy_poll.count() > 0
                      ? fmt::format(" polling {} us before they sleep", config.busy_poll.count())
                      : std::string());
  }

  std::uint16_t port() const {
    std::lock_guard lock(mutex_);
    return listener_ ? listener_->port() : 0;
  }

  void wait() {
    {
      std::unique_lock lock(mutex_);
      if (!started_) return;
      stop_begun_cv_.wait(lock, [&] { return stop_begun_; });
    }
    finish_stop();
  }

  void stop() {
    begin_stop();
    if (on_server_thread()) return;  // wait() completes it
    finish_stop();
  }

 private:
  /// Stops accepting and asks every session to close; any thread, idempotent.
  void begin_stop() {
    bool started = false;
    {
      std::lock_guard lock(mutex_);
      if (stop_begun_) return;
      stop_begun_ = true;
      stop_deadline_ = std::chrono::steady_clock::now() + state_->config().shutdown_timeout;
      started = started_;
    }
    stop_begun_cv_.notify_all();
    state_->set_stopping();
    if (!started) return;
    listener_->stop();
    if (signals_) {
      asio::post(*ioc_, [this] {
        boost::system::error_code ignored;
        signals_->cancel(ignored);
      });
    }
    for (const auto& session : state_->websocket_sessions()) {
      session->close(boost::beast::websocket::close_code::going_away, "server shutting down");
    }
    for (const auto& session : state_->http_sessions()) session->shutdown();
  }

  /// Waits for the sessions to end (until the deadline), then ends the threads; not on a server
  /// thread; idempotent.
  void finish_stop() {
    std::lock_guard finish_lock(finish_mutex_);
    if (finished_) return;
    if (started_) {
      while (state_->live_sessions() > 0 && std::chrono::steady_clock::now() < stop_deadline_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      if (state_->live_sessions() > 0) {
        spdlog::warn("stop: {} session(s) did not close in time; abandoning them",
                     state_->live_sessions());
      }
      ioc_->stop();
      for (std::thread& thread : threads_) thread.join();
      threads_.clear();
      // A shared context outlives the server, and the Service may be gone when it destroys the
      // handlers that hold the abandoned sessions: tell the Service of them now.
      if (!own_) {
        for (const auto& session : state_->websocket_sessions()) session->abandon();
      }
    }
    // No Peer call may post into the io_context from now on; then destroy what it still holds
    // (abandoned sessions tell the Service of their disconnect as they go).
    state_->retire();
    signals_.reset();
    listener_.reset();
    own_.reset();
    finished_ = true;
    if (started_) spdlog::info("server stopped");
  }

  bool on_server_thread() const {
    const auto self = std::this_thread::get_id();
    return std::any_of(threads_.begin(), threads_.end(),
                       [&](const std::thread& t) { return t.get_id() == self; });
  }

  std::shared_ptr<ServerState> state_;
  std::optional<asio::io_context> own_;  ///< the context, unless a shared one was given
  asio::io_context* ioc_ = nullptr;      ///< the one the connections run on
  std::shared_ptr<Listener> listener_;
  std::optional<asio::signal_set> signals_;
  std::vector<std::thread> threads_;

  mutable std::mutex mutex_;  ///< started_, stop_begun_, stop_deadline_, listener_ (pointer)
  std::condition_variable stop_begun_cv_;
  bool started_ = false;
  bool stop_begun_ = false;
  std::chrono::steady_clock::time_point stop_deadline_;
  std::mutex finish_mutex_;
  bool finished_ = false;
};

Server::Server(ServerConfig config, Service& service, Metrics& metrics) {
  validate(config);
  impl_ = std::make_unique<Impl>(std::move(config), service, metrics, nullptr);
}

Server::Server(ServerConfig config, Service& service, Metrics& metrics,
               boost::asio::io_context& shared) {
  validate(config);
  impl_ = std::make_unique<Impl>(std::move(config), service, metrics, &shared);
}

Server::~Server() = default;

void Server::start() { impl_->start(); }
std::uint16_t Server::port() const { return impl_->port(); }
void Server::wait() { impl_->wait(); }
void Server::run() {
  start();
  wait();
}
void Server::stop() { impl_->stop(); }

}  // namespace stance::net
