// The real server on 127.0.0.1, an ephemeral port, with a fake Service, driven by the test
// WebSocket client: the handshake, the envelope checks, the limits, HTTP, and shutdown.

#include "net/server.hpp"

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>

#include "common/check.hpp"
#include "net/rpc.hpp"
#include "support/ws_client.hpp"

namespace stance::net {
namespace {

using namespace std::chrono_literals;
using test::HttpResponse;
using test::WsClient;
using Clock = std::chrono::steady_clock;

/// Waits up to `timeout` for `condition`.
template <typename F>
bool eventually(F&& condition, std::chrono::milliseconds timeout = 3000ms) {
  const auto deadline = Clock::now() + timeout;
  while (!condition()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

/// A Service with test methods:
///   echo {..}            -> result: the params (a notification is only counted)
///   late {delay_ms}      -> answered from another thread after the delay
///   stream {subscription, count, bytes} -> result {started}, then `count` frames of `bytes`
///                           pushed from another thread as fast as possible
///   flood {count, bytes} -> result, then up to `count` notifications of `bytes` from another
///                           thread, stopping once the peer is closed
///   solve {seconds}      -> observes a solve time
///   throw_rpc / throw_std -> throws rpc::Error / std::runtime_error from on_request
/// and anything else -> -32601.
class FakeService final : public Service {
 public:
  explicit FakeService(Metrics& metrics) : metrics_(metrics) {}
  ~FakeService() override {
    std::vector<std::thread> workers;
    {
      std::lock_guard lock(mutex_);
      workers.swap(workers_);
    }
    for (auto& w : workers) w.join();
  }

  void on_connect(const PeerPtr& peer) override {
    std::lock_guard lock(mutex_);
    ++connects_[peer->id()];
    EXPECT_TRUE(peer->is_open());
  }
  void on_disconnect(const PeerPtr& peer) override {
    std::lock_guard lock(mutex_);
    ++disconnects_[peer->id()];
    EXPECT_FALSE(peer->is_open());
  }

  void on_request(const PeerPtr& peer, Request req) override {
    ++requests_;
    if (req.method == "echo") {
      if (req.notification) {
        ++notifications_;
        return;
      }
      peer->send(rpc::result_text(req.id, req.params));
    } else if (req.method == "late") {
      const auto delay = std::chrono::milliseconds(req.params.value("delay_ms", 50));
      spawn([peer, id = req.id, delay] {
        std::this_thread::sleep_for(delay);
        peer->send(rpc::result_text(id, {{"late", true}}));
      });
    } else if (req.method == "stream") {
      const std::uint64_t subscription = req.params.value("subscription", 1);
      const int count = req.params.value("count", 100);
      const std::size_t bytes = req.params.value("bytes", 1000);
      streaming_ = true;
      stream_started_ = true;
      peer->send(rpc::result_text(req.id, {{"started", true}}));
      spawn([this, peer, subscription, count, bytes] {
        for (int seq = 0; seq < count; ++seq) {
          auto text = std::make_shared<const std::string>(rpc::notification_text(
              "frame",
              {{"subscription", subscription}, {"seq", seq}, {"pad", std::string(bytes, 'x')}}));
          peer->send_frame(subscription, std::move(text));
        }
        streaming_ = false;
      });
    } else if (req.method == "flood") {
      const int count = req.params.value("count", 1000);
      const std::size_t bytes = req.params.value("bytes", 1000);
      peer->send(rpc::result_text(req.id, {{"started", true}}));
      spawn([this, peer, count, bytes] {
        const std::string pad(bytes, 'y');
        int sent = 0;
        while (sent < count && peer->is_open()) {
          peer->send(rpc::notification_text("flood.item", {{"n", sent}, {"pad", pad}}));
          ++sent;
        }
        flood_sent_ = sent;
        flood_done_ = true;
      });
    } else if (req.method == "solve") {
      metrics_.solve_seconds.observe(req.params.value("seconds", 0.0));
      peer->send(rpc::result_text(req.id, nullptr));
    } else if (req.method == "throw_rpc") {
      throw rpc::invalid_params("pose.weight", "must be positive");
    } else if (req.method == "throw_std") {
      throw std::runtime_error("boom");
    } else if (!req.notification) {
      metrics_.count_error(rpc::code::kMethodNotFound);
      peer->send(rpc::error_text(
          req.id, {rpc::code::kMethodNotFound, "no method '" + req.method + "'", nullptr}));
    }
  }

  Json hello() const override {
    return {{"capabilities", {{"scenes", true}}}, {"limits", {{"max_scenes", 7}}}};
  }
  std::size_t scene_count() const override { return 3; }

  int connects(std::uint64_t id) {
    std::lock_guard lock(mutex_);
    return connects_.count(id) ? connects_[id] : 0;
  }
  int disconnects(std::uint64_t id) {
    std::lock_guard lock(mutex_);
    return disconnects_.count(id) ? disconnects_[id] : 0;
  }
  /// Every connected peer disconnected exactly once.
  void expect_balanced() {
    std::lock_guard lock(mutex_);
    for (const auto& [id, n] : connects_) {
      EXPECT_EQ(n, 1) << "peer " << id;
      EXPECT_EQ(disconnects_[id], 1) << "peer " << id;
    }
    for (const auto& [id, n] : disconnects_) EXPECT_EQ(connects_[id], 1) << "peer " << id;
  }

  std::atomic<int> requests_{0};
  std::atomic<int> notifications_{0};
  std::atomic<bool> streaming_{false};
  std::atomic<bool> stream_started_{false};
  std::atomic<bool> flood_done_{false};
  std::atomic<int> flood_sent_{0};

 private:
  template <typename F>
  void spawn(F&& f) {
    std::lock_guard lock(mutex_);
    workers_.emplace_back(std::forward<F>(f));
  }

  Metrics& metrics_;
  std::mutex mutex_;
  std::map<std::uint64_t, int> connects_;
  std::map<std::uint64_t, int> disconnects_;
  std::vector<std::thread> workers_;
};

/// Metrics, the fake Service and a started Server on 127.0.0.1:<any free port>.
struct Harness {
  explicit Harness(ServerConfig config = {}) {
    config.bind_address = "127.0.0.1";
    config.port = 0;
    server = std::make_unique<Server>(config, service, metrics);
    server->start();
  }
  ~Harness() {
    server.reset();  // stops: every connection gets its on_disconnect
    service.expect_balanced();
  }

  std::string url(std::string_view target = "/ws") const {
    return "ws://127.0.0.1:" + std::to_string(server->port()) + std::string(target);
  }
  std::uint16_t port() const { return server->port(); }

  /// A connected client that has read its hello.
  std::unique_ptr<WsClient> client(Json* hello = nullptr) {
    auto c = std::make_unique<WsClient>();
    const WsClient::Handshake hs = c->connect(url());
    EXPECT_TRUE(hs.accepted) << hs.status << " " << hs.body << " " << hs.error;
    const auto h = c->receive_until_method("server.hello");
    EXPECT_TRUE(h);
    if (hello && h) *hello = *h;
    return c;
  }

  Metrics metrics;
  FakeService service{metrics};
  std::unique_ptr<Server> server;
};

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { spdlog::set_level(spdlog::level::warn); }
};

// ---- handshake and hello ---------------------------------------------------------------------

TEST_F(ServerTest, HelloComesFirstWithTheLimitsAndTheServiceFields) {
  ServerConfig config;
  config.max_message_bytes = 12345;
  config.rate_limit_per_second = 50;
  config.rate_limit_burst = 60;
  config.idle_timeout = 7000ms;
  Harness h(config);
  WsClient a;
  const auto hs = a.connect(h.url());
  ASSERT_TRUE(hs.accepted) << hs.error;
  EXPECT_EQ(hs.status, 101);
  EXPECT_EQ(hs.subprotocol, "stance.v1");

  const auto first = a.receive_json();
  ASSERT_TRUE(first);
  EXPECT_EQ((*first)["jsonrpc"], "2.0");
  EXPECT_EQ((*first)["method"], "server.hello");
  EXPECT_FALSE(first->contains("id"));
  const Json& p = (*first)["params"];
  EXPECT_EQ(p["protocol"], "stance.v1");
  EXPECT_EQ(p["server"].get<std::string>().rfind("stance ", 0), 0u);
  EXPECT_EQ(p["session_id"].get<std::string>().size(), 32u);
  EXPECT_EQ(p["limits"]["max_message_bytes"], 12345);
  EXPECT_EQ(p["limits"]["rate_limit"]["per_second"], 50.0);
  EXPECT_EQ(p["limits"]["rate_limit"]["burst"], 60.0);
  EXPECT_EQ(p["limits"]["idle_timeout_ms"], 7000);
  EXPECT_EQ(p["limits"]["max_scenes"], 7);       // merged from Service::hello
  EXPECT_EQ(p["capabilities"]["scenes"], true);  // merged
  EXPECT_EQ(p["capabilities"]["batch"], false);  // kept
  const std::uint64_t id = p["connection"];
  EXPECT_EQ(h.service.connects(id), 1);

  // Another connection: the same session id, its own connection id.
  Json second_hello;
  auto b = h.client(&second_hello);
  EXPECT_EQ(second_hello["params"]["session_id"], p["session_id"]);
  EXPECT_NE(second_hello["params"]["connection"], p["connection"]);

  // Closing tells the Service exactly once.
  EXPECT_TRUE(a.close());
  EXPECT_EQ(a.close_code(), 1000);
  EXPECT_TRUE(eventually([&] { return h.service.disconnects(id) == 1; }));
}

TEST_F(ServerTest, TheSubprotocolIsRequired) {
  Harness h;
  for (const char* offered : {"", "other"}) {
    WsClient c;
    const auto hs = c.connect(h.url(), offered);
    EXPECT_FALSE(hs.accepted);
    EXPECT_EQ(hs.status, 400) << offered;
    EXPECT_NE(hs.body.find("stance.v1"), std::string::npos) << hs.body;
  }
  WsClient listed;
  const auto hs = listed.connect(h.url(), "other, stance.v1");
  ASSERT_TRUE(hs.accepted) << hs.body;
  EXPECT_EQ(hs.subprotocol, "stance.v1");
  EXPECT_EQ(h.metrics.connections_refused_total.load(), 2u);
}

TEST_F(ServerTest, OnlyWsUpgrades) {
  Harness h;
  WsClient c;
  const auto hs = c.connect(h.url("/socket"));
  EXPECT_FALSE(hs.accepted);
  EXPECT_EQ(hs.status, 404);
  const HttpResponse plain = test::http_get(h.port(), "/ws");
  EXPECT_EQ(plain.status, 426);
  EXPECT_NE(plain.body.find("WebSocket"), std::string::npos);
}

TEST_F(ServerTest, TokenFromHeaderOrQuery) {
  ServerConfig config;
  config.token = "s3cret";
  Harness h(config);
  {
    WsClient c;
    const auto hs = c.connect(h.url());
    EXPECT_EQ(hs.status, 401);
    EXPECT_NE(hs.body.find("token is required"), std::string::npos) << hs.body;
  }
  {
    WsClient c;
    const auto hs = c.connect(h.url(), "stance.v1", {{"Authorization", "Bearer nope"}});
    EXPECT_EQ(hs.status, 401);
    EXPECT_NE(hs.body.find("wrong token"), std::string::npos) << hs.body;
  }
  {
    WsClient c;
    EXPECT_EQ(c.connect(h.url("/ws?token=nope")).status, 401);
  }
  {
    WsClient c;
    const auto hs = c.connect(h.url(), "stance.v1", {{"Authorization", "Bearer s3cret"}});
    ASSERT_TRUE(hs.accepted) << hs.body;
    EXPECT_TRUE(c.receive_until_method("server.hello"));
    EXPECT_EQ((*c.call("echo", {{"a", 1}}))["result"]["a"], 1);
  }
  {
    WsClient c;
    ASSERT_TRUE(c.connect(h.url("/ws?token=s3cret")).accepted);
    EXPECT_TRUE(c.receive_until_method("server.hello"));
  }
  // Plain HTTP needs no token.
  EXPECT_EQ(test::http_get(h.port(), "/healthz").status, 200);
}

TEST_F(ServerTest, BrowserOriginsMustBeListed) {
  ServerConfig config;
  config.allow_origins = {"http://localhost:8080"};
  Harness h(config);
  {
    WsClient c;
    const auto hs = c.connect(h.url(), "stance.v1", {{"Origin", "http://evil.example"}});
    EXPECT_EQ(hs.status, 403);
    EXPECT_NE(hs.body.find("evil.example"), std::string::npos);
  }
  {
    WsClient c;
    EXPECT_TRUE(c.connect(h.url(), "stance.v1", {{"Origin", "http://localhost:8080"}}).accepted);
  }
  {
    WsClient c;  // no Origin: not a browser
    EXPECT_TRUE(c.connect(h.url()).accepted);
  }
}

TEST_F(ServerTest, ConnectionsBeyondTheLimitGet503) {
  ServerConfig config;
  config.max_connections = 2;
  Harness h(config);
  auto a = h.client();
  auto b = h.client();
  {
    WsClient c;
    const auto hs = c.connect(h.url());
    EXPECT_EQ(hs.status, 503);
    EXPECT_NE(hs.body.find("too many connections"), std::string::npos) << hs.body;
  }
  EXPECT_TRUE(a->close());
  ASSERT_TRUE(eventually([&] { return h.metrics.connections.load() == 1; }));
  WsClient c;
  EXPECT_TRUE(c.connect(h.url()).accepted);
}

// ---- requests and envelopes ------------------------------------------------------------------

TEST_F(ServerTest, ResponsesCarryTheRequestsId) {
  Harness h;
  auto c = h.client();
  for (const Json& id : {Json("abc"), Json(42), Json(-7), Json(2.5), Json(nullptr)}) {
    ASSERT_TRUE(c->send_request(id, "echo", {{"v", id}}));
    const auto response = c->receive_json();
    ASSERT_TRUE(response);
    EXPECT_EQ((*response)["jsonrpc"], "2.0");
    EXPECT_EQ((*response)["id"], id);
    EXPECT_EQ((*response)["result"]["v"], id);
  }
  // Unknown methods are the Service's to answer.
  const auto unknown = c->call("nope");
  EXPECT_EQ((*unknown)["error"]["code"], rpc::code::kMethodNotFound);
}

TEST_F(ServerTest, NotificationsGetNoResponse) {
  Harness h;
  auto c = h.client();
  ASSERT_TRUE(c->send_json({{"jsonrpc", "2.0"}, {"method", "echo"}, {"params", {{"n", 1}}}}));
  ASSERT_TRUE(c->send_json({{"jsonrpc", "2.0"}, {"method", "unknown.method"}}));
  ASSERT_TRUE(c->send_request(9, "echo"));
  const auto next = c->receive_json();  // the first message back answers id 9
  ASSERT_TRUE(next);
  EXPECT_EQ((*next)["id"], 9);
  EXPECT_EQ(h.service.notifications_.load(), 1);
  EXPECT_FALSE(c->receive(100ms));
}

TEST_F(ServerTest, BadEnvelopesAreAnsweredAndTheConnectionStays) {
  Harness h;
  auto c = h.client();
  struct Case {
    std::string text;
    int code;
    Json id;
  };
  const std::vector<Case> cases = {
      {"{", rpc::code::kParseError, nullptr},
      {R"({"jsonrpc":"2.0","id":1,"method":"echo","params":{"x":NaN}})", rpc::code::kParseError,
       nullptr},
      {R"({"jsonrpc":"2.0","id":1,"method":"echo","params":{"x":Infinity}})",
       rpc::code::kParseError, nullptr},
      {R"({"jsonrpc":"2.0","id":1,"method":"\ud800"})", rpc::code::kParseError, nullptr},
      {"[]", rpc::code::kInvalidRequest, nullptr},
      {R"([{"jsonrpc":"2.0","id":1,"method":"echo"}])", rpc::code::kInvalidRequest, nullptr},
      {"17", rpc::code::kInvalidRequest, nullptr},
      {R"({"jsonrpc":"1.0","id":2,"method":"echo"})", rpc::code::kInvalidRequest, 2},
      {R"({"id":3,"method":"echo"})", rpc::code::kInvalidRequest, 3},
      {R"({"jsonrpc":"2.0","id":4,"method":5})", rpc::code::kInvalidRequest, 4},
      {R"({"jsonrpc":"2.0","id":5})", rpc::code::kInvalidRequest, 5},
      {R"({"jsonrpc":"2.0","id":6,"method":"echo","params":[1]})", rpc::code::kInvalidRequest, 6},
      {R"({"jsonrpc":"2.0","id":true,"method":"echo"})", rpc::code::kInvalidRequest, nullptr},
      {R"({"jsonrpc":"2.0","id":{},"method":"echo"})", rpc::code::kInvalidRequest, nullptr},
      {R"({"jsonrpc":"2.0","method":7})", rpc::code::kInvalidRequest, nullptr},
  };
  for (const Case& k : cases) {
    ASSERT_TRUE(c->send_text(k.text));
    const auto response = c->receive_json();
    ASSERT_TRUE(response) << k.text;
    EXPECT_EQ((*response)["error"]["code"], k.code) << k.text;
    EXPECT_EQ((*response)["id"], k.id) << k.text;
    EXPECT_TRUE((*response)["error"]["message"].is_string());
  }
  EXPECT_EQ(h.service.requests_.load(), 0);  // none reached the Service
  EXPECT_EQ((*c->call("echo", {{"ok", true}}))["result"]["ok"], true);
  EXPECT_EQ(h.metrics.errors(rpc::code::kParseError), 4u);
  EXPECT_EQ(h.metrics.errors(rpc::code::kInvalidRequest), 11u);
}

TEST_F(ServerTest, BinaryMessagesAreRefusedAndTheConnectionStays) {
  Harness h;
  auto c = h.client();
  ASSERT_TRUE(c->send_binary(std::string("\x00\x01{\"jsonrpc\":\"2.0\"}", 19)));
  const auto response = c->receive_json();
  ASSERT_TRUE(response);
  EXPECT_EQ((*response)["error"]["code"], rpc::code::kInvalidRequest);
  EXPECT_NE((*response)["error"]["message"].get<std::string>().find("binary"), std::string::npos);
  EXPECT_TRUE((*response)["id"].is_null());
  EXPECT_EQ((*c->call("echo", {{"ok", 1}}))["result"]["ok"], 1);
}

TEST_F(ServerTest, InvalidUtf8FailsTheConnectionWith1007) {
  // RFC 6455 §8.1: a text message that is not UTF-8 fails the connection (Beast enforces it), so
  // it never reaches the JSON parser; escapes that decode to no UTF-8 (a lone surrogate) are
  // -32700 (see BadEnvelopes...). Other clients are unaffected.
  Harness h;
  auto bystander = h.client();
  auto c = h.client();
  ASSERT_TRUE(c->send_text("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"e\xff\xfe\"}"));
  EXPECT_TRUE(c->wait_closed(2000ms));
  EXPECT_EQ(c->close_code(), 1007);
  EXPECT_EQ((*bystander->call("echo", {{"ok", 1}}))["result"]["ok"], 1);
}

TEST_F(ServerTest, OversizedMessagesClose1009AndOthersAreServed) {
  ServerConfig config;
  config.max_message_bytes = 4096;
  Harness h(config);
  auto bystander = h.client();
  auto c = h.client();
  // Exactly at the limit is fine.
  const std::string prefix = R"({"jsonrpc":"2.0","id":1,"method":"echo","params":{"p":")";
  const std::string suffix = R"("}})";
  const std::string at_limit =
      prefix + std::string(4096 - prefix.size() - suffix.size(), 'a') + suffix;
  ASSERT_EQ(at_limit.size(), 4096u);
  ASSERT_TRUE(c->send_text(at_limit));
  ASSERT_TRUE(c->receive_until_id(1));
  // One byte more closes the connection with 1009 (tests/reliability/hostile_clients_test sends
  // megabytes more: the server reads and discards them, and the 1009 still arrives).
  ASSERT_TRUE(c->is_open());
  c->send_text(at_limit + " ");
  EXPECT_TRUE(c->wait_closed(2000ms));
  EXPECT_EQ(c->close_code(), 1009);
  EXPECT_EQ((*bystander->call("echo", {{"ok", 1}}))["result"]["ok"], 1);
  WsClient fresh;
  EXPECT_TRUE(fresh.connect(h.url()).accepted);
}

