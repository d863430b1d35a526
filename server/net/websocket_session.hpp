#pragma once
/// One WebSocket connection (internal to server/net): accepts the upgrade, reads messages,
/// checks their envelopes and rate, hands requests to the Service, and writes what the Service
/// queues through its Peer, one async_write at a time on the connection's strand.
/// The Peer the Service holds is a separate small handle with a weak reference to the session,
/// so a Service that keeps a Peer after the disconnect keeps no socket alive.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "net/send_queue.hpp"
#include "net/server_state.hpp"
#include "net/token_bucket.hpp"

namespace stance::net {

class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  /// Takes over a socket whose upgrade request passed the checks and which holds one of the
  /// server's connection slots (released when the session is destroyed).
  WebsocketSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerState> state);
  ~WebsocketSession();
  WebsocketSession(const WebsocketSession&) = delete;
  WebsocketSession& operator=(const WebsocketSession&) = delete;

  /// Completes the handshake for `request` (answering with subprotocol stance.v1), then calls
  /// Service::on_connect, sends `server.hello` and starts reading.
  void run(boost::beast::http::request<boost::beast::http::string_body> request);

  std::uint64_t id() const { return id_; }
  /// False before the handshake completed and once closing began.
  bool is_open() const { return open_.load(std::memory_order_acquire); }

  /// Any thread: queue a response or notification (see Peer::send).
  void enqueue(std::string text);
  /// Any thread: queue the newest frame of a subscription (see Peer::send_frame).
  void enqueue_frame(std::uint64_t subscription, SharedText text);
  /// Any thread: close with `code` and `reason` after writing what is queued (stop() uses 1001
  /// going away). A session still in its handshake is simply dropped.
  void close(boost::beast::websocket::close_code code, std::string reason);
  /// Once no thread runs the context (the server's stop, on a shared context): a session that
  /// did not close in time tells the Service of its end now instead of when the context destroys
  /// it, which may be after the Service is gone.
  void abandon();

 private:
  using Stream = boost::beast::websocket::stream<boost::beast::tcp_stream>;

  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_message(std::string_view text);
  void reply_error(const Json& id, int code, std::string message, Json data = nullptr);
  void do_write();
  void on_write(boost::beast::error_code ec, std::size_t bytes);
  void on_close(boost::beast::error_code ec);
  /// The read side ended: the connection is gone; tell the Service (once).
  void finish(boost::beast::error_code ec);

  /// With mutex_ held: stop accepting messages and close once the queue (all of it when `flush`,
  /// else only urgent messages) is written. Returns whether the caller must start the writer.
  bool request_close_locked(boost::beast::websocket::close_code code, std::string reason,
                            bool flush);
  /// With mutex_ held: bring Metrics::send_queue_bytes up to date with queue_.
  void sync_queue_gauge_locked();
  /// Posts do_write to the strand, through the state's alive guard.
  void kick_writer();

  Stream ws_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<ServerState> state_;
  const std::uint64_t id_;
  PeerPtr peer_;
  TokenBucket bucket_;

  // Shared between the strand and the Service's threads, under mutex_.
  std::mutex mutex_;
  SendQueue queue_;
  bool writer_active_ = false;    ///< a do_write is posted or a write is in flight
  bool close_requested_ = false;  ///< close once the queue is written
  boost::beast::websocket::close_reason close_reason_;
  std::size_t gauge_bytes_ = 0;  ///< this session's share of Metrics::send_queue_bytes
  std::atomic<bool> open_{false};

  // Strand only.
  SendQueue::Item in_flight_;   ///< the message being written
  bool accepted_ = false;       ///< the handshake completed
  bool close_started_ = false;  ///< async_close issued
  bool finished_ = false;       ///< finish() ran
  bool too_big_ = false;        ///< an oversized message is being refused: no more reads
};

}  // namespace stance::net
