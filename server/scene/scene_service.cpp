#include "scene/scene_service.hpp"

#include <atomic>
#include <chrono>
#include <cstring>
#include <future>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <stdexcept>
#include <vector>

#include <spdlog/spdlog.h>
#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>

#include "common/check.hpp"
#include "net/rpc.hpp"
#include "scene/journal_writer.hpp"
#include "scene/json_io.hpp"
#include "scene/scene_methods.hpp"
#include "timeline/action_json.hpp"

namespace stance {

namespace asio = boost::asio;
namespace fs = std::filesystem;
using nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

namespace {

// The error a failed request is answered with.
rpc::Error to_rpc_error(const FieldError& e) {
  const std::string& problem = e.problem();
  bool unknown_name = false;
  for (const char* prefix :
       {"unknown site", "unknown DOF", "unknown dof", "unknown joint", "unknown segment"}) {
    unknown_name = unknown_name || problem.rfind(prefix, 0) == 0;
  }
  rpc::Error err = rpc::invalid_params(e.field(), problem);
  if (unknown_name) err.code = rpc::code::kUnknownSite;
  return err;
}

rpc::Error unknown_scene(const std::string& id) {
  return rpc::Error{rpc::code::kUnknownScene, "unknown scene '" + id + "'",
                    json{{"field", "scene"}}};
}

std::string scene_param(const json& params) {
  const json* s = io::member(params, "scene");
  if (s == nullptr) throw FieldError("scene", "missing");
  return io::string(*s, "scene", kMaxNameLength);
}

}  // namespace

// One scene with its strand and timers; every member is touched only on `strand`.
struct SceneEntry : std::enable_shared_from_this<SceneEntry> {
  SceneEntry(const asio::any_io_executor& executor, std::unique_ptr<Scene> s)
      : scene(std::move(s)),
        strand(asio::make_strand(executor)),
        frame_timer(strand),
        journal_timer(strand),
        tick_timer(strand) {}
  std::unique_ptr<Scene> scene;
  asio::strand<asio::any_io_executor> strand;
  asio::steady_timer frame_timer;
  bool frame_timer_armed = false;
  asio::steady_timer journal_timer;
  bool journal_timer_armed = false;
  asio::steady_timer tick_timer;  ///< drives the clock while it plays
  bool ticking = false;
  SteadyClock::time_point last_tick{};
  bool deleted = false;
  /// The service is gone (destroyed while a shared context runs on): a handler still queued on
  /// the strand or a timer returns without touching it.
  bool detached = false;

  // goal.move requests waiting for the next solve, filled from the I/O threads.
  struct Move {
    net::PeerPtr peer;
    net::Request req;
  };
  std::mutex moves_mutex;
  std::vector<Move> moves;
  bool drain_posted = false;

  // The newest state of a drag waiting for the journal writer; one job per scene at a time writes
  // whatever is newest when it runs, so a writer that falls behind holds one state per scene.
  struct JournalBox {
    std::mutex mutex;
    std::optional<SceneState> state;
  };
  std::shared_ptr<JournalBox> journal_box = std::make_shared<JournalBox>();
};

struct SceneService::Impl {
  explicit Impl(SceneServiceConfig c) : config(std::move(c)) {
    if (config.threads > 0) {
      pool.emplace(static_cast<std::size_t>(config.threads));
    } else if (config.io_context == nullptr) {
      throw std::invalid_argument("SceneServiceConfig: threads 0 needs an io_context");
    }
  }

  asio::any_io_executor executor() {
    if (pool) return pool->get_executor();
    return config.io_context->get_executor();
  }
  // Whether queued work can still run: false once a shared context has been stopped (the
  // server's shutdown), when only the stopping thread is left.
  bool running() const { return pool || !config.io_context->stopped(); }

  // Runs `fn` on the entry's strand, unless the service is gone by then. Every handler the
  // service queues goes through here or checks `detached` first: on a shared context it may
  // run after the service's destructor.
  template <typename Fn>
  static void on_strand(const std::shared_ptr<SceneEntry>& entry, Fn fn) {
    asio::post(entry->strand, [entry, fn = std::move(fn)]() mutable {
      if (!entry->detached) fn();
    });
  }

  // Runs fn(entry) for every scene (and every deleted one still held) on its strand and waits
  // for all of them; on a shared context that has been stopped, runs it on this thread (nothing
  // else can touch the scenes then). Not from a thread of the context.
  template <typename Fn>
  void on_every_strand(Fn fn) {
    for (const auto& e : entries(true)) {
      if (!running()) {
        fn(*e);
        continue;
      }
      std::promise<void> done;
      auto future = done.get_future();
      asio::post(e->strand, [&fn, &e, &done] {
        fn(*e);
        done.set_value();
      });
      future.wait();
    }
  }

  // The scenes, and with `deleted` the deleted ones that handlers still hold, at this moment.
  std::vector<std::shared_ptr<SceneEntry>> entries(bool deleted = false) const {
    std::vector<std::shared_ptr<SceneEntry>> out;
    std::shared_lock lock(mutex);
    for (const auto& [id, e] : scenes) out.push_back(e);
    if (deleted) {
      for (const auto& w : deleted_scenes) {
        if (auto e = w.lock()) out.push_back(std::move(e));
      }
    }
    return out;
  }

