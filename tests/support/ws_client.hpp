#pragma once
/// Synchronous WebSocket and HTTP clients for integration tests (Beast). Every call takes a
/// timeout and returns instead of hanging; nothing is read unless the test asks (receive...), so
/// a test can play a client that stops reading. One WsClient is one connection: connect() once.
///
///   stance::test::WsClient client;
///   auto hs = client.connect("ws://127.0.0.1:" + std::to_string(port) + "/ws");
///   ASSERT_TRUE(hs.accepted) << hs.status << " " << hs.body;
///   auto hello = client.receive_until_method("server.hello");
///   auto response = client.call("scene.get", {{"scene", "default"}});   // waits for its id
///
/// Implementation: asynchronous Beast operations on the client's own io_context, driven with
/// run_one_until(deadline); a receive that times out leaves its read pending, so the next
/// receive continues it and the stream stays consistent.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace stance::test {

using Json = nlohmann::json;
using Milliseconds = std::chrono::milliseconds;
/// Extra request headers, (name, value), sent in order.
using Headers = std::vector<std::pair<std::string, std::string>>;

inline constexpr Milliseconds kDefaultTimeout{5000};

/// An HTTP response, or why there is none.
struct HttpResponse {
  int status = 0;  ///< 0 when no response arrived (see error)
  std::string body;
  std::map<std::string, std::string> headers;  ///< names lower-cased
  std::string error;                           ///< what failed when status is 0

  /// The value of header `name` (any case), empty when absent.
  std::string header(std::string_view name) const {
    std::string key(name);
    for (char& c : key) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    const auto it = headers.find(key);
    return it == headers.end() ? std::string() : it->second;
  }
};

namespace detail {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;

/// Runs `ioc` until `done()` or the deadline; returns done().
template <typename Done>
bool run_until(asio::io_context& ioc, Done&& done, std::chrono::steady_clock::time_point deadline) {
  while (!done()) {
    if (ioc.stopped()) ioc.restart();
    if (ioc.run_one_until(deadline) == 0) return done();  // timed out, or nothing left to run
  }
  return true;
}

inline std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return out;
}

}  // namespace detail

/// Sends one request (`target` exactly as given, not normalised: "/../x" goes out as is) to
/// host:port over a fresh connection and reads the response.
inline HttpResponse http_request(std::uint16_t port, std::string_view method,
                                 std::string_view target, const Headers& headers = {},
                                 Milliseconds timeout = kDefaultTimeout,
                                 std::string_view host = "127.0.0.1") {
  namespace beast = detail::beast;
  namespace http = detail::http;
  namespace asio = detail::asio;
  HttpResponse out;
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  beast::flat_buffer buffer;
  http::request<http::empty_body> request;
  request.method(http::string_to_verb(beast::string_view(method.data(), method.size())));
  request.target(beast::string_view(target.data(), target.size()));
  request.version(11);
  request.set(http::field::host, std::string(host) + ":" + std::to_string(port));
  request.set(http::field::connection, "close");
  for (const auto& [name, value] : headers) request.set(name, value);
  http::response_parser<http::string_body> parser;
  parser.body_limit(std::uint64_t{256} << 20);
  if (request.method() == http::verb::head) parser.skip(true);

  beast::error_code result;
  bool done = false;
  stream.expires_after(timeout);
  const asio::ip::tcp::endpoint endpoint(asio::ip::make_address(host), port);
  stream.async_connect(endpoint, [&](beast::error_code ec) {
    if (ec) {
      result = ec;
      done = true;
      return;
    }
    http::async_write(stream, request, [&](beast::error_code write_ec, std::size_t) {
      if (write_ec) {
        result = write_ec;
        done = true;
        return;
      }
      http::async_read(stream, buffer, parser, [&](beast::error_code read_ec, std::size_t) {
        result = read_ec;
        done = true;
      });
    });
  });
  ioc.run();
  if (!done || result) {
    out.error = done ? result.message() : "no response";
    return out;
  }
  const auto& response = parser.get();
  out.status = static_cast<int>(response.result_int());
  out.body = response.body();
  for (const auto& field : response) {
    out.headers[detail::lower(std::string_view(
        field.name_string().data(), field.name_string().size()))] = std::string(field.value());
  }
  return out;
}

