#include "load_run.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>

#include "drag_path.hpp"
#include "duration_report.hpp"
#include "frame_scan.hpp"
#include "histogram.hpp"
#include "move_tracker.hpp"
#include "server_stats.hpp"
#include "ws_connection.hpp"

namespace stance::load {

namespace asio = boost::asio;
using std::chrono::duration_cast;
using std::chrono::nanoseconds;

namespace {

std::int64_t ns(Clock::time_point t) {
  return duration_cast<nanoseconds>(t.time_since_epoch()).count();
}

// ---- results shared by all threads ----

struct Stats {
  std::mutex mutex;
  LogLinearHistogram round_trip = duration_histogram();
  LogLinearHistogram solve = duration_histogram();
  LogLinearHistogram send_lag = duration_histogram();  // actual send - intended send
  std::uint64_t moves_sent = 0;                        // in the window
  std::uint64_t moves_matched = 0;                     // in the window
  std::uint64_t frames_dragging = 0;  // frames read by dragging connections, in the window
  std::uint64_t seq_gaps = 0;         // frames a dragging subscription skipped
  std::uint64_t probes = 0;
  std::map<std::string, std::uint64_t> errors;  // kind -> count
  std::vector<std::string> error_samples;       // the first few messages

  void error(const std::string& kind, const std::string& message) {
    std::lock_guard lock(mutex);
    ++errors[kind];
    if (error_samples.size() < 10) error_samples.push_back(kind + ": " + message);
  }
};

// Waits for a count of asynchronous completions, with a deadline.
class Countdown {
 public:
  explicit Countdown(std::size_t n) : left_(n) {}
  void done() {
    std::lock_guard lock(mutex_);
    if (left_ > 0 && --left_ == 0) cv_.notify_all();
  }
  bool wait_for(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return left_ == 0; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::size_t left_;
};

// The state of a batch of asynchronous set-up steps, shared with their callbacks (which may
// outlive a wait that timed out).
struct Batch {
  explicit Batch(std::size_t n) : done(n) {}
  Countdown done;
  std::mutex mutex;
  std::string failure;
  void fail(const std::string& why) {
    {
      std::lock_guard lock(mutex);
      if (failure.empty()) failure = why;
    }
    done.done();
  }
  std::string first_failure() {
    std::lock_guard lock(mutex);
    return failure;
  }
};

std::string error_text(const Json& response) {
  const auto e = response.find("error");
  if (e == response.end()) return "";
  return fmt::format("{} ({})", e->value("message", std::string("?")), e->value("code", 0));
}

struct SceneRun;

struct Dragger {
  int index = 0;   // among all dragging connections
  int editor = 0;  // among its scene's
  SceneRun* scene = nullptr;
  std::shared_ptr<WsConnection> conn;
  std::unique_ptr<asio::steady_timer> timer;
  std::uint64_t subscription = 0;
  std::uint64_t constraint = 0;
  std::uint64_t add_rev = 0;
  DragPath path;
  std::string move_prefix;  // {"jsonrpc":"2.0","method":"goal.move","params":{...,"position":
  std::int64_t first_intended = 0;  // ns, move 1
  std::int64_t period = 0;          // ns between moves
  std::uint64_t next_move = 1;
  std::uint64_t last_seq = 0;
};

struct SceneRun {
  std::string id;
  Strand strand;
  std::vector<Dragger*> editors;
  std::unique_ptr<MoveTracker> tracker;
  bool probing = false;
  Clock::time_point last_probe{};
  std::uint64_t last_solve_rev = 0;
  bool final_anchor = false;  // an anchor showed every move applied
  std::uint64_t coalesced = 0;
  explicit SceneRun(Strand s) : strand(std::move(s)) {}
};

struct Subscriber {
  std::shared_ptr<WsConnection> conn;
  std::uint64_t subscription = 0;
  std::atomic<std::uint64_t> frames_window{0};
  std::atomic<std::uint64_t> frames_total{0};
  std::atomic<std::uint64_t> notifications{0};
};

struct Window {
  std::int64_t start = 0;  // ns, measured window [start, end)
  std::int64_t end = 0;
  bool contains(std::int64_t t) const { return t >= start && t < end; }
};

// Server counters at one moment.
struct ServerSample {
  std::optional<std::map<std::string, double>> metrics;
  std::optional<ProcessSample> process;
  std::string metrics_error;
};

ServerSample sample_server(const Endpoint& endpoint, int pid) {
  ServerSample s;
  std::string error;
  if (auto body = http_get(endpoint.host, endpoint.port, "/metrics", 5000, &error)) {
    s.metrics = parse_prometheus(*body);
  } else {
    s.metrics_error = error;
  }
  s.process = sample_process(pid);
  return s;
}

Json metric_delta(const ServerSample& a, const ServerSample& b, std::string_view name) {
  if (!a.metrics || !b.metrics) return nullptr;
  const auto x = metric_sum(*a.metrics, name);
  const auto y = metric_sum(*b.metrics, name);
  if (!x || !y) return nullptr;
  return *y - *x;
}

// A server histogram over the run, in us (see histogram_delta).
Json histogram_delta_us(const ServerSample& a, const ServerSample& b, const std::string& name) {
  if (!a.metrics || !b.metrics) return nullptr;
  const auto h = histogram_delta(*a.metrics, *b.metrics, name);
  if (!h) return nullptr;
  const auto us = [](const std::optional<double>& s) -> Json {
    if (!s) return nullptr;
    return std::isfinite(*s) ? Json(1e6 * *s) : Json("+Inf");
  };
  return Json{{"count", h->count},
              {"mean", h->count > 0 ? Json(1e6 * h->mean) : Json(nullptr)},
              {"p50_at_most", us(h->p50_at_most)},
              {"p99_at_most", us(h->p99_at_most)}};
}

Json server_json(const ServerSample& before, const ServerSample& after, double seconds) {
  Json out = Json::object();
  if (before.process && after.process) {
    const double cpu = after.process->cpu_seconds - before.process->cpu_seconds;
    out["source"] = "proc";
    out["cpu_seconds"] = cpu;
    out["cpu_percent"] = seconds > 0 ? 100.0 * cpu / seconds : 0.0;
    out["rss_start_bytes"] = before.process->rss_bytes;
    out["rss_bytes"] = after.process->rss_bytes;
    out["peak_rss_bytes"] = after.process->peak_rss_bytes;
  } else if (before.metrics && after.metrics &&
             metric_sum(*after.metrics, "process_cpu_seconds_total")) {
    // A server exporting the standard process metrics.
    const double cpu = *metric_sum(*after.metrics, "process_cpu_seconds_total") -
                       metric_sum(*before.metrics, "process_cpu_seconds_total").value_or(0.0);
    out["source"] = "metrics";
    out["cpu_seconds"] = cpu;
    out["cpu_percent"] = seconds > 0 ? 100.0 * cpu / seconds : 0.0;
    const auto rss = metric_sum(*after.metrics, "process_resident_memory_bytes");
    out["rss_bytes"] = rss ? Json(*rss) : Json(nullptr);
  } else {
    return nullptr;
  }
  return out;
}

// ---- the run ----

class Run {
 public:
  Run(const LoadConfig& config, std::ostream& log)
      : config_(config), log_(log), endpoint_(parse_ws_url(config.url)) {
    endpoint_.token = config.token;
    for (int i = 0; i < std::max(1, config.threads); ++i) {
      contexts_.push_back(std::make_unique<asio::io_context>(1));  // hint: one thread runs it
    }
  }

