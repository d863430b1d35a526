#pragma once
/// JSON-RPC 2.0 as Stance speaks it: the error codes (JSON-RPC's own and the application's, all
/// listed in protocol/PROTOCOL.md), the exception a handler throws to answer with an error, and
/// the formatting of responses and notifications.

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace stance::rpc {

using Json = nlohmann::json;

/// Error codes. -32768 ... -32000 is JSON-RPC's reserved range; the application's codes are
/// -32001 ... -32099 ("server error" range, which JSON-RPC leaves to the implementation).
namespace code {
inline constexpr int kParseError = -32700;      ///< not JSON
inline constexpr int kInvalidRequest = -32600;  ///< JSON, but not a JSON-RPC 2.0 request
inline constexpr int kMethodNotFound = -32601;  ///< no such method
inline constexpr int kInvalidParams = -32602;   ///< data.field names the bad field
inline constexpr int kInternalError = -32603;   ///< a bug; logged
inline constexpr int kUnknownScene = -32001;
inline constexpr int kUnknownConstraint = -32002;
inline constexpr int kUnknownAction = -32003;
inline constexpr int kUnknownSite = -32004;  ///< also unknown DOF, segment or joint names
inline constexpr int kStaleRevision = -32005;
inline constexpr int kRateLimited = -32006;
inline constexpr int kLimitExceeded = -32007;
inline constexpr int kUnauthorized = -32008;
inline constexpr int kStorageFailed = -32009;  ///< the edit could not be journaled; not applied
inline constexpr int kNothingToUndo = -32010;  ///< undo/redo with an empty history
inline constexpr int kUnknownSubscription = -32011;
}  // namespace code

/// The symbolic name of a code ("invalid_params", "unknown_scene", ...), for /metrics labels
/// and logs; "unknown" for codes not listed above.
const char* code_name(int code);

/// Thrown by a request handler to answer with an error; `data` is sent as the error's data
/// member when not null.
struct Error {
  int code = code::kInternalError;
  std::string message;
  Json data;
};

/// -32602 with data {"field": field}; message "<field>: <problem>".
Error invalid_params(std::string_view field, std::string_view problem);

/// A result already written as JSON text (one that embeds a frame that frame_text wrote, which a
/// nlohmann::json tree would have to parse only to serialise it again).
struct RawResult {
  std::string text;  ///< valid JSON
};

/// {"jsonrpc":"2.0","id":id,"result":result}, serialised.
std::string result_text(const Json& id, const Json& result);
/// The same with the result given as its text.
std::string raw_result_text(const Json& id, const RawResult& result);
/// `value` serialised as the server sends it: compact, a string that is not valid UTF-8 repaired
/// with U+FFFD.
std::string wire_text(const Json& value);
/// {"jsonrpc":"2.0","id":id,"error":{"code","message","data"?}}, serialised.
std::string error_text(const Json& id, const Error& error);
/// {"jsonrpc":"2.0","method":method,"params":params}, serialised.
std::string notification_text(std::string_view method, const Json& params);

}  // namespace stance::rpc