TEST_F(ServerTest, ResponsesMayComeLaterFromAnotherThread) {
  Harness h;
  auto c = h.client();
  ASSERT_TRUE(c->send_request("slow", "late", {{"delay_ms", 150}}));
  ASSERT_TRUE(c->send_request("fast", "echo"));
  const auto first = c->receive_json();
  ASSERT_TRUE(first);
  EXPECT_EQ((*first)["id"], "fast");  // the late one does not hold the connection up
  const auto second = c->receive_json();
  ASSERT_TRUE(second);
  EXPECT_EQ((*second)["id"], "slow");
  EXPECT_EQ((*second)["result"]["late"], true);
}

TEST_F(ServerTest, HandlerExceptionsBecomeErrorResponses) {
  Harness h;
  auto c = h.client();
  const auto invalid = c->call("throw_rpc");
  ASSERT_TRUE(invalid);
  EXPECT_EQ((*invalid)["error"]["code"], rpc::code::kInvalidParams);
  EXPECT_EQ((*invalid)["error"]["data"]["field"], "pose.weight");
  const auto internal = c->call("throw_std");
  ASSERT_TRUE(internal);
  EXPECT_EQ((*internal)["error"]["code"], rpc::code::kInternalError);
  EXPECT_EQ((*internal)["error"]["message"], "internal error");  // no internals leaked
}

