#pragma once
/// A connection's outbound queue. Two kinds of message wait in it:
///  - ordinary messages (responses, notifications): never dropped, kept in order; bounded by a
///    count and a byte size, with a high-water mark at which the caller warns the client once,
///    and an overflow at which the caller closes the connection;
///  - frames: latest-only per subscription id, so a slow client holds at most one unsent frame
///    per subscription; a frame replaced before it was sent is counted as dropped.
/// Writes alternate between the two kinds when both wait, so neither starves the other.
/// Not thread-safe: the websocket session guards it with its mutex.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>

namespace stance::net {

using SharedText = std::shared_ptr<const std::string>;

/// Bounds of the ordinary-message queue (frames are bounded by their subscriptions).
struct SendQueueLimits {
  std::size_t max_messages = 4096;                ///< queued messages at which the queue overflows
  std::size_t max_bytes = std::size_t{64} << 20;  ///< queued bytes at which it overflows
  /// High-water mark as a fraction of either limit: reaching it asks for one warning, re-armed
  /// once the queue has drained below half of the mark.
  double high_water = 0.75;
};

class SendQueue {
 public:
  /// What pushing an ordinary message did.
  enum class Push {
    kQueued,     ///< queued, below the high-water mark (or already warned)
    kHighWater,  ///< queued, and the high-water mark was reached now: warn the client once
    kOverflow,   ///< not queued: the queue is full; the caller closes the connection
  };

  /// One message taken for writing.
  struct Item {
    SharedText text;
    bool frame = false;  ///< a frame (counted in frames_sent_total) rather than a message
  };

  explicit SendQueue(SendQueueLimits limits = {});

  /// Queues an ordinary message at the back.
  Push push_message(SharedText text);
  /// Queues an ordinary message at the front, outside the limits (the slow-consumer warning:
  /// it must reach the client before the close that may follow).
  void push_urgent(SharedText text);
  /// Queues the newest frame of `subscription`, replacing an unsent older one in its place in the
  /// rotation; returns true when one was replaced (dropped).
  bool push_frame(std::uint64_t subscription, SharedText text);

  /// The next message to write: alternates between ordinary messages and frames when both wait
  /// (ordinary first), frames round-robin across subscriptions. Empty when nothing waits.
  std::optional<Item> pop();

  /// Drops every waiting message except urgent ones not yet taken (used when closing).
  void clear_except_urgent();
  /// Drops every waiting message (the connection is gone).
  void clear();

  bool empty() const { return messages_.empty() && frame_order_.empty(); }
  std::size_t message_count() const { return messages_.size(); }   ///< ordinary, urgent included
  std::size_t frame_count() const { return frame_order_.size(); }  ///< unsent frames
  std::size_t bytes() const { return bytes_; }  ///< of every waiting message and frame

 private:
  struct Message {
    SharedText text;
    bool urgent = false;
  };

  SendQueueLimits limits_;
  std::deque<Message> messages_;           ///< ordinary messages, urgent ones at the front
  std::deque<std::uint64_t> frame_order_;  ///< subscriptions with a frame waiting
  std::unordered_map<std::uint64_t, SharedText> frames_;  ///< the newest frame of each
  std::size_t bytes_ = 0;                                 ///< sum of waiting text sizes
  std::size_t message_bytes_ = 0;  ///< of the non-urgent ordinary messages (what the limit counts)
  std::size_t counted_messages_ = 0;  ///< non-urgent ordinary messages
  bool warned_ = false;               ///< high-water warning given and not yet re-armed
  bool last_was_message_ = false;     ///< for the alternation in pop()
};

}  // namespace stance::net
