#include "scene/journal_writer.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <exception>
#include <utility>

#include <spdlog/spdlog.h>

namespace stance {

JournalWriter::JournalWriter() : thread_([this] { run(); }) {}

JournalWriter::~JournalWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void JournalWriter::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
    ++posted_;
  }
  wake_.notify_one();
}

void JournalWriter::drain() {
  if (std::this_thread::get_id() == thread_.get_id()) return;
  std::unique_lock lock(mutex_);
  const std::uint64_t target = posted_;
  done_.wait(lock, [&] { return finished_ >= target; });
}

void JournalWriter::run() {
  // A lower priority than the network threads (Linux keeps a nice value per thread); refused,
  // the writer runs at the normal one.
  setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 5);
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
    if (jobs_.empty()) return;  // stopping, with nothing left to write
    std::function<void()> job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    try {
      job();
    } catch (const std::exception& e) {
      spdlog::error("journal writer: {}", e.what());
    }
    lock.lock();
    ++finished_;
    done_.notify_all();
  }
}

}  // namespace stance