  // The service is going: whatever is still queued for the scene, or armed on its timers, will
  // find it detached.
  static void detach(SceneEntry& e) {
    e.detached = true;
    e.frame_timer.cancel();
    e.journal_timer.cancel();
    e.tick_timer.cancel();
  }

  SceneServiceConfig config;
  std::optional<asio::thread_pool> pool;  ///< the service's own threads, when it has any
  /// Writes drags' journal records off these threads; shared with the journal timers' handlers,
  /// which may outlive the service on a context that keeps running.
  std::shared_ptr<JournalWriter> writer = std::make_shared<JournalWriter>();
  mutable std::shared_mutex mutex;  // guards `scenes`
  std::map<std::string, std::shared_ptr<SceneEntry>> scenes;
  /// Deleted scenes that handlers still hold (their strands may still run queued requests,
  /// answered "unknown scene", or cancelled timers): the destructor detaches them too.
  std::vector<std::weak_ptr<SceneEntry>> deleted_scenes;
  std::atomic<std::uint64_t> next_scene{2};
  std::atomic<std::uint64_t> next_subscription{1};

  fs::path scene_dir(const std::string& id) const { return config.data_dir / "scenes" / id; }

  std::shared_ptr<SceneEntry> find(const std::string& id) const {
    std::shared_lock lock(mutex);
    const auto it = scenes.find(id);
    return it == scenes.end() ? nullptr : it->second;
  }

  // ---- start-up ----

  void restore() {
    std::error_code ec;
    fs::create_directories(config.data_dir / "scenes", ec);
    if (ec) {
      throw StorageError("cannot create " + (config.data_dir / "scenes").string() + ": " +
                         ec.message());
    }
    for (const auto& dir : fs::directory_iterator(config.data_dir / "scenes")) {
      if (!dir.is_directory()) continue;
      if (SceneStore::is_removed(dir.path())) {
        fs::remove_all(dir.path(), ec);  // a deletion that a crash interrupted
        continue;
      }
      const std::string id = dir.path().filename().string();
      try {
        std::optional<json> state = SceneStore::load(dir.path());
        if (!state) continue;
        const HumanParameters params = figure_parameters_from_json(
            state->contains("figure") ? (*state)["figure"] : json::object(), "figure");
        auto figure = scene_figure(params);
        auto scene = std::make_unique<Scene>(id, figure, state_from_json(figure->model, *state));
        apply_posture(figure->model, scene->state.posture, scene->data);
        scene->store = std::make_shared<SceneStore>(dir.path());
        solve_report(*scene);
        add(std::move(scene));
        if (id.size() > 1 && id[0] == 's') {
          const std::uint64_t n = std::strtoull(id.c_str() + 1, nullptr, 10);
          if (n >= next_scene) next_scene = n + 1;
        }
      } catch (const std::exception& e) {
        spdlog::error("scene '{}' in {} could not be restored and is left as is: {}", id,
                      dir.path().string(), e.what());
      }
    }
    if (!find("default")) create("default", "default", HumanParameters{});
  }

  SolverOptions solver_options() const {
    SolverOptions options;
    options.max_seconds = config.solve_seconds;
    options.max_iterations = config.solve_iterations;
    return options;
  }

  // Fills scene.report for the posture as it stands, without moving it.
  void solve_report(Scene& scene) const {
    Data probe = scene.data;
    scene.report = solve_scene(*scene.figure, scene.state, probe, solver_options());
    scene.solved = true;
  }

  std::shared_ptr<SceneEntry> add(std::unique_ptr<Scene> scene) {
    auto entry = std::make_shared<SceneEntry>(executor(), std::move(scene));
    std::unique_lock lock(mutex);
    scenes[entry->scene->id] = entry;
    return entry;
  }

  std::shared_ptr<SceneEntry> create(const std::string& id, std::string name,
                                     const HumanParameters& params) {
    auto figure = scene_figure(params);
    auto scene = std::make_unique<Scene>(id, figure, initial_state(*figure, std::move(name)));
    apply_posture(figure->model, scene->state.posture, scene->data);
    scene->store = std::make_shared<SceneStore>(scene_dir(id));
    scene->store->snapshot(state_to_json(figure->model, scene->state));
    solve_report(*scene);
    return add(std::move(scene));
  }

  // ---- answering ----

  static void reply(const net::PeerPtr& peer, const net::Request& req, const json& result) {
    if (!req.notification) peer->send(rpc::result_text(req.id, result));
  }
  static void reply(const net::PeerPtr& peer, const net::Request& req, const MethodResult& result) {
    if (req.notification) return;
    if (const auto* raw = std::get_if<rpc::RawResult>(&result)) {
      peer->send(rpc::raw_result_text(req.id, *raw));
    } else {
      peer->send(rpc::result_text(req.id, std::get<json>(result)));
    }
  }
  void reply_error(const net::PeerPtr& peer, const net::Request& req, const rpc::Error& e) {
    if (config.on_error) config.on_error(e.code);
    if (!req.notification) peer->send(rpc::error_text(req.id, e));
  }