TEST_F(ServerTest, RequestsOverTheRateLimitAreRefusedWithRetryAfter) {
  ServerConfig config;
  config.rate_limit_per_second = 10;
  config.rate_limit_burst = 3;
  Harness h(config);
  auto c = h.client();
  for (int id = 1; id <= 6; ++id) ASSERT_TRUE(c->send_request(id, "echo"));
  // A notification over the limit is dropped, not passed on.
  ASSERT_TRUE(c->send_json({{"jsonrpc", "2.0"}, {"method", "echo"}}));
  long retry_after = 0;
  for (int id = 1; id <= 6; ++id) {
    const auto response = c->receive_json();
    ASSERT_TRUE(response);
    EXPECT_EQ((*response)["id"], id);
    if (id <= 3) {
      EXPECT_TRUE(response->contains("result")) << id;
    } else {
      EXPECT_EQ((*response)["error"]["code"], rpc::code::kRateLimited) << id;
      retry_after = (*response)["error"]["data"]["retry_after_ms"];
      EXPECT_GT(retry_after, 0);
      EXPECT_LE(retry_after, 100);
    }
  }
  EXPECT_EQ(h.service.requests_.load(), 3);
  EXPECT_EQ(h.service.notifications_.load(), 0);
  EXPECT_EQ(h.metrics.errors(rpc::code::kRateLimited), 3u);
  std::this_thread::sleep_for(std::chrono::milliseconds(retry_after + 10));
  EXPECT_TRUE((*c->call("echo"))["result"].is_object());
}

