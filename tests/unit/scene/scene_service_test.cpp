// SceneService driven without a network: requests in, responses, notifications and frames out.
#include "scene/scene_service.hpp"
#include "scene/scene_store.hpp"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

#include "fake_peer.hpp"
#include "net/rpc.hpp"
#include "scene/scene.hpp"
#include "support/bvh_reader.hpp"
#include "timeline/playback.hpp"

namespace stance {
namespace {

using nlohmann::json;
using testing::FakePeer;
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("stance-scene-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

json offset(const json& p, double dx, double dy, double dz) {
  return {p[0].get<double>() + dx, p[1].get<double>() + dy, p[2].get<double>() + dz};
}

// One client: numbered requests, waits for each response.
struct Client {
  SceneService& service;
  std::shared_ptr<FakePeer> peer;
  int next_id = 1;

  Client(SceneService& s, std::uint64_t id) : service(s), peer(std::make_shared<FakePeer>(id)) {
    service.on_connect(peer);
  }
  json call(const std::string& method, json params = json::object()) {
    const int id = next_id++;
    service.on_request(peer, net::Request{id, false, method, std::move(params)});
    json r = peer->response(id);
    EXPECT_FALSE(r.is_null()) << method << " got no response";
    return r;
  }
  json result(const std::string& method, json params = json::object()) {
    json r = call(method, std::move(params));
    EXPECT_TRUE(r.contains("result")) << method << ": " << r.dump();
    return r.value("result", json());
  }
  void notify(const std::string& method, json params) {
    service.on_request(peer, net::Request{nullptr, true, method, std::move(params)});
  }
  json site(const std::string& name, const std::string& scene = "default") {
    return result("pose.get", {{"scene", scene}, {"sites", {name}}})["sites"][name]["position"];
  }
  /// Adds a position constraint on `site` (of the default scene) and returns its id.
  std::uint64_t add_goal(const std::string& site, const json& position) {
    return result("constraint.add", {{"scene", "default"},
                                     {"kind", "position"},
                                     {"site", site},
                                     {"target", {{"position", position}}}})["constraint"]["id"];
  }
  void move_goal(std::uint64_t constraint, const json& position) {
    notify("goal.move", {{"scene", "default"}, {"constraint", constraint}, {"position", position}});
  }
  /// A goal on the right palm where it is, then moved by (0, dy, dz) with a goal.move
  /// notification (not waited for); returns where it was moved to.
  json jump_hand_goal(double dy, double dz) {
    const json hand = site("right_palm");
    const json goal = offset(hand, 0.0, dy, dz);
    move_goal(add_goal("right_palm", hand), goal);
    return goal;
  }
};

// Waits (up to 30 s) until the scene's last solve is no longer one a cap cut short, that is until
// the scene has finished continuing it; returns that frame's solve report.
json settle(Client& c, const std::string& scene = "default") {
  json solve;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  do {
    solve = c.result("pose.get", {{"scene", scene}})["solve"];
    const std::string status = solve.value("status", "");
    if (status != "time_limit" && status != "iteration_limit") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  } while (std::chrono::steady_clock::now() < deadline);
  return solve;
}

double dist(const json& a, const json& b) {
  double s = 0;
  for (int i = 0; i < 3; ++i)
    s += (a[i].get<double>() - b[i].get<double>()) * (a[i].get<double>() - b[i].get<double>());
  return std::sqrt(s);
}

int error_code(const json& response) { return response["error"]["code"].get<int>(); }

std::unique_ptr<SceneService> make_service(const fs::path& dir) {
  SceneServiceConfig config;
  config.data_dir = dir;
  config.threads = 2;
  return std::make_unique<SceneService>(config);
}

class SceneServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fresh_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    service = make_service(dir);
  }
  void TearDown() override {
    service.reset();
    fs::remove_all(dir);
  }
  // A fresh service whose solves a cap of 5 iterations cuts short (the time cap does the same on
  // a slow machine, but not reproducibly), so that it settles them; counts its solves.
  void restart_with_capped_solves() {
    service.reset();
    fs::remove_all(dir);
    SceneServiceConfig config;
    config.data_dir = dir;
    config.solve_iterations = 5;
    config.max_settle_passes = 1000;
    config.on_solve = [this](double) { ++solves; };
    service = std::make_unique<SceneService>(config);
  }
  // Waits until the service has not solved for 300 ms (at most 30 s); returns the solves so far.
  int wait_until_quiet() {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    int seen = solves;
    auto quiet_since = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (solves != seen) {
        seen = solves;
        quiet_since = std::chrono::steady_clock::now();
      } else if (std::chrono::steady_clock::now() - quiet_since > std::chrono::milliseconds(300)) {
        break;
      }
    }
    return seen;
  }
  std::atomic<int> solves = 0;
  fs::path dir;
  std::unique_ptr<SceneService> service;
};

TEST_F(SceneServiceTest, StartsWithTheDefaultSceneAndDescribesItsFigure) {
  Client c(*service, 1);
  const json scenes = c.result("scene.list")["scenes"];
  ASSERT_EQ(scenes.size(), 1u);
  EXPECT_EQ(scenes[0]["id"], "default");
  const json fig = c.result("figure.describe", {{"scene", "default"}});
  EXPECT_EQ(fig["joints"].size(), 36u);
  EXPECT_EQ(fig["segments"].size(), 37u);
  EXPECT_EQ(fig["dof_order"].size(), 88u);
  EXPECT_NEAR(fig["total_mass"].get<double>(), 73.0, 1e-9);
  EXPECT_EQ(service->scene_count(), 1u);
  EXPECT_TRUE(service->hello()["capabilities"]["methods"].size() > 20);
}