  Json run() {
    start_threads();
    try {
      Json report = config_.idle_scenes > 0 ? idle_scenes() : drag();
      stop_threads();
      return report;
    } catch (...) {
      stop_threads();
      throw;
    }
  }

 private:
  // ---- threads ----

  // An io_context per thread: a connection and its scene's strand live on one, so a reply read,
  // the next move and its write run on one thread without waking another (one context shared by
  // the threads woke the other thread for nearly every hand-off, which cost CPU on the cores the
  // server shares and added to the measured round trips). The server keeps one shared context:
  // there, its tail latency was better (README, known limits).
  asio::io_context& next_context() { return *contexts_[next_context_++ % contexts_.size()]; }

  void start_threads() {
    for (auto& c : contexts_) work_.push_back(asio::make_work_guard(*c));
    for (auto& c : contexts_) {
      threads_.emplace_back([this, &ioc = *c] {
        if (!config_.busy_poll) {
          ioc.run();
          return;
        }
        while (!ioc.stopped()) ioc.poll();
      });
    }
  }

  void stop_threads() {
    if (work_.empty()) return;
    for (auto& d : draggers_) {
      asio::post(d->scene->strand, [t = d->timer.get()] { t->cancel(); });
    }
    close_all();
    work_.clear();
    // Let the closing handshakes finish briefly, then stop whatever is left.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    for (auto& c : contexts_) c->stop();
    for (auto& t : threads_) t.join();
    threads_.clear();
  }

  void close_all() {
    for (auto& d : draggers_) {
      if (d->conn) d->conn->close();
    }
    for (auto& s : subscribers_) {
      if (s->conn) s->conn->close();
    }
    if (control_) control_->close();
  }

  // ---- helpers run from the main thread ----

  // Opens a connection on `strand`; throws when it cannot.
  std::shared_ptr<WsConnection> open(const Strand& strand, WsConnection::Handlers handlers) {
    auto conn = std::make_shared<WsConnection>(strand, endpoint_, std::move(handlers));
    std::promise<std::string> result;
    auto future = result.get_future();
    conn->start([&result](const std::string& error) { result.set_value(error); });
    if (future.wait_for(std::chrono::seconds(15)) != std::future_status::ready) {
      throw std::runtime_error("connecting to " + config_.url + ": timed out");
    }
    const std::string error = future.get();
    if (!error.empty()) throw std::runtime_error("connecting to " + config_.url + ": " + error);
    return conn;
  }

  // A request from the main thread, waiting for its response; throws on an error response.
  Json call(WsConnection& conn, const std::string& method, const Json& params) {
    auto result = std::make_shared<std::promise<Json>>();
    auto future = result->get_future();
    asio::post(conn.strand(), [&conn, method, params, result] {
      conn.request(method, params, [result](const Json& r) { result->set_value(r); });
    });
    if (future.wait_for(std::chrono::seconds(30)) != std::future_status::ready) {
      throw std::runtime_error(method + ": no response in 30 s");
    }
    Json response = future.get();
    if (response.contains("error")) {
      throw std::runtime_error(method + ": " + error_text(response));
    }
    return response["result"];
  }

  // Creates `n` scenes over the control connection, `batch` requests in flight at once.
  std::vector<std::string> create_scenes(int n, const std::string& prefix) {
    auto ids = std::make_shared<std::vector<std::string>>(static_cast<std::size_t>(n));
    for (int first = 0; first < n; first += config_.setup_batch) {
      const int last = std::min(n, first + config_.setup_batch);
      auto batch = std::make_shared<Batch>(static_cast<std::size_t>(last - first));
      for (int i = first; i < last; ++i) {
        asio::post(control_->strand(), [this, ids, batch, prefix, i] {
          control_->request("scene.create", Json{{"name", prefix + std::to_string(i)}},
                            [ids, batch, i](const Json& r) {
                              if (!r.contains("result")) {
                                return batch->fail("scene.create: " + error_text(r));
                              }
                              std::lock_guard lock(batch->mutex);
                              (*ids)[static_cast<std::size_t>(i)] =
                                  r["result"]["scene"].get<std::string>();
                              batch->done.done();
                            });
        });
      }
      const bool in_time = batch->done.wait_for(std::chrono::seconds(60));
      std::lock_guard lock(batch->mutex);
      for (int i = first; i < last; ++i) {
        if (!(*ids)[static_cast<std::size_t>(i)].empty()) {
          created_.push_back((*ids)[static_cast<std::size_t>(i)]);
        }
      }
      if (!in_time) throw std::runtime_error("scene.create: no response in 60 s");
      if (!batch->failure.empty()) throw std::runtime_error(batch->failure);
    }
    return *ids;
  }