// ---- slow consumers --------------------------------------------------------------------------

TEST_F(ServerTest, ASlowClientsFramesAreReplacedNotQueued) {
  Harness h;
  auto slow = h.client();
  auto other = h.client();
  constexpr int kFrames = 3000;
  constexpr std::size_t kBytes = 20000;  // 60 MB in all: far beyond the socket buffers
  ASSERT_TRUE(slow->send_request(1, "stream",
                                 {{"subscription", 5}, {"count", kFrames}, {"bytes", kBytes}}));
  // The slow client reads nothing now. Meanwhile the other client is answered promptly, and at
  // no point does more than about one frame wait in the send queues.
  ASSERT_TRUE(eventually([&] { return h.service.stream_started_.load(); }));
  std::int64_t most_queued = 0;
  int round_trips = 0;
  do {
    const auto start = Clock::now();
    const auto response = other->call("echo", {{"i", round_trips}});
    ASSERT_TRUE(response);
    EXPECT_LT(Clock::now() - start, 500ms);
    ++round_trips;
    most_queued = std::max(most_queued, h.metrics.send_queue_bytes.load());
  } while (h.service.streaming_);
  EXPECT_LE(most_queued, static_cast<std::int64_t>(2 * kBytes + 1000));
  EXPECT_GT(h.metrics.frames_dropped_total.load(), 0u);

  // Once it reads again it gets frames in order and, last, the newest one.
  const auto started = slow->receive_until_id(1);
  ASSERT_TRUE(started);
  int last_seq = -1;
  int received = 0;
  while (auto message = slow->receive(300ms)) {
    const Json frame = message->json();
    ASSERT_EQ(frame["method"], "frame");
    EXPECT_EQ(frame["params"]["subscription"], 5);
    EXPECT_GT(frame["params"]["seq"].get<int>(), last_seq);
    last_seq = frame["params"]["seq"];
    ++received;
  }
  EXPECT_EQ(last_seq, kFrames - 1);
  EXPECT_LT(received, kFrames);
  // Every frame was either sent or replaced.
  EXPECT_TRUE(eventually([&] {
    return h.metrics.frames_sent_total.load() + h.metrics.frames_dropped_total.load() ==
           static_cast<std::uint64_t>(kFrames);
  })) << h.metrics.frames_sent_total.load()
      << " + " << h.metrics.frames_dropped_total.load();
  EXPECT_TRUE(eventually([&] { return h.metrics.send_queue_bytes.load() == 0; }));
}

