/// protocol_fuzz: libFuzzer target over the protocol's dispatch path against live scenes. The
/// input is one or more WebSocket text messages, one per line (so that one input can build state:
/// constraint.add, then goal.move, ...). Each goes through what the transport does with a text
/// message (net::parse_envelope, an envelope error answered as websocket_session.cpp answers it)
/// and then to SceneService::on_request with a recording Peer, all of the input's messages sent
/// before any answer is awaited, as a pipelining client would.
///
/// The service is real: its own thread pool and strands, scenes journaled to a data directory
/// under a temporary directory, scenes "default" and "s2" (the ids protocol/examples use). It is
/// rebuilt from an empty data directory every STANCE_FUZZ_RESET_EVERY inputs (default 1: every
/// input starts from the same state, so a finding reproduces from its input alone), which also
/// bounds the scenes, constraints, actions, undo history and journal an input can grow.
///
/// Findings (the process aborts, libFuzzer keeps the input):
///  - a request with an id that gets no response within 60 s, or more than one;
///  - a notification (no id) that gets a response (its id would be null: not told apart when the
///    same input also holds a request with id null and that request's response is missing);
///  - a message the service sends that is not JSON, or not a JSON-RPC 2.0 response (jsonrpc
///    "2.0", the id, exactly one of result and error, error.code an integer of the listed codes
///    and error.message a string) or notification (jsonrpc "2.0", method a string);
///  - an internal_error (-32603) response, which rpc.hpp defines as a bug;
///  - on_request throwing (the transport would have to answer for it);
///  - a number in q, root, com or segments that is not finite (a NaN is serialised as null), in
///    any frame, any response carrying a frame or posture, or the pose.get of every scene that
///    the harness sends after the input;
///  - whatever ASan and UBSan report.
///
/// STANCE_FUZZ_TRACE=1 prints every message sent and received (to follow a reproducer);
/// STANCE_FUZZ_LOG=1 keeps the service's log.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "net/envelope.hpp"
#include "net/rpc.hpp"
#include "net/service.hpp"
#include "scene/scene_service.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxMessages = 16;  // lines of one input that are sent; the rest ignored
constexpr auto kResponseTimeout = std::chrono::seconds(60);

// STANCE_FUZZ_TRACE set: every message in and out is printed, to follow a reproducer.
const bool trace = std::getenv("STANCE_FUZZ_TRACE") != nullptr;

[[noreturn]] void finding(const std::string& what, const std::string& detail) {
  std::fprintf(stderr, "protocol_fuzz: %s: %.4000s\n", what.c_str(), detail.c_str());
  std::abort();
}

/// A Peer that queues what the service sends it; send after close() is a no-op, as Peer asks.
class RecordingPeer final : public stance::net::Peer {
 public:
  explicit RecordingPeer(std::uint64_t id) : id_(id) {}
  std::uint64_t id() const override { return id_; }
  void send(std::string text) override { push(std::move(text)); }
  void send_frame(std::uint64_t, std::shared_ptr<const std::string> text) override { push(*text); }
  bool is_open() const override { return open_; }
  void close() { open_ = false; }

  /// The next message, or nullopt at `deadline`.
  std::optional<std::string> next(Clock::time_point deadline) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_until(lock, deadline, [&] { return !messages_.empty(); })) return std::nullopt;
    std::string text = std::move(messages_.front());
    messages_.pop_front();
    return text;
  }

 private:
  void push(std::string text) {
    if (!open_) return;
    {
      std::lock_guard lock(mutex_);
      messages_.push_back(std::move(text));
    }
    cv_.notify_all();
  }
  std::uint64_t id_;
  std::atomic<bool> open_{true};
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::string> messages_;
};

// Every leaf under a posture member must be a finite number; NaN and infinity are dumped as null.
void check_finite_leaves(const json& value, const std::string& path, const std::string& text) {
  if (value.is_object() || value.is_array()) {
    std::size_t i = 0;
    for (const auto& item : value)
      check_finite_leaves(item, path + "/" + std::to_string(i++), text);
    return;
  }
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    finding("non-finite number in a posture at " + path, text);
  }
}

