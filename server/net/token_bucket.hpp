#pragma once
/// The per-connection request rate limit: a token bucket. Plain data with an explicit clock
/// argument, so that it is tested without sleeping; not thread-safe (one per connection, used on
/// the connection's strand).

#include <algorithm>
#include <chrono>
#include <cmath>

namespace stance::net {

class TokenBucket {
 public:
  using Clock = std::chrono::steady_clock;

  /// `rate` tokens per second are added up to `burst` tokens; the bucket starts full. A rate of
  /// zero (or less) disables the limit: every take succeeds.
  TokenBucket(double rate, double burst, Clock::time_point now = Clock::now())
      : rate_(rate), burst_(std::max(burst, 1.0)), tokens_(burst_), last_(now) {}

  /// Takes one token if there is one; false when the caller is over the limit.
  bool try_take(Clock::time_point now) {
    if (rate_ <= 0.0) return true;
    refill(now);
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

  /// How long until the next token is available, ms (0 when one is available now), rounded up.
  long retry_after_ms(Clock::time_point now) {
    if (rate_ <= 0.0) return 0;
    refill(now);
    if (tokens_ >= 1.0) return 0;
    return static_cast<long>(std::ceil((1.0 - tokens_) / rate_ * 1000.0));
  }

 private:
  void refill(Clock::time_point now) {
    if (now <= last_) return;
    const double elapsed = std::chrono::duration<double>(now - last_).count();
    tokens_ = std::min(burst_, tokens_ + elapsed * rate_);
    last_ = now;
  }

  double rate_;             ///< tokens per second; <= 0: unlimited
  double burst_;            ///< bucket capacity, tokens (at least 1)
  double tokens_;           ///< tokens available at last_
  Clock::time_point last_;  ///< when tokens_ was last brought up to date
};

}  // namespace stance::net