TEST_F(ServerTest, AResponseQueueOverflowWarnsThenCloses1008) {
  ServerConfig config;
  config.max_queued_messages = 64;
  Harness h(config);
  auto slow = h.client();
  auto other = h.client();
  ASSERT_TRUE(slow->send_request(1, "flood", {{"count", 100000}, {"bytes", 16384}}));
  // The Service sees the peer close once the queue overflows.
  ASSERT_TRUE(eventually([&] { return h.service.flood_done_.load(); }, 10000ms));
  EXPECT_LT(h.service.flood_sent_.load(), 100000);
  EXPECT_EQ((*other->call("echo", {{"ok", 1}}))["result"]["ok"], 1);

  std::vector<WsClient::Message> seen;
  ASSERT_TRUE(slow->wait_closed(5000ms, &seen));
  EXPECT_EQ(slow->close_code(), 1008);
  int warnings = 0;
  for (const auto& m : seen) {
    const Json json = m.json();
    if (json.value("method", "") == "server.warning") {
      ++warnings;
      EXPECT_EQ(json["params"]["reason"], "slow consumer");
    }
  }
  // One warning per crossing of the high-water mark (re-armed if the queue drained meanwhile).
  EXPECT_GE(warnings, 1);
}

// ---- idle and shutdown -----------------------------------------------------------------------