  void delete_created() {
    if (config_.keep_scenes || created_.empty() || !control_ || !control_->is_open()) return;
    auto done = std::make_shared<Countdown>(created_.size());
    for (const auto& id : created_) {
      asio::post(control_->strand(), [this, id, done] {
        control_->request("scene.delete", Json{{"scene", id}},
                          [done](const Json&) { done->done(); });
      });
    }
    done->wait_for(std::chrono::seconds(30));
    created_.clear();
  }

  // With --use-default: takes the run's goals off the scene again.
  void remove_constraints() {
    auto done = std::make_shared<Countdown>(draggers_.size());
    for (const auto& d : draggers_) {
      asio::post(control_->strand(), [this, done, scene = d->scene->id, id = d->constraint] {
        control_->request("constraint.remove", Json{{"scene", scene}, {"constraint", id}},
                          [done](const Json&) { done->done(); });
      });
    }
    done->wait_for(std::chrono::seconds(10));
  }

  void open_control() {
    control_ = open(asio::make_strand(next_context()),
                    WsConnection::Handlers{nullptr, [this](const std::string& why) {
                                             stats_.error("connection", "control: " + why);
                                           }});
  }

  // ---- idle-scene memory ----

  Json idle_scenes() {
    if (config_.server_pid <= 0) {
      throw std::runtime_error("--idle-scenes needs --server-pid to read the server's memory");
    }
    open_control();
    const auto before = sample_process(config_.server_pid);
    if (!before) {
      throw std::runtime_error("cannot read /proc/" + std::to_string(config_.server_pid));
    }
    log_ << fmt::format("creating {} idle scenes\n", config_.idle_scenes);
    const auto t0 = Clock::now();
    create_scenes(config_.idle_scenes, "idle-");
    const double create_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let the server settle
    const auto after = sample_process(config_.server_pid);
    if (!after) throw std::runtime_error("the server process went away");
    const double per_scene =
        (static_cast<double>(after->rss_bytes) - static_cast<double>(before->rss_bytes)) /
        config_.idle_scenes;
    delete_created();
    Json report{{"mode", "idle_scenes"},
                {"config", config_json()},
                {"idle_scenes",
                 {{"count", config_.idle_scenes},
                  {"rss_before_bytes", before->rss_bytes},
                  {"rss_after_bytes", after->rss_bytes},
                  {"bytes_per_scene", per_scene},
                  {"create_seconds", create_seconds}}},
                {"errors", total_errors()},
                {"error_kinds", stats_.errors},
                {"error_samples", stats_.error_samples}};
    return report;
  }

  // ---- dragging ----

