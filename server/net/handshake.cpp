#include "net/handshake.hpp"

#include <algorithm>

#include "net/http_target.hpp"

namespace stance::net {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           const auto lower = [](char c) {
             return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
           };
           return lower(x) == lower(y);
         });
}

/// The token of `Authorization: Bearer <token>`, when the header has that form.
std::optional<std::string_view> bearer_token(std::string_view authorization) {
  authorization = trim(authorization);
  constexpr std::string_view kScheme = "bearer";
  if (authorization.size() <= kScheme.size() ||
      !iequals(authorization.substr(0, kScheme.size()), kScheme) ||
      (authorization[kScheme.size()] != ' ' && authorization[kScheme.size()] != '\t')) {
    return std::nullopt;
  }
  return trim(authorization.substr(kScheme.size()));
}

}  // namespace

bool constant_time_equal(std::string_view a, std::string_view b) {
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i]) ^
            static_cast<unsigned char>(b.empty() ? 0 : b[i % b.size()]);
  }
  return diff == 0;
}

bool offers_subprotocol(std::string_view subprotocols) {
  while (true) {
    const std::size_t comma = subprotocols.find(',');
    if (trim(subprotocols.substr(0, comma)) == kSubprotocol) return true;
    if (comma == std::string_view::npos) return false;
    subprotocols.remove_prefix(comma + 1);
  }
}

std::optional<Refusal> check_upgrade(const ServerConfig& config, const UpgradeRequest& request) {
  // Endpoint.
  const Target target = split_target(request.target);
  if (target.path != "/ws") {
    return Refusal{404, "no WebSocket endpoint here: connect to /ws"};
  }

  // Origin: only browsers send it, and only they need protecting from other sites' pages.
  if (!config.allow_origins.empty() && request.origin) {
    const std::string_view origin = trim(*request.origin);
    const bool listed = std::any_of(config.allow_origins.begin(), config.allow_origins.end(),
                                    [&](const std::string& o) { return iequals(o, origin); });
    if (!listed) {
      return Refusal{403, "origin '" + std::string(origin) + "' is not allowed"};
    }
  }

  // Token, from the Authorization header or the query (browsers cannot set headers on a
  // WebSocket handshake).
  if (!config.token.empty()) {
    const std::optional<std::string_view> from_header = bearer_token(request.authorization);
    const std::optional<std::string> from_query = query_param(target.query, "token");
    if (!from_header && !from_query) {
      return Refusal{401,
                     "a token is required: send 'Authorization: Bearer <token>' or ?token=<token>"};
    }
    const bool ok = (from_header && constant_time_equal(*from_header, config.token)) ||
                    (from_query && constant_time_equal(*from_query, config.token));
    if (!ok) return Refusal{401, "wrong token"};
  }

  // Subprotocol.
  if (!offers_subprotocol(request.subprotocols)) {
    return Refusal{400, std::string("the WebSocket subprotocol '") + kSubprotocol +
                            "' is required (Sec-WebSocket-Protocol: " + kSubprotocol + ")"};
  }
  return std::nullopt;
}

}  // namespace stance::net
