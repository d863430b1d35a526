#pragma once
/// One plain HTTP connection (internal to server/net): serves /healthz, /metrics and the static
/// viewer files, keep-alive, one request at a time; a WebSocket upgrade request is checked
/// (handshake.hpp, then the connection limit) and either refused with a status and a reason or
/// handed to a WebsocketSession.

#include <cstdint>
#include <memory>
#include <optional>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "net/server_state.hpp"

namespace stance::net {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerState> state);
  ~HttpSession();
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;

  /// Starts reading requests.
  void run();
  /// Any thread: close the connection now (stop()).
  void shutdown();

 private:
  using Request = boost::beast::http::request<boost::beast::http::string_body>;

  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_upgrade(Request request);
  void on_request(const Request& request);
  /// Writes `response` (keeping it alive until written), then reads the next request unless the
  /// response says close.
  template <typename Response>
  void send(Response&& response);
  void on_write(bool close, boost::beast::error_code ec, std::size_t bytes);
  void do_close();

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<ServerState> state_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  std::shared_ptr<void> response_;  ///< the response being written
  std::uint64_t registry_key_ = 0;
};

}  // namespace stance::net
