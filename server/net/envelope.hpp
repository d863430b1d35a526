#pragma once
/// Checking one incoming WebSocket text message as a JSON-RPC 2.0 request envelope. Only the
/// envelope is checked (jsonrpc, id, method, params); what the params mean is the Service's.
/// A pure function of the text: no I/O, no state.

#include <string_view>
#include <variant>

#include "net/rpc.hpp"
#include "net/service.hpp"

namespace stance::net {

/// Deepest nesting of arrays and objects accepted in a message; deeper is -32600 (so that no
/// recursive walk of the params, by the Service or when echoing them, can exhaust the stack).
inline constexpr int kMaxJsonDepth = 64;

/// A message that is not an acceptable request: the error to answer with and the id to answer it
/// with. The id is the request's own when it could be read and is of a valid type (string, number
/// or null), else null, as JSON-RPC 2.0 §5 asks.
struct EnvelopeError {
  Json id;           ///< null unless the message carried a valid id
  rpc::Error error;  ///< kParseError or kInvalidRequest, with a message saying what is wrong
};

/// Parses and checks `text`:
///  - not JSON (syntax, invalid UTF-8 or a lone surrogate escape, NaN/Infinity literals, a number
///    out of double range) -> kParseError;
///  - JSON but not a request object (an array, i.e. a batch, which is not supported; jsonrpc
///    other than "2.0"; method missing or not a string; params present but not an object; id a
///    boolean, object or array; nesting deeper than kMaxJsonDepth) -> kInvalidRequest;
///  - otherwise the Request, params defaulting to {} and `notification` set when id is absent.
/// Members other than jsonrpc, id, method and params are ignored.
std::variant<Request, EnvelopeError> parse_envelope(std::string_view text);

}  // namespace stance::net