// The posture members of a frame (a frame notification's params, a result's frame: q, root, com
// and segments) or of a posture (pose.get's result, scene.get's posture: q, root, com).
void check_posture(const json& object, const std::string& path, const std::string& text,
                   bool frame) {
  if (!object.is_object()) return;
  for (const char* key : {"q", "root", "com", "segments"}) {
    if (!frame && std::string_view(key) == "segments") continue;  // figure.describe's are names
    const auto it = object.find(key);
    if (it != object.end()) check_finite_leaves(*it, path + "/" + key, text);
  }
}

/// Everything the service sent during one input, checked as it arrives.
class Inbox {
 public:
  explicit Inbox(RecordingPeer& peer) : peer_(peer) {}

  /// Awaits one response to `id`.
  void expect(const json& id) { expected_.push_back(id); }

  /// Reads messages until every expected response has arrived; returns the last of them.
  json wait(const std::string& context) {
    const auto deadline = Clock::now() + kResponseTimeout;
    json last;
    while (!expected_.empty()) {
      std::optional<std::string> text = peer_.next(deadline);
      if (!text) {
        finding("no response to id " + expected_.front().dump() + " within 60 s", context);
      }
      if (auto response = take(*text)) last = std::move(*response);
    }
    return last;
  }

 private:
  // Checks one message; returns it when it is an awaited response.
  std::optional<json> take(const std::string& text) {
    if (trace) std::fprintf(stderr, "<- %.2000s\n", text.c_str());
    json m = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (m.is_discarded()) finding("the service sent a message that is not JSON", text);
    if (!m.is_object() || m.value("jsonrpc", json()) != "2.0") {
      finding("the service sent a message that is not JSON-RPC 2.0", text);
    }
    if (m.contains("method")) {  // a notification: frame, scene.changed
      if (!m["method"].is_string() || m.contains("id")) finding("malformed notification", text);
      if (m["method"] == "frame") check_posture(m.value("params", json()), "/params", text, true);
      return std::nullopt;
    }
    if (!m.contains("id") || m.contains("result") == m.contains("error") || m.size() != 3) {
      finding("malformed response", text);
    }
    if (m.contains("error")) {
      const json& e = m["error"];
      if (!e.is_object() || !e.contains("code") || !e["code"].is_number_integer() ||
          !e.contains("message") || !e["message"].is_string()) {
        finding("malformed error object", text);
      }
      const int code = e["code"].get<int>();
      if (code == stance::rpc::code::kInternalError) finding("internal error response", text);
      if (std::string_view(stance::rpc::code_name(code)) == "unknown") {
        finding("error code not listed in rpc.hpp", text);
      }
    } else {
      const json& r = m["result"];
      check_posture(r, "/result", text, false);
      if (r.is_object()) {
        if (r.contains("frame")) check_posture(r["frame"], "/result/frame", text, true);
        if (r.contains("posture")) check_posture(r["posture"], "/result/posture", text, false);
      }
    }
    for (auto it = expected_.begin(); it != expected_.end(); ++it) {
      if (*it == m["id"]) {
        expected_.erase(it);
        return m;
      }
    }
    finding("a response nobody waits for (a second response, or one to a notification)", text);
  }

  RecordingPeer& peer_;
  std::vector<json> expected_;
};

struct Harness {
  fs::path root;  // the temporary directory; the data directory is root/data
  std::unique_ptr<stance::SceneService> service;
  std::uint64_t inputs_since_reset = 0;
  std::uint64_t reset_every = 1;
  std::uint64_t next_peer = 1;
  std::uint64_t next_own_id = 1;

  // A harness request: its id is an array, which no envelope lets through, so it cannot be
  // confused with one of the input's.
  stance::net::Request own(std::string method, json params) {
    stance::net::Request r;
    r.id = json::array({"fuzz", next_own_id++});
    r.method = std::move(method);
    r.params = std::move(params);
    return r;
  }

  // Sends a harness request and returns its result; null for an unknown_scene error (a scene
  // the input deleted between scene.list and pose.get); any other error is a finding.
  json call(const stance::net::PeerPtr& peer, Inbox& inbox, stance::net::Request r) {
    inbox.expect(r.id);
    const std::string context = r.method + " " + r.params.dump();
    service->on_request(peer, std::move(r));
    json reply = inbox.wait("harness request " + context);
    if (reply.contains("result")) return reply["result"];
    if (reply["error"]["code"] == stance::rpc::code::kUnknownScene) return nullptr;
    finding("a harness request failed", context + " -> " + reply.dump());
  }