  // Runs `body` and answers with its result or the error it throws.
  template <typename Body>
  void answer(const net::PeerPtr& peer, const net::Request& req, Body&& body) {
    try {
      reply(peer, req, body());
    } catch (const rpc::Error& e) {
      reply_error(peer, req, e);
    } catch (const FieldError& e) {
      reply_error(peer, req, to_rpc_error(e));
    } catch (const StorageError& e) {
      spdlog::error("{}: {}", req.method, e.what());
      reply_error(
          peer, req,
          rpc::Error{rpc::code::kStorageFailed,
                     std::string("the edit could not be stored and was not applied: ") + e.what(),
                     json()});
    } catch (const std::exception& e) {
      spdlog::error("{}: internal error: {}", req.method, e.what());
      reply_error(peer, req, rpc::Error{rpc::code::kInternalError, e.what(), json()});
    }
  }

  // Params without the routing fields; checks an expected revision.
  static json method_params(const Scene& scene, const json& params) {
    json p = params;
    p.erase("scene");
    if (const json* rev = io::member(params, "rev")) {
      const std::uint64_t expected = io::count(*rev, "rev", UINT64_MAX);
      if (expected != scene.state.rev) {
        throw rpc::Error{rpc::code::kStaleRevision,
                         "the scene is at revision " + std::to_string(scene.state.rev) + ", not " +
                             std::to_string(expected),
                         json{{"field", "rev"}, {"rev", scene.state.rev}}};
      }
      p.erase("rev");
    }
    return p;
  }

  // Appends `state` to the scene's journal and syncs it; throws StorageError when it is not
  // stored (a full disk; a removed store, which no edit should reach).
  static void store_synced(Scene& scene, const SceneState& state) {
    if (!scene.store->append(state_to_json(scene.figure->model, state), true)) {
      throw StorageError("the scene's files have been removed");
    }
  }

  // Makes `next`/`data` the scene's state: journals first (the edit is lost, not half-applied,
  // when that fails), then pushes the undo history.
  void commit(SceneEntry& e, SceneState next, Data data, std::string_view what, bool sync,
              bool fold_undo) {
    Scene& scene = *e.scene;
    next.posture = posture_of(data);
    next.rev = scene.state.rev + 1;
    if (sync) {
      store_synced(scene, next);
      scene.journal_dirty = false;
    } else {
      scene.journal_dirty = true;
      schedule_journal(e);
    }
    if (!fold_undo) {
      scene.undo.push_back(std::move(scene.state));
      if (scene.undo.size() > kMaxUndo) scene.undo.pop_front();
      scene.redo.clear();
    }
    scene.state = std::move(next);
    scene.data = std::move(data);
    scene.last_edit = std::string(what);
  }

  void schedule_journal(SceneEntry& e) {
    if (e.journal_timer_armed) return;
    e.journal_timer_armed = true;
    e.journal_timer.expires_after(std::chrono::milliseconds(50));
    // The handler keeps the entry alive: a deleted scene's cancelled timer still runs it.
    e.journal_timer.async_wait(
        [writer = writer, self = e.shared_from_this()](const boost::system::error_code&) {
          self->journal_timer_armed = false;
          journal_now(*writer, *self);
        });
  }

  // Hands the scene's state, changed by goal.move notifications since the last record, to the
  // journal writer (the strand goes on with moves and frames meanwhile). The record is written
  // unless an edit stored a newer state first; one that cannot be written is logged (the
  // notifications were never acknowledged) and the next move journals the drag again.
  static void journal_now(JournalWriter& writer, SceneEntry& e) {
    Scene& scene = *e.scene;
    if (e.deleted || e.detached) return;
    if (scene.change_pending) notify_changed(scene, scene.change_editor, "goal.move");
    if (!scene.journal_dirty) return;
    scene.journal_dirty = false;
    const std::shared_ptr<SceneEntry::JournalBox>& box = e.journal_box;
    bool post = false;
    {
      std::lock_guard lock(box->mutex);
      post = !box->state;
      box->state = scene.state;
    }
    if (!post) return;  // the job already queued writes this newer state
    writer.post([box, store = scene.store, figure = scene.figure, id = scene.id] {
      std::optional<SceneState> state;
      {
        std::lock_guard lock(box->mutex);
        state.swap(box->state);
      }
      if (!state) return;
      try {
        store->append(state_to_json(figure->model, *state), false);
      } catch (const StorageError& err) {
        spdlog::error("scene '{}': goal moves not journaled: {}", id, err.what());
      }
    });
  }

  void observe(const PostureReport& report) {
    if (config.on_solve) config.on_solve(report.solve.seconds);
  }

  void remember(Scene& scene, const net::PeerPtr& peer) { scene.members[peer->id()] = peer; }

  static void notify_changed(Scene& scene, const net::PeerPtr& editor, std::string_view what) {
    notify_changed(scene, editor ? std::optional(editor->id()) : std::nullopt, what);
  }

  // Tells every member but `editor` (all when none) that the scene is at a new revision.
  static void notify_changed(Scene& scene, std::optional<std::uint64_t> editor,
                             std::string_view what) {
    scene.change_pending = false;  // this announcement names the newest revision
    const std::string text = rpc::notification_text(
        "scene.changed", json{{"scene", scene.id}, {"rev", scene.state.rev}, {"what", what}});
    for (auto it = scene.members.begin(); it != scene.members.end();) {
      auto peer = it->second.lock();
      if (!peer || !peer->is_open()) {
        it = scene.members.erase(it);
        continue;
      }
      if (!editor || peer->id() != *editor) peer->send(text);
      ++it;
    }
  }

