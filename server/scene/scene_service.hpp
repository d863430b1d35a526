#pragma once
/// SceneService: the protocol's methods over many scenes. Scenes live in a registry; every
/// request naming a scene runs on that scene's strand (edits and solves of one scene are
/// serialised, different scenes solve in parallel: on the service's own threads, or on the
/// threads of a context it is given, such as the network server's). `goal.move`s
/// that arrive while a solve runs are coalesced: the next solve takes the latest goal of each
/// constraint, once. Every accepted edit is journaled — synced before its response — and the
/// scenes are restored from the data directory on start. After each solve the scene's frame is
/// serialised once and fanned out to its subscribers, each at most at its max_hz.

#include <filesystem>
#include <functional>
#include <memory>

#include "net/service.hpp"

namespace boost::asio {
class io_context;
}

namespace stance {

struct SceneServiceConfig {
  std::filesystem::path data_dir = "stance-data";  ///< scenes/<id>/{snapshot.json,journal.jsonl}
  /// Solver threads of the service's own (the strands run on these), or 0: the strands run on
  /// `io_context`, whose threads — the network server's, sharing it — then read a request,
  /// solve it and write its frame without handing it from thread to thread.
  int threads = 2;
  /// With threads 0: the context to run on. Its owner keeps it alive as long as the service,
  /// and has it running or stopped when the service is destroyed (which journals what is left:
  /// on a running context through the strands, on a stopped one by itself; destroyed from a
  /// thread that is not the context's, with no request still arriving). The service's handlers
  /// that run after that (queued requests, timers) do nothing.
  boost::asio::io_context* io_context = nullptr;
  std::size_t max_scenes = 1000;  ///< scene.create beyond this: limit_exceeded
  double max_frame_hz = 120.0;    ///< cap on a subscription's max_hz
  double tick_hz = 60.0;  ///< how often a playing scene advances its clock and sends a frame
  /// The solver's wall-clock cap per solve, s. A solve the cap (or the iteration cap) cuts short
  /// is continued: the scene keeps solving the same goals, a pass at a time between other work,
  /// until they converge or reach a minimum, another edit arrives, or max_settle_passes.
  double solve_seconds = 0.05;
  int solve_iterations = 200;  ///< the solver's iteration cap per solve (continued the same way)
  int max_settle_passes = 50;  ///< continuation solves after one cut short
  /// Called with every solve's wall time, s (the transport's /metrics histogram).
  std::function<void(double)> on_solve;
  /// Called with the seconds from a goal.move's receipt by the transport (Request::received) to
  /// the publication of its solve's frame, for each move a solve took (/metrics
  /// stance_move_seconds).
  std::function<void(double)> on_move;
  /// Called with the code of every error response the service sends (/metrics errors_total).
  std::function<void(int)> on_error;
};

class SceneService final : public net::Service {
 public:
  /// Restores every scene under config.data_dir (creating the directory when missing) and
  /// creates the scene "default" with the default figure when there is none. Throws
  /// StorageError when the directory cannot be used, std::invalid_argument for threads 0
  /// without an io_context.
  explicit SceneService(SceneServiceConfig config);
  ~SceneService() override;
  SceneService(const SceneService&) = delete;
  SceneService& operator=(const SceneService&) = delete;

  void on_connect(const net::PeerPtr& peer) override;
  void on_disconnect(const net::PeerPtr& peer) override;
  void on_request(const net::PeerPtr& peer, net::Request req) override;
  net::Json hello() const override;
  std::size_t scene_count() const override;

  /// Journals whatever goal moves are not yet on disk and waits for queued work (shutdown). On a
  /// shared context that has been stopped it journals them itself: call it only then from the
  /// thread that stopped it.
  void flush();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stance
