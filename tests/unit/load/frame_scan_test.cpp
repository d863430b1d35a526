#include "frame_scan.hpp"

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace stance::load {
namespace {

// A frame as stance-server writes it (SceneService::flush_frames around frame_text's text).
std::string server_frame(const std::string& scene, std::uint64_t seq, std::uint64_t rev) {
  nlohmann::json body{
      {"scene", scene},
      {"seq", seq},
      {"t", 0.0},
      {"rev", rev},
      {"root", {{"position", {0.0, 0.97, 0.0}}, {"orientation", {0.0, 0.0, 0.0, 1.0}}}},
      {"q", std::vector<double>(88, 0.01)},
      {"com", {0.0, 0.98, 0.01}},
      {"balance",
       {{"point", {0.0, 0.0, 0.02}}, {"inside", true}, {"margin", 0.05}, {"error", 0.0}}},
      {"support_polygon", {{0.1, 0.0, 0.1}, {-0.1, 0.0, 0.1}, {0.0, 0.0, -0.1}}},
      {"solve",
       {{"status", "converged"},
        {"iterations", 3},
        {"outer_iterations", 1},
        {"restart", "none"},
        {"energy", 1.5e-9},
        {"micros", 41.25}}}};
  const std::string text = body.dump();
  return R"({"jsonrpc":"2.0","method":"frame","params":{"subscription":)" + std::to_string(7) +
         "," + text.substr(1) + "}";
}

TEST(FrameScan, ReadsAServerFrame) {
  const std::string text = server_frame("s12", 40, 1234);
  ASSERT_TRUE(nlohmann::json::accept(text));
  const auto f = scan_frame(text);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->subscription, 7u);
  EXPECT_EQ(f->seq, 40u);
  EXPECT_EQ(f->rev, 1234u);
  EXPECT_DOUBLE_EQ(f->solve_micros, 41.25);
}

TEST(FrameScan, IsNotFooledByKeysInsideStrings) {
  // A scene id holding the text "rev":9 is escaped inside its string and is not a key.
  const std::string text = server_frame(R"(x"rev":9,"seq":1)", 5, 77);
  ASSERT_TRUE(nlohmann::json::accept(text));
  const auto f = scan_frame(text);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->rev, 77u);
  EXPECT_EQ(f->seq, 5u);
}

TEST(FrameScan, RejectsOtherMessagesAndIncompleteFrames) {
  EXPECT_FALSE(scan_frame(R"({"jsonrpc":"2.0","id":3,"result":{"rev":4}})"));
  EXPECT_FALSE(scan_frame(R"({"jsonrpc":"2.0","method":"scene.changed","params":{"rev":4}})"));
  EXPECT_FALSE(scan_frame(R"({"jsonrpc":"2.0","method":"frame","params":{"subscription":1}})"));
  EXPECT_FALSE(scan_frame(
      R"({"jsonrpc":"2.0","method":"frame","params":{"subscription":1,"seq":2,"rev":"x"}})"));
}

TEST(FrameScan, AFrameWithoutSolveHasNoMicros) {
  const auto f = scan_frame(
      R"({"jsonrpc":"2.0","method":"frame","params":{"subscription":2,"rev":9,"scene":"default","seq":3,"t":0.0}})");
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->rev, 9u);
  EXPECT_TRUE(std::isnan(f->solve_micros));
}

}  // namespace
}  // namespace stance::load

namespace stance::load {
namespace {

TEST(NotificationMethod, NamesNotificationsAndNotResponses) {
  EXPECT_EQ(notification_method(R"({"jsonrpc":"2.0","method":"scene.changed","params":{}})"),
            "scene.changed");
  EXPECT_EQ(notification_method(R"({"jsonrpc":"2.0","method":"server.warning","params":{}})"),
            "server.warning");
  EXPECT_EQ(notification_method(R"({"id":3,"jsonrpc":"2.0","result":{"method":"x"}})"), "");
  EXPECT_EQ(notification_method(R"({"error":{"code":-32600},"id":null,"jsonrpc":"2.0"})"), "");
  EXPECT_EQ(notification_method(R"({"jsonrpc":"2.0","method":"unterminated)"), "");
  EXPECT_TRUE(is_frame(R"({"jsonrpc":"2.0","method":"frame","params":{}})"));
  EXPECT_FALSE(is_frame(R"({"jsonrpc":"2.0","method":"frames","params":{}})"));
}

}  // namespace
}  // namespace stance::load