  // ---- frames ----

  // `ignore_rate`: send every pending frame now, whatever max_hz; used for the last frame of a
  // play so that it reaches clients before "clock.stopped" does.
  void publish(SceneEntry& e, bool ignore_rate = false) {
    Scene& scene = *e.scene;
    ++scene.frame_seq;
    for (Subscription& s : scene.subscriptions) s.pending = true;
    flush_frames(e, ignore_rate);
  }

  void flush_frames(SceneEntry& e, bool ignore_rate = false) {
    Scene& scene = *e.scene;
    const auto now = SteadyClock::now();
    auto earliest = SteadyClock::time_point::max();
    // Serialised once per distinct field set and tick.
    std::vector<std::pair<const FrameFields*, std::string>> bodies;
    const auto body_for = [&](const FrameFields& f) -> const std::string& {
      for (auto& [fields, text] : bodies) {
        if (std::memcmp(fields, &f, sizeof f) == 0) return text;
      }
      std::string text = frame_text(scene, f);
      bodies.emplace_back(&f, std::move(text));
      return bodies.back().second;
    };
    std::erase_if(scene.subscriptions, [](const Subscription& s) {
      auto peer = s.peer.lock();
      return !peer || !peer->is_open();
    });
    for (Subscription& s : scene.subscriptions) {
      if (!s.pending) continue;
      const auto due = s.last_sent + std::chrono::duration_cast<SteadyClock::duration>(
                                         std::chrono::duration<double>(s.min_interval));
      if (due > now && !ignore_rate) {
        earliest = std::min(earliest, due);
        continue;
      }
      // The peer may have gone since the sweep above (its last owner is another thread).
      auto peer = s.peer.lock();
      if (!peer) continue;
      const std::string& body = body_for(s.fields);
      auto text = std::make_shared<std::string>();
      text->reserve(body.size() + 80);
      *text += R"({"jsonrpc":"2.0","method":"frame","params":{"subscription":)";
      *text += std::to_string(s.id);
      *text += ',';
      text->append(body, 1, std::string::npos);
      *text += '}';
      peer->send_frame(s.id, std::move(text));
      s.pending = false;
      s.last_sent = now;
    }
    if (earliest != SteadyClock::time_point::max() && !e.frame_timer_armed) {
      e.frame_timer_armed = true;
      e.frame_timer.expires_at(earliest);
      e.frame_timer.async_wait(
          [this, self = e.shared_from_this()](const boost::system::error_code&) {
            if (self->detached) return;
            self->frame_timer_armed = false;
            if (!self->deleted) flush_frames(*self);
          });
    }
  }

  // ---- methods on a scene's strand ----

  void run(const std::shared_ptr<SceneEntry>& entry, const net::PeerPtr& peer,
           const net::Request& req) {
    SceneEntry& e = *entry;
    Scene& scene = *e.scene;
    if (e.deleted) {
      reply_error(peer, req, unknown_scene(scene.id));
      return;
    }
    remember(scene, peer);
    bool changed = false;
    bool clock_only = false;  // moved the clock, not the state: no journal, no new rev
    answer(peer, req, [&]() -> MethodResult {
      const json params = method_params(scene, req.params);
      if (req.method == "scene.undo" || req.method == "scene.redo") {
        io::expect_object(params, "", {});
        const bool undo = req.method == "scene.undo";
        auto& from = undo ? scene.undo : scene.redo;
        if (from.empty()) {
          throw rpc::Error{rpc::code::kNothingToUndo, undo ? "nothing to undo" : "nothing to redo",
                           json()};
        }
        SceneState target = from.back();
        Data data(scene.figure->model);
        apply_posture(scene.figure->model, target.posture, data);
        target.rev = scene.state.rev + 1;
        store_synced(scene, target);
        from.pop_back();
        auto& to = undo ? scene.redo : scene.undo;
        to.push_back(std::move(scene.state));
        scene.state = std::move(target);
        scene.data = std::move(data);
        scene.last_edit.clear();
        scene.journal_dirty = false;
        solve_report(scene);
        update_shown(scene);
        changed = true;
        return with_frame(json{{"rev", scene.state.rev}}, scene);
      }
      if (req.method.rfind("clock.", 0) == 0) {
        rpc::RawResult result = clock_method(entry, req.method, params);
        changed = req.method != "clock.get";
        clock_only = true;
        return result;
      }
      if (req.method == "frames.subscribe") return subscribe(e, peer, params);
      if (req.method == "frames.unsubscribe") return unsubscribe(e, peer, params);
      const SceneMethod* m = find_scene_method(req.method);
      STANCE_ASSERT(m != nullptr);
      if (m->read != nullptr) return m->read(scene, params);
      SceneState next = scene.state;
      Data data = scene.data;
      EditContext ctx{scene, params, next, data};
      json result = m->edit(ctx);
      if (ctx.solve) {
        const PostureReport& report = solve_scene(*scene.figure, next, data, solver_options());
        observe(report);
        commit(e, std::move(next), std::move(data), req.method, true, false);
        scene.report = report;
        settle_later(entry);
      } else {
        commit(e, std::move(next), std::move(data), req.method, true, false);
        solve_report(scene);
      }
      changed = true;
      update_shown(scene);
      result["rev"] = scene.state.rev;
      return with_frame(result, scene);
    });
    if (changed) {
      notify_changed(scene, peer, req.method);
      publish(e);
      if (!clock_only) prefill(entry);
    }
  }

