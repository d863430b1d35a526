#include "net/server_config.hpp"

#include <cmath>
#include <system_error>

#include <boost/asio/ip/address.hpp>

#include "common/check.hpp"

namespace stance::net {

void validate(const ServerConfig& config) {
  boost::system::error_code ec;
  boost::asio::ip::make_address(config.bind_address, ec);
  if (ec) {
    throw FieldError("bind_address", "not an IP address: '" + config.bind_address + "'");
  }
  if (config.threads < 1) throw FieldError("threads", "must be at least 1");
  if (config.busy_poll.count() < 0 || config.busy_poll > std::chrono::seconds(1)) {
    throw FieldError("busy_poll", "must be 0 .. 1 s");
  }
  if (!config.static_dir.empty()) {
    std::error_code fs_ec;
    if (!std::filesystem::is_directory(config.static_dir, fs_ec)) {
      throw FieldError("static_dir", "not a directory: " + config.static_dir.string());
    }
  }
  if (config.max_message_bytes < 1) throw FieldError("max_message_bytes", "must be at least 1");
  if (config.max_connections < 1) throw FieldError("max_connections", "must be at least 1");
  if (!std::isfinite(config.rate_limit_per_second) || config.rate_limit_per_second < 0.0) {
    throw FieldError("rate_limit_per_second", "must be a finite number >= 0 (0: unlimited)");
  }
  if (!std::isfinite(config.rate_limit_burst) || config.rate_limit_burst < 1.0) {
    throw FieldError("rate_limit_burst", "must be a finite number >= 1");
  }
  if (config.idle_timeout.count() <= 0) throw FieldError("idle_timeout", "must be positive");
  if (config.handshake_timeout.count() <= 0) {
    throw FieldError("handshake_timeout", "must be positive");
  }
  if (config.max_queued_messages < 1) {
    throw FieldError("max_queued_messages", "must be at least 1");
  }
  if (config.max_queued_bytes < 1) throw FieldError("max_queued_bytes", "must be at least 1");
  if (config.shutdown_timeout.count() < 0) {
    throw FieldError("shutdown_timeout", "must not be negative");
  }
}

}  // namespace stance::net
