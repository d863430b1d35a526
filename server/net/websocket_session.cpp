#include "net/websocket_session.hpp"

#include <chrono>
#include <utility>
#include <variant>

#include <spdlog/spdlog.h>
#include <boost/asio/post.hpp>

#include "net/envelope.hpp"
#include "net/rpc.hpp"

namespace stance::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;

namespace {

/// The Peer the Service holds: forwards to the session while it exists, through the server's
/// alive guard (so that a call racing with the server's destruction does nothing).
class SessionPeer final : public Peer {
 public:
  SessionPeer(std::uint64_t id, std::weak_ptr<WebsocketSession> session,
              std::shared_ptr<ServerState> state)
      : id_(id), session_(std::move(session)), state_(std::move(state)) {}

  std::uint64_t id() const override { return id_; }

  void send(std::string text) override {
    state_->while_alive([&] {
      if (auto session = session_.lock()) session->enqueue(std::move(text));
    });
  }

  void send_frame(std::uint64_t subscription, std::shared_ptr<const std::string> text) override {
    state_->while_alive([&] {
      if (auto session = session_.lock()) session->enqueue_frame(subscription, std::move(text));
    });
  }

  bool is_open() const override {
    bool open = false;
    state_->while_alive([&] {
      if (auto session = session_.lock()) open = session->is_open();
    });
    return open;
  }

 private:
  const std::uint64_t id_;
  const std::weak_ptr<WebsocketSession> session_;
  const std::shared_ptr<ServerState> state_;
};

/// Read buffer capacity kept between messages, bytes.
constexpr std::size_t kKeptReadBufferBytes = 64 * 1024;
/// At most this much of a message is read at a time, bytes: a message never holds more than the
/// limit plus this in memory before it is refused.
constexpr std::size_t kReadChunkBytes = 64 * 1024;

SendQueueLimits queue_limits(const ServerConfig& config) {
  SendQueueLimits limits;
  limits.max_messages = config.max_queued_messages;
  limits.max_bytes = config.max_queued_bytes;
  return limits;
}

/// Logs how the read side ended; the ordinary ends (the client closed, the server cancelled) at
/// debug level, the limits' ends at info.
void log_end(std::uint64_t id, beast::error_code ec, const websocket::close_reason& reason) {
  if (ec == websocket::error::closed) {
    spdlog::debug("connection {}: closed by the client (code {})", id, reason.code);
  } else if (ec == asio::error::operation_aborted || ec == asio::error::eof ||
             ec == asio::error::connection_reset || ec == asio::error::broken_pipe) {
    spdlog::debug("connection {}: ended ({})", id, ec.message());
  } else if (ec == websocket::error::message_too_big) {
    spdlog::info("connection {}: message larger than the limit, closed with 1009", id);
  } else if (ec == websocket::error::bad_frame_payload) {
    spdlog::info("connection {}: invalid UTF-8 in a text message, closed with 1007", id);
  } else if (ec == beast::error::timeout) {
    spdlog::info("connection {}: idle timeout, closed", id);
  } else {
    spdlog::info("connection {}: read failed: {}", id, ec.message());
  }
}

}  // namespace

WebsocketSession::WebsocketSession(asio::ip::tcp::socket&& socket,
                                   std::shared_ptr<ServerState> state)
    : ws_(std::move(socket)),
      state_(std::move(state)),
      id_(ServerState::next_peer_id()),
      bucket_(state_->config().rate_limit_per_second, state_->config().rate_limit_burst),
      queue_(queue_limits(state_->config())) {}

WebsocketSession::~WebsocketSession() {
  // Only a forced shutdown (handlers destroyed with the io_context) ends a connected session
  // without finish(); the Service still hears of it, exactly once.
  if (accepted_ && !finished_) {
    try {
      state_->service().on_disconnect(peer_);
    } catch (const std::exception& e) {
      spdlog::error("connection {}: Service::on_disconnect threw: {}", id_, e.what());
    }
  }
  state_->metrics().send_queue_bytes.fetch_sub(static_cast<std::int64_t>(gauge_bytes_),
                                               std::memory_order_relaxed);
  state_->remove_websocket(id_);
  state_->release_connection();
}