  // Rebuilds the timeline's checkpoints a few frames at a time in idle moments of the strand,
  // so that seeks after an edit are cheap again soon after it.
  void prefill(const std::shared_ptr<SceneEntry>& entry) {
    Scene& scene = *entry->scene;
    if (entry->deleted || !scene.playback || scene.state.timeline.actions.empty()) return;
    constexpr int kFramesPerTurn = 20;  // about 1 ms of solving, then other work goes first
    try {
      if (extend_checkpoints(*scene.playback, scene.state.timeline, kFramesPerTurn)) return;
    } catch (const std::exception& err) {
      spdlog::error("scene '{}': checkpoints not built: {}", scene.id, err.what());
      return;
    }
    on_strand(entry, [this, entry] { prefill(entry); });
  }

  // ---- the clock ----

  rpc::RawResult clock_method(const std::shared_ptr<SceneEntry>& entry, const std::string& method,
                              const json& params) {
    Scene& scene = *entry->scene;
    Clock c = scene.clock;
    const double duration = timeline_duration(scene.state.timeline);
    const auto time = [&](const char* key) {
      return io::number_at(params, key, "", std::nullopt, 0.0, 3600.0);
    };
    if (method == "clock.get") {
      io::expect_object(params, "", {});
    } else if (method == "clock.play") {
      io::expect_object(params, "", {"from", "rate", "loop"});
      c = io::member(params, "from") != nullptr ? run_from(c, time("from")) : play(c);
      if (io::member(params, "rate") != nullptr) {
        c = set_rate(c, io::number_at(params, "rate", "", 1.0, -16.0, 16.0));
      }
      if (const json* loop = io::member(params, "loop")) {
        if (loop->is_boolean()) {
          c = set_loop(c, loop->get<bool>(), 0.0, std::max(duration, 1e-3));
        } else {
          io::expect_object(*loop, "loop", {"begin", "end"});
          c = set_loop(c, true, io::number_at(*loop, "begin", "loop", 0.0, 0.0, 3600.0),
                       io::number_at(*loop, "end", "loop", std::max(duration, 1e-3), 0.0, 3600.0));
        }
      }
      // Playing from the end of a finished sequence starts it again.
      if (io::member(params, "from") == nullptr && !c.loop && c.rate > 0.0 && c.t >= duration) {
        c = seek(c, 0.0);
      }
    } else if (method == "clock.pause") {
      io::expect_object(params, "", {});
      c = pause(c);
    } else if (method == "clock.seek") {
      io::expect_object(params, "", {"t"});
      c.mode = ClockMode::kRunning;  // a seek shows the timeline at t
      c = seek(c, time("t"));
    } else if (method == "clock.step") {
      io::expect_object(params, "", {"dt"});
      c.mode = ClockMode::kRunning;
      c = step(c,
               io::number_at(params, "dt", "", 1.0 / scene.state.timeline.settings.frame_rate,
                             -3600.0, 3600.0),
               duration);
    } else if (method == "clock.freeze") {
      io::expect_object(params, "", {});
      c = freeze(c);
    } else {
      throw rpc::Error{rpc::code::kMethodNotFound, "unknown method '" + method + "'",
                       json{{"method", method}}};
    }
    const Clock before = scene.clock;
    scene.clock = c;
    try {
      update_shown(scene);
    } catch (...) {
      scene.clock = before;
      update_shown(scene);
      throw;
    }
    if (scene.clock.playing) start_ticking(entry);
    if (before.mode == ClockMode::kRunning && scene.clock.mode == ClockMode::kFrozen) {
      settle_later(entry);  // what the timeline's display held up
    }
    return with_frame(json{{"clock", clock_to_json(scene.clock)}, {"duration", duration}}, scene);
  }

  void start_ticking(const std::shared_ptr<SceneEntry>& entry) {
    if (entry->ticking) return;
    entry->ticking = true;
    entry->last_tick = SteadyClock::now();
    schedule_tick(entry);
  }

  void schedule_tick(const std::shared_ptr<SceneEntry>& entry) {
    entry->tick_timer.expires_after(std::chrono::duration_cast<SteadyClock::duration>(
        std::chrono::duration<double>(1.0 / config.tick_hz)));
    entry->tick_timer.async_wait([this, entry](const boost::system::error_code& ec) {
      if (entry->detached) return;
      if (ec || entry->deleted) {
        entry->ticking = false;
        return;
      }
      tick(entry);
    });
  }

