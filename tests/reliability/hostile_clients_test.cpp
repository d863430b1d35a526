// Slow, dead and hostile clients against the real stance-server over real sockets, while a
// well-behaved client drags a hand goal: a client that stops reading while frames stream and
// requests pile up (memory stays bounded, it is warned then dropped, the dragger is served); dead
// peers and connections that never finish their handshake (reaped within the idle timeout,
// descriptors back to the baseline); a reconnect storm; oversized, invalid UTF-8 and binary
// messages, a flood over the rate limit, handshakes without the subprotocol or the token.
//
// Each test prints one `reliability-result hostile_<name> key=value ...` line with what it
// measured (scripts/reliability.sh collects them into RELIABILITY.md). Latencies are reported, not
// asserted: timing belongs to benchmarks; the assertions are about what must always happen.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server_stats.hpp"
#include "support/rpc_session.hpp"
#include "support/sanitizers.hpp"
#include "support/server_process.hpp"

namespace stance {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using test::Json;
using test::RpcSession;
using test::ServerProcess;
using test::WsClient;

// Under a sanitizer the server's allocator keeps freed memory in quarantine and every request
// costs several times more, so memory bounds and the other clients' service times are asserted
// in the normal build only (scripts/reliability.sh records them from that build).
using test::kSanitized;

std::size_t open_fds(int pid) {
  std::size_t n = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
       !ec && it != fs::directory_iterator(); it.increment(ec)) {
    ++n;
  }
  return n;
}

