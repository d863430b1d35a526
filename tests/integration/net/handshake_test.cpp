#include "net/handshake.hpp"

#include <gtest/gtest.h>

#include "net/http_target.hpp"

namespace stance::net {
namespace {

UpgradeRequest upgrade(std::string_view target, std::string_view subprotocols = "stance.v1") {
  UpgradeRequest r;
  r.target = target;
  r.subprotocols = subprotocols;
  return r;
}

TEST(HttpTargetTest, SplitsAndDecodes) {
  EXPECT_EQ(split_target("/ws?token=a").path, "/ws");
  EXPECT_EQ(split_target("/ws?token=a").query, "token=a");
  EXPECT_EQ(split_target("/x").query, "");
  EXPECT_EQ(percent_decode("/%2e%2E/a+b", false), "/../a+b");
  EXPECT_EQ(percent_decode("a+b%20c", true), "a b c");
  EXPECT_FALSE(percent_decode("%2", false));
  EXPECT_FALSE(percent_decode("%zz", false));
  EXPECT_FALSE(percent_decode("a%00b", false));  // NUL never decodes
  EXPECT_EQ(query_param("a=1&token=x%20y&token=z", "token"), "x y");
  EXPECT_EQ(query_param("flag&b=2", "flag"), "");
  EXPECT_FALSE(query_param("a=1", "token"));
  EXPECT_FALSE(query_param("", "token"));
}

TEST(HandshakeTest, OnlyTheWsPathUpgrades) {
  const ServerConfig config;
  EXPECT_FALSE(check_upgrade(config, upgrade("/ws")));
  EXPECT_FALSE(check_upgrade(config, upgrade("/ws?x=1")));
  for (const char* target : {"/", "/ws/", "/wss", "/api/ws"}) {
    const auto refusal = check_upgrade(config, upgrade(target));
    ASSERT_TRUE(refusal) << target;
    EXPECT_EQ(refusal->status, 404);
  }
}

TEST(HandshakeTest, TheSubprotocolIsRequired) {
  const ServerConfig config;
  for (const char* offered : {"", "stance.v2", "stance", "chat, superchat"}) {
    const auto refusal = check_upgrade(config, upgrade("/ws", offered));
    ASSERT_TRUE(refusal) << offered;
    EXPECT_EQ(refusal->status, 400);
    EXPECT_NE(refusal->reason.find("stance.v1"), std::string::npos);
  }
  EXPECT_FALSE(check_upgrade(config, upgrade("/ws", "chat, stance.v1")));
  EXPECT_FALSE(check_upgrade(config, upgrade("/ws", " stance.v1 ,x")));
}

TEST(HandshakeTest, TokenFromHeaderOrQuery) {
  ServerConfig config;
  config.token = "s3cret";
  const auto missing = check_upgrade(config, upgrade("/ws"));
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 401);
  EXPECT_NE(missing->reason.find("token is required"), std::string::npos);

  UpgradeRequest header = upgrade("/ws");
  header.authorization = "Bearer s3cret";
  EXPECT_FALSE(check_upgrade(config, header));
  header.authorization = "bearer   s3cret ";
  EXPECT_FALSE(check_upgrade(config, header));
  header.authorization = "Bearer wrong";
  ASSERT_TRUE(check_upgrade(config, header));
  EXPECT_EQ(check_upgrade(config, header)->reason, "wrong token");
  header.authorization = "Basic czNjcmV0";  // not a bearer token: as if missing
  EXPECT_NE(check_upgrade(config, header)->reason.find("required"), std::string::npos);

  EXPECT_FALSE(check_upgrade(config, upgrade("/ws?token=s3cret")));
  EXPECT_FALSE(check_upgrade(config, upgrade("/ws?a=1&token=s3cr%65t")));
  EXPECT_EQ(check_upgrade(config, upgrade("/ws?token=s3cre"))->reason, "wrong token");
  EXPECT_EQ(check_upgrade(config, upgrade("/ws?token=s3cretx"))->reason, "wrong token");
  EXPECT_EQ(check_upgrade(config, upgrade("/ws?token="))->reason, "wrong token");
}

TEST(HandshakeTest, OriginsAreCheckedOnlyWhenListedAndPresent) {
  ServerConfig config;
  UpgradeRequest browser = upgrade("/ws");
  browser.origin = "http://evil.example";
  EXPECT_FALSE(check_upgrade(config, browser));  // no list: any origin

  config.allow_origins = {"http://localhost:8080", "https://stance.example"};
  const auto refusal = check_upgrade(config, browser);
  ASSERT_TRUE(refusal);
  EXPECT_EQ(refusal->status, 403);
  EXPECT_NE(refusal->reason.find("http://evil.example"), std::string::npos);
  browser.origin = "https://stance.example";
  EXPECT_FALSE(check_upgrade(config, browser));
  EXPECT_FALSE(check_upgrade(config, upgrade("/ws")));  // no Origin: not a browser
}

TEST(HandshakeTest, ChecksComeInOrder) {
  ServerConfig config;
  config.token = "t";
  config.allow_origins = {"http://ok"};
  UpgradeRequest r = upgrade("/nope", "");
  r.origin = "http://bad";
  EXPECT_EQ(check_upgrade(config, r)->status, 404);
  r.target = "/ws";
  EXPECT_EQ(check_upgrade(config, r)->status, 403);
  r.origin = "http://ok";
  EXPECT_EQ(check_upgrade(config, r)->status, 401);
  r.authorization = "Bearer t";
  EXPECT_EQ(check_upgrade(config, r)->status, 400);
  r.subprotocols = "stance.v1";
  EXPECT_FALSE(check_upgrade(config, r));
}

TEST(HandshakeTest, ConstantTimeEqualIsEquality) {
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_TRUE(constant_time_equal("", ""));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "ab"));
  EXPECT_FALSE(constant_time_equal("ab", "abc"));
  EXPECT_FALSE(constant_time_equal("", "a"));
  EXPECT_FALSE(constant_time_equal("a", ""));
}

}  // namespace
}  // namespace stance::net