  void tick(const std::shared_ptr<SceneEntry>& entry) {
    Scene& scene = *entry->scene;
    const auto now = SteadyClock::now();
    const double dt = std::chrono::duration<double>(now - entry->last_tick).count();
    entry->last_tick = now;
    if (!scene.clock.playing || scene.clock.mode != ClockMode::kRunning) {
      entry->ticking = false;
      return;
    }
    scene.clock = advance(scene.clock, dt, timeline_duration(scene.state.timeline));
    try {
      update_shown(scene);
    } catch (const std::exception& err) {
      spdlog::error("scene '{}': the timeline cannot be played: {}", scene.id, err.what());
      scene.clock = pause(scene.clock);
    }
    if (scene.shown != nullptr) observe(scene.shown->report);
    publish(*entry, /*ignore_rate=*/!scene.clock.playing);
    if (scene.clock.playing) {
      schedule_tick(entry);
    } else {
      entry->ticking = false;
      notify_changed(scene, nullptr, "clock.stopped");
    }
  }

  json subscribe(SceneEntry& e, const net::PeerPtr& peer, const json& params) {
    io::expect_object(params, "", {"max_hz", "fields"});
    Subscription s;
    s.id = next_subscription++;
    s.peer = peer;
    const double hz =
        io::number_at(params, "max_hz", "", config.max_frame_hz, 0.1, config.max_frame_hz);
    s.min_interval = 1.0 / hz;
    if (const json* f = io::member(params, "fields")) {
      if (!f->is_array()) throw FieldError("fields", "expected an array of field names");
      constexpr std::size_t kFieldNames = 7;
      if (f->size() > kFieldNames) {
        throw FieldError("fields", "at most " + std::to_string(kFieldNames) + " distinct names");
      }
      s.fields = FrameFields{false, false, false, false, false, false, false};
      for (std::size_t i = 0; i < f->size(); ++i) {
        const std::string field = "fields[" + std::to_string(i) + "]";
        const std::string name = io::string((*f)[i], field);
        bool* flag = name == "root"              ? &s.fields.root
                     : name == "q"               ? &s.fields.q
                     : name == "com"             ? &s.fields.com
                     : name == "balance"         ? &s.fields.balance
                     : name == "support_polygon" ? &s.fields.support_polygon
                     : name == "solve"           ? &s.fields.solve
                     : name == "segments"        ? &s.fields.segments
                                                 : nullptr;
        if (flag == nullptr) {
          throw FieldError(field, "unknown field '" + name +
                                      "' (root, q, com, balance, support_polygon, solve, "
                                      "segments)");
        }
        if (*flag) throw FieldError(field, "'" + name + "' named twice");
        *flag = true;
      }
    }
    constexpr std::size_t kMaxSubscriptions = 4096;
    if (e.scene->subscriptions.size() >= kMaxSubscriptions) {
      throw rpc::Error{rpc::code::kLimitExceeded, "too many subscriptions on this scene",
                       json{{"limit", kMaxSubscriptions}}};
    }
    s.pending = true;  // the current frame right away
    e.scene->subscriptions.push_back(s);
    on_strand(e.shared_from_this(), [this, &e] { flush_frames(e); });
    return json{{"subscription", s.id}, {"scene", e.scene->id}, {"max_hz", hz}};
  }

  json unsubscribe(SceneEntry& e, const net::PeerPtr& peer, const json& params) {
    io::expect_object(params, "", {"subscription"});
    const json* id = io::member(params, "subscription");
    if (id == nullptr) throw FieldError("subscription", "missing");
    const std::uint64_t sid = io::count(*id, "subscription", UINT64_MAX);
    const auto n = std::erase_if(e.scene->subscriptions, [&](const Subscription& s) {
      auto p = s.peer.lock();
      return s.id == sid && p && p->id() == peer->id();
    });
    if (n == 0) {
      throw rpc::Error{rpc::code::kUnknownSubscription,
                       "unknown subscription " + std::to_string(sid),
                       json{{"field", "subscription"}}};
    }
    return json{{"unsubscribed", sid}};
  }

  // goal.moves queued since the last drain: applied in order, solved once.
  void drain_moves(const std::shared_ptr<SceneEntry>& entry) {
    SceneEntry& e = *entry;
    std::vector<SceneEntry::Move> moves;
    {
      std::lock_guard lock(e.moves_mutex);
      moves.swap(e.moves);
      e.drain_posted = false;
    }
    Scene& scene = *e.scene;
    if (e.deleted) {
      for (auto& m : moves) reply_error(m.peer, m.req, unknown_scene(scene.id));
      return;
    }
    SceneState next = scene.state;
    Data data = scene.data;
    std::vector<SceneEntry::Move*> accepted;
    bool sync = false;
    const SceneMethod* move_goal = find_scene_method("goal.move");
    for (auto& m : moves) {
      remember(scene, m.peer);
      try {
        const json params = method_params(scene, m.req.params);
        // A goal move that throws changes nothing (and none touches the posture), so the batch
        // is applied to one state.
        EditContext ctx{scene, params, next, data};
        move_goal->edit(ctx);
        accepted.push_back(&m);
        sync = sync || !m.req.notification;
      } catch (const rpc::Error& err) {
        reply_error(m.peer, m.req, err);
      } catch (const FieldError& err) {
        reply_error(m.peer, m.req, to_rpc_error(err));
      }
    }
    if (accepted.empty()) return;
    const PostureReport& report = solve_scene(*scene.figure, next, data, solver_options());
    observe(report);
    // A drag is one undo step: moves of the same constraint fold into the first.
    const std::string what =
        "goal.move:" + accepted.back()->req.params.value("constraint", json()).dump();
    const bool fold = scene.last_edit == what;
    try {
      commit(e, std::move(next), std::move(data), what, sync, fold);
    } catch (const StorageError& err) {
      for (auto* m : accepted) {
        reply_error(m->peer, m->req,
                    rpc::Error{rpc::code::kStorageFailed,
                               std::string("the edit could not be stored and was not applied: ") +
                                   err.what(),
                               json()});
      }
      return;
    }
    scene.report = report;
    try {
      update_shown(scene);
    } catch (const std::exception& err) {
      spdlog::error("scene '{}': the timeline cannot be played: {}", scene.id, err.what());
    }
    const json result{{"rev", scene.state.rev}};
    for (auto* m : accepted) reply(m->peer, m->req, result);
    // The members hear of a drag when it starts and of a goal.move request at once; of the
    // notifications that follow, at most once per journal flush (50 ms), with the newest
    // revision: frames already carry every move, and a drag at 60 Hz to a thousand members
    // would otherwise double what the server sends.
    if (!fold || sync) {
      notify_changed(scene, accepted.back()->peer, "goal.move");
    } else {
      scene.change_pending = true;
      scene.change_editor = accepted.back()->peer->id();
    }
    publish(e);
    if (config.on_move) {
      const auto now = std::chrono::steady_clock::now();
      for (auto* m : accepted) {
        if (m->req.received == std::chrono::steady_clock::time_point{}) continue;
        config.on_move(std::chrono::duration<double>(now - m->req.received).count());
      }
    }
    settle_later(entry);
  }

