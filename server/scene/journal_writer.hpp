#pragma once
/// JournalWriter: a thread of its own that writes the journal records of goal-move drags, so that
/// turning a scene's state into its JSON line and writing it (and, every
/// SceneStore::compact_every records, a synced snapshot) is not done on the threads that read
/// moves and send frames. Jobs run one at a time in the order they were posted, on a thread with
/// a lower priority than the network threads (nice +5: under contention it gets about a quarter
/// of a core's share, never nothing, so its queue cannot starve).
///
///   JournalWriter writer;
///   writer.post([store, state] { store->append(state, false); });
///   writer.drain();   // every job posted before it has run
///
/// A job that throws is logged and dropped; the writer carries on. The destructor runs what is
/// queued, then joins the thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

namespace stance {

class JournalWriter {
 public:
  JournalWriter();
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  /// Queues `job` to run on the writer's thread after every job posted before it.
  void post(std::function<void()> job);
  /// Blocks until every job posted before this call has run (at once when called from a job).
  void drain();

 private:
  void run();
  std::mutex mutex_;
  std::condition_variable wake_;  ///< a job was posted, or the writer is to stop
  std::condition_variable done_;  ///< a job finished
  std::deque<std::function<void()>> jobs_;
  std::uint64_t posted_ = 0;    ///< jobs posted so far
  std::uint64_t finished_ = 0;  ///< jobs run so far (in order, so the first `finished_` ones)
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace stance