void WebsocketSession::run(http::request<http::string_body> request) {
  peer_ = std::make_shared<SessionPeer>(id_, weak_from_this(), state_);
  state_->add(id_, weak_from_this());

  const ServerConfig& config = state_->config();
  websocket::stream_base::timeout timeouts;
  timeouts.handshake_timeout = config.handshake_timeout;
  timeouts.idle_timeout = config.idle_timeout;
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& response) {
    response.set(http::field::server, server_name());
    response.set(http::field::sec_websocket_protocol, kSubprotocol);
  }));
  // The message size limit is enforced by on_read rather than by Beast: Beast 1.74 fails an
  // oversized message by sending 1009 and closing after a single read of the rest, so the client,
  // still sending, gets a reset and usually never sees the 1009. on_read closes through
  // async_close instead, which reads and discards the rest and waits for the client's close.
  ws_.read_message_max(0);
  ws_.auto_fragment(false);
  ws_.async_accept(request,
                   beast::bind_front_handler(&WebsocketSession::on_accept, shared_from_this()));
}

void WebsocketSession::on_accept(beast::error_code ec) {
  if (ec) {
    spdlog::debug("connection {}: WebSocket handshake failed: {}", id_, ec.message());
    return;
  }
  if (state_->stopping()) {  // stop() began while the handshake was in flight
    ws_.async_close({websocket::close_code::going_away, "server shutting down"},
                    beast::bind_front_handler(&WebsocketSession::on_close, shared_from_this()));
    return;
  }
  accepted_ = true;
  open_.store(true, std::memory_order_release);
  state_->metrics().connections_total.fetch_add(1, std::memory_order_relaxed);
  spdlog::debug("connection {}: open", id_);

  // The Service first, then the hello (at the front of the queue, so it is the first message
  // even if on_connect already sent something: the writer runs after this handler returns).
  Service& service = state_->service();
  try {
    service.on_connect(peer_);
  } catch (const std::exception& e) {
    spdlog::error("connection {}: Service::on_connect threw: {}", id_, e.what());
  }
  Json hello = state_->hello_base();
  hello["connection"] = id_;
  try {
    const Json extra = service.hello();
    if (extra.is_object()) hello.update(extra, /*merge_objects=*/true);
  } catch (const std::exception& e) {
    spdlog::error("connection {}: Service::hello threw: {}", id_, e.what());
  }
  bool kick = false;
  {
    std::lock_guard lock(mutex_);
    queue_.push_urgent(
        std::make_shared<const std::string>(rpc::notification_text("server.hello", hello)));
    sync_queue_gauge_locked();
    if (!writer_active_) kick = writer_active_ = true;
  }
  if (kick) kick_writer();
  do_read();
}

void WebsocketSession::do_read() {
  ws_.async_read_some(buffer_, kReadChunkBytes,
                      beast::bind_front_handler(&WebsocketSession::on_read, shared_from_this()));
}

void WebsocketSession::on_read(beast::error_code ec, std::size_t /*bytes*/) {
  if (ec) return finish(ec);
  if (buffer_.size() > state_->config().max_message_bytes) {
    // Refused with 1009; what is queued for the client is dropped, and no more is read here
    // (async_close reads and discards the rest of the message).
    too_big_ = true;
    buffer_.consume(buffer_.size());
    buffer_.shrink_to_fit();
    bool kick = false;
    {
      std::lock_guard lock(mutex_);
      kick = request_close_locked(
          websocket::close_code::too_big,
          fmt::format("message larger than {} bytes", state_->config().max_message_bytes),
          /*flush=*/false);
    }
    if (kick) do_write();
    return;
  }
  if (!ws_.is_message_done()) return do_read();
  state_->metrics().messages_received_total.fetch_add(1, std::memory_order_relaxed);
  const auto data = buffer_.cdata();
  on_message(std::string_view(static_cast<const char*>(data.data()), data.size()));
  buffer_.consume(buffer_.size());
  // One large message should not pin its buffer for the connection's life.
  if (buffer_.capacity() > kKeptReadBufferBytes) buffer_.shrink_to_fit();
  do_read();
}

