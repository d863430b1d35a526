#pragma once
/// Accepts TCP connections and starts an HttpSession on each, on its own strand (internal to
/// server/net).

#include <cstdint>
#include <memory>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/error.hpp>

#include "net/server_state.hpp"

namespace stance::net {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  /// Opens, binds and listens on `endpoint`; throws std::runtime_error "cannot listen on
  /// <address>:<port>: <reason>" (e.g. the port is taken).
  Listener(boost::asio::io_context& ioc, const boost::asio::ip::tcp::endpoint& endpoint,
           std::shared_ptr<ServerState> state);

  /// The port actually bound (the chosen one when 0 was asked for).
  std::uint16_t port() const { return port_; }
  /// Starts accepting.
  void run();
  /// Any thread: stops accepting and closes the listening socket.
  void stop();

 private:
  void do_accept();
  void on_accept(boost::beast::error_code ec, boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& ioc_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer retry_timer_;  ///< backs off after an accept error (e.g. EMFILE)
  std::shared_ptr<ServerState> state_;
  std::uint16_t port_ = 0;
  bool stopped_ = false;  ///< on the acceptor's strand
};

}  // namespace stance::net
