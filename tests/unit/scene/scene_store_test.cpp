#include "scene/scene_store.hpp"

#include <atomic>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace stance {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct StoreTest : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("stance-store-test-" + std::to_string(::getpid()));
  void SetUp() override { fs::remove_all(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(StoreTest, TheNewestRecordWins) {
  SceneStore store(dir);
  EXPECT_FALSE(SceneStore::load(dir).has_value());
  store.snapshot(json{{"rev", 1}, {"x", "a"}});
  store.append(json{{"rev", 2}, {"x", "b"}}, true);
  store.append(json{{"rev", 3}, {"x", "c"}}, false);
  EXPECT_EQ((*SceneStore::load(dir))["x"], "c");
}

TEST_F(StoreTest, ATornLineIsSkippedAndTheNextAppendIsClean) {
  {
    SceneStore store(dir);
    store.append(json{{"rev", 1}, {"x", "a"}}, true);
  }
  {
    std::ofstream torn(dir / "journal.jsonl", std::ios::app);
    torn << R"({"rev":2,"x":)";
  }
  EXPECT_EQ((*SceneStore::load(dir))["x"], "a");
  // The server restarts on this journal and acknowledges the next edit: it must be recovered.
  {
    SceneStore store(dir);
    store.append(json{{"rev", 2}, {"x", "b"}}, true);
  }
  EXPECT_EQ((*SceneStore::load(dir))["x"], "b");
  std::ifstream journal(dir / "journal.jsonl");
  std::string first, second, third;
  std::getline(journal, first);
  std::getline(journal, second);
  EXPECT_EQ(json::parse(first)["x"], "a");
  EXPECT_EQ(json::parse(second)["x"], "b");
  EXPECT_FALSE(std::getline(journal, third));
}

TEST_F(StoreTest, AJournalThatIsAllOneTornRecordIsEmptiedBeforeTheNextAppend) {
  fs::create_directories(dir);
  {
    std::ofstream torn(dir / "journal.jsonl");
    torn << std::string(10000, 'x');  // longer than one read chunk, no newline
  }
  {
    SceneStore store(dir);
    store.append(json{{"rev", 1}, {"x", "a"}}, true);
  }
  EXPECT_EQ((*SceneStore::load(dir))["x"], "a");
  EXPECT_LT(fs::file_size(dir / "journal.jsonl"), 100u);
}

// A compaction (snapshot) that fails after the edit's journal line was synced does not fail the
// edit: the edit is stored, and recovered.
TEST_F(StoreTest, AFailedCompactionDoesNotFailAStoredEdit) {
  SceneStore store(dir);
  for (std::size_t i = 1; i < SceneStore::compact_every; ++i) store.append(json{{"rev", i}}, false);
  // The snapshot's temporary file cannot be created: a directory stands in its place.
  fs::create_directories(dir / "snapshot.json.tmp" / "blocker");
  EXPECT_NO_THROW(store.append(json{{"rev", SceneStore::compact_every}}, true));
  EXPECT_EQ((*SceneStore::load(dir))["rev"], SceneStore::compact_every);
  EXPECT_EQ(store.records(), SceneStore::compact_every);  // compaction still due
  fs::remove_all(dir / "snapshot.json.tmp");
  store.append(json{{"rev", SceneStore::compact_every + 1}}, true);
  EXPECT_EQ(store.records(), 0u);  // compacted at the next record
  EXPECT_EQ((*SceneStore::load(dir))["rev"], SceneStore::compact_every + 1);
}

TEST_F(StoreTest, CompactionKeepsTheLatestStateAndEmptiesTheJournal) {
  SceneStore store(dir);
  for (std::size_t i = 1; i <= SceneStore::compact_every + 3; ++i) {
    store.append(json{{"rev", i}}, false);
  }
  EXPECT_EQ((*SceneStore::load(dir))["rev"], SceneStore::compact_every + 3);
  EXPECT_EQ(store.records(), 3u);
  EXPECT_LT(fs::file_size(dir / "journal.jsonl"), 100u);
}

TEST_F(StoreTest, OlderJournalLinesBehindASnapshotDoNotWin) {
  // A crash between the snapshot's rename and the journal's truncation.
  {
    SceneStore store(dir);
    store.append(json{{"rev", 4}}, true);
  }
  {
    std::ofstream snap(dir / "snapshot.json");
    snap << R"({"rev":5})"
         << "\n";
  }
  EXPECT_EQ((*SceneStore::load(dir))["rev"], 5);
}

// A journal writer that serialised a drag's state before an edit stored a newer one cannot put
// the older state behind it.
TEST_F(StoreTest, AnOlderStateThanTheNewestAppendedIsNotWritten) {
  SceneStore store(dir);
  EXPECT_TRUE(store.append(json{{"rev", 4}, {"x", "edit"}}, true));
  EXPECT_FALSE(store.append(json{{"rev", 3}, {"x", "drag"}}, false));
  EXPECT_EQ(store.records(), 1u);
  EXPECT_EQ((*SceneStore::load(dir))["x"], "edit");
  EXPECT_TRUE(store.append(json{{"rev", 5}, {"x", "next"}}, false));
  EXPECT_EQ((*SceneStore::load(dir))["x"], "next");
}

TEST_F(StoreTest, NothingIsAppendedOnceTheStoreIsRemoved) {
  SceneStore store(dir);
  store.append(json{{"rev", 1}}, true);
  store.remove();
  EXPECT_FALSE(store.append(json{{"rev", 2}}, false));
  EXPECT_FALSE(fs::exists(dir));
}

// The scene's strand and the journal writer append to one store from two threads: every line
// is whole, and the newest state is what a restart loads.
TEST_F(StoreTest, AppendsFromTwoThreadsTakeTurns) {
  SceneStore store(dir);
  std::atomic<std::uint64_t> rev{0};
  const auto appender = [&](bool sync) {
    for (int i = 0; i < 300; ++i) {
      const std::uint64_t r = ++rev;
      store.append(json{{"rev", r}, {"pad", std::string(200, sync ? 's' : 'a')}},
                   sync && i % 50 == 0);
    }
  };
  std::thread a(appender, false), b(appender, true);
  a.join();
  b.join();
  std::ifstream journal(dir / "journal.jsonl");
  std::string line;
  while (std::getline(journal, line)) {
    EXPECT_FALSE(json::parse(line, nullptr, false).is_discarded()) << line.substr(0, 80);
  }
  EXPECT_EQ((*SceneStore::load(dir))["rev"], rev.load());
}

TEST_F(StoreTest, AFailedWriteThrowsAndRemoveDeletesEverything) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", dir / "journal.jsonl");
  SceneStore store(dir);
  EXPECT_THROW(store.append(json{{"rev", 1}}, true), StorageError);
  fs::remove(dir / "journal.jsonl");
  SceneStore other(dir / "x");
  other.remove();
  EXPECT_FALSE(fs::exists(dir / "x"));
}

}  // namespace
}  // namespace stance
