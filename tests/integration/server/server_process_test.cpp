// The stance-server program over real sockets: the methods a client uses, their error paths and
// several clients on one scene. Crash safety (SIGKILL, restart, every acknowledged edit present)
// is tests/reliability/crash_loop_test.cpp.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/rpc_session.hpp"
#include "support/server_process.hpp"
#include "support/ws_client.hpp"

namespace stance {
namespace {

namespace fs = std::filesystem;
using test::Json;
using test::ServerProcess;
using test::WsClient;

using test::RpcSession;
using test::temp_dir;

class ServerProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(ServerProcessTest, ServesTheDefaultSceneToAClient) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string());
  ASSERT_TRUE(server.started()) << server.output();
  RpcSession c(server.url());
  EXPECT_EQ(c.hello["params"]["protocol"], "stance.v1");
  EXPECT_EQ(c.hello["params"]["scenes"][0], "default");
  const Json fig = c.result("figure.describe", {{"scene", "default"}});
  EXPECT_EQ(fig["dof_order"].size(), 88u);
  const Json sub = c.result("frames.subscribe", {{"scene", "default"}, {"fields", {"q", "solve"}}});
  const auto frame = c.notification("frame");
  ASSERT_TRUE(frame);
  EXPECT_EQ((*frame)["params"]["subscription"], sub["subscription"]);
  EXPECT_EQ((*frame)["params"]["q"].size(), 88u);
  const Json bent = c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.6}});
  EXPECT_EQ(bent["rev"], 1);
  EXPECT_LT(bent["frame"]["balance"]["error"].get<double>(), 0.002);
  const auto test_health = test::http_get(server.port(), "/healthz");
  EXPECT_EQ(test_health.status, 200);
  const auto metrics = test::http_get(server.port(), "/metrics");
  EXPECT_NE(metrics.body.find("stance_scenes 1"), std::string::npos);
  EXPECT_NE(metrics.body.find("stance_solve_seconds_count"), std::string::npos);
}