TEST_F(ServerTest, ASilentClientIsClosedAfterTheIdleTimeout) {
  ServerConfig config;
  config.idle_timeout = 300ms;
  Harness h(config);
  Json hello;
  auto silent = h.client(&hello);
  auto live = h.client();
  // `live` keeps reading, so it answers the server's pings; `silent` does nothing at all.
  const auto until = Clock::now() + 900ms;
  while (Clock::now() < until) live->receive(50ms);
  EXPECT_TRUE(live->is_open());
  EXPECT_EQ((*live->call("echo", {{"ok", 1}}))["result"]["ok"], 1);
  const std::uint64_t id = hello["params"]["connection"];
  EXPECT_EQ(h.service.disconnects(id), 1);
  EXPECT_TRUE(silent->wait_closed(1000ms));
}

TEST_F(ServerTest, StopClosesClientsWith1001) {
  auto h = std::make_unique<Harness>();
  auto a = h->client();
  auto b = h->client();
  // The clients keep reading (answering the closing handshake) while stop() runs.
  const auto start = Clock::now();
  std::thread stopper([&] { h->server->stop(); });
  for (WsClient* c : {a.get(), b.get()}) {
    EXPECT_TRUE(c->wait_closed(2000ms));
    EXPECT_EQ(c->close_code(), 1001);
    EXPECT_EQ(c->close_reason(), "server shutting down");
  }
  stopper.join();
  EXPECT_LT(Clock::now() - start, 1000ms);  // not the 3 s shutdown timeout
  EXPECT_EQ(h->metrics.connections.load(), 0);
  h->server->stop();  // idempotent
  h.reset();          // checks every on_connect had exactly one on_disconnect
}