  Json drag() {
    open_control();
    std::vector<std::string> ids;
    if (config_.use_default) {
      ids = {"default"};
    } else {
      log_ << fmt::format("creating {} scenes\n", config_.scenes);
      ids = create_scenes(config_.scenes, "load-");
    }
    for (const auto& id : ids) {
      scenes_.push_back(std::make_unique<SceneRun>(asio::make_strand(next_context())));
      scenes_.back()->id = id;
    }
    for (int i = 0; i < config_.connections; ++i) {
      auto d = std::make_unique<Dragger>();
      d->index = i;
      d->scene = scenes_[static_cast<std::size_t>(i % config_.scenes)].get();
      d->editor = static_cast<int>(d->scene->editors.size());
      d->scene->editors.push_back(d.get());
      d->timer = std::make_unique<asio::steady_timer>(d->scene->strand);
      draggers_.push_back(std::move(d));
    }
    log_ << fmt::format("opening {} dragging connections\n", config_.connections);
    set_up_draggers();
    if (config_.subscribers > 0) {
      log_ << fmt::format("opening {} subscribers\n", config_.subscribers);
      set_up_subscribers();
    }
    start_trackers();

    // The schedule: moves start 100 ms from now, each connection at its own phase of the period
    // so that the scenes' moves are spread over it rather than sent in one burst.
    const auto t0 = Clock::now() + std::chrono::milliseconds(100);
    window_.start = ns(t0) + static_cast<std::int64_t>(config_.warmup * 1e9);
    window_.end = window_.start + static_cast<std::int64_t>(config_.duration * 1e9);
    const auto period = static_cast<std::int64_t>(1e9 / config_.rate);
    for (auto& d : draggers_) {
      d->period = period;
      d->first_intended = ns(t0) + period * d->index / config_.connections;
      asio::post(d->scene->strand, [this, dp = d.get()] { schedule(*dp); });
    }
    log_ << fmt::format("dragging for {:.1f} s (+{:.1f} s warm-up)\n", config_.duration,
                        config_.warmup);
    sleep_until(window_.start);
    const ServerSample before = sample_server(endpoint_, config_.server_pid);
    sleep_until(window_.end);
    const ServerSample after = sample_server(endpoint_, config_.server_pid);

    // Wait for the last frames, asking each scene for its final state until every move is in.
    for (auto& s : scenes_) asio::post(s->strand, [this, sp = s.get()] { final_probe(*sp); });
    const std::int64_t drain_end = window_.end + static_cast<std::int64_t>(config_.drain * 1e9);
    while (ns(Clock::now()) < drain_end && !all_resolved()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    Json report = drag_report(before, after);
    close_draggers_and_subscribers();
    if (config_.use_default) remove_constraints();
    delete_created();
    return report;
  }

  void set_up_draggers() {
    for (std::size_t first = 0; first < draggers_.size();
         first += static_cast<std::size_t>(config_.setup_batch)) {
      const std::size_t last =
          std::min(draggers_.size(), first + static_cast<std::size_t>(config_.setup_batch));
      auto batch = std::make_shared<Batch>(last - first);
      for (std::size_t i = first; i < last; ++i) {
        Dragger& d = *draggers_[i];
        d.conn = std::make_shared<WsConnection>(
            d.scene->strand, endpoint_,
            WsConnection::Handlers{[this, &d](std::string_view text, Clock::time_point t) {
                                     on_dragger_message(d, text, t);
                                   },
                                   [this, &d](const std::string& why) {
                                     stats_.error(
                                         "connection",
                                         fmt::format("dragging connection {}: {}", d.index, why));
                                   }});
        const auto fail = [batch, index = d.index](const std::string& why) {
          batch->fail(fmt::format("dragging connection {}: {}", index, why));
        };
        d.conn->start([this, &d, fail, batch](const std::string& error) {
          if (!error.empty()) return fail(error);
          set_up_drag(d, fail, [batch] { batch->done.done(); });
        });
      }
      if (!batch->done.wait_for(std::chrono::seconds(60))) {
        throw std::runtime_error("setting up the dragging connections: timed out");
      }
      if (const std::string f = batch->first_failure(); !f.empty()) throw std::runtime_error(f);
    }
  }

  // subscribe -> pose.get -> constraint.add, on the scene's strand.
  void set_up_drag(Dragger& d, std::function<void(const std::string&)> fail,
                   std::function<void()> ok) {
    const std::string scene = d.scene->id;
    d.conn->request(
        "frames.subscribe", Json{{"scene", scene}, {"max_hz", config_.drag_hz}},
        [this, &d, scene, fail, ok](const Json& r) {
          if (!r.contains("result")) return fail("frames.subscribe: " + error_text(r));
          d.subscription = r["result"]["subscription"].get<std::uint64_t>();
          d.conn->request(
              "pose.get", Json{{"scene", scene}, {"sites", {"right_palm"}}},
              [this, &d, scene, fail, ok](const Json& p) {
                if (!p.contains("result")) return fail("pose.get: " + error_text(p));
                const Json& pos = p["result"]["sites"]["right_palm"]["position"];
                d.path.start = {pos[0].get<double>(), pos[1].get<double>(), pos[2].get<double>()};
                d.path.radius = config_.radius;
                d.path.period = config_.period;
                d.path.rate = config_.rate;
                const Vec3 start = d.path.position(0);
                d.conn->request(
                    "constraint.add",
                    Json{{"scene", scene},
                         {"kind", "position"},
                         {"site", "right_palm"},
                         {"name", fmt::format("load-{}", d.index)},
                         {"target", {{"position", start}}}},
                    [&d, scene, fail, ok](const Json& a) {
                      if (!a.contains("result")) return fail("constraint.add: " + error_text(a));
                      d.constraint = a["result"]["constraint"]["id"].get<std::uint64_t>();
                      d.add_rev = a["result"]["rev"].get<std::uint64_t>();
                      std::string prefix =
                          Json{{"jsonrpc", "2.0"},
                               {"method", "goal.move"},
                               {"params", {{"scene", scene}, {"constraint", d.constraint}}}}
                              .dump();
                      prefix.resize(prefix.size() - 2);  // drop "}}"
                      d.move_prefix = prefix + ",\"position\":";
                      ok();
                    });
              });
        });
  }

  void set_up_subscribers() {
    const std::string scene = scenes_.front()->id;
    for (int i = 0; i < config_.subscribers; ++i)
      subscribers_.push_back(std::make_unique<Subscriber>());
    for (std::size_t first = 0; first < subscribers_.size();
         first += static_cast<std::size_t>(config_.setup_batch)) {
      const std::size_t last =
          std::min(subscribers_.size(), first + static_cast<std::size_t>(config_.setup_batch));
      auto batch = std::make_shared<Batch>(last - first);
      for (std::size_t i = first; i < last; ++i) {
        Subscriber& s = *subscribers_[i];
        s.conn = std::make_shared<WsConnection>(
            asio::make_strand(next_context()), endpoint_,
            WsConnection::Handlers{[this, &s](std::string_view text, Clock::time_point t) {
                                     on_subscriber_message(s, text, t);
                                   },
                                   [this, i](const std::string& why) {
                                     stats_.error("connection",
                                                  fmt::format("subscriber {}: {}", i, why));
                                   }});
        const auto fail = [batch, i](const std::string& why) {
          batch->fail(fmt::format("subscriber {}: {}", i, why));
        };
        s.conn->start([this, &s, scene, fail, batch](const std::string& error) {
          if (!error.empty()) return fail(error);
          s.conn->request("frames.subscribe",
                          Json{{"scene", scene}, {"max_hz", config_.subscriber_hz}},
                          [&s, fail, batch](const Json& r) {
                            if (!r.contains("result")) {
                              return fail("frames.subscribe: " + error_text(r));
                            }
                            s.subscription = r["result"]["subscription"].get<std::uint64_t>();
                            batch->done.done();
                          });
        });
      }
      if (!batch->done.wait_for(std::chrono::seconds(60))) {
        throw std::runtime_error("setting up the subscribers: timed out");
      }
      if (const std::string f = batch->first_failure(); !f.empty()) throw std::runtime_error(f);
    }
  }

  // Each scene's tracker starts at the rev of its last constraint.add: no move applied yet.
  void start_trackers() {
    Countdown done(scenes_.size());
    for (auto& s : scenes_) {
      asio::post(s->strand, [sp = s.get(), &done] {
        std::uint64_t rev0 = 0;
        for (const Dragger* d : sp->editors) rev0 = std::max(rev0, d->add_rev);
        sp->tracker = std::make_unique<MoveTracker>(static_cast<int>(sp->editors.size()), rev0);
        sp->last_solve_rev = rev0;
        done.done();
      });
    }
    done.wait_for(std::chrono::seconds(30));
  }

  // ---- on a scene's strand ----

  void schedule(Dragger& d) {
    const std::int64_t intended =
        d.first_intended + static_cast<std::int64_t>(d.next_move - 1) * d.period;
    if (intended >= window_.end) return;  // the run is over for this connection
    const std::int64_t wake = intended - static_cast<std::int64_t>(config_.spin_us * 1000.0);
    d.timer->expires_at(Clock::time_point(nanoseconds(wake)));
    d.timer->async_wait([this, &d](const boost::system::error_code& ec) {
      if (ec) return;
      send_due(d);
    });
  }

  void send_due(Dragger& d) {
    for (;;) {
      const std::int64_t intended =
          d.first_intended + static_cast<std::int64_t>(d.next_move - 1) * d.period;
      if (intended >= window_.end) return;
      std::int64_t now = ns(Clock::now());
      if (intended > now) {
        if (intended - now > static_cast<std::int64_t>(config_.spin_us * 1000.0) + 50'000) break;
        while (now < intended) now = ns(Clock::now());  // the last few microseconds
      }
      send_move(d, intended, now);
    }
    schedule(d);
  }

  void send_move(Dragger& d, std::int64_t intended, std::int64_t now) {
    const Vec3 p = d.path.position(d.next_move);
    std::string text = d.move_prefix;
    text += Json(p).dump();
    text += "}}";
    d.conn->send(std::move(text));
    d.scene->tracker->on_sent(d.editor, intended, now);
    ++d.next_move;
    if (window_.contains(intended)) {
      std::lock_guard lock(stats_.mutex);
      ++stats_.moves_sent;
      stats_.send_lag.record(static_cast<std::uint64_t>(std::max<std::int64_t>(0, now - intended)));
    }
  }

  void on_dragger_message(Dragger& d, std::string_view text, Clock::time_point received) {
    if (!is_frame(text)) {
      on_notification(text, "dragging connection " + std::to_string(d.index));
      return;
    }
    const auto frame = scan_frame(text);
    if (!frame) {
      stats_.error("bad_frame", std::string(text.substr(0, 120)));
      return;
    }
    if (frame->subscription != d.subscription) return;
    SceneRun& s = *d.scene;
    if (!s.tracker) return;  // a set-up frame
    const std::int64_t t = ns(received);
    std::vector<MoveMatch> matches;
    s.tracker->on_frame(d.editor, frame->rev, t, matches);
    {
      std::lock_guard lock(stats_.mutex);
      if (window_.contains(t)) {
        ++stats_.frames_dragging;
        if (frame->rev > s.last_solve_rev && std::isfinite(frame->solve_micros)) {
          stats_.solve.record(
              static_cast<std::uint64_t>(std::max(0.0, frame->solve_micros) * 1000.0));
        }
      }
      if (d.last_seq != 0 && frame->seq > d.last_seq + 1)
        stats_.seq_gaps += frame->seq - d.last_seq - 1;
      record_locked(matches);
    }
    d.last_seq = frame->seq;
    s.last_solve_rev = std::max(s.last_solve_rev, frame->rev);
    maybe_probe(s);
  }

  void record_locked(const std::vector<MoveMatch>& matches) {
    for (const MoveMatch& m : matches) {
      if (!window_.contains(m.intended)) continue;
      ++stats_.moves_matched;
      stats_.round_trip.record(
          static_cast<std::uint64_t>(std::max<std::int64_t>(0, m.round_trip())));
    }
  }

  void maybe_probe(SceneRun& s) {
    if (s.probing || !s.tracker->wants_anchor()) return;
    const auto now = Clock::now();
    if (now - s.last_probe < std::chrono::duration<double>(config_.probe_interval)) {
      // Come back when the interval has passed, if it is still wanted then.
      auto timer = std::make_shared<asio::steady_timer>(s.strand);
      s.probing = true;
      timer->expires_at(s.last_probe + duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(config_.probe_interval)));
      timer->async_wait([this, &s, timer](const boost::system::error_code&) {
        s.probing = false;
        maybe_probe(s);
      });
      return;
    }
    probe(s, nullptr);
  }

  // constraint.list on the scene's first connection: the exact (rev, last applied move of each
  // editor), without the whole scene that scene.get would make the server build.
  void probe(SceneRun& s, std::function<void()> then) {
    s.probing = true;
    s.last_probe = Clock::now();
    {
      std::lock_guard lock(stats_.mutex);
      ++stats_.probes;
    }
    s.editors.front()->conn->request("constraint.list", Json{{"scene", s.id}},
                                     [this, &s, then](const Json& r) {
                                       s.probing = false;
                                       if (!r.contains("result")) {
                                         stats_.error("probe", "constraint.list: " + error_text(r));
                                       } else {
                                         apply_anchor(s, r["result"]);
                                       }
                                       if (then) then();
                                     });
  }

  void apply_anchor(SceneRun& s, const Json& state) {
    std::vector<std::uint64_t> applied(s.editors.size(), 0);
    std::vector<bool> seen(s.editors.size(), false);
    for (const Json& c : state["constraints"]) {
      const auto id = c["id"].get<std::uint64_t>();
      for (std::size_t e = 0; e < s.editors.size(); ++e) {
        if (s.editors[e]->constraint != id) continue;
        const Json& p = c["target"]["position"];
        const auto k = s.editors[e]->path.index_of(
            {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()});
        if (!k) {
          stats_.error("anchor", fmt::format("scene {}: constraint {} has a target this client "
                                             "never sent (another client edits the scene?)",
                                             s.id, id));
          return;
        }
        applied[e] = *k;
        seen[e] = true;
      }
    }
    if (std::find(seen.begin(), seen.end(), false) != seen.end()) {
      stats_.error("anchor", "scene " + s.id + ": a dragged constraint is gone");
      return;
    }
    std::vector<MoveMatch> matches;
    s.tracker->on_anchor(state["rev"].get<std::uint64_t>(), applied, matches);
    std::lock_guard lock(stats_.mutex);
    record_locked(matches);
  }

  // After the window: constraint.list until every move sent shows as applied.
  void final_probe(SceneRun& s) {
    if (s.probing) {  // one is on its way; try again shortly
      retry_final(s);
      return;
    }
    probe(s, [this, &s] {
      // Every sent move applied at the newest anchor?
      std::uint64_t sent = 0;
      for (int e = 0; e < s.tracker->editors(); ++e) sent += s.tracker->sent(e);
      if (s.tracker->anchor_applied() == sent) {
        s.final_anchor = true;
        s.coalesced = sent - (s.tracker->anchor_rev() - s.tracker->start_rev());
        return;
      }
      retry_final(s);
    });
  }

  void retry_final(SceneRun& s) {
    if (ns(Clock::now()) > window_.end + static_cast<std::int64_t>(config_.drain * 1e9)) return;
    auto timer = std::make_shared<asio::steady_timer>(s.strand, std::chrono::milliseconds(20));
    timer->async_wait([this, &s, timer](const boost::system::error_code&) { final_probe(s); });
  }

  bool all_resolved() {
    Countdown done(scenes_.size());
    std::atomic<bool> resolved{true};
    for (auto& s : scenes_) {
      asio::post(s->strand, [sp = s.get(), &resolved, &done] {
        if (!sp->final_anchor || sp->tracker->unmatched() > 0) resolved = false;
        done.done();
      });
    }
    done.wait_for(std::chrono::seconds(5));
    return resolved;
  }

  void on_subscriber_message(Subscriber& s, std::string_view text, Clock::time_point received) {
    if (!is_frame(text)) {
      s.notifications.fetch_add(1, std::memory_order_relaxed);
      on_notification(text, "subscriber");
      return;
    }
    const auto frame = scan_frame(text);
    if (!frame) {
      stats_.error("bad_frame", std::string(text.substr(0, 120)));
      return;
    }
    if (frame->subscription != s.subscription) return;
    s.frames_total.fetch_add(1, std::memory_order_relaxed);
    if (window_.contains(ns(received))) s.frames_window.fetch_add(1, std::memory_order_relaxed);
  }

  // Notifications other than frames, and messages that are neither notifications nor responses.
  void on_notification(std::string_view text, const std::string& who) {
    const std::string_view method = notification_method(text);
    if (method == "server.warning") {
      stats_.error("server_warning", who + ": " + std::string(text.substr(0, 300)));
    } else if (method.empty()) {
      stats_.error("unexpected", who + ": " + std::string(text.substr(0, 200)));
    }
    // server.hello and scene.changed need nothing.
  }

  void close_draggers_and_subscribers() {
    for (auto& d : draggers_) {
      asio::post(d->scene->strand, [t = d->timer.get()] { t->cancel(); });
      d->conn->close();
    }
    for (auto& s : subscribers_) s->conn->close();
  }

  // ---- the report ----

  Json drag_report(const ServerSample& before, const ServerSample& after) {
    // Read the scenes' state on their strands.
    struct SceneResult {
      std::uint64_t unmatched = 0, violations = 0, coalesced = 0, sent = 0;
      bool final_anchor = false;
    };
    std::vector<SceneResult> results(scenes_.size());
    Countdown done(scenes_.size());
    for (std::size_t i = 0; i < scenes_.size(); ++i) {
      asio::post(scenes_[i]->strand, [sp = scenes_[i].get(), r = &results[i], &done] {
        r->unmatched = sp->tracker->unmatched();
        r->violations = sp->tracker->violations();
        r->coalesced = sp->coalesced;
        r->final_anchor = sp->final_anchor;
        for (int e = 0; e < sp->tracker->editors(); ++e) r->sent += sp->tracker->sent(e);
        done.done();
      });
    }
    done.wait_for(std::chrono::seconds(10));
    std::uint64_t unmatched_all = 0, violations = 0, coalesced = 0, sent_all = 0;
    int unresolved_scenes = 0;
    for (const auto& r : results) {
      unmatched_all += r.unmatched;
      violations += r.violations;
      coalesced += r.coalesced;
      sent_all += r.sent;
      if (!r.final_anchor) ++unresolved_scenes;
    }

    std::lock_guard lock(stats_.mutex);
    const double seconds = config_.duration;
    Json subscribers = nullptr;
    Json per_subscriber = nullptr;
    std::uint64_t frames_subscribers = 0;
    if (!subscribers_.empty()) {
      double lo = INFINITY, hi = 0, sum = 0;
      std::uint64_t notes = 0;
      for (const auto& s : subscribers_) {
        const double rate = static_cast<double>(s->frames_window.load()) / seconds;
        lo = std::min(lo, rate);
        hi = std::max(hi, rate);
        sum += rate;
        frames_subscribers += s->frames_window.load();
        notes += s->notifications.load();
      }
      per_subscriber = sum / static_cast<double>(subscribers_.size());
      subscribers = Json{{"count", subscribers_.size()}, {"max_hz", config_.subscriber_hz},
                         {"frames", frames_subscribers}, {"frames_per_second_mean", per_subscriber},
                         {"frames_per_second_min", lo},  {"frames_per_second_max", hi},
                         {"other_notifications", notes}};
    }
    const std::uint64_t unmatched_window =
        stats_.moves_sent - std::min(stats_.moves_sent, stats_.moves_matched);
    Json report{
        {"mode", "drag"},
        {"config", config_json()},
        {"round_trip_us", histogram_json(stats_.round_trip)},
        {"solve_us", histogram_json(stats_.solve)},
        {"send_lag_us", histogram_json(stats_.send_lag)},
        {"moves_sent", stats_.moves_sent},
        {"moves_matched", stats_.moves_matched},
        {"moves_unmatched", unmatched_window},
        {"moves_sent_all", sent_all},
        {"moves_unmatched_all", unmatched_all},
        {"moves_coalesced", coalesced},
        {"scenes_without_final_state", unresolved_scenes},
        {"association_violations", violations},
        {"probes", stats_.probes},
        {"frames_received", stats_.frames_dragging + frames_subscribers},
        {"frames_received_dragging", stats_.frames_dragging},
        {"frames_seq_gaps_dragging", stats_.seq_gaps},
        {"frames_per_second_per_subscriber", per_subscriber},
        {"subscribers", subscribers},
        {"frames_dropped", metric_delta(before, after, "stance_frames_dropped_total")},
        {"server_metrics",
         {{"frames_sent", metric_delta(before, after, "stance_frames_sent_total")},
          {"messages_sent", metric_delta(before, after, "stance_messages_sent_total")},
          {"messages_received", metric_delta(before, after, "stance_messages_received_total")},
          {"solves", metric_delta(before, after, "stance_solve_seconds_count")},
          {"move_us", histogram_delta_us(before, after, "stance_move_seconds")},
          {"errors", metric_delta(before, after, "stance_errors_total")},
          {"send_queue_bytes_at_end",
           after.metrics ? Json(metric_sum(*after.metrics, "stance_send_queue_bytes").value_or(0))
                         : Json(nullptr)},
          {"unavailable", after.metrics ? Json(nullptr) : Json(after.metrics_error)}}},
        {"server", server_json(before, after, seconds)},
        {"errors", nullptr},
        {"error_kinds", stats_.errors},
        {"error_samples", stats_.error_samples}};
    // Errors: the client's own count plus error responses the server sent (those to notifications
    // are only visible there).
    std::uint64_t errors = 0;
    for (const auto& [kind, n] : stats_.errors) errors += n;
    const Json server_errors = report["server_metrics"]["errors"];
    if (server_errors.is_number())
      errors += static_cast<std::uint64_t>(server_errors.get<double>());
    report["errors"] = errors;
    return report;
  }

  std::uint64_t total_errors() {
    std::lock_guard lock(stats_.mutex);
    std::uint64_t n = 0;
    for (const auto& [kind, count] : stats_.errors) n += count;
    return n;
  }

  Json config_json() const {
    return Json{{"url", config_.url},
                {"connections", config_.connections},
                {"scenes", config_.scenes},
                {"use_default", config_.use_default},
                {"rate_hz", config_.rate},
                {"duration_s", config_.duration},
                {"warmup_s", config_.warmup},
                {"subscribers", config_.subscribers},
                {"subscriber_hz", config_.subscriber_hz},
                {"drag_frames_max_hz", config_.drag_hz},
                {"threads", config_.threads},
                {"radius_m", config_.radius},
                {"period_s", config_.period},
                {"spin_us", config_.spin_us},
                {"busy_poll", config_.busy_poll},
                {"probe_interval_s", config_.probe_interval},
                {"server_pid", config_.server_pid},
                {"idle_scenes", config_.idle_scenes}};
  }

  static void sleep_until(std::int64_t t) {
    std::this_thread::sleep_until(Clock::time_point(nanoseconds(t)));
  }

  const LoadConfig& config_;
  std::ostream& log_;
  Endpoint endpoint_;
  std::vector<std::unique_ptr<asio::io_context>> contexts_;  ///< one per thread
  std::size_t next_context_ = 0;                             ///< set-up thread only
  std::vector<asio::executor_work_guard<asio::io_context::executor_type>> work_;
  std::vector<std::thread> threads_;
  Stats stats_;
  Window window_;
  std::shared_ptr<WsConnection> control_;
  std::vector<std::string> created_;
  std::vector<std::unique_ptr<SceneRun>> scenes_;
  std::vector<std::unique_ptr<Dragger>> draggers_;
  std::vector<std::unique_ptr<Subscriber>> subscribers_;
};

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace

void validate(const LoadConfig& c) {
  parse_ws_url(c.url);
  require(c.connections >= 1 && c.connections <= 10000, "--connections: must be 1..10000");
  require(c.scenes >= 1 && c.scenes <= 10000, "--scenes: must be 1..10000");
  require(c.connections >= c.scenes, "--connections: must be >= --scenes (each scene is dragged)");
  require(!c.use_default || c.scenes == 1, "--use-default: needs --scenes 1");
  require(c.rate > 0 && c.rate <= 1000, "--rate: must be > 0 and <= 1000");
  require(c.duration > 0 && c.duration <= 3600, "--duration: must be > 0 and <= 3600");
  require(c.warmup >= 0 && c.warmup <= 600, "--warmup: must be 0..600");
  require(c.subscribers >= 0 && c.subscribers <= 100000, "--subscribers: must be 0..100000");
  require(c.subscriber_hz > 0 && c.subscriber_hz <= 1000, "--subscriber-hz: must be > 0");
  require(c.drag_hz > 0 && c.drag_hz <= 1000, "--drag-hz: must be > 0");
  require(c.threads >= 1 && c.threads <= 64, "--threads: must be 1..64");
  require(c.radius >= 0 && c.radius <= 0.5, "--radius: must be 0..0.5 m");
  require(c.period > 0, "--period: must be > 0");
  require(c.spin_us >= 0 && c.spin_us <= 10000, "--spin-us: must be 0..10000");
  require(c.probe_interval >= 0, "--probe-interval: must be >= 0");
  require(c.drain >= 0 && c.drain <= 600, "--drain: must be 0..600");
  require(c.idle_scenes >= 0 && c.idle_scenes <= 100000, "--idle-scenes: must be 0..100000");
  require(c.idle_scenes == 0 || c.server_pid > 0, "--idle-scenes: needs --server-pid");
  require(c.setup_batch >= 1, "--setup-batch: must be >= 1");
}

Json run_load(const LoadConfig& config, std::ostream& log) {
  validate(config);
  Run run(config, log);
  return run.run();
}

bool report_ok(const Json& report) {
  if (report.value("errors", std::uint64_t{1}) != 0) return false;
  if (report.value("mode", std::string()) != "drag") return true;
  return report.value("association_violations", std::uint64_t{1}) == 0 &&
         report.value("moves_unmatched", std::uint64_t{1}) == 0 &&
         report["round_trip_us"].value("count", std::uint64_t{0}) > 0;
}

std::string summary_text(const Json& report) {
  std::ostringstream out;
  const auto num = [](const Json& v, const char* format) {
    return v.is_number() ? fmt::format(fmt::runtime(format), v.get<double>()) : std::string("n/a");
  };
  const auto row = [&](const char* name, const Json& h) {
    out << fmt::format("  {:<12} p50 {:>9} p90 {:>9} p99 {:>9} p99.9 {:>9} max {:>9} us  (n={})\n",
                       name, num(h["p50"], "{:.1f}"), num(h["p90"], "{:.1f}"),
                       num(h["p99"], "{:.1f}"), num(h["p999"], "{:.1f}"), num(h["max"], "{:.1f}"),
                       h.value("count", 0));
  };
  if (report.value("mode", std::string()) == "idle_scenes") {
    const Json& i = report["idle_scenes"];
    out << fmt::format(
        "idle scenes: {} created, server RSS {:.1f} MB -> {:.1f} MB, {:.1f} KB per "
        "scene\n",
        i["count"].get<int>(), i["rss_before_bytes"].get<double>() / 1e6,
        i["rss_after_bytes"].get<double>() / 1e6, i["bytes_per_scene"].get<double>() / 1024.0);
    out << fmt::format("errors: {}\n", report["errors"].get<std::uint64_t>());
    return out.str();
  }
  const Json& c = report["config"];
  out << fmt::format(
      "stance-load: {} connection(s) over {} scene(s) at {} Hz for {} s, {} "
      "subscriber(s)\n",
      c["connections"].get<int>(), c["scenes"].get<int>(), c["rate_hz"].get<double>(),
      c["duration_s"].get<double>(), c["subscribers"].get<int>());
  row("round trip", report["round_trip_us"]);
  row("solve", report["solve_us"]);
  row("send lag", report["send_lag_us"]);
  out << fmt::format(
      "  moves sent {}, matched {}, unmatched {}, coalesced {}, probes {}\n",
      report["moves_sent"].get<std::uint64_t>(), report["moves_matched"].get<std::uint64_t>(),
      report["moves_unmatched"].get<std::uint64_t>(),
      report["moves_coalesced"].get<std::uint64_t>(), report["probes"].get<std::uint64_t>());
  out << fmt::format(
      "  frames received {} (dragging {}, subscribers {}), dropped by the server {}\n",
      report["frames_received"].get<std::uint64_t>(),
      report["frames_received_dragging"].get<std::uint64_t>(),
      report["frames_received"].get<std::uint64_t>() -
          report["frames_received_dragging"].get<std::uint64_t>(),
      num(report["frames_dropped"], "{:.0f}"));
  if (report["subscribers"].is_object()) {
    const Json& s = report["subscribers"];
    out << fmt::format("  per subscriber {:.1f} frames/s (min {:.1f}, max {:.1f}) at max_hz {}\n",
                       s["frames_per_second_mean"].get<double>(),
                       s["frames_per_second_min"].get<double>(),
                       s["frames_per_second_max"].get<double>(), s["max_hz"].get<double>());
  }
  const Json& move = report["server_metrics"]["move_us"];
  if (move.is_object() && move["mean"].is_number()) {
    out << fmt::format(
        "  server part (a goal.move read to its frame published): mean {:.1f} us, median <= {} "
        "us, p99 <= {} us (n={:.0f}, /metrics stance_move_seconds)\n",
        move["mean"].get<double>(), num(move["p50_at_most"], "{:.0f}"),
        num(move["p99_at_most"], "{:.0f}"), move["count"].get<double>());
  }
  if (report["server"].is_object()) {
    const Json& s = report["server"];
    out << fmt::format("  server CPU {:.2f} s ({:.0f}% of one core), RSS {}\n",
                       s["cpu_seconds"].get<double>(), s["cpu_percent"].get<double>(),
                       s["rss_bytes"].is_number()
                           ? fmt::format("{:.1f} MB", s["rss_bytes"].get<double>() / 1e6)
                           : std::string("n/a"));
  }
  out << fmt::format("  errors {}, association violations {}\n",
                     report["errors"].get<std::uint64_t>(),
                     report["association_violations"].get<std::uint64_t>());
  for (const auto& e : report["error_samples"]) out << "    " << e.get<std::string>() << "\n";
  return out.str();
}

}  // namespace stance::load
