#include "scene/journal_writer.hpp"

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace stance {
namespace {

TEST(JournalWriter, RunsJobsInTheOrderPostedOnAThreadOfItsOwn) {
  JournalWriter writer;
  std::mutex mutex;
  std::vector<int> order;
  std::vector<std::thread::id> threads;
  for (int i = 0; i < 100; ++i) {
    writer.post([&, i] {
      std::lock_guard lock(mutex);
      order.push_back(i);
      threads.push_back(std::this_thread::get_id());
    });
  }
  writer.drain();
  std::lock_guard lock(mutex);
  ASSERT_EQ(order.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(order[i], i);
  for (const auto& id : threads) {
    EXPECT_EQ(id, threads.front());
    EXPECT_NE(id, std::this_thread::get_id());
  }
}

TEST(JournalWriter, DrainWaitsForSlowJobs) {
  JournalWriter writer;
  std::atomic<bool> done{false};
  writer.post([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    done = true;
  });
  writer.drain();
  EXPECT_TRUE(done);
}

TEST(JournalWriter, AJobThatThrowsIsDroppedAndTheWriterCarriesOn) {
  JournalWriter writer;
  std::atomic<int> ran{0};
  writer.post([] { throw std::runtime_error("disk on fire"); });
  writer.post([&] { ++ran; });
  writer.drain();
  EXPECT_EQ(ran, 1);
}

TEST(JournalWriter, WhatIsQueuedRunsBeforeItGoes) {
  std::atomic<int> ran{0};
  {
    JournalWriter writer;
    writer.post([] { std::this_thread::sleep_for(std::chrono::milliseconds(20)); });
    for (int i = 0; i < 10; ++i) writer.post([&] { ++ran; });
  }
  EXPECT_EQ(ran, 10);
}

TEST(JournalWriter, DrainFromAJobDoesNotWaitForItself) {
  JournalWriter writer;
  std::atomic<bool> ran{false};
  writer.post([&] {
    writer.drain();
    ran = true;
  });
  writer.drain();
  EXPECT_TRUE(ran);
}

}  // namespace
}  // namespace stance
