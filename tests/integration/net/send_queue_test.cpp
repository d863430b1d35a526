#include "net/send_queue.hpp"

#include <gtest/gtest.h>

namespace stance::net {
namespace {

SharedText text(std::string s) { return std::make_shared<const std::string>(std::move(s)); }

std::vector<std::string> drain(SendQueue& q) {
  std::vector<std::string> out;
  while (auto item = q.pop()) out.push_back((item->frame ? "F:" : "M:") + *item->text);
  return out;
}

TEST(SendQueueTest, MessagesKeepTheirOrderAndAreNeverReplaced) {
  SendQueue q;
  for (const char* m : {"a", "b", "c"})
    EXPECT_EQ(q.push_message(text(m)), SendQueue::Push::kQueued);
  EXPECT_EQ(q.message_count(), 3u);
  EXPECT_EQ(q.bytes(), 3u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"M:a", "M:b", "M:c"}));
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.bytes(), 0u);
}

TEST(SendQueueTest, OnlyTheNewestFrameOfASubscriptionWaits) {
  SendQueue q;
  EXPECT_FALSE(q.push_frame(1, text("1a")));
  EXPECT_FALSE(q.push_frame(2, text("2a")));
  EXPECT_TRUE(q.push_frame(1, text("1bb")));  // replaces 1a, keeps its turn
  EXPECT_TRUE(q.push_frame(1, text("1ccc")));
  EXPECT_EQ(q.frame_count(), 2u);
  EXPECT_EQ(q.bytes(), 4u + 2u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"F:1ccc", "F:2a"}));
  EXPECT_EQ(q.bytes(), 0u);
  // Once taken, a subscription's next frame queues anew.
  EXPECT_FALSE(q.push_frame(1, text("1d")));
  EXPECT_EQ(drain(q), (std::vector<std::string>{"F:1d"}));
}

TEST(SendQueueTest, MessagesAndFramesAlternate) {
  SendQueue q;
  for (const char* m : {"a", "b", "c"}) q.push_message(text(m));
  q.push_frame(1, text("x"));
  q.push_frame(2, text("y"));
  EXPECT_EQ(drain(q), (std::vector<std::string>{"M:a", "F:x", "M:b", "F:y", "M:c"}));
}

TEST(SendQueueTest, HighWaterWarnsOnceThenOverflowRefuses) {
  SendQueueLimits limits;
  limits.max_messages = 8;
  limits.max_bytes = 1 << 20;
  limits.high_water = 0.75;  // at 6 messages
  SendQueue q(limits);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kQueued) << i;
  EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kHighWater);  // the 6th
  EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kQueued);     // warned already
  EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kQueued);     // the 8th fits
  EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kOverflow);   // the 9th does not
  EXPECT_EQ(q.message_count(), 8u);
  // Frames and urgent messages are outside the limit.
  q.push_urgent(text("warn"));
  EXPECT_FALSE(q.push_frame(1, text("f")));
  // Drained below half the mark (3 of 8), the warning re-arms.
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(q.pop());
  while (q.message_count() > 0) q.pop();
  for (int i = 0; i < 5; ++i) EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kQueued);
  EXPECT_EQ(q.push_message(text("m")), SendQueue::Push::kHighWater);
}

TEST(SendQueueTest, TheByteLimitCountsToo) {
  SendQueueLimits limits;
  limits.max_messages = 1000;
  limits.max_bytes = 100;
  SendQueue q(limits);
  EXPECT_EQ(q.push_message(text(std::string(70, 'a'))), SendQueue::Push::kQueued);
  EXPECT_EQ(q.push_message(text(std::string(10, 'b'))), SendQueue::Push::kHighWater);  // 80 >= 75
  EXPECT_EQ(q.push_message(text(std::string(21, 'c'))), SendQueue::Push::kOverflow);   // 101 > 100
  EXPECT_EQ(q.push_message(text(std::string(20, 'd'))), SendQueue::Push::kQueued);     // 100 fits
}

TEST(SendQueueTest, UrgentMessagesGoFirstAndSurviveAClear) {
  SendQueue q;
  q.push_message(text("a"));
  q.push_message(text("b"));
  q.push_urgent(text("u1"));
  q.push_urgent(text("u2"));  // behind u1
  q.push_frame(1, text("f"));
  q.clear_except_urgent();
  EXPECT_EQ(q.bytes(), 4u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"M:u1", "M:u2"}));
  q.push_urgent(text("u3"));
  q.push_message(text("c"));
  q.clear();
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.bytes(), 0u);
}

}  // namespace
}  // namespace stance::net