std::uint64_t rss_bytes(int pid) {
  const auto s = load::sample_process(pid);
  return s ? s->rss_bytes : 0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Waits up to `timeout` for `done`, polling; true when it happened.
template <typename F>
bool eventually(F&& done, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return done();
}

// A TCP connection made with the socket API, for clients that never speak WebSocket.
class RawSocket {
 public:
  explicit RawSocket(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  bool connected() const { return connected_; }
  void send(std::string_view text) { (void)!::send(fd_, text.data(), text.size(), MSG_NOSIGNAL); }
  /// Ends the connection with a reset instead of a FIN (SO_LINGER 0), as a crashed peer's kernel
  /// would.
  void reset() {
    linger l{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    ::close(fd_);
    fd_ = -1;
  }
  /// True once the server has closed its side (a read returns 0 or fails).
  bool closed_by_peer() {
    char c;
    const ssize_t n = ::recv(fd_, &c, 1, MSG_DONTWAIT);
    return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// A client dragging the right hand on a small circle with goal.move requests, timing each answer.
class Dragger {
 public:
  explicit Dragger(const ServerProcess& server) : session_(server.url()) {
    hand_ = session_.result(
        "pose.get",
        {{"scene", "default"}, {"sites", {"right_palm"}}})["sites"]["right_palm"]["position"];
    constraint_ =
        session_.result("constraint.add", {{"scene", "default"},
                                           {"kind", "position"},
                                           {"site", "right_palm"},
                                           {"target", {{"position", hand_}}}})["constraint"]["id"];
  }
  /// One move; its round trip in microseconds, or a negative value when it was not answered
  /// with a result within 5 s.
  double move() {
    const double a = 0.3 * static_cast<double>(step_++);
    const Json target = {hand_[0].get<double>() + 0.05 * std::cos(a), hand_[1],
                         hand_[2].get<double>() + 0.05 * std::sin(a)};
    const auto t0 = Clock::now();
    const auto r = session_.client.call(
        "goal.move", {{"scene", "default"}, {"constraint", constraint_}, {"position", target}},
        5000ms, &session_.seen);
    session_.seen.clear();
    if (!r || !r->contains("result")) return -1.0;
    return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  }
  /// `n` moves at ~60 Hz; the round trips of the answered ones, counting the others in `failed`.
  std::vector<double> drag(int n, int& failed) {
    std::vector<double> out;
    for (int i = 0; i < n; ++i) {
      const double us = move();
      if (us < 0) {
        ++failed;
      } else {
        out.push_back(us);
      }
      std::this_thread::sleep_for(16ms);
    }
    return out;
  }
  RpcSession& session() { return session_; }

 private:
  RpcSession session_;
  Json hand_;
  Json constraint_;
  int step_ = 0;
};

class HostileClientsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

// A client subscribes to every frame field at the highest rate, pipelines thousands of large
// requests and never reads. Its frames are replaced rather than queued, its responses pile up to
// the queue bound, it is warned and closed with 1008; the server's memory stays within the bound;
// the dragger on the same scene is answered throughout.
TEST_F(HostileClientsTest, AClientThatStopsReadingIsBoundedWarnedAndDropped) {
  constexpr std::size_t kQueueBytes = std::size_t{16} << 20;
  ServerProcess server(STANCE_SERVER_BINARY, dir.string(),
                       {"--max-queued-bytes", std::to_string(kQueueBytes), "--rate-limit", "0"});
  ASSERT_TRUE(server.started()) << server.output();
  Dragger dragger(server);
  int failed = 0;
  const std::vector<double> before = dragger.drag(60, failed);
  const std::uint64_t rss_before = rss_bytes(server.pid());

  WsClient slow;
  ASSERT_TRUE(slow.connect(server.url()).accepted);
  ASSERT_TRUE(slow.send_request(1, "frames.subscribe", {{"scene", "default"}, {"max_hz", 120}}));
  // Enough scene.get requests that their answers overflow the queue bound three times over.
  const std::size_t answer_bytes =
      dragger.session().result("scene.get", {{"scene", "default"}}).dump().size();
  const std::size_t requests = 3 * kQueueBytes / answer_bytes;
  std::atomic<bool> flood_done = false;
  std::size_t sent = 0;
  std::thread flood([&] {
    // Ends when every request is out, or when a send stalls: the server no longer reads from a
    // connection it is closing.
    for (std::size_t i = 0; i < requests; ++i, ++sent) {
      const Json request = {{"jsonrpc", "2.0"},
                            {"id", i + 2},
                            {"method", "scene.get"},
                            {"params", {{"scene", "default"}}}};
      if (!slow.send_text(request.dump(), 2000ms)) {
        break;
      }
    }
    flood_done = true;
  });
  std::uint64_t rss_peak = rss_before;
  std::vector<double> during;
  const auto until = Clock::now() + 30s;
  while (Clock::now() < until && (!flood_done || during.size() < 120)) {
    const double us = dragger.move();
    if (us < 0) {
      ++failed;
    } else {
      during.push_back(us);
    }
    rss_peak = std::max(rss_peak, rss_bytes(server.pid()));
    std::this_thread::sleep_for(16ms);
  }
  flood.join();
  // What the slow client was sent before the close, read now.
  std::vector<WsClient::Message> seen;
  ASSERT_TRUE(slow.wait_closed(30000ms, &seen))
      << seen.size() << " messages read, " << sent << " requests sent";
  EXPECT_EQ(slow.close_code(), 1008);
  int warnings = 0;
  for (const auto& m : seen) {
    const Json j = m.json();
    if (j.value("method", "") == "server.warning") ++warnings;
  }
  EXPECT_GE(warnings, 1) << "the slow client is warned before it is dropped";
  const double growth_mb = (static_cast<double>(rss_peak) - static_cast<double>(rss_before)) / 1e6;
  if (!kSanitized) {
    EXPECT_EQ(failed, 0) << "every one of the dragger's moves is answered within 5 s";
    // Bounded: the queue's bytes plus what the kernel and allocator hold on to.
    EXPECT_LT(growth_mb, 2.0 * static_cast<double>(kQueueBytes) / 1e6 + 32.0);
  }
  const auto metrics = load::http_get("127.0.0.1", server.port(), "/metrics", 2000);
  ASSERT_TRUE(metrics);
  const auto samples = load::parse_prometheus(*metrics);
  const double dropped = load::metric_sum(samples, "stance_frames_dropped_total").value_or(0);
  std::cout << "reliability-result hostile_slow_reader queue_bound_mb=" << kQueueBytes / 1e6
            << " rss_growth_mb=" << growth_mb << " warnings=" << warnings
            << " requests_sent=" << sent << " close_code=" << slow.close_code().value_or(0)
            << " frames_dropped=" << dropped << " other_moves_failed=" << failed
            << " other_median_us_before=" << median(before)
            << " other_median_us_during=" << median(during) << std::endl;
}

// WebSocket clients that go silent (they neither read nor answer pings, like a peer whose
// machine vanished), TCP connections that never send a request, and ones that stop half-way
// through their handshake: all are closed within the idle timeout (plus the ping it waits for),
// and the server's descriptors return to their baseline.
TEST_F(HostileClientsTest, DeadPeersAreReapedWithinTheIdleTimeout) {
  // Opening the 80 connections must take less than the idle timeout, or the first are reaped
  // before the last are open; under a sanitizer on a busy machine it has taken more than 2 s.
  constexpr double kIdle = kSanitized ? 8.0 : 2.0;
  const auto idle =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(kIdle));
  ServerProcess server(STANCE_SERVER_BINARY, dir.string(),
                       {"--idle-timeout", std::to_string(kIdle)});
  ASSERT_TRUE(server.started()) << server.output();
  const std::size_t baseline = open_fds(server.pid());
  std::vector<std::unique_ptr<WsClient>> silent;
  for (int i = 0; i < 40; ++i) {
    auto c = std::make_unique<WsClient>();
    ASSERT_TRUE(c->connect(server.url()).accepted);
    silent.push_back(std::move(c));
  }
  std::vector<std::unique_ptr<RawSocket>> raw;
  for (int i = 0; i < 40; ++i) {
    auto s = std::make_unique<RawSocket>(server.port());
    ASSERT_TRUE(s->connected());
    if (i % 2 == 1) s->send("GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: webso");
    raw.push_back(std::move(s));
  }
  ASSERT_TRUE(eventually([&] { return open_fds(server.pid()) >= baseline + 80; }, idle / 2))
      << "the server holds a descriptor per connection";
  const auto t0 = Clock::now();
  const bool reaped = eventually([&] { return open_fds(server.pid()) <= baseline; }, 4 * idle);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(reaped) << open_fds(server.pid()) << " descriptors, baseline " << baseline;
  EXPECT_LE(seconds, 2 * kIdle + 1.0);
  int raw_closed = 0;
  for (auto& s : raw) raw_closed += s->closed_by_peer() ? 1 : 0;
  EXPECT_EQ(raw_closed, 40);
  // And the server still serves.
  RpcSession c(server.url());
  EXPECT_EQ(c.result("scene.get", {{"scene", "default"}})["rev"], 0);
  std::cout << "reliability-result hostile_dead_peers idle_timeout_s=" << kIdle
            << " connections=80 reaped_after_s=" << seconds << " fds_baseline=" << baseline
            << " fds_after=" << open_fds(server.pid()) - 1 << std::endl;
}

// Hundreds of clients connect, say hello and vanish (some close properly, some drop the TCP
// connection, some reset it) from several threads at once; meanwhile the dragger is answered,
// and afterwards the descriptors are back at the baseline.
TEST_F(HostileClientsTest, AReconnectStormLeavesNothingBehind) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string());
  ASSERT_TRUE(server.started()) << server.output();
  Dragger dragger(server);
  const std::size_t baseline = open_fds(server.pid());
  constexpr int kThreads = 4, kEach = 150;
  std::atomic<int> accepted = 0, refused = 0;
  std::vector<std::thread> storm;
  const auto t0 = Clock::now();
  for (int t = 0; t < kThreads; ++t) {
    storm.emplace_back([&, t] {
      for (int i = 0; i < kEach; ++i) {
        if ((i + t) % 3 == 2) {
          RawSocket s(server.port());
          s.send("GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\n");
          s.reset();
          continue;
        }
        WsClient c;
        if (!c.connect(server.url()).accepted) {
          ++refused;
          continue;
        }
        ++accepted;
        if ((i + t) % 3 == 0) {
          c.close();
        } else {
          c.disconnect();
        }
      }
    });
  }
  int failed = 0;
  std::vector<double> during;
  while (accepted + refused < kThreads * kEach * 2 / 3) {
    const double us = dragger.move();
    if (us < 0) {
      ++failed;
    } else {
      during.push_back(us);
    }
    if (std::chrono::duration<double>(Clock::now() - t0).count() > 60) break;
  }
  for (auto& t : storm) t.join();
  const double storm_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(refused, 0);
  EXPECT_EQ(failed, 0);
  const bool back = eventually([&] { return open_fds(server.pid()) <= baseline; }, 10000ms);
  EXPECT_TRUE(back) << open_fds(server.pid()) << " descriptors, baseline " << baseline;
  const auto metrics = load::http_get("127.0.0.1", server.port(), "/metrics", 2000);
  ASSERT_TRUE(metrics);
  EXPECT_EQ(load::metric_sum(load::parse_prometheus(*metrics), "stance_connections"), 1.0);
  std::cout << "reliability-result hostile_reconnect_storm connections=" << kThreads * kEach
            << " seconds=" << storm_seconds << " refused=" << refused
            << " fds_baseline=" << baseline << " fds_after=" << open_fds(server.pid())
            << " other_moves=" << during.size() << " other_moves_failed=" << failed
            << " other_median_us=" << median(during) << std::endl;
}

// Malformed traffic from other connections: each gets its documented answer; the dragger's
// every move is answered and the scene holds only the dragger's edits.
TEST_F(HostileClientsTest, MalformedTrafficIsAnsweredAndChangesNothing) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string(),
                       {"--rate-limit", "100", "--rate-burst", "50", "--max-message", "65536"});
  ASSERT_TRUE(server.started()) << server.output();
  Dragger dragger(server);
  const int rev_before = dragger.session().result("scene.get", {{"scene", "default"}})["rev"];
  std::atomic<bool> done = false;
  int failed = 0, moves = 0;
  std::thread drag([&] {
    while (!done) {
      failed += dragger.move() < 0 ? 1 : 0;
      ++moves;
      std::this_thread::sleep_for(16ms);
    }
  });
  int checks = 0;
  {  // a message just over --max-message: closed with 1009
    WsClient c;
    ASSERT_TRUE(c.connect(server.url()).accepted);
    c.send_text(std::string(65537, ' '));
    EXPECT_TRUE(c.wait_closed(5000ms));
    EXPECT_EQ(c.close_code(), 1009);
    ++checks;
  }
  {  // one far over it: also 1009, after the server has read and discarded the rest of it
    WsClient c;
    ASSERT_TRUE(c.connect(server.url()).accepted);
    EXPECT_TRUE(c.send_text(std::string(4 << 20, ' '), 10000ms));
    EXPECT_TRUE(c.wait_closed(10000ms));
    EXPECT_EQ(c.close_code(), 1009);
    ++checks;
  }
  {  // invalid UTF-8: closed with 1007
    WsClient c;
    ASSERT_TRUE(c.connect(server.url()).accepted);
    c.send_text("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"scene.get\",\"params\":\"\xff\xfe\"}");
    EXPECT_TRUE(c.wait_closed(5000ms));
    EXPECT_EQ(c.close_code(), 1007);
    ++checks;
  }
  {  // binary where text is expected: an error, and the connection stays
    RpcSession c(server.url());
    c.client.send_binary(std::string("\x00\x01\x02", 3));
    const auto m = c.client.receive_json(5000ms);
    ASSERT_TRUE(m);
    EXPECT_TRUE(m->contains("error")) << m->dump();
    EXPECT_EQ(c.result("scene.get", {{"scene", "default"}})["id"], "default");
    ++checks;
  }
  int rate_limited = 0;
  {  // a flood over the rate limit: refused with rate_limited, the connection stays
    RpcSession c(server.url());
    for (int i = 0; i < 400; ++i) c.client.send_request(i, "scene.get", {{"scene", "default"}});
    // Refusals are answered at once, accepted requests once solved: they arrive out of order.
    std::set<int> answered;
    while (answered.size() < 400) {
      const auto m = c.client.receive_json(5000ms);
      ASSERT_TRUE(m) << answered.size() << " of 400 answered";
      if (!m->contains("id")) continue;
      answered.insert((*m)["id"].get<int>());
      if (m->contains("error")) {
        EXPECT_EQ((*m)["error"]["code"], -32006) << m->dump();
        ++rate_limited;
      }
    }
    EXPECT_GT(rate_limited, 100);
    std::this_thread::sleep_for(600ms);  // the bucket refills
    EXPECT_EQ(c.result("scene.get", {{"scene", "default"}})["id"], "default");
    ++checks;
  }
  {  // garbage and wrong shapes: each answered with its error
    RpcSession c(server.url());
    const std::vector<std::pair<std::string, int>> bad = {
        {"{not json", -32700},
        {R"({"jsonrpc":"2.0","id":1})", -32600},
        {R"({"jsonrpc":"2.0","id":2,"method":"no.such"})", -32601},
        {R"({"jsonrpc":"2.0","id":3,"method":"pose.set","params":{"scene":"default",
            "dofs":{"elbow_right.flexion":1e400}}})",
         -32700},
        {R"({"jsonrpc":"2.0","id":4,"method":"manipulate.bend_torso","params":{"scene":"default",
            "forward":"far"}})",
         -32602},
        {R"({"jsonrpc":"2.0","id":5,"method":"scene.get","params":{"scene":"nowhere"}})", -32001},
    };
    for (const auto& [text, code] : bad) {
      c.client.send_text(text);
      const auto m = c.client.receive_json(5000ms);
      ASSERT_TRUE(m) << text;
      ASSERT_TRUE(m->contains("error")) << text << " -> " << m->dump();
      EXPECT_EQ((*m)["error"]["code"], code) << text << " -> " << m->dump();
      ++checks;
    }
  }
  {  // handshakes without the subprotocol: refused with a reason
    WsClient c;
    const auto hs = c.connect(server.url(), "");
    EXPECT_FALSE(hs.accepted);
    EXPECT_EQ(hs.status, 400);
    EXPECT_NE(hs.body.find("stance.v1"), std::string::npos) << hs.body;
    ++checks;
  }
  done = true;
  drag.join();
  EXPECT_EQ(failed, 0);
  // Only the dragger edited (goal moves fold into one undo step but each is a revision).
  const Json state = dragger.session().result("scene.get", {{"scene", "default"}});
  EXPECT_GE(state["rev"].get<int>(), rev_before);
  EXPECT_EQ(state["constraints"].size(), 1u);
  std::cout << "reliability-result hostile_malformed checks=" << checks
            << " rate_limited=" << rate_limited << " other_moves=" << moves
            << " other_moves_failed=" << failed << std::endl;
}

// With --token, handshakes without it or with a wrong one are refused with 401; the right one
// (header or query) is accepted.
TEST_F(HostileClientsTest, HandshakesWithoutTheTokenAreRefused) {
  ServerProcess server(STANCE_SERVER_BINARY, dir.string(), {"--token", "s3cret"});
  ASSERT_TRUE(server.started()) << server.output();
  int refused = 0;
  for (const test::Headers& h : {test::Headers{}, test::Headers{{"Authorization", "Bearer wrong"}},
                                 test::Headers{{"Authorization", "s3cret"}}}) {
    WsClient c;
    const auto hs = c.connect(server.url(), "stance.v1", h);
    EXPECT_FALSE(hs.accepted);
    EXPECT_EQ(hs.status, 401) << hs.body;
    refused += hs.accepted ? 0 : 1;
  }
  WsClient by_header, by_query;
  EXPECT_TRUE(
      by_header.connect(server.url(), "stance.v1", {{"Authorization", "Bearer s3cret"}}).accepted);
  EXPECT_TRUE(by_query.connect(server.url() + "?token=s3cret").accepted);
  std::cout << "reliability-result hostile_token refused=" << refused << " accepted=2" << std::endl;
}

}  // namespace
}  // namespace stance