void WebsocketSession::on_message(std::string_view text) {
  const auto received = std::chrono::steady_clock::now();
  const ServerConfig& config = state_->config();
  const auto now = TokenBucket::Clock::now();
  const bool allowed = bucket_.try_take(now);

  // Binary frames carry no JSON-RPC; the connection stays.
  if (!ws_.got_text()) {
    if (!allowed) {
      reply_error(nullptr, rpc::code::kRateLimited, "rate limit exceeded",
                  {{"retry_after_ms", bucket_.retry_after_ms(now)}});
      return;
    }
    reply_error(nullptr, rpc::code::kInvalidRequest,
                "binary messages are not supported: send JSON-RPC requests as text");
    return;
  }

  std::variant<Request, EnvelopeError> parsed = parse_envelope(text);

  // Over the rate limit: answered without reaching the Service; notifications just dropped.
  if (!allowed) {
    Json id;
    if (const auto* request = std::get_if<Request>(&parsed)) {
      if (request->notification) {
        spdlog::debug("connection {}: notification dropped (rate limit)", id_);
        return;
      }
      id = request->id;
    } else {
      id = std::get<EnvelopeError>(parsed).id;
    }
    reply_error(id, rpc::code::kRateLimited,
                fmt::format("rate limit exceeded: at most {} requests per second, bursts of {}",
                            config.rate_limit_per_second, config.rate_limit_burst),
                {{"retry_after_ms", bucket_.retry_after_ms(now)}});
    return;
  }

  // A bad envelope is answered here, even when it has no id (it cannot be told a notification).
  if (auto* error = std::get_if<EnvelopeError>(&parsed)) {
    reply_error(error->id, error->error.code, std::move(error->error.message));
    return;
  }

  // A request: the Service's. A handler that throws anyway still gets its request answered.
  Request& request = std::get<Request>(parsed);
  request.received = received;
  const Json id = request.id;
  const bool notification = request.notification;
  try {
    state_->service().on_request(peer_, std::move(request));
  } catch (const rpc::Error& e) {
    if (!notification) reply_error(id, e.code, e.message, e.data);
  } catch (const std::exception& e) {
    spdlog::error("connection {}: Service::on_request threw: {}", id_, e.what());
    if (!notification) reply_error(id, rpc::code::kInternalError, "internal error");
  }
}

void WebsocketSession::reply_error(const Json& id, int code, std::string message, Json data) {
  state_->metrics().count_error(code);
  enqueue(rpc::error_text(id, rpc::Error{code, std::move(message), std::move(data)}));
}

void WebsocketSession::enqueue(std::string text) {
  auto shared = std::make_shared<const std::string>(std::move(text));
  bool kick = false;
  {
    std::lock_guard lock(mutex_);
    if (!open_.load(std::memory_order_relaxed)) return;
    switch (queue_.push_message(std::move(shared))) {
      case SendQueue::Push::kQueued:
        break;
      case SendQueue::Push::kHighWater: {
        spdlog::warn("connection {}: slow consumer, {} messages ({} bytes) waiting", id_,
                     queue_.message_count(), queue_.bytes());
        const ServerConfig& config = state_->config();
        queue_.push_urgent(std::make_shared<const std::string>(rpc::notification_text(
            "server.warning", {{"reason", "slow consumer"},
                               {"queued_messages", queue_.message_count()},
                               {"queued_bytes", queue_.bytes()},
                               {"max_queued_messages", config.max_queued_messages},
                               {"max_queued_bytes", config.max_queued_bytes}})));
        break;
      }
      case SendQueue::Push::kOverflow:
        spdlog::warn("connection {}: send queue overflow, closing with 1008", id_);
        kick = request_close_locked(websocket::close_code::policy_error,
                                    "send queue overflow (slow consumer)", /*flush=*/false);
        break;
    }
    sync_queue_gauge_locked();
    if (!writer_active_) kick = writer_active_ = true;
  }
  if (kick) kick_writer();
}

void WebsocketSession::enqueue_frame(std::uint64_t subscription, SharedText text) {
  if (!text) return;
  bool kick = false;
  {
    std::lock_guard lock(mutex_);
    if (!open_.load(std::memory_order_relaxed)) return;
    if (queue_.push_frame(subscription, std::move(text))) {
      state_->metrics().frames_dropped_total.fetch_add(1, std::memory_order_relaxed);
    }
    sync_queue_gauge_locked();
    if (!writer_active_) kick = writer_active_ = true;
  }
  if (kick) kick_writer();
}

