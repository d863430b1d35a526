#include "net/envelope.hpp"

#include <gtest/gtest.h>

namespace stance::net {
namespace {

/// The error parse_envelope answers `text` with; fails the test when it accepts it.
EnvelopeError error_of(std::string_view text) {
  auto parsed = parse_envelope(text);
  EXPECT_TRUE(std::holds_alternative<EnvelopeError>(parsed)) << "accepted: " << text;
  if (auto* e = std::get_if<EnvelopeError>(&parsed)) return *e;
  return {};
}

Request request_of(std::string_view text) {
  auto parsed = parse_envelope(text);
  if (auto* e = std::get_if<EnvelopeError>(&parsed)) {
    ADD_FAILURE() << "refused: " << text << ": " << e->error.message;
    return {};
  }
  return std::get<Request>(parsed);
}

TEST(EnvelopeTest, MalformedJsonIsAParseError) {
  for (const std::string_view text :
       {"", "{", "{\"jsonrpc\":\"2.0\",", "nul", "{'a':1}", "{\"a\":1}}", "[1,]"}) {
    const EnvelopeError e = error_of(text);
    EXPECT_EQ(e.error.code, rpc::code::kParseError) << text;
    EXPECT_TRUE(e.id.is_null());
  }
}

TEST(EnvelopeTest, NonJsonNumbersAreParseErrors) {
  for (const std::string_view text :
       {R"({"jsonrpc":"2.0","id":1,"method":"m","params":{"x":NaN}})",
        R"({"jsonrpc":"2.0","id":1,"method":"m","params":{"x":Infinity}})",
        R"({"jsonrpc":"2.0","id":1,"method":"m","params":{"x":-Infinity}})",
        R"({"jsonrpc":"2.0","id":1,"method":"m","params":{"x":1e400}})"}) {
    EXPECT_EQ(error_of(text).error.code, rpc::code::kParseError) << text;
  }
}

TEST(EnvelopeTest, InvalidUtf8IsAParseError) {
  EXPECT_EQ(error_of("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"m\xff\"}").error.code,
            rpc::code::kParseError);
  // A lone surrogate escape decodes to no valid UTF-8 either.
  EXPECT_EQ(error_of(R"({"jsonrpc":"2.0","id":1,"method":"\ud800"})").error.code,
            rpc::code::kParseError);
  // A surrogate pair is fine.
  EXPECT_EQ(request_of(R"({"jsonrpc":"2.0","id":1,"method":"\ud83d\ude00"})").method,
            "\xF0\x9F\x98\x80");
}

TEST(EnvelopeTest, BatchesAreRefused) {
  for (const std::string_view text : {"[]", R"([{"jsonrpc":"2.0","id":1,"method":"m"}])"}) {
    const EnvelopeError e = error_of(text);
    EXPECT_EQ(e.error.code, rpc::code::kInvalidRequest);
    EXPECT_EQ(e.error.message, "batches are not supported");
  }
}

TEST(EnvelopeTest, NonRequestsAreInvalidRequests) {
  struct Case {
    std::string_view text;
    Json id;  // the id the error is answered to
    std::string_view message_part;
  };
  const std::vector<Case> cases = {
      {"42", nullptr, "JSON object"},
      {"\"hi\"", nullptr, "JSON object"},
      {"null", nullptr, "JSON object"},
      {R"({"id":1,"method":"m"})", 1, "jsonrpc"},
      {R"({"jsonrpc":"1.0","id":"a","method":"m"})", "a", "jsonrpc"},
      {R"({"jsonrpc":2.0,"id":2,"method":"m"})", 2, "jsonrpc"},
      {R"({"jsonrpc":"2.0","id":3})", 3, "method: missing"},
      {R"({"jsonrpc":"2.0","id":4,"method":5})", 4, "method: must be a string"},
      {R"({"jsonrpc":"2.0","id":5,"method":null})", 5, "method: must be a string"},
      {R"({"jsonrpc":"2.0","id":6,"method":"m","params":[1,2]})", 6, "params: must be an object"},
      {R"({"jsonrpc":"2.0","id":7,"method":"m","params":"x"})", 7, "params: must be an object"},
      {R"({"jsonrpc":"2.0","id":8,"method":"m","params":null})", 8, "params: must be an object"},
      {R"({"jsonrpc":"2.0","id":true,"method":"m"})", nullptr, "id: must be"},
      {R"({"jsonrpc":"2.0","id":{"a":1},"method":"m"})", nullptr, "id: must be"},
      {R"({"jsonrpc":"2.0","id":[1],"method":"m"})", nullptr, "id: must be"},
      // Without an id it cannot be told a notification: still answered, to id null.
      {R"({"jsonrpc":"2.0","method":1})", nullptr, "method: must be a string"},
  };
  for (const Case& c : cases) {
    const EnvelopeError e = error_of(c.text);
    EXPECT_EQ(e.error.code, rpc::code::kInvalidRequest) << c.text;
    EXPECT_EQ(e.id, c.id) << c.text;
    EXPECT_NE(e.error.message.find(c.message_part), std::string::npos)
        << c.text << " -> " << e.error.message;
  }
}

TEST(EnvelopeTest, NestingBeyondTheLimitIsRefused) {
  const auto nested = [](int depth) {
    std::string params = "1";
    for (int i = 1; i < depth; ++i) params = "[" + params + "]";
    return R"({"jsonrpc":"2.0","id":1,"method":"m","params":{"x":)" + params + "}}";
  };
  // The envelope object and params take two levels.
  EXPECT_EQ(request_of(nested(kMaxJsonDepth - 1)).method, "m");
  const EnvelopeError e = error_of(nested(kMaxJsonDepth));
  EXPECT_EQ(e.error.code, rpc::code::kInvalidRequest);
  EXPECT_EQ(e.id, 1);
  // Brackets inside strings do not count.
  const Request r = request_of(R"({"jsonrpc":"2.0","id":1,"method":"m","params":{"s":")" +
                               std::string(200, '[') + R"(\""}})");
  EXPECT_EQ(r.params["s"].get<std::string>().size(), 201u);
}

TEST(EnvelopeTest, AcceptsRequestsAndNotifications) {
  const Request a =
      request_of(R"({"jsonrpc":"2.0","id":"abc","method":"scene.get","params":{"scene":"s"}})");
  EXPECT_FALSE(a.notification);
  EXPECT_EQ(a.id, "abc");
  EXPECT_EQ(a.method, "scene.get");
  EXPECT_EQ(a.params, Json({{"scene", "s"}}));

  const Request b = request_of(R"({"jsonrpc":"2.0","id":-12,"method":"m"})");
  EXPECT_EQ(b.id, -12);
  EXPECT_TRUE(b.params.is_object());  // absent params arrive as {}
  EXPECT_TRUE(b.params.empty());

  const Request c = request_of(R"({"jsonrpc":"2.0","id":null,"method":"m","extra":1})");
  EXPECT_FALSE(c.notification);  // id null is still a request
  EXPECT_TRUE(c.id.is_null());

  const Request d = request_of(R"({"jsonrpc":"2.0","id":2.5,"method":"m"})");
  EXPECT_EQ(d.id, 2.5);

  const Request n = request_of(R"({"jsonrpc":"2.0","method":"goal.move","params":{}})");
  EXPECT_TRUE(n.notification);
  EXPECT_EQ(n.method, "goal.move");
}

}  // namespace
}  // namespace stance::net
