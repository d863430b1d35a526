#include "ws_connection.hpp"

#include <stdexcept>
#include <utility>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>

#include "frame_scan.hpp"

namespace stance::load {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

Endpoint parse_ws_url(std::string_view url) {
  constexpr std::string_view kScheme = "ws://";
  if (url.substr(0, kScheme.size()) != kScheme) {
    throw std::invalid_argument("url: must start with ws://");
  }
  const std::string_view rest = url.substr(kScheme.size());
  const std::size_t slash = rest.find('/');
  const std::string_view authority = rest.substr(0, slash);
  Endpoint e;
  e.target = slash == std::string_view::npos ? "/" : std::string(rest.substr(slash));
  const std::size_t colon = authority.rfind(':');
  if (colon == std::string_view::npos || colon + 1 == authority.size()) {
    throw std::invalid_argument("url: must name a port");
  }
  e.host = std::string(authority.substr(0, colon));
  if (e.host.size() > 2 && e.host.front() == '[' && e.host.back() == ']') {
    e.host = e.host.substr(1, e.host.size() - 2);
  }
  boost::system::error_code ec;
  asio::ip::make_address(e.host, ec);
  if (ec) throw std::invalid_argument("url: host must be an IP address, not '" + e.host + "'");
  const std::string port(authority.substr(colon + 1));
  std::size_t used = 0;
  unsigned long value = 0;
  try {
    value = std::stoul(port, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port.size() || value == 0 || value > 65535) {
    throw std::invalid_argument("url: bad port '" + port + "'");
  }
  e.port = static_cast<std::uint16_t>(value);
  return e;
}

WsConnection::WsConnection(Strand strand, Endpoint endpoint, Handlers handlers)
    : strand_(std::move(strand)),
      endpoint_(std::move(endpoint)),
      handlers_(std::move(handlers)),
      ws_(strand_) {}

void WsConnection::start(std::function<void(const std::string& error)> done) {
  started_ = std::move(done);
  asio::dispatch(strand_, [self = shared_from_this()] {
    boost::system::error_code ec;
    const tcp::endpoint to(asio::ip::make_address(self->endpoint_.host, ec), self->endpoint_.port);
    auto& stream = beast::get_lowest_layer(self->ws_);
    stream.expires_after(std::chrono::seconds(10));
    stream.async_connect(to, beast::bind_front_handler(&WsConnection::on_connect, self));
  });
}

void WsConnection::on_connect(beast::error_code ec) {
  if (ec) return fail("connect: " + ec.message());
  auto& stream = beast::get_lowest_layer(ws_);
  stream.socket().set_option(tcp::no_delay(true), ec);  // small messages go out at once
  ws_.set_option(
      websocket::stream_base::decorator([token = endpoint_.token](websocket::request_type& req) {
        req.set(http::field::sec_websocket_protocol, "stance.v1");
        req.set(http::field::user_agent, "stance-load");
        if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
      }));
  const std::string host = endpoint_.host + ":" + std::to_string(endpoint_.port);
  ws_.async_handshake(handshake_response_, host, endpoint_.target,
                      beast::bind_front_handler(&WsConnection::on_handshake, shared_from_this()));
}

void WsConnection::on_handshake(beast::error_code ec) {
  if (ec) {
    std::string why = "handshake: " + ec.message();
    if (handshake_response_.result_int() != 0 && handshake_response_.result_int() != 101) {
      why += " (HTTP " + std::to_string(handshake_response_.result_int()) + ": " +
             handshake_response_.body() + ")";
    }
    return fail(why);
  }
  beast::get_lowest_layer(ws_).expires_never();
  // The server pings when idle; Beast answers. No client-side idle limit: a run may be quiet.
  websocket::stream_base::timeout timeouts =
      websocket::stream_base::timeout::suggested(beast::role_type::client);
  timeouts.idle_timeout = websocket::stream_base::none();
  ws_.set_option(timeouts);
  ws_.read_message_max(std::uint64_t{64} << 20);
  open_ = true;
  if (started_) std::exchange(started_, nullptr)("");
  do_read();
  if (!outbox_.empty() && !writing_) do_write();
}

void WsConnection::do_read() {
  ws_.async_read(buffer_, beast::bind_front_handler(&WsConnection::on_read, shared_from_this()));
}

void WsConnection::on_read(beast::error_code ec, std::size_t /*bytes*/) {
  const Clock::time_point received = Clock::now();
  if (ec) {
    if (closing_ && (ec == websocket::error::closed || ec == asio::error::operation_aborted)) {
      ended_ = true;
      open_ = false;
      return;
    }
    std::string why = "read: " + ec.message();
    if (ec == websocket::error::closed) {
      why = "closed by the server: " + std::to_string(ws_.reason().code) + " " +
            std::string(ws_.reason().reason.c_str());
    }
    return fail(why);
  }
  const auto data = buffer_.cdata();
  const std::string_view text(static_cast<const char*>(data.data()), data.size());
  // No exception leaves the handler: one from the owner's callbacks (an unexpected response
  // shape) ends the connection with its message.
  try {
    dispatch(text, received);
  } catch (const std::exception& e) {
    return fail(std::string("handling a message: ") + e.what());
  }
  buffer_.consume(buffer_.size());
  if (!ended_) do_read();
}

void WsConnection::dispatch(std::string_view text, Clock::time_point received) {
  if (is_notification(text)) {
    if (handlers_.on_message) handlers_.on_message(text, received);
  } else {
    const Json message = Json::parse(text, nullptr, false);
    const auto id = message.is_object() ? message.find("id") : message.end();
    if (id != message.end() && id->is_number_unsigned() &&
        (message.contains("result") || message.contains("error"))) {
      const auto it = pending_.find(id->get<std::uint64_t>());
      if (it != pending_.end()) {
        auto callback = std::move(it->second);
        pending_.erase(it);
        callback(message);
      }
    } else if (handlers_.on_message) {
      handlers_.on_message(text, received);  // not a response of ours: the owner reports it
    }
  }
}

void WsConnection::send(std::string text) {
  if (ended_ || closing_) return;
  outbox_.push_back(std::move(text));
  if (open_ && !writing_) do_write();
}

void WsConnection::request(const std::string& method, const Json& params,
                           std::function<void(const Json& response)> on_response) {
  if (ended_ || closing_) {
    on_response(Json{{"error", {{"code", -32603}, {"message", "connection closed"}}}});
    return;
  }
  const std::uint64_t id = next_id_++;
  pending_[id] = std::move(on_response);
  send(Json{{"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", params}}.dump());
}

void WsConnection::do_write() {
  writing_ = true;
  ws_.text(true);
  ws_.async_write(asio::buffer(outbox_.front()),
                  beast::bind_front_handler(&WsConnection::on_write, shared_from_this()));
}

void WsConnection::on_write(beast::error_code ec, std::size_t /*bytes*/) {
  writing_ = false;
  if (ec) return fail("write: " + ec.message());
  outbox_.pop_front();
  if (!outbox_.empty()) {
    do_write();
  } else if (closing_ && open_) {
    open_ = false;
    ws_.async_close(websocket::close_code::normal,
                    [self = shared_from_this()](beast::error_code) { self->ended_ = true; });
  }
}

void WsConnection::close() {
  asio::dispatch(strand_, [self = shared_from_this()] {
    if (self->closing_ || self->ended_) return;
    self->closing_ = true;
    if (!self->open_) {  // not connected yet, or failed: just drop the socket
      self->ended_ = true;
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().close(ignored);
      return;
    }
    if (!self->writing_) {
      self->open_ = false;
      self->ws_.async_close(websocket::close_code::normal,
                            [self](beast::error_code) { self->ended_ = true; });
    }
  });
}

void WsConnection::fail(const std::string& why) {
  if (ended_) return;
  ended_ = true;
  const bool was_closing = closing_;
  open_ = false;
  beast::error_code ignored;
  beast::get_lowest_layer(ws_).socket().close(ignored);
  auto pending = std::move(pending_);
  pending_.clear();
  for (auto& [id, callback] : pending) {
    callback(Json{{"error", {{"code", -32603}, {"message", "connection closed: " + why}}}});
  }
  if (started_) {
    std::exchange(started_, nullptr)(why);
    return;
  }
  if (!was_closing && handlers_.on_closed) handlers_.on_closed(why);
}

}  // namespace stance::load