TEST_F(SceneServiceTest, AReachMovesTheHandAndNotTheFeet) {
  Client c(*service, 1);
  const json left = c.site("left_ball"), right = c.site("right_ball");
  const json hand = c.site("right_palm");
  const json target = {hand[0].get<double>() - 0.1, hand[1].get<double>() + 0.3,
                       hand[2].get<double>() + 0.3};
  const json added = c.result("constraint.add", {{"scene", "default"},
                                                 {"kind", "position"},
                                                 {"site", "right_palm"},
                                                 {"target", {{"position", target}}}});
  EXPECT_EQ(added["constraint"]["site"], "right_palm");
  EXPECT_EQ(added["rev"], 1);
  EXPECT_LT(dist(c.site("right_palm"), target), 2e-3);
  EXPECT_LT(dist(c.site("left_ball"), left), 1e-3);
  EXPECT_LT(dist(c.site("right_ball"), right), 1e-3);
  EXPECT_TRUE(added["frame"]["balance"]["inside"].get<bool>());
}

TEST_F(SceneServiceTest, GoalMovesAreCoalescedAndTheFrameShowsTheLatest) {
  Client c(*service, 1);
  const json sub = c.result("frames.subscribe", {{"scene", "default"}});
  ASSERT_FALSE(c.peer->notification("frame").is_null());  // the current frame at once
  const json hand = c.site("right_palm");
  const std::uint64_t id = c.add_goal("right_palm", hand);
  json goal = hand;
  for (int i = 1; i <= 30; ++i) {
    goal = {hand[0].get<double>(), hand[1].get<double>() + 0.01 * i,
            hand[2].get<double>() + 0.005 * i};
    c.notify("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", goal}});
  }
  // A request after the notifications: answered once the moves before it are solved.
  const json last =
      c.call("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", goal}});
  ASSERT_TRUE(last.contains("result"))
      << last.dump() << c.call("pose.get", {{"scene", "default"}}).dump().substr(0, 100000);
  settle(c);
  EXPECT_LT(dist(c.site("right_palm"), goal), 2e-3);
  // Fewer solves than moves: revisions count solves.
  EXPECT_LE(last["result"]["rev"].get<int>(), 31);
  EXPECT_GE(last["result"]["rev"].get<int>(), 2);
  // A drag is one undo step.
  c.result("scene.undo", {{"scene", "default"}});
  EXPECT_LT(dist(c.site("right_palm"), hand), 2e-3);
  EXPECT_TRUE(sub.contains("subscription"));
}

TEST_F(SceneServiceTest, ASolveACapCutShortIsContinuedUntilTheGoalIsReached) {
  // Every solve of a 34 cm jump is cut short; the scene keeps solving.
  restart_with_capped_solves();
  Client c(*service, 1);
  Client watcher(*service, 2);
  watcher.result("frames.subscribe", {{"scene", "default"}});
  const json hand = c.site("right_palm");
  const json left = c.site("left_ball");
  const std::uint64_t id = c.add_goal("right_palm", hand);
  const json goal = {hand[0].get<double>(), hand[1].get<double>() + 0.3,
                     hand[2].get<double>() + 0.15};
  const json moved =
      c.result("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", goal}});
  const json solve = settle(c);
  EXPECT_EQ(solve["status"], "converged") << solve.dump();
  EXPECT_LT(dist(c.site("right_palm"), goal), 1e-3);
  EXPECT_LT(dist(c.site("left_ball"), left), 1e-3);
  // The passes continue the move's edit: its revision, a frame each.
  const json state = c.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(state["rev"], moved["rev"]);
  // The subscriber saw the figure arrive.
  json frame;
  while (true) {
    json f = watcher.peer->notification("frame", std::chrono::milliseconds(200));
    if (f.is_null()) break;
    frame = std::move(f);
  }
  ASSERT_FALSE(frame.is_null());
  EXPECT_EQ(frame["params"]["rev"], state["rev"]);
  EXPECT_GT(frame["params"]["seq"].get<std::uint64_t>(), 3u);
  EXPECT_EQ(frame["params"]["solve"]["status"], "converged");
  // The continuation belongs to the move: one undo goes back to before it.
  c.result("scene.undo", {{"scene", "default"}});
  EXPECT_LT(dist(c.site("right_palm"), hand), 1e-3);
}

TEST_F(SceneServiceTest, BendingTheTorsoShiftsTheHipsBackWhileBalanced) {
  Client c(*service, 1);
  const json pelvis = c.site("pelvis_centre");
  const json r = c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.785}});
  EXPECT_LT(c.site("pelvis_centre")[2].get<double>(), pelvis[2].get<double>() - 0.03);
  EXPECT_LT(r["frame"]["balance"]["error"].get<double>(), 2e-3);
  EXPECT_EQ(r["frame"]["solve"]["status"], "converged");
}

TEST_F(SceneServiceTest, EveryManipulationAnswersWithASolvedFrame) {
  Client c(*service, 1);
  const json s = {{"scene", "default"}};
  auto with = [&](json extra) {
    json p = s;
    p.update(extra);
    return p;
  };
  for (const auto& [method, params] : std::vector<std::pair<std::string, json>>{
           {"manipulate.rotate_pelvis", with({{"twist", 0.2}})},
           {"manipulate.move_com", with({{"delta", {0.0, -0.1, 0.0}}})},
           {"manipulate.move_foot", with({{"foot", "right"}, {"delta", {0.05, 0.0, 0.1}}})},
           {"manipulate.raise_heel", with({{"foot", "right"}, {"angle", 0.3}})},
           {"manipulate.reset", s},
           {"manipulate.rise_onto_toes", with({{"rise", 0.03}})},
           {"behavior.set", with({{"dominant_foot", "right"}, {"head_hold", true}})},
           {"pose.set", with({{"dofs", {{"elbow_left.flexion", 1.0}}}})}}) {
    const json r = c.result(method, params);
    ASSERT_TRUE(r.contains("frame")) << method;
    EXPECT_EQ(r["frame"]["q"].size(), 88u) << method;
    for (const auto& q : r["frame"]["q"]) EXPECT_TRUE(std::isfinite(q.get<double>())) << method;
  }
  EXPECT_EQ(c.result("behavior.get", s)["dominant_foot"], "right");
}

