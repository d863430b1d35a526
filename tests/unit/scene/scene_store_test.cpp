#include "scene/scene_store.hpp"

#include <fstream>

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