TEST_F(ServerProcessTest, ErrorsOverTheWireChangeNothingAndTheServerCarriesOn) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string());
  ASSERT_TRUE(server.started()) << server.output();
  RpcSession a(server.url()), b(server.url());
  const Json before = a.result("scene.get", {{"scene", "default"}});
  // Malformed JSON, NaN, wrong types, unknown names, out of range, oversized arrays.
  ASSERT_TRUE(a.client.send_text("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":"));
  EXPECT_EQ((*a.client.receive_json())["error"]["code"], -32700);
  ASSERT_TRUE(a.client.send_text(
      R"({"jsonrpc":"2.0","id":2,"method":"manipulate.bend_torso","params":{"scene":"default","forward":NaN}})"));
  EXPECT_EQ((*a.client.receive_json())["error"]["code"], -32700);
  EXPECT_EQ(a.error("manipulate.bend_torso", {{"scene", "default"}, {"forward", "far"}}), -32602);
  EXPECT_EQ(
      a.error("manipulate.raise_heel", {{"scene", "default"}, {"foot", "left"}, {"angle", 3}}),
      -32602);
  EXPECT_EQ(a.error("constraint.add", {{"scene", "default"},
                                       {"kind", "position"},
                                       {"site", "third_hand"},
                                       {"target", {{"position", {0, 1, 0}}}}}),
            -32004);
  EXPECT_EQ(a.error("pose.get", {{"scene", "default"}, {"sites", Json::array({"x"})}}), -32004);
  Json many = Json::array();
  for (int i = 0; i < 1000; ++i) many.push_back("chest");
  EXPECT_EQ(a.error("pose.get", {{"scene", "default"}, {"sites", many}}), -32602);
  Json fields = Json::array();
  for (int i = 0; i < 100000; ++i) fields.push_back("q");
  EXPECT_EQ(a.error("frames.subscribe", {{"scene", "default"}, {"fields", fields}}), -32602);
  EXPECT_EQ(a.error("frames.subscribe", {{"scene", "default"}, {"fields", {"q", "q"}}}), -32602);
  EXPECT_EQ(a.error("scene.get", {{"scene", "nowhere"}}), -32001);
  EXPECT_EQ(a.error("teleport", {{"scene", "default"}}), -32601);
  // Nothing changed, and another client is served as before.
  const Json after = b.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(after["rev"], before["rev"]);
  EXPECT_EQ(after["posture"], before["posture"]);
  EXPECT_EQ(b.result("manipulate.rotate_pelvis", {{"scene", "default"}, {"twist", 0.1}})["rev"], 1);
}

TEST_F(ServerProcessTest, ABadFlagIsRefusedByNameAndTheServerDoesNotStart) {
  const std::vector<std::vector<std::string>> bad = {
      {"--solve-time-cap", "0"},  {"--solve-time-cap", "nan"}, {"--solve-time-cap", "11"},
      {"--idle-timeout", "nan"},  {"--idle-timeout", "-5"},    {"--max-message", "-1"},
      {"--solver-threads", "-1"}, {"--threads", "0"},          {"--rate-limit", "inf"},
      {"--max-scenes", "0"},      {"--port", "70000"},         {"--log-level", "loud"},
      {"--tick-hz", "0"},         {"--tick-hz", "nan"},        {"--max-queued-bytes", "1e13"},
      {"--busy-poll", "-1"},      {"--busy-poll", "2e6"}};
  for (const auto& flag : bad) {
    const test::ProgramExit run = test::run_program(
        {STANCE_SERVER_BINARY, "--port", "0", "--data-dir", dir.string(), flag[0], flag[1]});
    EXPECT_NE(run.status, 0) << flag[0] << " " << flag[1] << ": " << run.output;
    EXPECT_NE(run.output.find(flag[0]), std::string::npos) << run.output;
    EXPECT_EQ(run.output.find("Stance is running"), std::string::npos) << run.output;
  }
  // Good values start it, and it serves.
  ServerProcess server(STANCE_SERVER_BINARY, dir.string(),
                       {"--solve-time-cap", "0.02", "--busy-poll", "500"});
  ASSERT_TRUE(server.started()) << server.output();
  RpcSession client(server.url());
  EXPECT_EQ(client.result("scene.get", {{"scene", "default"}})["rev"], 0);
}

TEST_F(ServerProcessTest, AnEditByOneClientReachesTheOthers) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string());
  ASSERT_TRUE(server.started()) << server.output();
  RpcSession a(server.url()), b(server.url());
  b.result("frames.subscribe", {{"scene", "default"}, {"max_hz", 60}});
  ASSERT_TRUE(b.notification("frame"));
  const Json hand = a.result(
      "pose.get",
      {{"scene", "default"}, {"sites", {"right_palm"}}})["sites"]["right_palm"]["position"];
  const Json added = a.result("constraint.add", {{"scene", "default"},
                                                 {"kind", "position"},
                                                 {"site", "right_palm"},
                                                 {"target", {{"position", hand}}}});
  const auto changed = b.notification("scene.changed");
  ASSERT_TRUE(changed);
  EXPECT_EQ((*changed)["params"]["what"], "constraint.add");
  // A drag of goal.move notifications: b sees frames with the hand following.
  const double x = hand[0], y = hand[1], z = hand[2];
  for (int i = 1; i <= 20; ++i) {
    a.client.send_json({{"jsonrpc", "2.0"},
                        {"method", "goal.move"},
                        {"params",
                         {{"scene", "default"},
                          {"constraint", added["constraint"]["id"]},
                          {"position", {x, y + 0.01 * i, z + 0.01 * i}}}}});
  }
  const Json done = a.result("goal.move", {{"scene", "default"},
                                           {"constraint", added["constraint"]["id"]},
                                           {"position", {x, y + 0.2, z + 0.2}}});
  const Json seen = b.result("pose.get", {{"scene", "default"}, {"sites", {"right_palm"}}});
  EXPECT_GE(seen["rev"].get<int>(), done["rev"].get<int>());
  const Json p = seen["sites"]["right_palm"]["position"];
  EXPECT_NEAR(p[1].get<double>(), y + 0.2, 2e-3);
  EXPECT_NEAR(p[2].get<double>(), z + 0.2, 2e-3);
  // /metrics times the server's part of each move that a solve took (coalesced ones included).
  const std::string metrics = test::http_get(server.port(), "/metrics").body;
  const auto at = metrics.find("\nstance_move_seconds_count ");
  ASSERT_NE(at, std::string::npos) << metrics;
  const long moves = std::atol(metrics.c_str() + at + 27);
  EXPECT_GE(moves, 2);
  EXPECT_LE(moves, 21);
}

}  // namespace
}  // namespace stance