/// GET `target` on 127.0.0.1:port.
inline HttpResponse http_get(std::uint16_t port, std::string_view target,
                             const Headers& headers = {}, Milliseconds timeout = kDefaultTimeout) {
  return http_request(port, "GET", target, headers, timeout);
}

class WsClient {
 public:
  /// One received message.
  struct Message {
    std::string text;
    bool binary = false;
    /// The text parsed as JSON; a discarded value (is_discarded()) when it is not JSON.
    Json json() const { return Json::parse(text, nullptr, false); }
  };

  /// The outcome of connect(): accepted, or the HTTP status and body of the refusal (or, with
  /// status 0, the transport error).
  struct Handshake {
    bool accepted = false;
    int status = 0;           ///< 101 when accepted
    std::string subprotocol;  ///< the server's Sec-WebSocket-Protocol
    std::string body;         ///< the refusal's body
    std::string error;        ///< what failed, when not accepted
  };

  explicit WsClient(Milliseconds default_timeout = kDefaultTimeout)
      : timeout_(default_timeout), ws_(ioc_) {}
  ~WsClient() { disconnect(); }
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  /// Connects to `url` (ws://host:port/target, host an IP literal) asking for `subprotocol`
  /// (none when empty) with the extra `headers` (e.g. {"Authorization", "Bearer x"},
  /// {"Origin", "http://localhost"}).
  Handshake connect(std::string_view url, std::string_view subprotocol = "stance.v1",
                    const Headers& headers = {}) {
    namespace beast = detail::beast;
    namespace http = detail::http;
    namespace asio = detail::asio;
    namespace websocket = beast::websocket;
    Handshake out;
    // Split ws://host:port/target.
    constexpr std::string_view kScheme = "ws://";
    if (url.substr(0, kScheme.size()) != kScheme) {
      out.error = "url must start with ws://";
      return out;
    }
    std::string_view rest = url.substr(kScheme.size());
    const std::size_t slash = rest.find('/');
    const std::string_view authority = rest.substr(0, slash);
    const std::string target(slash == std::string_view::npos ? "/" : rest.substr(slash));
    const std::size_t colon = authority.rfind(':');
    if (colon == std::string_view::npos) {
      out.error = "url must name a port";
      return out;
    }
    const std::string host(authority.substr(0, colon));
    const auto port =
        static_cast<std::uint16_t>(std::stoi(std::string(authority.substr(colon + 1))));

    const auto deadline = std::chrono::steady_clock::now() + timeout_;
    beast::error_code result;
    bool done = false;
    auto& tcp = beast::get_lowest_layer(ws_);
    tcp.expires_after(timeout_);
    tcp.async_connect(asio::ip::tcp::endpoint(asio::ip::make_address(host), port),
                      [&](beast::error_code ec) {
                        result = ec;
                        done = true;
                      });
    if (!detail::run_until(
            ioc_, [&] { return done; }, deadline)) {
      abandon();  // completes the pending connect while `done` and `result` still exist
      out.error = "connect timed out";
      return out;
    }
    if (result) {
      out.error = result.message();
      return out;
    }

    ws_.set_option(websocket::stream_base::decorator(
        [subprotocol = std::string(subprotocol), headers](websocket::request_type& request) {
          if (!subprotocol.empty()) request.set(http::field::sec_websocket_protocol, subprotocol);
          for (const auto& [name, value] : headers) request.set(name, value);
        }));
    done = false;
    ws_.async_handshake(response_, authority_string(host, port), target, [&](beast::error_code ec) {
      result = ec;
      done = true;
    });
    if (!detail::run_until(
            ioc_, [&] { return done; }, deadline)) {
      abandon();
      out.error = "handshake timed out";
      return out;
    }
    tcp.expires_never();
    out.status = static_cast<int>(response_.result_int());
    out.body = response_.body();
    out.subprotocol = std::string(response_[http::field::sec_websocket_protocol]);
    if (result) {
      out.error = result.message();
      return out;
    }
    ws_.read_message_max(std::uint64_t{256} << 20);
    ws_.write_buffer_bytes(64 * 1024);  // masked (client) writes go out in chunks of this size
    ws_.auto_fragment(false);
    open_ = true;
    out.accepted = true;
    return out;
  }

