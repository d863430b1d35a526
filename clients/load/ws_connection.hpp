#pragma once
/// One asynchronous WebSocket client connection to a Stance server (Beast), for the load tester:
/// connects, asks for the subprotocol stance.v1 (with the bearer token if any), then reads every
/// message, timestamps it on arrival and hands frames and notifications to its owner; requests
/// get their response through a callback. Everything it does runs on the strand it is given
/// (the load tester gives all connections of one scene the same strand), and its callbacks are
/// called there. Network errors are values: they end the connection and are reported once
/// through on_closed; no exception leaves a completion handler.
///
///   auto c = std::make_shared<WsConnection>(strand, endpoint, handlers);
///   c->start([](const std::string& error) { ... });          // "" when open
///   c->request("scene.get", {{"scene", "default"}}, [](const Json& response) { ... });
///   c->send(text);                                            // a notification, as is

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/io_context.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace stance::load {

using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using Strand = boost::asio::strand<boost::asio::io_context::executor_type>;

/// Where a client connects: ws://<host>:<port><target>.
struct Endpoint {
  std::string host;  ///< an IP literal
  std::uint16_t port = 0;
  std::string target = "/ws";
  std::string token;  ///< sent as Authorization: Bearer <token> when not empty
};

/// Splits "ws://127.0.0.1:8080/ws" into an Endpoint. Throws std::invalid_argument naming the
/// problem ("url: must start with ws://", "url: must name a port", "url: host must be an IP
/// address").
Endpoint parse_ws_url(std::string_view url);

class WsConnection : public std::enable_shared_from_this<WsConnection> {
 public:
  struct Handlers {
    /// A message that is not a response to one of this connection's requests, as text:
    /// notifications (frames, scene.changed, server.hello, server.warning: the owner scans what
    /// it needs, see frame_scan.hpp, without parsing every message) and anything unexpected.
    /// `received` is the time the whole message had been read.
    std::function<void(std::string_view text, Clock::time_point received)> on_message;
    /// The connection ended without close() having been called: why.
    std::function<void(const std::string& why)> on_closed;
  };

  WsConnection(Strand strand, Endpoint endpoint, Handlers handlers);

  /// Connects and shakes hands, then starts reading; calls `done` on the strand with "" once
  /// open, or with the reason it failed (e.g. "handshake: ... (HTTP 401: ...)"). Call once.
  void start(std::function<void(const std::string& error)> done);

  /// Queues `text` to be written as one text message (in order with everything else sent).
  void send(std::string text);

  /// Sends the request {"jsonrpc":"2.0","id":<next id>,"method","params"}; `on_response` gets
  /// the whole response object (with "result" or "error"); if the connection ends first it gets
  /// {"error": {"code": -32603, "message": "connection closed"}}.
  void request(const std::string& method, const Json& params,
               std::function<void(const Json& response)> on_response);

  /// Closes with 1000 after what is queued has been written; no on_closed follows.
  void close();

  bool is_open() const { return open_; }
  const Strand& strand() const { return strand_; }

 private:
  void on_connect(boost::beast::error_code ec);
  void on_handshake(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void dispatch(std::string_view text, Clock::time_point received);
  void do_write();
  void on_write(boost::beast::error_code ec, std::size_t bytes);
  void fail(const std::string& why);

  Strand strand_;
  Endpoint endpoint_;
  Handlers handlers_;
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::beast::websocket::response_type handshake_response_;
  boost::beast::flat_buffer buffer_;
  std::function<void(const std::string&)> started_;
  std::deque<std::string> outbox_;
  bool writing_ = false;
  bool open_ = false;
  bool closing_ = false;
  bool ended_ = false;
  std::uint64_t next_id_ = 1;
  std::map<std::uint64_t, std::function<void(const Json&)>> pending_;
};

}  // namespace stance::load
