#pragma once
/// ContextPool: the I/O contexts the network threads run, one thread on each. A connection lives
/// on one context, and so does a scene created over it (SceneService), so the handlers that
/// follow one another for a request (read, solve, frame, write) run on one thread: handing work
/// on from one to the next wakes no other thread. One context shared by all the threads woke the
/// other thread for nearly every hand-off (a futex or an interrupted epoll_wait, a context switch,
/// and mostly a thread that then found the work taken). What crosses contexts (a scene dragged
/// over a connection of another context) is a post between threads, as before.
///
///   stance::net::ContextPool contexts(2);
///   stance::net::Server server(config, service, metrics, contexts);  // config.threads == 2

#include <atomic>
#include <memory>
#include <vector>

namespace boost::asio {
class io_context;
}

namespace stance::net {

class ContextPool {
 public:
  /// `size` contexts, each made for a single thread. Throws std::invalid_argument when size < 1.
  explicit ContextPool(int size);
  ~ContextPool();
  ContextPool(const ContextPool&) = delete;
  ContextPool& operator=(const ContextPool&) = delete;

  int size() const { return static_cast<int>(contexts_.size()); }
  boost::asio::io_context& at(int i) { return *contexts_.at(static_cast<std::size_t>(i)); }
  /// The contexts in turn (any thread): where the next connection or scene goes.
  boost::asio::io_context& next();
  /// The context this thread is running (inside its run() or poll()), or nullptr.
  boost::asio::io_context* current() const;
  /// The context this thread is running, or else the next in turn.
  boost::asio::io_context& current_or_next();
  /// Stops every context (any thread); their run() calls return.
  void stop();
  /// Whether every context has been stopped.
  bool stopped() const;

 private:
  std::vector<std::unique_ptr<boost::asio::io_context>> contexts_;
  std::atomic<unsigned> next_{0};
};

}  // namespace stance::net