TEST_F(SceneServiceTest, MoveComToAPositionIsAbsolute) {
  Client c(*service, 1);
  const json s = {{"scene", "default"}};
  c.result("manipulate.move_com", {{"scene", "default"}, {"delta", {0.03, 0.0, 0.02}}});
  const json com = c.result("pose.get", s)["com"];
  // Wherever the balance point is now, a position puts the centre of mass there.
  const json goal = {-0.02, com[1], -0.01};
  const json r = c.result("manipulate.move_com", {{"scene", "default"}, {"position", goal}});
  EXPECT_NEAR(r["frame"]["com"][0].get<double>(), -0.02, 2e-3);
  EXPECT_NEAR(r["frame"]["com"][2].get<double>(), -0.01, 2e-3);
  EXPECT_NEAR(r["frame"]["com"][1].get<double>(), com[1].get<double>(), 5e-3);
  const json low = c.call("manipulate.move_com", {{"scene", "default"}, {"position", {0, 0, 0}}});
  EXPECT_EQ(low["error"]["data"]["field"], "position");
}

TEST_F(SceneServiceTest, BadRequestsGetTheirCodeAndChangeNothing) {
  Client c(*service, 1);
  const json before = c.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(error_code(c.call("no.such_method")), rpc::code::kMethodNotFound);
  EXPECT_EQ(error_code(c.call("scene.get", {{"scene", "nope"}})), rpc::code::kUnknownScene);
  json r = c.call("scene.get");
  EXPECT_EQ(error_code(r), rpc::code::kInvalidParams);
  EXPECT_EQ(r["error"]["data"]["field"], "scene");
  r = c.call("constraint.add", {{"scene", "default"},
                                {"kind", "position"},
                                {"site", "tail"},
                                {"target", {{"position", {0, 1, 0}}}}});
  EXPECT_EQ(error_code(r), rpc::code::kUnknownSite);
  EXPECT_EQ(r["error"]["data"]["field"], "site");
  r = c.call("constraint.add", {{"scene", "default"},
                                {"kind", "position"},
                                {"site", "right_palm"},
                                {"target", {{"position", {0, "high", 0}}}}});
  EXPECT_EQ(error_code(r), rpc::code::kInvalidParams);
  EXPECT_EQ(r["error"]["data"]["field"], "target.position[1]");
  r = c.call("manipulate.bend_torso", {{"scene", "default"}, {"forward", 1e300}});
  EXPECT_EQ(r["error"]["data"]["field"], "forward");
  r = c.call("manipulate.bend_torso", {{"scene", "default"}, {"forwards", 0.1}});
  EXPECT_EQ(r["error"]["data"]["field"], "forwards");
  EXPECT_EQ(error_code(c.call("goal.move", {{"scene", "default"}, {"constraint", 99}})),
            rpc::code::kUnknownConstraint);
  EXPECT_EQ(error_code(c.call("manipulate.reset", {{"scene", "default"}, {"rev", 7}})),
            rpc::code::kStaleRevision);
  EXPECT_EQ(error_code(c.call("scene.undo", {{"scene", "default"}})), rpc::code::kNothingToUndo);
  EXPECT_EQ(error_code(c.call("behavior.set",
                              {{"scene", "default"}, {"balance", {{"mode", "sideways"}}}})),
            rpc::code::kInvalidParams);
  EXPECT_EQ(error_code(
                c.call("pose.set", {{"scene", "default"}, {"dofs", {{"knee_left.flexion", 9.0}}}})),
            rpc::code::kInvalidParams);
  const json after = c.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(after["rev"], before["rev"]);
  EXPECT_EQ(after["posture"], before["posture"]);
  EXPECT_EQ(after["behaviors"], before["behaviors"]);
}

// Goal moves are applied in batches to one state: a move refused for its orientation leaves its
// (valid) position unapplied too, and the moves around it stand.
TEST_F(SceneServiceTest, ARefusedGoalMoveChangesNothingOfItsBatch) {
  Client c(*service, 1);
  const json hand = c.site("right_palm");
  const std::uint64_t id = c.add_goal("right_palm", hand);
  const json good = offset(hand, 0.0, 0.05, 0.05);
  c.move_goal(id, good);
  const json r = c.call("goal.move", {{"scene", "default"},
                                      {"constraint", id},
                                      {"position", offset(hand, 0.0, 0.3, 0.3)},
                                      {"orientation", {0.0, 0.0, 0.0, 5.0}}});
  EXPECT_EQ(error_code(r), rpc::code::kInvalidParams);
  EXPECT_EQ(r["error"]["data"]["field"], "orientation[3]");
  const json constraints = c.result("constraint.list", {{"scene", "default"}})["constraints"];
  ASSERT_EQ(constraints.size(), 1u);
  EXPECT_EQ(constraints[0]["target"]["position"], good);
}

// constraint.list names the revision its goals belong to, the one scene.get reports: a client (the
// load tester's anchor) can read where the goals are at a revision without the whole scene.
TEST_F(SceneServiceTest, ConstraintListReportsTheRevisionOfItsGoals) {
  Client c(*service, 1);
  const json hand = c.site("right_palm");
  const std::uint64_t id = c.add_goal("right_palm", hand);
  json list = c.result("constraint.list", {{"scene", "default"}});
  EXPECT_EQ(list["rev"], c.result("scene.get", {{"scene", "default"}})["rev"]);
  const std::uint64_t added = list["rev"];
  const json moved = offset(hand, 0.0, 0.02, 0.02);
  const json r =
      c.result("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", moved}});
  list = c.result("constraint.list", {{"scene", "default"}});
  EXPECT_EQ(list["rev"], r["rev"]);
  EXPECT_EQ(list["rev"].get<std::uint64_t>(), added + 1);
  EXPECT_EQ(list["constraints"][0]["target"]["position"], moved);
  EXPECT_EQ(list["rev"], c.result("scene.get", {{"scene", "default"}})["rev"]);
}