void WebsocketSession::close(websocket::close_code code, std::string reason) {
  asio::post(ws_.get_executor(), [self = shared_from_this(), code, reason = std::move(reason)] {
    if (self->finished_) return;
    if (!self->accepted_) {  // still in the handshake: drop it
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().close(ignored);
      return;
    }
    bool kick = false;
    {
      std::lock_guard lock(self->mutex_);
      kick = self->request_close_locked(code, reason, /*flush=*/true);
    }
    if (kick) self->do_write();
  });
}

bool WebsocketSession::request_close_locked(websocket::close_code code, std::string reason,
                                            bool flush) {
  if (close_requested_) return false;
  close_requested_ = true;
  open_.store(false, std::memory_order_release);
  close_reason_ = websocket::close_reason(code, reason);
  if (!flush) queue_.clear_except_urgent();
  sync_queue_gauge_locked();
  if (writer_active_) return false;  // the writer closes once it has written what is left
  writer_active_ = true;
  return true;
}

void WebsocketSession::sync_queue_gauge_locked() {
  const std::size_t now = queue_.bytes();
  state_->metrics().send_queue_bytes.fetch_add(
      static_cast<std::int64_t>(now) - static_cast<std::int64_t>(gauge_bytes_),
      std::memory_order_relaxed);
  gauge_bytes_ = now;
}

void WebsocketSession::kick_writer() {
  // From the Service's threads this runs inside SessionPeer's alive guard; from the strand the
  // io_context is alive by definition.
  asio::post(ws_.get_executor(), [self = shared_from_this()] { self->do_write(); });
}

void WebsocketSession::do_write() {
  std::unique_lock lock(mutex_);
  std::optional<SendQueue::Item> item;
  if (!finished_) item = queue_.pop();
  if (!item) {
    if (close_requested_ && !close_started_ && !finished_) {
      close_started_ = true;
      const websocket::close_reason reason = close_reason_;
      lock.unlock();
      ws_.async_close(reason,
                      beast::bind_front_handler(&WebsocketSession::on_close, shared_from_this()));
      return;
    }
    // Once closing, the writer stays "active" so that nothing starts it again.
    writer_active_ = close_requested_;
    return;
  }
  sync_queue_gauge_locked();
  lock.unlock();
  in_flight_ = std::move(*item);
  ws_.text(true);
  ws_.async_write(asio::buffer(*in_flight_.text),
                  beast::bind_front_handler(&WebsocketSession::on_write, shared_from_this()));
}

void WebsocketSession::on_write(beast::error_code ec, std::size_t /*bytes*/) {
  const bool frame = in_flight_.frame;
  in_flight_ = {};
  if (ec) {
    // The read side ends too and finishes the session; write nothing more.
    if (ec != asio::error::operation_aborted && ec != websocket::error::closed) {
      spdlog::debug("connection {}: write failed: {}", id_, ec.message());
    }
    std::lock_guard lock(mutex_);
    open_.store(false, std::memory_order_release);
    close_requested_ = true;
    queue_.clear();
    sync_queue_gauge_locked();
    return;
  }
  auto& metrics = state_->metrics();
  (frame ? metrics.frames_sent_total : metrics.messages_sent_total)
      .fetch_add(1, std::memory_order_relaxed);
  do_write();
}

void WebsocketSession::on_close(beast::error_code ec) {
  if (ec && ec != asio::error::operation_aborted && ec != websocket::error::closed) {
    spdlog::debug("connection {}: close failed: {}", id_, ec.message());
  }
  // Otherwise the pending read finishes the session; after an oversized message none is pending.
  if (too_big_) finish(websocket::error::message_too_big);
}

void WebsocketSession::abandon() {
  if (!accepted_ || finished_) return;
  finished_ = true;
  try {
    state_->service().on_disconnect(peer_);
  } catch (const std::exception& e) {
    spdlog::error("connection {}: Service::on_disconnect threw: {}", id_, e.what());
  }
}

void WebsocketSession::finish(beast::error_code ec) {
  if (finished_) return;
  finished_ = true;
  log_end(id_, ec, ws_.reason());
  {
    std::lock_guard lock(mutex_);
    open_.store(false, std::memory_order_release);
    close_requested_ = true;
    queue_.clear();
    sync_queue_gauge_locked();
  }
  try {
    state_->service().on_disconnect(peer_);
  } catch (const std::exception& e) {
    spdlog::error("connection {}: Service::on_disconnect threw: {}", id_, e.what());
  }
}

}  // namespace stance::net
