#include "net/rpc.hpp"

#include <string>

namespace stance::rpc {

// A string that is not valid UTF-8 (which a handler might pass through from somewhere) is
// repaired with U+FFFD instead of throwing.
std::string wire_text(const Json& value) {
  return value.dump(-1, ' ', false, Json::error_handler_t::replace);
}

const char* code_name(int error_code) {
  switch (error_code) {
    case code::kParseError:
      return "parse_error";
    case code::kInvalidRequest:
      return "invalid_request";
    case code::kMethodNotFound:
      return "method_not_found";
    case code::kInvalidParams:
      return "invalid_params";
    case code::kInternalError:
      return "internal_error";
    case code::kUnknownScene:
      return "unknown_scene";
    case code::kUnknownConstraint:
      return "unknown_constraint";
    case code::kUnknownAction:
      return "unknown_action";
    case code::kUnknownSite:
      return "unknown_site";
    case code::kStaleRevision:
      return "stale_revision";
    case code::kRateLimited:
      return "rate_limited";
    case code::kLimitExceeded:
      return "limit_exceeded";
    case code::kUnauthorized:
      return "unauthorized";
    case code::kStorageFailed:
      return "storage_failed";
    case code::kNothingToUndo:
      return "nothing_to_undo";
    case code::kUnknownSubscription:
      return "unknown_subscription";
    default:
      return "unknown";
  }
}

Error invalid_params(std::string_view field, std::string_view problem) {
  Error error;
  error.code = code::kInvalidParams;
  error.message = std::string(field) + ": " + std::string(problem);
  error.data = Json{{"field", std::string(field)}};
  return error;
}

std::string result_text(const Json& id, const Json& result) {
  return wire_text(Json{{"jsonrpc", "2.0"}, {"id", id}, {"result", result}});
}

std::string raw_result_text(const Json& id, const RawResult& result) {
  // The members in name order, as nlohmann::json writes them.
  std::string text = R"({"id":)";
  text += wire_text(id);
  text += R"(,"jsonrpc":"2.0","result":)";
  text += result.text;
  text += '}';
  return text;
}

std::string error_text(const Json& id, const Error& error) {
  Json body{{"code", error.code}, {"message", error.message}};
  if (!error.data.is_null()) body["data"] = error.data;
  return wire_text(Json{{"jsonrpc", "2.0"}, {"id", id}, {"error", std::move(body)}});
}

std::string notification_text(std::string_view method, const Json& params) {
  return wire_text(Json{{"jsonrpc", "2.0"}, {"method", std::string(method)}, {"params", params}});
}

}  // namespace stance::rpc
