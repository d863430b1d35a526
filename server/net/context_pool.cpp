#include "net/context_pool.hpp"

#include <stdexcept>
#include <string>

#include <boost/asio/io_context.hpp>

namespace stance::net {

ContextPool::ContextPool(int size) {
  if (size < 1) {
    throw std::invalid_argument("ContextPool: needs at least 1 context, not " +
                                std::to_string(size));
  }
  contexts_.reserve(static_cast<std::size_t>(size));
  // Concurrency hint 1: the scheduler knows one thread runs it, so a handler's posts go to that
  // thread's own queue (no wake-up); posts from other threads still lock and wake it.
  for (int i = 0; i < size; ++i) contexts_.push_back(std::make_unique<boost::asio::io_context>(1));
}

ContextPool::~ContextPool() = default;

boost::asio::io_context& ContextPool::next() {
  const unsigned i = next_.fetch_add(1, std::memory_order_relaxed);
  return *contexts_[i % contexts_.size()];
}

boost::asio::io_context* ContextPool::current() const {
  for (const auto& c : contexts_) {
    if (c->get_executor().running_in_this_thread()) return c.get();
  }
  return nullptr;
}

boost::asio::io_context& ContextPool::current_or_next() {
  if (boost::asio::io_context* c = current()) return *c;
  return next();
}

void ContextPool::stop() {
  for (const auto& c : contexts_) c->stop();
}

bool ContextPool::stopped() const {
  for (const auto& c : contexts_) {
    if (!c->stopped()) return false;
  }
  return true;
}

}  // namespace stance::net
