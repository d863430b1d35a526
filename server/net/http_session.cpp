#include "net/http_session.hpp"

#include <string>
#include <utility>

#include <spdlog/spdlog.h>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>

#include "net/handshake.hpp"
#include "net/http_target.hpp"
#include "net/static_files.hpp"
#include "net/websocket_session.hpp"

namespace stance::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;

namespace {

constexpr std::uint32_t kHeaderLimit = 16 * 1024;  ///< bytes of request header
constexpr std::uint64_t kBodyLimit = 64 * 1024;    ///< bytes of request body (we serve GETs)

/// A short response with a text body.
http::response<http::string_body> text_response(const http::request<http::string_body>& request,
                                                http::status status, std::string body,
                                                std::string_view content_type) {
  http::response<http::string_body> response{status, request.version()};
  response.set(http::field::server, server_name());
  response.set(http::field::content_type,
               beast::string_view(content_type.data(), content_type.size()));
  response.set(http::field::cache_control, "no-store");
  response.keep_alive(request.keep_alive());
  response.body() = std::move(body);
  response.prepare_payload();
  return response;
}

/// All values of a header, comma-joined (a header may be repeated).
std::string joined(const http::request<http::string_body>& request, http::field field) {
  std::string out;
  for (auto [it, end] = request.equal_range(field); it != end; ++it) {
    if (!out.empty()) out += ", ";
    out += std::string(it->value());
  }
  return out;
}

}  // namespace

HttpSession::HttpSession(asio::ip::tcp::socket&& socket, std::shared_ptr<ServerState> state)
    : stream_(std::move(socket)), state_(std::move(state)) {}

HttpSession::~HttpSession() {
  if (registry_key_ != 0) state_->remove_http(registry_key_);
}

