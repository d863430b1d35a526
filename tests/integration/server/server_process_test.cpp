// The stance-server program over real sockets: the methods a client uses, their error paths,
// several clients on one scene, and crash safety (SIGKILL, restart, every acknowledged edit
// present).
#include <filesystem>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "support/server_process.hpp"
#include "support/ws_client.hpp"

namespace stance {
namespace {

namespace fs = std::filesystem;
using test::Json;
using test::ServerProcess;
using test::WsClient;

fs::path temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("stance-it-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

struct Connected {
  WsClient client;
  Json hello;
  explicit Connected(const ServerProcess& server) {
    const auto hs = client.connect(server.url());
    EXPECT_TRUE(hs.accepted) << hs.status << " " << hs.body;
    hello = client.receive_until_method("server.hello").value_or(Json());
  }
  // Notifications read while waiting for responses, oldest first.
  std::vector<Json> seen;
  // The next notification `method`, from those already read or from the socket.
  std::optional<Json> notification(std::string_view method) {
    for (auto it = seen.begin(); it != seen.end(); ++it) {
      if (it->value("method", "") == method) {
        Json m = std::move(*it);
        seen.erase(it);
        return m;
      }
    }
    return client.receive_until_method(method);
  }
  Json result(std::string_view method, const Json& params = Json::object()) {
    const auto r = client.call(method, params, test::Milliseconds(-1), &seen);
    EXPECT_TRUE(r && r->contains("result")) << method << ": " << (r ? r->dump() : "no answer");
    return r && r->contains("result") ? (*r)["result"] : Json();
  }
  int error(std::string_view method, const Json& params = Json::object()) {
    const auto r = client.call(method, params);
    EXPECT_TRUE(r && r->contains("error")) << method << ": " << (r ? r->dump() : "no answer");
    return r && r->contains("error") ? (*r)["error"]["code"].get<int>() : 0;
  }
};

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
  Connected c(server);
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
  Connected a(server), b(server);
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
  EXPECT_EQ(a.error("scene.get", {{"scene", "nowhere"}}), -32001);
  EXPECT_EQ(a.error("teleport", {{"scene", "default"}}), -32601);
  // Nothing changed, and another client is served as before.
  const Json after = b.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(after["rev"], before["rev"]);
  EXPECT_EQ(after["posture"], before["posture"]);
  EXPECT_EQ(b.result("manipulate.rotate_pelvis", {{"scene", "default"}, {"twist", 0.1}})["rev"], 1);
}

TEST_F(ServerProcessTest, AnEditByOneClientReachesTheOthers) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string());
  ASSERT_TRUE(server.started()) << server.output();
  Connected a(server), b(server);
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
}

// Edits, SIGKILL at a random moment, restart: every acknowledged edit is present.
TEST_F(ServerProcessTest, EveryAcknowledgedEditSurvivesSigkill) {
  std::mt19937 rng(1991);
  int acknowledged_rev = 0;
  Json acknowledged_posture;
  for (int round = 0; round < 5; ++round) {
    ServerProcess server(STANCE_SERVER_BINARY, dir.string());
    ASSERT_TRUE(server.started()) << server.output();
    Connected c(server);
    const Json state = c.result("scene.get", {{"scene", "default"}});
    ASSERT_EQ(state["rev"].get<int>(), acknowledged_rev) << "round " << round;
    if (round > 0) EXPECT_EQ(state["posture"], acknowledged_posture) << "round " << round;
    // Edits as fast as they are answered, killed after a random number of them, with one more
    // sent and not yet answered when the kill comes.
    const int edits = 3 + static_cast<int>(rng() % 8);
    for (int i = 0; i < edits; ++i) {
      const Json r = c.result("manipulate.bend_torso",
                              {{"scene", "default"}, {"forward", 0.05 * ((round * 7 + i) % 12)}});
      acknowledged_rev = r["rev"];
    }
    acknowledged_posture = c.result("scene.get", {{"scene", "default"}})["posture"];
    c.client.send_request(999, "manipulate.rotate_pelvis", {{"scene", "default"}, {"twist", 0.2}});
    std::this_thread::sleep_for(std::chrono::microseconds(rng() % 3000));
    server.kill();
    // The unanswered edit may or may not have been stored; if it was, it is the newest.
    ServerProcess peek(STANCE_SERVER_BINARY, dir.string());
    ASSERT_TRUE(peek.started()) << peek.output();
    Connected p(peek);
    const Json now = p.result("scene.get", {{"scene", "default"}});
    ASSERT_GE(now["rev"].get<int>(), acknowledged_rev);
    ASSERT_LE(now["rev"].get<int>(), acknowledged_rev + 1);
    if (now["rev"].get<int>() == acknowledged_rev) {
      EXPECT_EQ(now["posture"], acknowledged_posture);
    }
    acknowledged_rev = now["rev"];
    acknowledged_posture = now["posture"];
    peek.kill();
  }
}

}  // namespace
}  // namespace stance