TEST_F(SceneServiceTest, UndoAndRedoRestoreEachState) {
  Client c(*service, 1);
  const json s = {{"scene", "default"}};
  const json q0 = c.result("scene.get", s)["posture"];
  c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.5}});
  const json q1 = c.result("scene.get", s)["posture"];
  c.result("scene.undo", s);
  EXPECT_EQ(c.result("scene.get", s)["posture"], q0);
  c.result("scene.redo", s);
  EXPECT_EQ(c.result("scene.get", s)["posture"], q1);
  EXPECT_EQ(c.result("scene.get", s)["rev"], 3);
}

TEST_F(SceneServiceTest, OtherClientsHearOfEditsAndGetFrames) {
  Client a(*service, 1), b(*service, 2);
  const json sub = b.result("frames.subscribe",
                            {{"scene", "default"}, {"max_hz", 30}, {"fields", {"q", "com"}}});
  ASSERT_FALSE(b.peer->notification("frame").is_null());
  a.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.3}});
  const json changed = b.peer->notification("scene.changed");
  ASSERT_FALSE(changed.is_null());
  EXPECT_EQ(changed["params"]["what"], "manipulate.bend_torso");
  EXPECT_EQ(changed["params"]["rev"], 1);
  const json frame = b.peer->notification("frame");
  ASSERT_FALSE(frame.is_null());
  EXPECT_EQ(frame["params"]["subscription"], sub["subscription"]);
  EXPECT_EQ(frame["params"]["rev"], 1);
  EXPECT_TRUE(frame["params"].contains("q"));
  EXPECT_FALSE(frame["params"].contains("support_polygon"));
  // The editor is not told of its own edit.
  EXPECT_TRUE(a.peer->notification("scene.changed", std::chrono::milliseconds(100)).is_null());
}

TEST_F(SceneServiceTest, SettlingStopsWhenAPassGainsLessThanOnePercent) {
  // A goal 3 m away cannot be reached: each pass meets the iteration cap, the energy levels off,
  // and the scene stops well before its 1000 passes instead of solving for ever.
  restart_with_capped_solves();
  Client c(*service, 1);
  const json hand = c.site("right_palm"), left = c.site("left_ball");
  const std::uint64_t id = c.add_goal("right_palm", hand);
  const int before = wait_until_quiet();
  c.move_goal(id, offset(hand, 0.0, 0.0, 3.0));
  const int passes = wait_until_quiet() - before;
  std::cout << "settle passes for an unreachable goal: " << passes << "\n";
  EXPECT_GE(passes, 2);
  EXPECT_LT(passes, 500);
  EXPECT_EQ(c.result("pose.get", {{"scene", "default"}})["solve"]["status"], "iteration_limit");
  // It got as far as the arm and the balance allow, the feet planted.
  EXPECT_GT(c.site("right_palm")[2].get<double>(), hand[2].get<double>() + 0.3);
  EXPECT_LT(dist(c.site("left_ball"), left), 1e-3);
}

TEST_F(SceneServiceTest, SettlingWaitsWhileTheTimelineIsShownAndResumesWhenFrozen) {
  // The live figure is the timeline's base: settling it while a seek shows the timeline would
  // change what the seek shows.
  restart_with_capped_solves();
  Client c(*service, 1);
  const json goal = c.jump_hand_goal(0.3, 0.15);  // solved, cut short, before the seek
  c.result("clock.seek", {{"scene", "default"}, {"t", 0.0}});
  const json shown = c.site("right_palm");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(c.site("right_palm"), shown);
  c.result("clock.freeze", {{"scene", "default"}});
  EXPECT_EQ(settle(c)["status"], "converged");
  EXPECT_LT(dist(c.site("right_palm"), goal), 1e-3);
}

TEST_F(SceneServiceTest, AnEditDuringSettlingStartsFromTheLiveFigureAndIsSettledInItsTurn) {
  restart_with_capped_solves();
  Client c(*service, 1);
  const json goal = c.jump_hand_goal(0.3, 0.15);
  const json bent = c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.3}});
  const json solve = settle(c);
  EXPECT_TRUE(solve["status"] == "converged" || solve["status"] == "minimum") << solve.dump();
  EXPECT_LT(dist(c.site("right_palm"), goal), 2e-3);
  EXPECT_EQ(c.result("scene.get", {{"scene", "default"}})["rev"], bent["rev"]);
}

TEST_F(SceneServiceTest, ADragIsAnnouncedWhenItStartsAndThenAtMostPerJournalFlush) {
  Client a(*service, 1), b(*service, 2);
  b.result("scene.get", {{"scene", "default"}});  // b is a member of the scene
  const json hand = a.site("right_palm");
  const std::uint64_t id = a.add_goal("right_palm", hand);
  ASSERT_FALSE(b.peer->notification("scene.changed").is_null());  // the constraint.add
  // 40 moves as notifications, 5 ms apart (200 ms), as a drag sends them.
  const auto start = std::chrono::steady_clock::now();
  for (int i = 1; i <= 40; ++i) {
    const json goal = {hand[0].get<double>(), hand[1].get<double>() + 0.004 * i,
                       hand[2].get<double>()};
    a.notify("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", goal}});
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // past the last journal flush
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<std::uint64_t> revs;
  while (true) {
    const json changed = b.peer->notification("scene.changed", std::chrono::milliseconds(50));
    if (changed.is_null()) break;
    EXPECT_EQ(changed["params"]["what"], "goal.move");
    revs.push_back(changed["params"]["rev"].get<std::uint64_t>());
  }
  // The start at once, then one per 50 ms flush at most, the last with the drag's newest rev.
  ASSERT_FALSE(revs.empty());
  EXPECT_LE(revs.size(), static_cast<std::size_t>(2 + seconds / 0.05));
  EXPECT_LT(revs.size(), 40u);
  EXPECT_TRUE(std::is_sorted(revs.begin(), revs.end()));
  const json state = a.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(revs.back(), state["rev"].get<std::uint64_t>());
  // A goal.move request (a drag's final commit) is announced with its own revision.
  const json moved =
      a.result("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", hand}});
  const json last = b.peer->notification("scene.changed");
  ASSERT_FALSE(last.is_null());
  EXPECT_EQ(last["params"]["rev"], moved["rev"]);
}

