#include "net/send_queue.hpp"

#include <utility>

namespace stance::net {

SendQueue::SendQueue(SendQueueLimits limits) : limits_(limits) {}

SendQueue::Push SendQueue::push_message(SharedText text) {
  const std::size_t size = text->size();
  // Overflow: one more message, or its bytes, would pass a limit.
  if (counted_messages_ + 1 > limits_.max_messages || message_bytes_ + size > limits_.max_bytes) {
    return Push::kOverflow;
  }
  messages_.push_back({std::move(text), false});
  ++counted_messages_;
  message_bytes_ += size;
  bytes_ += size;
  // High water: warn once per crossing.
  const bool high = static_cast<double>(counted_messages_) >=
                        limits_.high_water * static_cast<double>(limits_.max_messages) ||
                    static_cast<double>(message_bytes_) >=
                        limits_.high_water * static_cast<double>(limits_.max_bytes);
  if (high && !warned_) {
    warned_ = true;
    return Push::kHighWater;
  }
  return Push::kQueued;
}

void SendQueue::push_urgent(SharedText text) {
  bytes_ += text->size();
  // Behind any urgent message already waiting, ahead of every ordinary one.
  auto it = messages_.begin();
  while (it != messages_.end() && it->urgent) ++it;
  messages_.insert(it, {std::move(text), true});
}

bool SendQueue::push_frame(std::uint64_t subscription, SharedText text) {
  bytes_ += text->size();
  auto [it, inserted] = frames_.try_emplace(subscription, nullptr);
  if (inserted) {
    frame_order_.push_back(subscription);
    it->second = std::move(text);
    return false;
  }
  bytes_ -= it->second->size();
  it->second = std::move(text);
  return true;
}

std::optional<SendQueue::Item> SendQueue::pop() {
  const bool take_frame = !frame_order_.empty() && (messages_.empty() || last_was_message_);
  if (take_frame) {
    const std::uint64_t subscription = frame_order_.front();
    frame_order_.pop_front();
    auto node = frames_.extract(subscription);
    bytes_ -= node.mapped()->size();
    last_was_message_ = false;
    return Item{std::move(node.mapped()), true};
  }
  if (messages_.empty()) return std::nullopt;
  Message message = std::move(messages_.front());
  messages_.pop_front();
  const std::size_t size = message.text->size();
  bytes_ -= size;
  if (!message.urgent) {
    --counted_messages_;
    message_bytes_ -= size;
    // Re-arm the warning once drained well below the mark.
    const double rearm = limits_.high_water / 2.0;
    if (warned_ &&
        static_cast<double>(counted_messages_) <
            rearm * static_cast<double>(limits_.max_messages) &&
        static_cast<double>(message_bytes_) < rearm * static_cast<double>(limits_.max_bytes)) {
      warned_ = false;
    }
  }
  last_was_message_ = true;
  return Item{std::move(message.text), false};
}

void SendQueue::clear_except_urgent() {
  std::deque<Message> kept;
  for (Message& m : messages_) {
    if (m.urgent) kept.push_back(std::move(m));
  }
  messages_ = std::move(kept);
  frame_order_.clear();
  frames_.clear();
  bytes_ = 0;
  for (const Message& m : messages_) bytes_ += m.text->size();
  counted_messages_ = 0;
  message_bytes_ = 0;
}

void SendQueue::clear() {
  clear_except_urgent();
  messages_.clear();
  bytes_ = 0;
}

}  // namespace stance::net