  void reset() {
    service.reset();
    std::error_code ec;
    fs::remove_all(root / "data", ec);
    stance::SceneServiceConfig config;
    config.data_dir = root / "data";
    config.threads = 1;
    config.max_scenes = 4;
    service = std::make_unique<stance::SceneService>(config);
    // "s2": the scene protocol/examples act on after their scene.create.
    auto peer = std::make_shared<RecordingPeer>(next_peer++);
    Inbox inbox(*peer);
    const json created = call(peer, inbox, own("scene.create", json{{"name", "fuzz"}}));
    if (created.value("scene", "") != "s2") finding("the second scene is not s2", created.dump());
    peer->close();
    service->on_disconnect(peer);
    inputs_since_reset = 0;
  }
};

Harness* harness = nullptr;

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  while (lines.size() < kMaxMessages) {
    const std::size_t end = text.find('\n');
    lines.push_back(text.substr(0, end));
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return lines;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (std::getenv("STANCE_FUZZ_LOG") == nullptr) spdlog::set_level(spdlog::level::off);
  harness = new Harness;
  const char* tmp = std::getenv("TMPDIR");
  std::error_code ec;
  const fs::path base = tmp != nullptr                     ? fs::path(tmp)
                        : fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm")
                                                           : fs::temp_directory_path();
  std::string pattern = (base / "stance-fuzz-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) finding("cannot create a temporary directory", pattern);
  harness->root = pattern;
  if (const char* every = std::getenv("STANCE_FUZZ_RESET_EVERY")) {
    harness->reset_every = std::max<std::uint64_t>(1, std::strtoull(every, nullptr, 10));
  }
  // The temporary directory goes when the process ends normally (libFuzzer exits via exit()).
  std::atexit([] {
    harness->service.reset();
    std::error_code e;
    fs::remove_all(harness->root, e);
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  Harness& h = *harness;
  if (!h.service || h.inputs_since_reset >= h.reset_every) h.reset();
  ++h.inputs_since_reset;

  const std::string_view input(reinterpret_cast<const char*>(bytes), size);
  auto peer = std::make_shared<RecordingPeer>(h.next_peer++);
  stance::net::PeerPtr as_peer = peer;
  Inbox inbox(*peer);
  h.service->on_connect(as_peer);

  // The input's messages, all sent before any answer is awaited.
  for (std::string_view line : split_lines(input)) {
    if (trace) std::fprintf(stderr, "-> %.*s\n", static_cast<int>(line.size()), line.data());
    std::variant<stance::net::Request, stance::net::EnvelopeError> parsed =
        stance::net::parse_envelope(line);
    if (auto* error = std::get_if<stance::net::EnvelopeError>(&parsed)) {
      // The transport answers a bad envelope itself (websocket_session.cpp).
      const int code = error->error.code;
      if (code != stance::rpc::code::kParseError && code != stance::rpc::code::kInvalidRequest) {
        finding("an envelope error that is neither parse_error nor invalid_request",
                std::string(line));
      }
      if (!(error->id.is_null() || error->id.is_string() || error->id.is_number())) {
        finding("an envelope error answered to an invalid id", std::string(line));
      }
      inbox.expect(error->id);
      peer->send(stance::rpc::error_text(error->id, error->error));
      continue;
    }
    stance::net::Request& request = std::get<stance::net::Request>(parsed);
    if (!request.notification) inbox.expect(request.id);
    try {
      h.service->on_request(as_peer, std::move(request));
    } catch (const std::exception& e) {
      finding("SceneService::on_request threw", e.what());
    }
  }
  inbox.wait(std::string(input));

  // Then every scene's posture: queued on each scene's strand behind the input's work, so the
  // answers also mean that the notifications among the input have been handled.
  const json scenes = h.call(as_peer, inbox, h.own("scene.list", json::object()));
  for (const json& s : scenes.at("scenes")) {
    const json pose = h.call(as_peer, inbox, h.own("pose.get", json{{"scene", s.at("id")}}));
    if (pose.is_null()) continue;  // deleted by the input meanwhile
    for (const char* key : {"q", "root", "com"}) {
      if (!pose.contains(key)) finding(std::string("pose.get without ") + key, pose.dump());
    }
  }

  peer->close();
  h.service->on_disconnect(as_peer);
  return 0;
}
