#include "net/rpc.hpp"

#include <gtest/gtest.h>

namespace stance::rpc {
namespace {

TEST(RpcTest, EveryListedCodeHasItsOwnName) {
  const std::vector<std::pair<int, std::string>> codes = {
      {code::kParseError, "parse_error"},
      {code::kInvalidRequest, "invalid_request"},
      {code::kMethodNotFound, "method_not_found"},
      {code::kInvalidParams, "invalid_params"},
      {code::kInternalError, "internal_error"},
      {code::kUnknownScene, "unknown_scene"},
      {code::kUnknownConstraint, "unknown_constraint"},
      {code::kUnknownAction, "unknown_action"},
      {code::kUnknownSite, "unknown_site"},
      {code::kStaleRevision, "stale_revision"},
      {code::kRateLimited, "rate_limited"},
      {code::kLimitExceeded, "limit_exceeded"},
      {code::kUnauthorized, "unauthorized"},
      {code::kStorageFailed, "storage_failed"},
      {code::kNothingToUndo, "nothing_to_undo"},
      {code::kUnknownSubscription, "unknown_subscription"}};
  for (const auto& [c, name] : codes) EXPECT_EQ(code_name(c), name) << c;
  EXPECT_STREQ(code_name(-32099), "unknown");
  EXPECT_STREQ(code_name(0), "unknown");
}

TEST(RpcTest, InvalidParamsNamesTheField) {
  const Error e = invalid_params("constraints[2].weight", "must be positive");
  EXPECT_EQ(e.code, code::kInvalidParams);
  EXPECT_EQ(e.message, "constraints[2].weight: must be positive");
  EXPECT_EQ(e.data, Json({{"field", "constraints[2].weight"}}));
}

// A result given as text (one that embeds a frame's text) makes the same response, byte for byte,
// as the same result given as a tree.
TEST(RpcTest, AResultGivenAsTextMakesTheSameResponse) {
  const Json result = {{"rev", 3}, {"frame", {{"q", {0.5, -1.25}}, {"scene", "s\u00e9"}}}};
  for (const Json& id : {Json(7), Json("a1"), Json(nullptr)}) {
    EXPECT_EQ(raw_result_text(id, RawResult{wire_text(result)}), result_text(id, result)) << id;
  }
  // Invalid UTF-8 is repaired on the way, as in every other response.
  EXPECT_EQ(Json::parse(wire_text(Json("a\xff"))), Json("a\xef\xbf\xbd"));
}

TEST(RpcTest, ResponsesAndNotificationsAreJsonRpc20) {
  const Json result = Json::parse(result_text("a1", {{"x", 1}}));
  EXPECT_EQ(result, Json({{"jsonrpc", "2.0"}, {"id", "a1"}, {"result", {{"x", 1}}}}));

  const Json error = Json::parse(error_text(7, Error{code::kUnknownScene, "no scene 'x'", {}}));
  EXPECT_EQ(error, Json({{"jsonrpc", "2.0"},
                         {"id", 7},
                         {"error", {{"code", -32001}, {"message", "no scene 'x'"}}}}));
  EXPECT_FALSE(error["error"].contains("data"));  // null data is left out

  const Json with_data = Json::parse(
      error_text(nullptr, Error{code::kRateLimited, "slow down", {{"retry_after_ms", 5}}}));
  EXPECT_TRUE(with_data["id"].is_null());
  EXPECT_EQ(with_data["error"]["data"]["retry_after_ms"], 5);

  const Json note = Json::parse(notification_text("scene.changed", {{"revision", 3}}));
  EXPECT_EQ(note,
            Json({{"jsonrpc", "2.0"}, {"method", "scene.changed"}, {"params", {{"revision", 3}}}}));
  EXPECT_FALSE(note.contains("id"));
}

TEST(RpcTest, InvalidUtf8InAResultIsRepairedNotThrown) {
  std::string text;
  ASSERT_NO_THROW(text = result_text(1, Json("bad \xff byte")));
  const Json parsed = Json::parse(text);
  EXPECT_EQ(parsed["result"], "bad \xEF\xBF\xBD byte");  // U+FFFD
}

}  // namespace
}  // namespace stance::rpc
