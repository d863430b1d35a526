#include "loopback_floor.hpp"

#include <sched.h>

#include <stdexcept>
#include <string>
#include <utility>

#include <gtest/gtest.h>

namespace stance::load {
namespace {

// A short, fast run on whatever CPUs the kernel picks (the test machine may have one).
FloorConfig quick() {
  FloorConfig c;
  c.rate = 1000.0;
  c.count = 40;
  c.warmup = 5;
  c.echo_core = -1;
  c.client_core = -1;
  c.spin_us = 0.0;
  return c;
}

void expect_sane(const nlohmann::json& report, int count) {
  ASSERT_EQ(report["mode"], "floor");
  const nlohmann::json& rt = report["round_trip_us"];
  EXPECT_EQ(rt["count"].get<int>(), count);  // every request answered, warm-up left out
  EXPECT_GT(rt["min"].get<double>(), 0.0);
  EXPECT_LE(rt["min"].get<double>(), rt["p50"].get<double>());
  EXPECT_LE(rt["p50"].get<double>(), rt["p90"].get<double>());
  EXPECT_LE(rt["p90"].get<double>(), rt["p99"].get<double>());
  EXPECT_LE(rt["p99"].get<double>(), rt["max"].get<double>());
  EXPECT_EQ(report["send_lag_us"]["count"].get<int>(), count);
}

TEST(LoopbackFloor, EveryRequestGetsItsReplyAndIsTimed) {
  const nlohmann::json report = run_floor(quick());
  expect_sane(report, 40);
  EXPECT_EQ(report["config"]["request_bytes"], 160);
  EXPECT_EQ(report["config"]["reply_bytes"], 2600);
  EXPECT_FALSE(report["config"]["echo_poll"].get<bool>());
}

TEST(LoopbackFloor, PollingSidesAnswerToo) {
  FloorConfig c = quick();
  c.echo_poll = true;
  c.client_poll = true;
  expect_sane(run_floor(c), 40);
}

// Messages far larger than one read on either side: the echo answers each whole request once,
// and the client waits for the whole reply.
TEST(LoopbackFloor, LargeMessagesAreReassembled) {
  FloorConfig c = quick();
  c.count = 10;
  c.request_bytes = 200'000;
  c.reply_bytes = 300'000;
  const nlohmann::json report = run_floor(c);
  expect_sane(report, 10);
}

// The first CPU this process may run on (a container may not have CPU 0).
int first_allowed_cpu() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return -1;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) return cpu;
  }
  return -1;
}

TEST(LoopbackFloor, PinsToTheCpusAsked) {
  const int cpu = first_allowed_cpu();
  ASSERT_GE(cpu, 0);
  FloorConfig c = quick();
  c.echo_core = cpu;
  c.client_core = cpu;
  const nlohmann::json report = run_floor(c);
  expect_sane(report, 40);
  EXPECT_EQ(report["config"]["echo_core"], cpu);
}

void expect_refused(FloorConfig c, const std::string& flag) {
  try {
    validate(c);
    ADD_FAILURE() << "accepted a bad " << flag;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(flag + ":", 0), 0u) << e.what();
  }
  EXPECT_THROW(run_floor(c), std::invalid_argument) << flag;
}

TEST(LoopbackFloor, RefusesBadSettingsByName) {
  const std::pair<const char*, void (*)(FloorConfig&)> cases[] = {
      {"--rate", [](FloorConfig& c) { c.rate = 0; }},
      {"--count", [](FloorConfig& c) { c.count = 0; }},
      {"--warmup", [](FloorConfig& c) { c.warmup = -1; }},
      {"--request-bytes", [](FloorConfig& c) { c.request_bytes = 0; }},
      {"--reply-bytes", [](FloorConfig& c) { c.reply_bytes = (1 << 20) + 1; }},
      {"--spin-us", [](FloorConfig& c) { c.spin_us = -1; }},
      {"--echo-core", [](FloorConfig& c) { c.echo_core = 4096; }},
      {"--client-core", [](FloorConfig& c) { c.client_core = -2; }},
  };
  for (const auto& [flag, spoil] : cases) {
    FloorConfig c = quick();
    spoil(c);
    expect_refused(c, flag);
  }
}

TEST(LoopbackFloor, SummarySaysTheModesAndMedian) {
  const nlohmann::json report = run_floor(quick());
  const std::string text = floor_summary_text(report);
  EXPECT_NE(text.find("echo sleeping"), std::string::npos) << text;
  EXPECT_NE(text.find("client sleeping"), std::string::npos) << text;
  EXPECT_NE(text.find("p50 "), std::string::npos) << text;
  EXPECT_NE(text.find("(n=40)"), std::string::npos) << text;
}

}  // namespace
}  // namespace stance::load
