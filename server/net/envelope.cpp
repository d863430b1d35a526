#include "net/envelope.hpp"

#include <string>
#include <utility>

namespace stance::net {

namespace {

/// Deepest nesting of arrays and objects in `text`, which must be valid JSON (brackets inside
/// strings are skipped; escapes inside strings are stepped over).
int json_depth(std::string_view text) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped character cannot end the string
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

EnvelopeError envelope_error(int code, std::string message, Json id = nullptr) {
  EnvelopeError e;
  e.id = std::move(id);
  e.error.code = code;
  e.error.message = std::move(message);
  return e;
}

}  // namespace

std::variant<Request, EnvelopeError> parse_envelope(std::string_view text) {
  // Parse: any failure of the JSON text itself is a parse error. nlohmann's parser rejects the
  // NaN/Infinity literals, ill-formed UTF-8 and lone surrogates, and throws out_of_range for a
  // number beyond double range (1e400), which is not representable JSON for us either.
  Json message;
  try {
    message = Json::parse(text.begin(), text.end());
  } catch (const Json::parse_error& e) {
    return envelope_error(rpc::code::kParseError, std::string("parse error: ") + e.what());
  } catch (const Json::exception& e) {
    return envelope_error(rpc::code::kParseError, std::string("parse error: ") + e.what());
  }

  // Shape: one request object; batches are refused as a whole.
  if (message.is_array()) {
    return envelope_error(rpc::code::kInvalidRequest, "batches are not supported");
  }
  if (!message.is_object()) {
    return envelope_error(rpc::code::kInvalidRequest, "a request must be a JSON object");
  }

  // The id first, so that the other errors can be answered to it.
  Request request;
  const auto id = message.find("id");
  if (id == message.end()) {
    request.notification = true;
  } else if (id->is_string() || id->is_number() || id->is_null()) {
    request.id = *id;
  } else {
    return envelope_error(
        rpc::code::kInvalidRequest,
        std::string("id: must be a string, a number or null, not ") + id->type_name());
  }

  const auto version = message.find("jsonrpc");
  if (version == message.end() || !version->is_string() || *version != "2.0") {
    return envelope_error(rpc::code::kInvalidRequest, "jsonrpc: must be \"2.0\"", request.id);
  }
  const auto method = message.find("method");
  if (method == message.end()) {
    return envelope_error(rpc::code::kInvalidRequest, "method: missing", request.id);
  }
  if (!method->is_string()) {
    return envelope_error(rpc::code::kInvalidRequest,
                          std::string("method: must be a string, not ") + method->type_name(),
                          request.id);
  }
  const auto params = message.find("params");
  if (params != message.end() && !params->is_object()) {
    return envelope_error(rpc::code::kInvalidRequest,
                          std::string("params: must be an object, not ") + params->type_name(),
                          request.id);
  }
  if (json_depth(text) > kMaxJsonDepth) {
    return envelope_error(rpc::code::kInvalidRequest,
                          "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels",
                          request.id);
  }

  request.method = method->get<std::string>();
  request.params = params == message.end() ? Json::object() : std::move(*params);
  return request;
}

}  // namespace stance::net