// On a context shared with the Service (stance-server's default), the server runs its threads
// on it and stops them, but leaves the context to its owner; a client that never answers the
// closing handshake is abandoned at the shutdown timeout and the Service still hears of it once,
// before stop() returns (later, when the owner destroys the context, the Service may be gone).
TEST_F(ServerTest, OnASharedContextStopLeavesTheContextAndEveryPeerIsToldOnce) {
  Metrics metrics;
  FakeService service(metrics);
  boost::asio::io_context context;
  ServerConfig config;
  config.bind_address = "127.0.0.1";
  config.port = 0;
  config.shutdown_timeout = 300ms;
  Server server(config, service, metrics, context);
  server.start();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server.port()) + "/ws";
  WsClient answering, silent;
  ASSERT_TRUE(answering.connect(url).accepted);
  ASSERT_TRUE(silent.connect(url).accepted);
  const auto h = answering.receive_until_method("server.hello");
  ASSERT_TRUE(h);
  EXPECT_EQ((*answering.call("echo", {{"ok", 1}}))["result"]["ok"], 1);
  ASSERT_TRUE(silent.receive_until_method("server.hello"));
  // `silent` reads nothing from now on, so it never answers the server's close frame.
  std::thread stopper([&] { server.stop(); });
  EXPECT_TRUE(answering.wait_closed(2000ms));
  EXPECT_EQ(answering.close_code(), 1001);
  stopper.join();
  service.expect_balanced();
  // The context is stopped, not destroyed: its owner can still run work on it.
  EXPECT_TRUE(context.stopped());
  bool ran = false;
  context.restart();
  boost::asio::post(context, [&] { ran = true; });
  context.poll();
  EXPECT_TRUE(ran);
}

// With a busy-poll time the threads poll for work instead of sleeping between messages, then
// sleep once it has been quiet that long: requests are answered while they poll, after they have
// gone to sleep, and from another thread; stop() ends them as promptly as sleeping ones.
TEST_F(ServerTest, BusyPollingThreadsServeAndStopLikeSleepingOnes) {
  ServerConfig config;
  config.threads = 2;
  config.busy_poll = 2ms;
  auto h = std::make_unique<Harness>(config);
  auto c = h->client();
  for (int i = 0; i < 20; ++i) {  // back to back: the threads are polling
    EXPECT_EQ((*c->call("echo", {{"i", i}}))["result"]["i"], i);
  }
  std::this_thread::sleep_for(50ms);  // long quiet: the threads are asleep in the kernel
  EXPECT_EQ((*c->call("echo", {{"after", "sleep"}}))["result"]["after"], "sleep");
  ASSERT_TRUE(c->send_request("slow", "late", {{"delay_ms", 30}}));  // answered from a worker
  const auto late = c->receive_json();
  ASSERT_TRUE(late);
  EXPECT_EQ((*late)["id"], "slow");
  EXPECT_EQ((*late)["result"]["late"], true);
  const auto start = Clock::now();
  std::thread stopper([&] { h->server->stop(); });
  EXPECT_TRUE(c->wait_closed(2000ms));
  EXPECT_EQ(c->close_code(), 1001);
  stopper.join();
  EXPECT_LT(Clock::now() - start, 1000ms);
  h.reset();
}

TEST_F(ServerTest, ATakenPortIsAClearError) {
  Harness h;
  Metrics metrics;
  FakeService service(metrics);
  ServerConfig config;
  config.port = h.port();
  Server second(config, service, metrics);
  try {
    second.start();
    FAIL() << "started on a taken port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:" + std::to_string(h.port())),
              std::string::npos)
        << e.what();
  }
}

TEST_F(ServerTest, BadConfigurationsNameTheField) {
  Metrics metrics;
  FakeService service(metrics);
  const auto field_of = [&](ServerConfig config) -> std::string {
    try {
      Server server(config, service, metrics);
    } catch (const FieldError& e) {
      return e.field();
    }
    return "";
  };
  ServerConfig c;
  c.threads = 0;
  EXPECT_EQ(field_of(c), "threads");
  c = {};
  c.bind_address = "localhost";
  EXPECT_EQ(field_of(c), "bind_address");
  c = {};
  c.static_dir = "/nonexistent/stance";
  EXPECT_EQ(field_of(c), "static_dir");
  c = {};
  c.rate_limit_burst = 0.5;
  EXPECT_EQ(field_of(c), "rate_limit_burst");
  c = {};
  c.max_message_bytes = 0;
  EXPECT_EQ(field_of(c), "max_message_bytes");
  c = {};
  c.busy_poll = std::chrono::microseconds(-1);
  EXPECT_EQ(field_of(c), "busy_poll");
  c.busy_poll = std::chrono::seconds(2);
  EXPECT_EQ(field_of(c), "busy_poll");
}

