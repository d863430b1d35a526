// Crash and restart: a client edits several scenes (posing them, creating and deleting scenes)
// as fast as the server answers while another thread kills the server with SIGKILL at a random
// moment; before each restart the data directory is checked for torn files, and after it every
// acknowledged edit must be present: each scene at its acknowledged revision with its
// acknowledged posture, or one revision further when an edit of it was in flight, created and
// deleted scenes as acknowledged.
//
// STANCE_CRASH_KILLS sets the number of kills (default 20; the long version runs 200). The test
// prints one line `reliability-result crash_loop kills=... edits_acknowledged=... lost=0 ...`.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "support/rpc_session.hpp"
#include "support/server_process.hpp"

namespace stance {
namespace {

namespace fs = std::filesystem;
using test::Json;
using test::RpcSession;
using test::ServerProcess;

int kills_wanted() {
  const char* text = std::getenv("STANCE_CRASH_KILLS");
  const int n = text != nullptr ? std::atoi(text) : 0;
  return n > 0 ? n : 20;
}

// What the client knows to be stored: per scene, the acknowledged revision and, once read back,
// the posture at that revision.
struct Known {
  int rev = 0;
  std::optional<Json> posture;
};

// The one request sent and not yet answered when the server died.
struct InFlight {
  enum class Kind { kEdit, kCreate, kDelete } kind = Kind::kEdit;
  std::string scene;  // edited or deleted scene (empty for a create)
};

// The files of every scene: a snapshot must always parse, and every complete journal line must;
// only the last line may be unfinished (the write a kill interrupted, never acknowledged).
struct FileCheck {
  int torn_files = 0;
  int unfinished_tails = 0;
  std::string problems;
};

FileCheck check_files(const fs::path& data_dir) {
  FileCheck out;
  const fs::path scenes = data_dir / "scenes";
  if (!fs::exists(scenes)) return out;
  for (const auto& dir : fs::directory_iterator(scenes)) {
    if (!dir.is_directory() || dir.path().filename().string().starts_with(".removed-")) continue;
    const fs::path snapshot = dir.path() / "snapshot.json";
    if (fs::exists(snapshot)) {
      std::ifstream in(snapshot);
      std::stringstream text;
      text << in.rdbuf();
      if (!Json::accept(text.str())) {
        ++out.torn_files;
        out.problems += snapshot.string() + " does not parse\n";
      }
    }
    const fs::path journal = dir.path() / "journal.jsonl";
    if (!fs::exists(journal)) continue;
    std::ifstream in(journal, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    const std::string all = text.str();
    std::size_t at = 0;
    while (at < all.size()) {
      const std::size_t end = all.find('\n', at);
      if (end == std::string::npos) {
        ++out.unfinished_tails;
        break;
      }
      if (!Json::accept(all.substr(at, end - at))) {
        ++out.torn_files;
        out.problems += journal.string() + ": a complete line does not parse\n";
      }
      at = end + 1;
    }
  }
  return out;
}

class CrashLoopTest : public ::testing::Test {
 protected:
  void SetUp() override { dir = test::temp_dir("crash-loop"); }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(CrashLoopTest, EveryAcknowledgedEditSurvivesRandomKills) {
  const int kills = kills_wanted();
  const std::uint64_t seed = 1991;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  std::map<std::string, Known> known = {{"default", {}}};
  long edits_acknowledged = 0, requests_in_flight_at_kill = 0, in_flight_stored = 0;
  int torn_files = 0, unfinished_tails = 0, lost = 0;
  std::optional<InFlight> in_flight;  // the request the last kill interrupted
  const auto random_scene = [&] {
    auto it = known.begin();
    std::advance(it, static_cast<long>(rng() % known.size()));
    return it->first;
  };
  for (int kill = 0; kill <= kills; ++kill) {
    ServerProcess server(STANCE_SERVER_BINARY, dir.string());
    ASSERT_TRUE(server.started()) << "restart " << kill << ": " << server.output();
    RpcSession c(server.url());
    // After a restart: every acknowledged edit is there.
    if (kill > 0) {
      std::map<std::string, Json> stored;  // scene id -> its state (scene.get)
      const Json list = c.result("scene.list");
      for (const Json& s : list["scenes"]) {
        stored[s["id"]] = c.result("scene.get", {{"scene", s["id"]}});
      }
      for (auto it = known.begin(); it != known.end();) {
        const auto found = stored.find(it->first);
        const bool deleting = in_flight && in_flight->kind == InFlight::Kind::kDelete &&
                              in_flight->scene == it->first;
        if (found == stored.end()) {
          if (deleting) {
            ++in_flight_stored;  // the deletion in flight was stored
          } else {
            ++lost;
            std::string files;
            for (const auto& d : fs::directory_iterator(dir / "scenes")) {
              files += " " + d.path().filename().string();
            }
            ADD_FAILURE() << "kill " << kill << ": acknowledged scene " << it->first
                          << " is gone; the data directory holds" << files << "; the server said:\n"
                          << server.output();
          }
          it = known.erase(it);
          continue;
        }
        const int rev = (found->second)["rev"];
        const bool editing =
            in_flight && in_flight->kind == InFlight::Kind::kEdit && in_flight->scene == it->first;
        if (rev == it->second.rev) {
          if (it->second.posture && (found->second)["posture"] != *it->second.posture) {
            ++lost;
            ADD_FAILURE() << "kill " << kill << ": scene " << it->first << " at rev " << rev
                          << " has another posture than acknowledged";
          }
        } else if (editing && rev == it->second.rev + 1) {
          ++in_flight_stored;  // the edit in flight was stored before the kill
        } else {
          ++lost;
          ADD_FAILURE() << "kill " << kill << ": scene " << it->first << " is at rev " << rev
                        << ", acknowledged " << it->second.rev;
        }
        it->second = Known{rev, (found->second)["posture"]};
        stored.erase(found);
        ++it;
      }
      // A scene the client does not know can only be the one whose creation was in flight.
      const bool creating = in_flight && in_flight->kind == InFlight::Kind::kCreate;
      EXPECT_LE(stored.size(), creating ? 1u : 0u) << "kill " << kill;
      for (const auto& [id, state] : stored) {
        known[id] = Known{state["rev"], state["posture"]};
        ++in_flight_stored;
      }
      in_flight.reset();
    }
    if (kill == kills) break;
    // Edits until the kill.
    // Joined when the round ends, however it ends.
    std::jthread killer([&, delay = 20 + static_cast<int>(rng() % 400)] {
      std::this_thread::sleep_for(std::chrono::milliseconds(delay));
      server.kill();
    });
    for (;;) {
      const double pick = static_cast<double>(rng() % 1000) / 1000.0;
      const std::string scene = random_scene();
      InFlight next;
      Json params = {{"scene", scene}};
      std::string method;
      if (pick < 0.06 && known.size() < 6) {
        next = {InFlight::Kind::kCreate, ""};
        method = "scene.create";
        params = Json::object();
      } else if (pick < 0.10 && scene != "default") {
        next = {InFlight::Kind::kDelete, scene};
        method = "scene.delete";
      } else if (pick < 0.55) {
        next = {InFlight::Kind::kEdit, scene};
        method = "manipulate.bend_torso";
        params["forward"] = 0.6 * static_cast<double>(rng() % 1000) / 1000.0 - 0.1;
        params["lateral"] = 0.2 * static_cast<double>(rng() % 1000) / 1000.0 - 0.1;
      } else if (pick < 0.8) {
        next = {InFlight::Kind::kEdit, scene};
        method = "manipulate.rotate_pelvis";
        params["twist"] = 0.4 * static_cast<double>(rng() % 1000) / 1000.0 - 0.2;
      } else {
        next = {InFlight::Kind::kEdit, scene};
        method = "pose.set";
        params["dofs"] = {
            {"elbow_right.flexion", 1.5 * static_cast<double>(rng() % 1000) / 1000.0}};
      }
      in_flight = next;
      const auto r = c.client.call(method, params, test::Milliseconds(3000), &c.seen);
      if (!r) break;  // the server is gone
      ASSERT_TRUE(r->contains("result")) << method << ": " << r->dump();
      const Json& result = (*r)["result"];
      in_flight.reset();
      ++edits_acknowledged;
      if (next.kind == InFlight::Kind::kCreate) {
        known[result["scene"]] = Known{result["rev"], std::nullopt};
      } else if (next.kind == InFlight::Kind::kDelete) {
        known.erase(next.scene);
      } else {
        known[next.scene] = Known{result["rev"], std::nullopt};
        // Read the posture back (a read is not an edit; the kill may come first).
        const auto got =
            c.client.call("scene.get", {{"scene", next.scene}}, test::Milliseconds(3000), &c.seen);
        if (!got) break;
        if ((*got)["result"]["rev"] == known[next.scene].rev) {
          known[next.scene].posture = (*got)["result"]["posture"];
        }
      }
    }
    killer.join();  // the server is dead from here on
    // An edit, creation or deletion in flight may or may not have been stored: both are
    // accepted after the restart.
    if (in_flight) ++requests_in_flight_at_kill;
    const FileCheck files = check_files(dir);
    torn_files += files.torn_files;
    unfinished_tails += files.unfinished_tails;
    EXPECT_EQ(files.torn_files, 0) << "kill " << kill << ":\n" << files.problems;
  }
  EXPECT_EQ(lost, 0);
  EXPECT_GT(edits_acknowledged, kills) << "the loop must edit between kills";
  std::cout << "reliability-result crash_loop kills=" << kills
            << " edits_acknowledged=" << edits_acknowledged
            << " in_flight_at_kill=" << requests_in_flight_at_kill
            << " in_flight_stored=" << in_flight_stored << " lost=" << lost
            << " torn_files=" << torn_files << " unfinished_journal_tails=" << unfinished_tails
            << std::endl;
}

}  // namespace
}  // namespace stance