void HttpSession::run() {
  registry_key_ = state_->add(weak_from_this());
  // On the connection's strand, as every later handler.
  asio::dispatch(stream_.get_executor(),
                 beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
}

void HttpSession::shutdown() {
  asio::post(stream_.get_executor(), [self = shared_from_this()] {
    beast::error_code ignored;
    self->stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    self->stream_.close();
  });
}

void HttpSession::do_read() {
  parser_.emplace();
  parser_->header_limit(kHeaderLimit);
  parser_->body_limit(kBodyLimit);
  stream_.expires_after(state_->config().idle_timeout);
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read(beast::error_code ec, std::size_t /*bytes*/) {
  if (ec == http::error::end_of_stream) return do_close();
  if (ec) {
    if (ec != asio::error::operation_aborted && ec != beast::error::timeout &&
        ec != asio::error::connection_reset && ec != asio::error::bad_descriptor) {
      spdlog::debug("http: read failed: {}", ec.message());
    }
    return;
  }
  if (websocket::is_upgrade(parser_->get())) return on_upgrade(parser_->release());
  on_request(parser_->get());
}

void HttpSession::on_upgrade(Request request) {
  Metrics& metrics = state_->metrics();
  const auto refuse = [&](http::status status, std::string reason) {
    metrics.connections_refused_total.fetch_add(1, std::memory_order_relaxed);
    spdlog::info("websocket handshake refused ({}): {}", static_cast<int>(status), reason);
    auto response = text_response(request, status, reason + "\n", "text/plain; charset=utf-8");
    if (status == http::status::unauthorized) {
      response.set(http::field::www_authenticate, "Bearer");
    }
    response.keep_alive(false);
    send(std::move(response));
  };

  if (state_->stopping()) return refuse(http::status::service_unavailable, "server shutting down");

  // The request's own checks: endpoint, origin, token, subprotocol.
  const std::string subprotocols = joined(request, http::field::sec_websocket_protocol);
  UpgradeRequest upgrade;
  upgrade.target = std::string_view(request.target().data(), request.target().size());
  upgrade.subprotocols = subprotocols;
  const auto authorization = request.find(http::field::authorization);
  if (authorization != request.end()) {
    upgrade.authorization =
        std::string_view(authorization->value().data(), authorization->value().size());
  }
  const auto origin = request.find(http::field::origin);
  if (origin != request.end()) {
    upgrade.origin = std::string_view(origin->value().data(), origin->value().size());
  }
  if (std::optional<Refusal> refusal = check_upgrade(state_->config(), upgrade)) {
    return refuse(static_cast<http::status>(refusal->status), std::move(refusal->reason));
  }

  // Capacity.
  if (!state_->try_reserve_connection()) {
    return refuse(http::status::service_unavailable,
                  "too many connections (the limit is " +
                      std::to_string(state_->config().max_connections) + ")");
  }

  // Hand the socket to the WebSocket session; this HTTP session ends here.
  stream_.expires_never();
  std::make_shared<WebsocketSession>(stream_.release_socket(), state_)->run(std::move(request));
}

void HttpSession::on_request(const Request& request) {
  Metrics& metrics = state_->metrics();
  metrics.http_requests_total.fetch_add(1, std::memory_order_relaxed);
  constexpr std::string_view kText = "text/plain; charset=utf-8";

  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    auto response = text_response(request, http::status::method_not_allowed,
                                  "only GET and HEAD are served\n", kText);
    response.set(http::field::allow, "GET, HEAD");
    return send(std::move(response));
  }
  const bool head = request.method() == http::verb::head;
  const std::string_view target(request.target().data(), request.target().size());
  const std::string_view path = split_target(target).path;

  // The fixed endpoints.
  auto fixed = [&](http::status status, std::string body, std::string_view type) {
    auto response = text_response(request, status, std::move(body), type);
    if (head) {
      const auto length = response.body().size();
      response.body().clear();
      response.content_length(length);
    }
    send(std::move(response));
  };
  if (path == "/healthz") {
    return fixed(http::status::ok, "{\"status\":\"ok\"}", "application/json");
  }
  if (path == "/metrics") {
    return fixed(http::status::ok, metrics.render(state_->service().scene_count()),
                 "text/plain; version=0.0.4; charset=utf-8");
  }
  if (path == "/ws") {
    return fixed(http::status::upgrade_required,
                 std::string("this is the WebSocket endpoint: connect with a WebSocket client, "
                             "subprotocol ") +
                     kSubprotocol + "\n",
                 kText);
  }

  // The viewer's files.
  StaticFile file = resolve_static(state_->config().static_dir, path);
  if (file.status != 200) {
    return fixed(static_cast<http::status>(file.status), file.reason + "\n", kText);
  }
  http::file_body::value_type body;
  beast::error_code ec;
  body.open(file.file.c_str(), beast::file_mode::scan, ec);
  if (ec) return fixed(http::status::not_found, "not found\n", kText);
  const auto size = body.size();
  http::response<http::file_body> response{std::piecewise_construct,
                                           std::make_tuple(std::move(body)),
                                           std::make_tuple(http::status::ok, request.version())};
  response.set(http::field::server, server_name());
  response.set(http::field::content_type, file.content_type);
  response.set(http::field::cache_control, "no-cache");
  response.set("X-Content-Type-Options", "nosniff");
  response.content_length(size);
  response.keep_alive(request.keep_alive());
  if (head) {
    http::response<http::empty_body> header{response.base()};
    header.content_length(size);
    return send(std::move(header));
  }
  send(std::move(response));
}

template <typename Response>
void HttpSession::send(Response&& response) {
  auto shared = std::make_shared<std::decay_t<Response>>(std::forward<Response>(response));
  const bool close = shared->need_eof();
  response_ = shared;
  http::async_write(stream_, *shared,
                    beast::bind_front_handler(&HttpSession::on_write, shared_from_this(), close));
}

void HttpSession::on_write(bool close, beast::error_code ec, std::size_t /*bytes*/) {
  response_.reset();
  if (ec) {
    spdlog::debug("http: write failed: {}", ec.message());
    return;
  }
  if (close) return do_close();
  do_read();
}

void HttpSession::do_close() {
  beast::error_code ignored;
  stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
}

}  // namespace stance::net
