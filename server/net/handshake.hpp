#pragma once
/// Whether a WebSocket upgrade request may be accepted: the endpoint, the origin, the token and
/// the subprotocol, checked in that order (the connection limit is the server's, checked after).
/// A pure function of the configuration and the request's headers.

#include <optional>
#include <string>
#include <string_view>

#include "net/server_config.hpp"

namespace stance::net {

/// The parts of an upgrade request the checks read.
struct UpgradeRequest {
  std::string_view target;                 ///< request-target, e.g. "/ws?token=abc"
  std::string_view subprotocols;           ///< Sec-WebSocket-Protocol values, comma-separated
  std::string_view authorization;          ///< Authorization header; empty when absent
  std::optional<std::string_view> origin;  ///< Origin header, when present
};

/// A refused handshake: the HTTP status and a one-line reason (sent as the text/plain body).
struct Refusal {
  int status = 400;
  std::string reason;
};

/// Empty when the handshake may proceed; otherwise why not:
///  - 404 when the path is not /ws;
///  - 403 when allow_origins is non-empty and an Origin header is present but not listed;
///  - 401 when a token is configured and neither `Authorization: Bearer <token>` nor
///    `?token=<token>` carries it (missing and wrong tokens have different reasons);
///  - 400 when `stance.v1` is not among the requested subprotocols.
std::optional<Refusal> check_upgrade(const ServerConfig& config, const UpgradeRequest& request);

/// True when the comma-separated `subprotocols` list names kSubprotocol.
bool offers_subprotocol(std::string_view subprotocols);

/// Compares without an early exit on the first difference, so the time taken does not tell how
/// much of a guessed token was right.
bool constant_time_equal(std::string_view a, std::string_view b);

}  // namespace stance::net