  /// Sends a text message (any bytes: invalid UTF-8 goes out as is); false on failure or
  /// timeout (then the connection is unusable).
  bool send_text(std::string_view text, Milliseconds timeout = Milliseconds(-1)) {
    return write(text, false, timeout);
  }
  /// Sends a binary message.
  bool send_binary(std::string_view data, Milliseconds timeout = Milliseconds(-1)) {
    return write(data, true, timeout);
  }
  /// Sends `message` serialised.
  bool send_json(const Json& message) { return send_text(message.dump()); }
  /// Sends a request {"jsonrpc":"2.0","id":id,"method":method,"params":params}.
  bool send_request(const Json& id, std::string_view method, const Json& params = Json::object()) {
    return send_json({{"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", params}});
  }

  /// The next message, waiting up to `timeout` (the default timeout when negative); empty on
  /// timeout or once the connection has closed (see is_open(), close_code()).
  std::optional<Message> receive(Milliseconds timeout = Milliseconds(-1)) {
    if (inbox_.empty() && open_) {
      start_read();
      detail::run_until(
          ioc_, [&] { return !inbox_.empty() || !open_; }, deadline(timeout));
    }
    if (inbox_.empty()) return std::nullopt;
    Message message = std::move(inbox_.front());
    inbox_.pop_front();
    return message;
  }

  /// The next message parsed as JSON; empty on timeout, close, or a message that is not JSON.
  std::optional<Json> receive_json(Milliseconds timeout = Milliseconds(-1)) {
    std::optional<Message> message = receive(timeout);
    if (!message) return std::nullopt;
    Json json = message->json();
    if (json.is_discarded()) return std::nullopt;
    return json;
  }

  /// Reads until the response whose id equals `id`; other messages go to `others` (if given).
  std::optional<Json> receive_until_id(const Json& id, Milliseconds timeout = Milliseconds(-1),
                                       std::vector<Json>* others = nullptr) {
    return receive_until([&](const Json& m) { return m.contains("id") && m["id"] == id; }, timeout,
                         others);
  }

  /// Reads until a notification of `method`; other messages go to `others` (if given).
  std::optional<Json> receive_until_method(std::string_view method,
                                           Milliseconds timeout = Milliseconds(-1),
                                           std::vector<Json>* others = nullptr) {
    return receive_until(
        [&](const Json& m) {
          return !m.contains("id") && m.contains("method") && m["method"] == method;
        },
        timeout, others);
  }

  /// Sends a request with a fresh numeric id and returns its response (result or error member
  /// inside); notifications read meanwhile go to `others`.
  std::optional<Json> call(std::string_view method, const Json& params = Json::object(),
                           Milliseconds timeout = Milliseconds(-1),
                           std::vector<Json>* others = nullptr) {
    const std::int64_t id = next_id_++;
    if (!send_request(id, method, params)) return std::nullopt;
    return receive_until_id(id, timeout, others);
  }

  /// Starts the closing handshake with `code` and waits for the server's close; true when done.
  bool close(std::uint16_t code = 1000, std::string_view reason = {},
             Milliseconds timeout = Milliseconds(-1)) {
    namespace beast = detail::beast;
    if (!open_) return true;
    bool done = false;
    beast::websocket::close_reason close_reason(code);  // any code, not only close_code's
    close_reason.reason.assign(reason.data(), std::min<std::size_t>(reason.size(), 123));
    ws_.async_close(close_reason, [&](beast::error_code ec) {
      done = true;
      end(ec ? ec : beast::websocket::error::closed);
    });
    if (detail::run_until(
            ioc_, [&] { return done; }, deadline(timeout)))
      return true;
    abandon();
    return false;
  }