// ---- HTTP ------------------------------------------------------------------------------------

TEST_F(ServerTest, HealthzAnswersOk) {
  Harness h;
  const HttpResponse r = test::http_get(h.port(), "/healthz");
  EXPECT_EQ(r.status, 200) << r.error;
  EXPECT_EQ(r.header("Content-Type"), "application/json");
  EXPECT_EQ(Json::parse(r.body), Json({{"status", "ok"}}));
  EXPECT_EQ(test::http_request(h.port(), "POST", "/healthz").status, 405);
}

TEST_F(ServerTest, MetricsFollowWhatHappens) {
  Harness h;
  const auto metric = [&](const std::string& name) -> double {
    const HttpResponse r = test::http_get(h.port(), "/metrics");
    EXPECT_EQ(r.status, 200);
    EXPECT_EQ(r.header("content-type"), "text/plain; version=0.0.4; charset=utf-8");
    const std::size_t at = r.body.find("\n" + name + " ");
    if (at == std::string::npos) {
      ADD_FAILURE() << "no metric " << name;
      return -1;
    }
    return std::stod(r.body.substr(at + name.size() + 2));
  };
  EXPECT_EQ(metric("stance_connections"), 0);
  EXPECT_EQ(metric("stance_scenes"), 3);
  auto c = h.client();
  ASSERT_TRUE(c->call("echo"));
  ASSERT_TRUE(c->call("solve", {{"seconds", 0.003}}));
  ASSERT_TRUE(c->send_text("not json"));
  ASSERT_TRUE(c->receive_json());
  EXPECT_EQ(metric("stance_connections"), 1);
  EXPECT_EQ(metric("stance_connections_total"), 1);
  EXPECT_EQ(metric("stance_messages_received_total"), 3);
  // hello, two results, one error (counted once written, which may trail the client's read)
  EXPECT_TRUE(eventually([&] { return metric("stance_messages_sent_total") == 4; }));
  EXPECT_EQ(metric("stance_errors_total{code=\"parse_error\"}"), 1);
  EXPECT_EQ(metric("stance_solve_seconds_bucket{le=\"0.0025\"}"), 0);
  EXPECT_EQ(metric("stance_solve_seconds_bucket{le=\"0.005\"}"), 1);
  EXPECT_EQ(metric("stance_solve_seconds_count"), 1);
  EXPECT_TRUE(c->close());
  EXPECT_TRUE(eventually([&] { return h.metrics.connections.load() == 0; }));
  EXPECT_EQ(metric("stance_connections"), 0);
  EXPECT_GE(metric("stance_http_requests_total"), 12);
}

TEST_F(ServerTest, ServesTheStaticDirectorySafely) {
  namespace fs = std::filesystem;
  const fs::path base = fs::temp_directory_path() /
                        ("stance_server_static_" + std::to_string(std::random_device{}()));
  fs::create_directories(base / "www" / "js");
  std::ofstream(base / "www" / "index.html") << "<!doctype html><title>viewer</title>";
  std::ofstream(base / "www" / "js" / "app.js") << "export const x = 1;";
  std::ofstream(base / "secret.txt") << "secret";
  {
    ServerConfig config;
    config.static_dir = base / "www";
    Harness h(config);
    const HttpResponse index = test::http_get(h.port(), "/");
    EXPECT_EQ(index.status, 200);
    EXPECT_EQ(index.header("content-type"), "text/html; charset=utf-8");
    EXPECT_EQ(index.body, "<!doctype html><title>viewer</title>");
    const HttpResponse js = test::http_get(h.port(), "/js/app.js?v=3");
    EXPECT_EQ(js.status, 200);
    EXPECT_EQ(js.header("content-type"), "text/javascript; charset=utf-8");
    EXPECT_EQ(js.body, "export const x = 1;");
    const HttpResponse head = test::http_request(h.port(), "HEAD", "/js/app.js");
    EXPECT_EQ(head.status, 200);
    EXPECT_EQ(head.header("content-length"), "19");
    EXPECT_TRUE(head.body.empty());
    EXPECT_EQ(test::http_get(h.port(), "/missing.js").status, 404);
    for (const char* target : {"/../secret.txt", "/%2e%2e/secret.txt", "/js/%2E%2E/../secret.txt",
                               "/js/..%2f..%2fsecret.txt"}) {
      const HttpResponse r = test::http_get(h.port(), target);
      EXPECT_EQ(r.status, 400) << target;
      EXPECT_EQ(r.body.find("secret"), std::string::npos) << target;
    }
  }
  fs::remove_all(base);
  Harness no_files;
  EXPECT_EQ(test::http_get(no_files.port(), "/").status, 404);
}

}  // namespace
}  // namespace stance::net