TEST_F(SceneServiceTest, FramesRespectMaxHz) {
  Client c(*service, 1);
  c.result("frames.subscribe", {{"scene", "default"}, {"max_hz", 4}, {"fields", {"com"}}});
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) {
    c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.01 * i}});
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int frames = 0;
  for (const json& m : c.peer->skipped) frames += m.value("method", "") == "frame";
  while (c.peer->pending() > 0) frames += c.peer->next().value("method", "") == "frame";
  EXPECT_LE(frames, static_cast<int>(seconds * 4) + 2);
  EXPECT_GE(frames, 1);
}

TEST_F(SceneServiceTest, ScenesAreCreatedWithTheirOwnFigureAndDeleted) {
  Client c(*service, 1);
  const json created = c.result(
      "scene.create",
      {{"name", "small"}, {"figure", {{"stature", 1.62}, {"mass", 58}, {"sex", "female"}}}});
  const std::string id = created["scene"];
  EXPECT_NEAR(c.result("figure.describe", {{"scene", id}})["total_mass"].get<double>(), 58.0, 1e-9);
  const json bad = c.call("scene.create", {{"figure", {{"stature", 7}}}});
  EXPECT_EQ(bad["error"]["data"]["field"], "figure.stature");
  EXPECT_EQ(c.result("scene.list")["scenes"].size(), 2u);
  c.result("scene.delete", {{"scene", id}});
  EXPECT_EQ(error_code(c.call("scene.get", {{"scene", id}})), rpc::code::kUnknownScene);
  EXPECT_FALSE(fs::exists(dir / "scenes" / id));
}

// With no threads of its own, the service runs on the context it is given (stance-server shares
// the network's): every solve on the thread running that context. Once the context has stopped,
// destroying the service journals the drag itself (goal moves are journaled in batches, not
// before each frame), so a restart finds the drag's last goal.
TEST_F(SceneServiceTest, OnAContextItDoesNotOwnItRunsThereAndJournalsWhenThatContextStops) {
  service.reset();
  boost::asio::io_context context;
  auto guard = boost::asio::make_work_guard(context);
  std::thread runner([&] { context.run(); });
  std::mutex mutex;
  std::set<std::thread::id> solved_on;
  SceneServiceConfig config;
  config.data_dir = dir;
  config.threads = 0;
  config.io_context = &context;
  config.on_solve = [&](double) {
    std::lock_guard lock(mutex);
    solved_on.insert(std::this_thread::get_id());
  };
  auto shared = std::make_unique<SceneService>(config);
  json goal;
  std::uint64_t constraint = 0;
  {
    Client c(*shared, 1);
    const json hand = c.site("right_palm");
    constraint = c.add_goal("right_palm", hand);
    for (int i = 1; i <= 5; ++i) {
      goal = offset(hand, 0.0, 0.02 * i, 0.01 * i);
      c.move_goal(constraint, goal);
    }
    settle(c);
    EXPECT_LT(dist(c.site("right_palm"), goal), 2e-3);
  }
  {
    std::lock_guard lock(mutex);
    EXPECT_EQ(solved_on, std::set<std::thread::id>{runner.get_id()});
  }
  guard.reset();
  context.stop();
  runner.join();
  shared.reset();  // the context is stopped: journals by itself, without waiting for a thread

  service = make_service(dir);
  Client c(*service, 2);
  const json constraints = c.result("constraint.list", {{"scene", "default"}})["constraints"];
  ASSERT_EQ(constraints.size(), 1u);
  EXPECT_LT(dist(constraints[0]["target"]["position"], goal), 1e-12) << constraints.dump();
}