  /// Reads (collecting the messages into `seen`, if given) until the server closes the
  /// connection; true when it closed within `timeout`.
  bool wait_closed(Milliseconds timeout = Milliseconds(-1), std::vector<Message>* seen = nullptr) {
    const auto until = deadline(timeout);
    while (true) {
      const auto left =
          std::chrono::duration_cast<Milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0 && open_) return false;
      std::optional<Message> message = receive(std::max(left, Milliseconds(0)));
      if (message) {
        if (seen) seen->push_back(std::move(*message));
        continue;
      }
      if (!open_) return true;
    }
  }

  /// Drops the TCP connection without a closing handshake.
  void disconnect() {
    boost::beast::get_lowest_layer(ws_).close();
    open_ = false;
  }

  /// True from an accepted connect() until the connection ends.
  bool is_open() const { return open_; }
  /// The code of the close frame the server sent (1000 normal, 1001 going away, 1007 bad
  /// payload, 1008 policy, 1009 too big, ...); empty when the connection ended without one.
  std::optional<int> close_code() const { return close_code_; }
  /// The reason of that close frame.
  const std::string& close_reason() const { return close_reason_; }
  /// Why the connection ended (websocket::error::closed after a close frame).
  boost::beast::error_code end_error() const { return end_error_; }
  /// Why the last send failed, if it did.
  boost::beast::error_code write_error() const { return write_error_; }

 private:
  static std::string authority_string(const std::string& host, std::uint16_t port) {
    return host + ":" + std::to_string(port);
  }

  std::chrono::steady_clock::time_point deadline(Milliseconds timeout) const {
    return std::chrono::steady_clock::now() + (timeout.count() < 0 ? timeout_ : timeout);
  }

  template <typename Match>
  std::optional<Json> receive_until(Match&& match, Milliseconds timeout,
                                    std::vector<Json>* others) {
    const auto until = deadline(timeout);
    while (true) {
      const auto left =
          std::chrono::duration_cast<Milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      std::optional<Message> message = receive(left);
      if (!message) return std::nullopt;
      Json json = message->json();
      if (!json.is_discarded() && match(json)) return json;
      if (others) others->push_back(std::move(json));
    }
  }

  /// Drops the connection and lets every pending operation complete (aborted) now, while the
  /// variables their handlers refer to still exist.
  void abandon() {
    disconnect();
    ioc_.restart();
    ioc_.run_for(std::chrono::seconds(1));
  }

  void start_read() {
    namespace beast = detail::beast;
    if (reading_ || !open_) return;
    reading_ = true;
    ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t) {
      reading_ = false;
      if (ec) return end(ec);
      inbox_.push_back({beast::buffers_to_string(buffer_.data()), !ws_.got_text()});
      buffer_.consume(buffer_.size());
    });
  }

  void end(boost::beast::error_code ec) {
    if (!open_) return;
    open_ = false;
    end_error_ = ec;
    // A close frame may have arrived even when the read then failed (the server dropped the
    // connection before our echo of its close frame got through).
    if (ec == boost::beast::websocket::error::closed ||
        ws_.reason().code != boost::beast::websocket::close_code::none) {
      close_code_ = ws_.reason().code;
      close_reason_ = std::string(ws_.reason().reason.c_str());
    }
  }

  bool write(std::string_view data, bool binary, Milliseconds timeout) {
    namespace beast = detail::beast;
    if (!open_ || writing_) return false;
    write_buffer_.assign(data);
    ws_.binary(binary);
    writing_ = true;
    beast::error_code result;
    ws_.async_write(detail::asio::buffer(write_buffer_), [&](beast::error_code ec, std::size_t) {
      writing_ = false;
      result = ec;
    });
    if (!detail::run_until(
            ioc_, [&] { return !writing_; }, deadline(timeout))) {
      abandon();  // a write that timed out leaves the stream unusable
      write_error_ = boost::asio::error::timed_out;
      return false;
    }
    write_error_ = result;
    return !result;
  }

  Milliseconds timeout_;
  boost::asio::io_context ioc_;
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::beast::websocket::response_type response_;
  boost::beast::flat_buffer buffer_;
  std::string write_buffer_;
  std::deque<Message> inbox_;
  std::int64_t next_id_ = 1;
  bool open_ = false;
  bool reading_ = false;
  bool writing_ = false;
  std::optional<int> close_code_;
  std::string close_reason_;
  boost::beast::error_code end_error_;
  boost::beast::error_code write_error_;
};

}  // namespace stance::test