  // A solve that the time or iteration cap cut short (a long jump of a goal, a slow machine)
  // leaves the figure short of goals it can reach. The scene then continues it: the same goals
  // again from where it stopped, one pass per turn of the strand so that moves, edits and frames
  // interleave; each pass moves the live figure only (the revision, its stored posture and the
  // undo step stay) and is sent to the subscribers. It stops when the goals converge or reach a
  // minimum, when anything else changes the scene (its revision moves on, or a move is waiting),
  // while the clock runs the timeline (until it is frozen again), when a pass met the iteration
  // cap having lowered the energy by less than 1 %, or after config.max_settle_passes.
  static constexpr double kSettleProgress = 0.99;

  static bool cut_short(const PostureReport& report) {
    return report.solve.status == SolveStatus::kTimeLimit ||
           report.solve.status == SolveStatus::kIterationLimit;
  }

  void settle_later(const std::shared_ptr<SceneEntry>& entry, int pass = 0) {
    if (!cut_short(entry->scene->report) || pass >= config.max_settle_passes) return;
    const std::uint64_t rev = entry->scene->state.rev;
    on_strand(entry, [this, entry, rev, pass] { settle(entry, rev, pass); });
  }

  void settle(const std::shared_ptr<SceneEntry>& entry, std::uint64_t rev, int pass) {
    SceneEntry& e = *entry;
    Scene& scene = *e.scene;
    // While the timeline is on display the live figure is its base: moving it would change what
    // a seek shows; freezing the clock resumes.
    if (e.deleted || scene.clock.mode != ClockMode::kFrozen || scene.state.rev != rev) return;
    {
      std::lock_guard lock(e.moves_mutex);
      if (!e.moves.empty()) return;  // their drain solves (and settles) anyway
    }
    // The same edit, solved further: only the live figure moves (frames, pose.get). The revision,
    // its stored posture (what was acknowledged, on disk) and the undo step stay; the next edit
    // starts from the live figure and stores it.
    const PostureReport& report =
        solve_scene(*scene.figure, scene.state, scene.data, solver_options());
    observe(report);
    scene.report = report;
    try {
      update_shown(scene);
    } catch (const std::exception& err) {
      spdlog::error("scene '{}': the timeline cannot be played: {}", scene.id, err.what());
    }
    publish(e);
    // A pass that used all its iterations and barely lowered the energy is not worth another
    // (an unreachable goal that keeps meeting the iteration cap); one the clock cut short after
    // a few iterations may gain little and still be on its way.
    if (report.solve.status == SolveStatus::kTimeLimit ||
        report.solve.energy < kSettleProgress * report.solve.initial_energy) {
      settle_later(entry, pass + 1);
    }
  }

  // ---- registry methods ----

  json list() const {
    json out = json::array();
    std::shared_lock lock(mutex);
    for (const auto& [id, entry] : scenes) {
      out.push_back({{"id", id}, {"name", entry->scene->state.name}});
    }
    return json{{"scenes", out}};
  }

  json create_scene(const json& params) {
    io::expect_object(params, "", {"name", "figure"});
    std::string name = "untitled";
    if (const json* n = io::member(params, "name")) name = io::string(*n, "name", kMaxNameLength);
    HumanParameters figure;
    if (const json* f = io::member(params, "figure")) {
      figure = figure_parameters_from_json(*f, "figure");
    }
    if (scene_count() >= config.max_scenes) {
      throw rpc::Error{rpc::code::kLimitExceeded,
                       "the server holds at most " + std::to_string(config.max_scenes) + " scenes",
                       json{{"limit", config.max_scenes}}};
    }
    const std::string id = "s" + std::to_string(next_scene++);
    auto entry = create(id, name, figure);
    return json{{"scene", id}, {"name", name}, {"rev", entry->scene->state.rev}};
  }