// A shared context may keep running after the service is destroyed: what the service left
// queued on it (moves, continuation solves, a playing clock's ticks, a rate-limited frame) runs
// into a detached scene and touches nothing of the service (ASan's run of this suite would
// report a use after free). The moves it acknowledged are on disk.
TEST_F(SceneServiceTest, HandlersLeftOnASharedContextOutliveTheServiceHarmlessly) {
  service.reset();
  boost::asio::io_context context;
  auto guard = boost::asio::make_work_guard(context);
  std::thread runner([&] { context.run(); });
  SceneServiceConfig config;
  config.data_dir = dir;
  config.threads = 0;
  config.io_context = &context;
  config.solve_iterations = 5;  // every solve is cut short and continued
  config.max_settle_passes = 1000;
  auto shared = std::make_unique<SceneService>(config);
  json goal;
  {
    Client c(*shared, 1);
    // A second scene plays a long action, with a subscription its max_hz holds back.
    const std::string played = c.result("scene.create", {{"name", "played"}})["scene"];
    const json hand = c.site("right_palm");
    c.result("action.create", {{"scene", played},
                               {"kind", "reach"},
                               {"site", "left_palm"},
                               {"start", 0.0},
                               {"end", 30.0},
                               {"target", {{"position", offset(hand, -0.3, 0.2, 0.2)}}}});
    c.result("frames.subscribe", {{"scene", played}, {"max_hz", 0.5}, {"fields", {"q"}}});
    c.result("clock.play", {{"scene", played}, {"from", 0.0}});
    // The default scene is dragged, each solve continued.
    const std::uint64_t constraint = c.add_goal("right_palm", hand);
    for (int i = 1; i <= 200; ++i) {
      goal = offset(hand, 0.0, 0.001 * i, 0.001 * i);
      c.move_goal(constraint, goal);
    }
    c.call("goal.move", {{"scene", "default"}, {"constraint", constraint}, {"position", goal}});
    for (int i = 0; i < 50; ++i) c.move_goal(constraint, offset(goal, 0.0, 0.3, 0.0));
    shared.reset();  // from this thread while the runner goes on
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  guard.reset();
  context.stop();
  runner.join();

  service = make_service(dir);
  Client c(*service, 2);
  const json constraints = c.result("constraint.list", {{"scene", "default"}})["constraints"];
  ASSERT_EQ(constraints.size(), 1u);
  // The acknowledged move is on disk, or a later one that the journal caught.
  EXPECT_GE(constraints[0]["target"]["position"][1].get<double>(), goal[1].get<double>() - 1e-12);
}

// A request queued on a scene's strand behind the scene's deletion holds the deleted scene. The
// service destroyed before the request runs detaches that scene too, so the request, run by the
// shared context afterwards, does nothing: it would otherwise answer "unknown scene" through the
// destroyed service. The test runs the context itself, one handler at a time.
TEST_F(SceneServiceTest, ARequestQueuedBehindADeletionOutlivesTheServiceHarmlessly) {
  service.reset();
  boost::asio::io_context context;
  SceneServiceConfig config;
  config.data_dir = dir;
  config.threads = 0;
  config.io_context = &context;
  auto shared = std::make_unique<SceneService>(config);
  // A failed assertion returns early: the context must be stopped before the service goes.
  const std::unique_ptr<boost::asio::io_context, void (*)(boost::asio::io_context*)> stop(
      &context, [](boost::asio::io_context* c) { c->stop(); });
  auto peer = std::make_shared<FakePeer>(1);
  shared->on_connect(peer);
  shared->on_request(peer, net::Request{1, false, "scene.create", {{"name", "doomed"}}});
  context.poll();
  const json created = peer->response(1, std::chrono::seconds(1));
  ASSERT_TRUE(created.contains("result")) << created.dump();
  const std::string id = created["result"]["scene"];
  // Both go to the scene's strand before it runs: the deletion first, the pose.get behind it.
  shared->on_request(peer, net::Request{2, false, "scene.delete", {{"scene", id}}});
  shared->on_request(peer, net::Request{3, false, "pose.get", {{"scene", id}}});
  context.restart();                  // the poll above, out of work, stopped it
  ASSERT_EQ(context.poll_one(), 1u);  // the strand's first turn: the deletion alone
  const json deleted = peer->response(2, std::chrono::seconds(1));
  ASSERT_TRUE(deleted.contains("result")) << deleted.dump();
  EXPECT_EQ(deleted["result"]["deleted"], id);
  ASSERT_EQ(peer->pending(), 0u);  // the pose.get is still queued
  // The server's shutdown: the context stops, the service goes, the context runs what is left.
  context.stop();
  shared.reset();
  context.restart();
  context.poll();
  EXPECT_EQ(peer->pending(), 0u) << "a request ran on the destroyed service: "
                                 << peer->next(std::chrono::milliseconds(0)).dump();
}

TEST_F(SceneServiceTest, NoThreadsOfItsOwnAndNoContextIsRefused) {
  SceneServiceConfig config;
  config.data_dir = dir;
  config.threads = 0;
  EXPECT_THROW(SceneService{config}, std::invalid_argument);
}

TEST_F(SceneServiceTest, EveryAcknowledgedEditSurvivesARestartExactly) {
  json before;
  {
    Client c(*service, 1);
    c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.4}});
    c.result("constraint.add", {{"scene", "default"},
                                {"kind", "position"},
                                {"site", "left_palm"},
                                {"target", {{"position", {0.3, 1.2, 0.3}}}}});
    c.result("scene.create", {{"name", "second"}});
    before = c.result("scene.get", {{"scene", "default"}});
  }
  // No flush: as after a kill, only what was acknowledged is on disk.
  service.reset();
  service = make_service(dir);
  Client c(*service, 2);
  const json after = c.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(after["rev"], before["rev"]);
  EXPECT_EQ(after["posture"], before["posture"]);
  EXPECT_EQ(after["constraints"], before["constraints"]);
  EXPECT_EQ(after["behaviors"], before["behaviors"]);
  EXPECT_EQ(c.result("scene.list")["scenes"].size(), 2u);
}

// goal.move notifications are never acknowledged; the journal writer stores the drag within
// the 50 ms flush all the same, off the scene's threads, with no shutdown flush needed.
TEST_F(SceneServiceTest, ADragIsOnDiskWithinAFlushWithoutBeingAcknowledged) {
  Client c(*service, 1);
  const json hand = c.site("right_palm");
  const std::uint64_t id = c.add_goal("right_palm", hand);
  for (int i = 1; i <= 10; ++i) {
    const json goal = {hand[0].get<double>(), hand[1].get<double>() + 0.01 * i,
                       hand[2].get<double>()};
    c.notify("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", goal}});
  }
  const std::uint64_t rev = c.result("scene.get", {{"scene", "default"}})["rev"];
  const fs::path scene_dir = dir / "scenes" / "default";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  std::uint64_t stored = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (const auto state = SceneStore::load(scene_dir)) stored = (*state)["rev"];
    if (stored == rev) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(stored, rev);
}

