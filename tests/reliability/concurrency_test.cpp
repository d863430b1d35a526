// The server's concurrency, in one process so that ThreadSanitizer sees every thread: the real
// transport (net::Server, its I/O threads) in front of the real SceneService (its solver
// threads), and client threads that join scenes, edit, drag with coalesced goal.move
// notifications, subscribe to frames, undo, play the clock, create and delete scenes, and
// disconnect abruptly — all at once. Afterwards every scene answers, every client's requests
// were each answered exactly once, and the frames each client saw carry non-decreasing
// sequence numbers per subscription.
//
// scripts/test.sh runs this under TSan (build-tsan) as well as in the normal builds.
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "net/metrics.hpp"
#include "net/server.hpp"
#include "scene/scene_service.hpp"
#include "support/rpc_session.hpp"
#include "support/sanitizers.hpp"

namespace stance {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::Json;
using test::WsClient;

struct Tally {
  std::atomic<long> requests = 0, answered = 0, errors = 0, frames = 0, disconnects = 0;
  std::atomic<long> out_of_order = 0, unanswered = 0, duplicate_answers = 0;
};

// One client's life: a few hundred random operations on a random scene, then (sometimes) an
// abrupt disconnect instead of a close.
void client_life(std::uint16_t port, const std::vector<std::string>& scenes, std::uint64_t seed,
                 int operations, Tally& tally) {
  std::mt19937_64 rng(seed);
  WsClient c(5000ms);
  if (!c.connect("ws://127.0.0.1:" + std::to_string(port) + "/ws").accepted) {
    ++tally.errors;
    return;
  }
  const std::string scene = scenes[rng() % scenes.size()];
  std::map<std::int64_t, int> answers;              // request id -> responses seen
  std::map<std::uint64_t, std::uint64_t> last_seq;  // subscription -> last frame seq
  std::int64_t next_id = 1;
  std::optional<std::int64_t> constraint;
  const auto absorb = [&](const Json& m) {
    if (m.contains("id") && !m["id"].is_null()) {
      const int seen = ++answers[m["id"].get<std::int64_t>()];
      ++tally.answered;
      if (seen > 1) ++tally.duplicate_answers;
      if (m.contains("error") && m["error"]["code"] != -32005 && m["error"]["code"] != -32010) {
        ++tally.errors;  // stale revisions and empty undo stacks are expected in a race
      }
    } else if (m.value("method", "") == "frame") {
      ++tally.frames;
      const auto sub = m["params"]["subscription"].get<std::uint64_t>();
      const auto seq = m["params"]["seq"].get<std::uint64_t>();
      auto [it, fresh] = last_seq.emplace(sub, seq);
      if (!fresh) {
        if (seq < it->second) ++tally.out_of_order;
        it->second = seq;
      }
    }
  };
  // Requests are sent and their answers collected as they come (several may be in flight).
  const auto send = [&](std::string_view method, Json params) {
    params["scene"] = scene;
    const std::int64_t id = next_id++;
    ++tally.requests;
    answers[id] = 0;
    c.send_request(id, method, params);
    return id;
  };
  const auto wait_for = [&](std::int64_t id) -> Json {
    while (true) {
      const auto m = c.receive_json(5000ms);
      if (!m) return Json();
      absorb(*m);
      if (m->contains("id") && (*m)["id"] == id) return *m;
    }
  };
  const Json added =
      wait_for(send("constraint.add", {{"kind", "position"},
                                       {"site", rng() % 2 ? "right_palm" : "left_palm"},
                                       {"target", {{"position", {0.3, 1.2, 0.3}}}}}));
  if (added.contains("result")) constraint = added["result"]["constraint"]["id"];
  for (int i = 0; i < operations; ++i) {
    const int pick = static_cast<int>(rng() % 100);
    const double u = static_cast<double>(rng() % 1000) / 1000.0;
    if (pick < 40 && constraint) {
      // A burst of notifications: coalesced by the scene's strand.
      for (int k = 0; k < 5; ++k) {
        c.send_json({{"jsonrpc", "2.0"},
                     {"method", "goal.move"},
                     {"params",
                      {{"scene", scene},
                       {"constraint", *constraint},
                       {"position", {0.2 + 0.2 * u, 1.0 + 0.01 * k, 0.3}}}}});
      }
    } else if (pick < 50) {
      send("frames.subscribe", {{"max_hz", 30 + 90 * u}});
    } else if (pick < 60) {
      send("manipulate.bend_torso", {{"forward", 0.5 * u}});
    } else if (pick < 65) {
      send("scene.undo", Json::object());
    } else if (pick < 70) {
      send("clock.play", {{"from", 0.0}});
    } else if (pick < 75) {
      send("clock.freeze", Json::object());
    } else if (pick < 85) {
      send("pose.get", {{"sites", {"right_palm"}}});
    } else {
      send("scene.get", Json::object());
    }
    // Read whatever has arrived without waiting long.
    while (const auto m = c.receive_json(1ms)) absorb(*m);
  }
  // Collect every answer still owed (frames may interleave). A loaded machine (the sanitizers,
  // CI's two shared cores) answers a scene's backlog slowly, so the limit is on silence, not on
  // the total: an answer lost for good shows as 10 s without any answer while some are owed.
  const auto owed = [&] {
    return std::any_of(answers.begin(), answers.end(), [](const auto& a) { return a.second == 0; });
  };
  auto last_answer = std::chrono::steady_clock::now();
  while (owed() && std::chrono::steady_clock::now() - last_answer < 10s) {
    const auto m = c.receive_json(200ms);
    if (!m) continue;
    if (m->contains("id")) last_answer = std::chrono::steady_clock::now();
    absorb(*m);
  }
  for (const auto& [id, n] : answers) tally.unanswered += n == 0 ? 1 : 0;
  if (rng() % 2) {
    c.disconnect();
    ++tally.disconnects;
  } else {
    c.close();
  }
}

// Run both ways the server can be built: the scenes on solver threads of their own, and on the
// network threads (the context shared, the default of stance-server).
class ConcurrencyTest : public ::testing::TestWithParam<bool> {};

TEST_P(ConcurrencyTest, ManyClientsOnSeveralThreadsAtOnce) {
  const bool shared = GetParam();
  const fs::path dir = test::temp_dir(shared ? "concurrency-shared" : "concurrency");
  {
    net::Metrics metrics;
    boost::asio::io_context context;
    SceneServiceConfig sc;
    sc.data_dir = dir;
    sc.threads = shared ? 0 : 2;
    sc.io_context = shared ? &context : nullptr;
    sc.on_solve = [&metrics](double s) { metrics.solve_seconds.observe(s); };
    sc.on_move = [&metrics](double s) { metrics.move_seconds.observe(s); };
    sc.on_error = [&metrics](int code) { metrics.count_error(code); };
    SceneService service(sc);
    net::ServerConfig nc;
    nc.port = 0;
    nc.threads = 2;
    nc.rate_limit_per_second = 0;
    std::optional<net::Server> storage;
    if (shared) {
      storage.emplace(nc, service, metrics, context);
    } else {
      storage.emplace(nc, service, metrics);
    }
    net::Server& server = *storage;
    server.start();

    std::vector<std::string> scenes = {"default"};
    {
      test::RpcSession admin("ws://127.0.0.1:" + std::to_string(server.port()) + "/ws");
      for (int i = 0; i < 3; ++i) scenes.push_back(admin.result("scene.create")["scene"]);
    }
    Tally tally;
    constexpr int kThreads = 6, kClientsEach = 4;
    // Under a sanitizer each operation costs 10x as much (the shared run took 141 s under ASan with
    // 200, the longest test of the test command's ASan pass): fewer there, all 200 in Release.
    constexpr int kOperations = test::kSanitized ? 60 : 200;
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int k = 0; k < kClientsEach; ++k) {
          client_life(server.port(), scenes, 1000 * t + k, kOperations, tally);
        }
      });
    }
    // Meanwhile scenes come and go.
    std::thread churn([&] {
      test::RpcSession admin("ws://127.0.0.1:" + std::to_string(server.port()) + "/ws");
      for (int i = 0; i < 10; ++i) {
        const Json made = admin.result("scene.create");
        admin.result("manipulate.bend_torso", {{"scene", made["scene"]}, {"forward", 0.2}});
        admin.result("scene.delete", {{"scene", made["scene"]}});
      }
    });
    for (auto& t : threads) t.join();
    churn.join();

    {
      test::RpcSession after("ws://127.0.0.1:" + std::to_string(server.port()) + "/ws");
      for (const std::string& s : scenes) {
        EXPECT_EQ(after.result("scene.get", {{"scene", s}})["id"], s);
      }
      EXPECT_EQ(after.result("scene.list")["scenes"].size(), scenes.size());
      after.client.close();
    }
    EXPECT_EQ(tally.errors, 0);
    EXPECT_EQ(tally.unanswered, 0);
    EXPECT_EQ(tally.duplicate_answers, 0);
    EXPECT_EQ(tally.out_of_order, 0);
    EXPECT_GT(tally.frames, 0);
    std::cout << "reliability-result concurrency" << (shared ? "_shared" : "")
              << " clients=" << kThreads * kClientsEach << " threads=" << kThreads
              << " requests=" << tally.requests << " answered=" << tally.answered
              << " frames=" << tally.frames << " abrupt_disconnects=" << tally.disconnects
              << " errors=" << tally.errors << std::endl;
    server.stop();
    service.flush();
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Threads, ConcurrencyTest, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& param) {
                           return param.param ? "SharedWithTheNetwork" : "SolverThreadsOfTheirOwn";
                         });

}  // namespace
}  // namespace stance