  std::size_t scene_count() const {
    std::shared_lock lock(mutex);
    return scenes.size();
  }
};

SceneService::SceneService(SceneServiceConfig config)
    : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->restore();
}

SceneService::~SceneService() {
  Impl& impl = *impl_;
  impl.on_every_strand([&impl](SceneEntry& e) {
    Impl::journal_now(*impl.writer, e);
    Impl::detach(e);
  });
  impl.writer->drain();
  if (impl_->pool) {
    impl_->pool->stop();
    impl_->pool->join();
  }
}

void SceneService::flush() {
  Impl& impl = *impl_;
  impl.on_every_strand([&impl](SceneEntry& e) { Impl::journal_now(*impl.writer, e); });
  impl.writer->drain();
}

void SceneService::on_connect(const net::PeerPtr& peer) {
  spdlog::debug("client {} connected", peer->id());
}

void SceneService::on_disconnect(const net::PeerPtr& peer) {
  const std::uint64_t id = peer->id();
  for (const auto& e : impl_->entries()) {
    asio::post(e->strand, [e, id] {
      e->scene->members.erase(id);
      std::erase_if(e->scene->subscriptions, [id](const Subscription& s) {
        auto p = s.peer.lock();
        return !p || p->id() == id;
      });
    });
  }
}

void SceneService::on_request(const net::PeerPtr& peer, net::Request req) {
  Impl& impl = *impl_;
  if (req.method == "scene.list") {
    impl.answer(peer, req, [&] {
      io::expect_object(req.params, "", {});
      return impl.list();
    });
    return;
  }
  if (req.method == "scene.create") {
    impl.answer(peer, req, [&] { return impl.create_scene(req.params); });
    return;
  }
  const bool clock = req.method == "clock.get" || req.method == "clock.play" ||
                     req.method == "clock.pause" || req.method == "clock.seek" ||
                     req.method == "clock.step" || req.method == "clock.freeze";
  const bool known = clock || req.method == "scene.delete" || req.method == "scene.undo" ||
                     req.method == "scene.redo" || req.method == "frames.subscribe" ||
                     req.method == "frames.unsubscribe" || find_scene_method(req.method);
  if (!known) {
    impl.reply_error(peer, req,
                     rpc::Error{rpc::code::kMethodNotFound, "unknown method '" + req.method + "'",
                                json{{"method", req.method}}});
    return;
  }
  std::shared_ptr<SceneEntry> entry;
  try {
    const std::string id = scene_param(req.params);
    entry = impl.find(id);
    if (!entry) throw unknown_scene(id);
  } catch (const FieldError& e) {
    impl.reply_error(peer, req, to_rpc_error(e));
    return;
  } catch (const rpc::Error& e) {
    impl.reply_error(peer, req, e);
    return;
  }
  if (req.method == "scene.delete") {
    Impl::on_strand(entry, [&impl, entry, peer, req = std::move(req)] {
      impl.answer(peer, req, [&] {
        io::expect_object(req.params, "", {"scene"});
        if (entry->deleted) throw unknown_scene(entry->scene->id);
        entry->scene->store->remove();
        entry->deleted = true;
        {
          std::unique_lock lock(impl.mutex);
          impl.scenes.erase(entry->scene->id);
          std::erase_if(impl.deleted_scenes, [](const auto& w) { return w.expired(); });
          impl.deleted_scenes.push_back(entry);
        }
        impl.notify_changed(*entry->scene, peer, "scene.delete");
        entry->scene->subscriptions.clear();
        entry->frame_timer.cancel();
        entry->journal_timer.cancel();
        entry->tick_timer.cancel();
        return json{{"deleted", entry->scene->id}};
      });
    });
    return;
  }
  if (req.method == "goal.move") {
    bool post = false;
    {
      std::lock_guard lock(entry->moves_mutex);
      entry->moves.push_back({peer, std::move(req)});
      post = !entry->drain_posted;
      entry->drain_posted = true;
    }
    if (post) Impl::on_strand(entry, [&impl, entry] { impl.drain_moves(entry); });
    return;
  }
  Impl::on_strand(entry,
                  [&impl, entry, peer, req = std::move(req)] { impl.run(entry, peer, req); });
}

net::Json SceneService::hello() const {
  json methods =
      json::array({"scene.list", "scene.create", "scene.delete", "scene.undo", "scene.redo",
                   "frames.subscribe", "frames.unsubscribe", "clock.get", "clock.play",
                   "clock.pause", "clock.seek", "clock.step", "clock.freeze"});
  for (const std::string& m : scene_method_names()) methods.push_back(m);
  std::vector<std::string> scenes;
  {
    std::shared_lock lock(impl_->mutex);
    for (const auto& [id, e] : impl_->scenes) scenes.push_back(id);
  }
  return json{
      {"capabilities",
       {{"methods", methods},
        {"frame_fields", {"root", "q", "com", "balance", "support_polygon", "solve", "segments"}}}},
      {"scene_limits",
       {{"max_scenes", impl_->config.max_scenes},
        {"max_constraints", kMaxConstraints},
        {"max_undo", kMaxUndo},
        {"max_frame_hz", impl_->config.max_frame_hz}}},
      {"scenes", scenes}};
}

std::size_t SceneService::scene_count() const { return impl_->scene_count(); }

}  // namespace stance