TEST_F(SceneServiceTest, ATornLastRecordIsIgnored) {
  json good;
  {
    Client c(*service, 1);
    c.result("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.2}});
    good = c.result("scene.get", {{"scene", "default"}});
  }
  service.reset();
  {
    std::ofstream journal(dir / "scenes" / "default" / "journal.jsonl", std::ios::app);
    journal << R"({"name":"default","rev":99,"posture":{"q":[0.1,)";  // crash mid-write
  }
  service = make_service(dir);
  Client c(*service, 2);
  const json after = c.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(after["rev"], good["rev"]);
  EXPECT_EQ(after["posture"], good["posture"]);
}

// A scene.delete that a crash interrupted leaves the scene's directory renamed, not half
// removed: on start it is swept away and the scene is not restored.
TEST_F(SceneServiceTest, ADeletionInterruptedByACrashIsNeverRestored) {
  std::string id;
  {
    Client c(*service, 1);
    id = c.result("scene.create", {{"name", "doomed"}})["scene"];
    c.result("manipulate.bend_torso", {{"scene", id}, {"forward", 0.3}});
  }
  service.reset();
  // What remove() leaves between its rename and its remove_all: the whole scene, renamed.
  const fs::path renamed = dir / "scenes" / (std::string(SceneStore::kRemovedPrefix) + id);
  fs::rename(dir / "scenes" / id, renamed);
  ASSERT_TRUE(fs::exists(renamed / "snapshot.json"));
  service = make_service(dir);
  Client c(*service, 2);
  EXPECT_EQ(error_code(c.call("scene.get", {{"scene", id}})), rpc::code::kUnknownScene);
  EXPECT_EQ(c.result("scene.list")["scenes"].size(), 1u);
  EXPECT_FALSE(fs::exists(renamed));
}

// A drag's records that the journal writer cannot write (a full disk) are logged; the drag goes
// on, its moves are solved and framed, and the service stops cleanly.
TEST_F(SceneServiceTest, ADragOnAFullDiskGoesOnWithoutItsRecords) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this system";
  const fs::path scene_dir = dir / "scenes" / "default";
  std::uint64_t id = 0;
  json hand;
  {
    Client c(*service, 1);
    hand = c.site("right_palm");
    id = c.add_goal("right_palm", hand);
  }
  // The stored state (with the goal) becomes the snapshot; the journal a device that is full.
  service.reset();
  { std::ofstream(scene_dir / "snapshot.json") << SceneStore::load(scene_dir)->dump() << "\n"; }
  fs::remove(scene_dir / "journal.jsonl");
  fs::create_symlink("/dev/full", scene_dir / "journal.jsonl");
  service = make_service(dir);
  Client c(*service, 2);
  const std::uint64_t rev = c.result("scene.get", {{"scene", "default"}})["rev"];
  for (int i = 1; i <= 5; ++i) {
    const json goal = {hand[0].get<double>(), hand[1].get<double>() + 0.01 * i,
                       hand[2].get<double>()};
    c.notify("goal.move", {{"scene", "default"}, {"constraint", id}, {"position", goal}});
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // past journal flushes
  }
  service->flush();  // waits for the writer, whose failures are logged, not thrown
  const json state = c.result("scene.get", {{"scene", "default"}});
  EXPECT_GT(state["rev"].get<std::uint64_t>(), rev);  // the moves were solved all the same
  EXPECT_LT(dist(c.site("right_palm"),
                 json{hand[0].get<double>(), hand[1].get<double>() + 0.05, hand[2].get<double>()}),
            2e-3);
  service.reset();
  fs::remove(scene_dir / "journal.jsonl");
}

TEST_F(SceneServiceTest, AFullDiskRejectsTheEditInsteadOfAcknowledgingIt) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this system";
  Client c(*service, 1);
  const json before = c.result("scene.get", {{"scene", "default"}});
  // Recreate the service with the journal pointing at a device that is always full.
  service.reset();
  const fs::path journal = dir / "scenes" / "default" / "journal.jsonl";
  service = make_service(dir);
  service.reset();
  fs::remove(journal);
  fs::create_symlink("/dev/full", journal);
  service = make_service(dir);
  Client d(*service, 2);
  const json r = d.call("manipulate.bend_torso", {{"scene", "default"}, {"forward", 0.5}});
  ASSERT_TRUE(r.contains("error")) << r.dump();
  EXPECT_EQ(error_code(r), rpc::code::kStorageFailed);
  const json after = d.result("scene.get", {{"scene", "default"}});
  EXPECT_EQ(after["rev"], before["rev"]);
  EXPECT_EQ(after["posture"], before["posture"]);
  service.reset();
  fs::remove(journal);
}

TEST_F(SceneServiceTest, AnActionPlaysOnTheClockAndSeeksDeterministically) {
  Client c(*service, 1);
  const json s = {{"scene", "default"}};
  auto with = [&](json extra) {
    json p = s;
    p.update(extra);
    return p;
  };
  const json hand = c.site("right_palm");
  const json target = {hand[0], hand[1].get<double>() + 0.3, hand[2].get<double>() + 0.25};
  const json made = c.result("action.create", with({{"kind", "reach"},
                                                    {"site", "right_palm"},
                                                    {"start", 0.0},
                                                    {"end", 0.5},
                                                    {"target", {{"position", target}}}}));
  const int id = made["action"]["id"];
  EXPECT_NEAR(made["duration"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(c.result("action.list", s)["actions"].size(), 1u);
  // Creating an action does not move the interactive posture.
  EXPECT_LT(dist(c.site("right_palm"), hand), 1e-9);
  // Seek to the end: the hand is at the target; to the middle: part way.
  c.result("clock.seek", with({{"t", 0.5}}));
  EXPECT_LT(dist(c.site("right_palm"), target), 5e-3);
  const json mid1 = c.result("clock.seek", with({{"t", 0.25}}))["frame"]["q"];
  EXPECT_GT(dist(c.site("right_palm"), hand), 0.05);
  // Playing to the end and seeking back gives the same posture, bit for bit.
  c.result("frames.subscribe", with({{"max_hz", 60}, {"fields", {"q"}}}));
  const json played = c.result("clock.play", with({{"from", 0.0}}));
  EXPECT_TRUE(played["clock"]["playing"].get<bool>());
  const json stopped = c.peer->notification("scene.changed", std::chrono::seconds(5));
  ASSERT_FALSE(stopped.is_null());
  EXPECT_EQ(stopped["params"]["what"], "clock.stopped");
  const json mid2 = c.result("clock.seek", with({{"t", 0.25}}))["frame"]["q"];
  EXPECT_EQ(mid1, mid2);
  // Frames while playing carried increasing times up to the end. (The first frame is the
  // subscription's own, of t = 0.25; the play's frame of t = 0 may have been replaced by a newer
  // one under max_hz, as a slow subscriber's frames are.)
  std::vector<double> times;
  for (const json& m : c.peer->skipped) {
    if (m.value("method", "") == "frame") times.push_back(m["params"]["t"]);
  }
  ASSERT_FALSE(times.empty());
  EXPECT_NEAR(times.front(), 0.25, 1e-12);
  const std::vector<double> played_times(times.begin() + 1, times.end());
  EXPECT_GE(played_times.size(), 3u);
  EXPECT_TRUE(std::is_sorted(played_times.begin(), played_times.end()));
  EXPECT_NEAR(played_times.back(), 0.5, 1e-9);
  // Back to interactive posing: the posture before the timeline.
  c.result("clock.freeze", s);
  EXPECT_LT(dist(c.site("right_palm"), hand), 1e-9);
  // Edits of the timeline: update, errors, delete, undo.
  EXPECT_EQ(c.result("action.update", with({{"action", id}, {"end", 1.0}}))["duration"], 1.0);
  EXPECT_EQ(error_code(c.call("action.update", with({{"action", 77}, {"end", 1.0}}))),
            rpc::code::kUnknownAction);
  const json bad = c.call("action.create", with({{"kind", "reach"},
                                                 {"site", "right_palm"},
                                                 {"start", 1.0},
                                                 {"end", 0.5},
                                                 {"target", {{"position", target}}}}));
  EXPECT_EQ(error_code(bad), rpc::code::kInvalidParams);
  c.result("action.delete", with({{"action", id}}));
  EXPECT_EQ(c.result("action.list", s)["actions"].size(), 0u);
  c.result("scene.undo", s);
  EXPECT_EQ(c.result("action.list", s)["actions"].size(), 1u);
}

TEST_F(SceneServiceTest, MacrosMakeEditableActionsAndTheSceneExportsBvh) {
  Client c(*service, 1);
  const json step = c.result("macro.step", {{"scene", "default"},
                                            {"foot", "right"},
                                            {"direction", "front"},
                                            {"distance", 0.3},
                                            {"start", 0.0},
                                            {"duration", 2.0}});
  EXPECT_EQ(step["actions"].size(), 5u);
  EXPECT_NEAR(step["duration"].get<double>(), 2.0, 1e-9);
  const json turn = c.result(
      "macro.turn", {{"scene", "default"}, {"angle", 0.5}, {"start", 2.0}, {"duration", 2.0}});
  EXPECT_GE(turn["actions"].size(), 5u);
  const json shift =
      c.result("macro.shift_weight",
               {{"scene", "default"}, {"foot", "left"}, {"start", 4.0}, {"duration", 1.0}});
  EXPECT_EQ(shift["actions"].size(), 1u);
  EXPECT_EQ(error_code(c.call("macro.step",
                              {{"scene", "default"}, {"foot", "right"}, {"direction", "up"}})),
            rpc::code::kInvalidParams);
  // After the step the right foot is 0.3 m further forward.
  const json before = c.site("right_ball");
  c.result("clock.seek", {{"scene", "default"}, {"t", 2.0}});
  EXPECT_NEAR(c.site("right_ball")[2].get<double>() - before[2].get<double>(), 0.3, 0.01);
  const json bvh =
      c.result("scene.export",
               {{"scene", "default"}, {"format", "bvh"}, {"fps", 10}, {"from", 0}, {"to", 2}});
  EXPECT_EQ(bvh["frames"], 21);
  const std::string text = bvh["text"];
  EXPECT_EQ(text.rfind("HIERARCHY", 0), 0u);
  EXPECT_NE(text.find("Frames: 21"), std::string::npos);
  EXPECT_NE(text.find("Frame Time: 0.1"), std::string::npos);
  EXPECT_EQ(error_code(c.call("scene.export", {{"scene", "default"}, {"format", "fbx"}})),
            rpc::code::kInvalidParams);

  // The export is the timeline played from the scene's posture: read back with the tests' own
  // BVH reader (not the exporter's code), every joint is within 1 mm of the solver's frame at
  // that time, and the motion is the step (the right ankle ends 0.3 m further forward).
  json state = c.result("scene.get", {{"scene", "default"}});
  for (const char* key : {"id", "frame", "undo", "redo"}) state.erase(key);
  const auto figure = scene_figure(HumanParameters{});
  const Model& model = figure->model;
  const SceneState played = state_from_json(model, state);
  Data base(model);
  apply_posture(model, played.posture, base);
  Playback playback(model, base, played.behaviors);
  const testing::Bvh read = testing::parse_bvh(text);
  ASSERT_EQ(read.frames, 21);
  const int ankle = model.joint_id("ankle_right");
  double worst = 0.0;
  Vec3 ankle_first, ankle_last;
  for (int f = 0; f < read.frames; ++f) {
    const Data& solved = evaluate(playback, played.timeline, f / 10.0).data;
    const testing::BvhPose pose = testing::pose_bvh(read, f);
    for (int j = 0; j < model.njoints(); ++j) {
      const Vec3 p = pose.p[read.node(model.joint_names[j])];
      worst = std::max(worst, (p - solved.p_WJ[j]).norm());
      if (j == ankle) (f == 0 ? ankle_first : ankle_last) = p;
    }
  }
  EXPECT_LE(worst, 1e-3);
  EXPECT_NEAR(ankle_last.z() - ankle_first.z(), 0.3, 0.01);
}

}  // namespace
}  // namespace stance
