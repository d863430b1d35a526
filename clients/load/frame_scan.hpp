#pragma once
/// Reads the few fields the load tester needs from a `frame` notification without parsing the
/// whole message (a frame carries ~90 DOF values and more; a thousand subscribers receive tens
/// of thousands of them a second on the machine that also runs the server). The fields are found
/// by their quoted key followed by a colon, which in JSON text cannot occur inside a string value
/// (a quote inside a string is escaped). Stance's frame params have `rev`, `seq` and
/// `subscription` only at the top level and `micros` only in `solve` (protocol/PROTOCOL.md).

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

namespace stance::load {

/// What the load tester reads from a frame.
struct FrameSummary {
  std::uint64_t subscription = 0;
  std::uint64_t seq = 0;
  std::uint64_t rev = 0;
  double solve_micros = NAN;  ///< solve.micros, NaN when the frame carries no `solve`
};

/// The method of a notification as Stance writes it (`{"jsonrpc":"2.0","method":"<name>",...`:
/// the members in name order, so a response, whose members are error/id/jsonrpc/result, has no
/// method there); empty when `text` does not start like one.
inline std::string_view notification_method(std::string_view text) {
  constexpr std::string_view kHead = R"({"jsonrpc":"2.0","method":")";
  if (text.substr(0, kHead.size()) != kHead) return {};
  const std::string_view rest = text.substr(kHead.size());
  const std::size_t end = rest.find('"');
  return end == std::string_view::npos ? std::string_view() : rest.substr(0, end);
}

/// Whether `text` (one JSON-RPC message) is a notification (see notification_method).
inline bool is_notification(std::string_view text) { return !notification_method(text).empty(); }

/// Whether `text` is a `frame` notification.
inline bool is_frame(std::string_view text) { return notification_method(text) == "frame"; }

/// The number after `"key":` in `text`, or nullopt when the key is absent or not followed by a
/// number.
template <typename T>
std::optional<T> scan_number(std::string_view text, std::string_view key) {
  std::size_t at = 0;
  while ((at = text.find(key, at)) != std::string_view::npos) {
    const std::size_t colon = at + key.size();
    const bool quoted = at > 0 && text[at - 1] == '"' && colon < text.size() && text[colon] == '"';
    at = colon;
    if (!quoted || colon + 1 >= text.size() || text[colon + 1] != ':') continue;
    const char* first = text.data() + colon + 2;
    const char* last = text.data() + text.size();
    while (first < last && *first == ' ') ++first;
    T value{};
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr == first) return std::nullopt;
    return value;
  }
  return std::nullopt;
}

/// The frame's subscription, seq, rev and solve micros; nullopt when `text` is not a frame or
/// lacks subscription, seq or rev.
inline std::optional<FrameSummary> scan_frame(std::string_view text) {
  if (!is_frame(text)) return std::nullopt;
  FrameSummary f;
  const auto subscription = scan_number<std::uint64_t>(text, "subscription");
  const auto seq = scan_number<std::uint64_t>(text, "seq");
  const auto rev = scan_number<std::uint64_t>(text, "rev");
  if (!subscription || !seq || !rev) return std::nullopt;
  f.subscription = *subscription;
  f.seq = *seq;
  f.rev = *rev;
  if (const auto micros = scan_number<double>(text, "micros")) f.solve_micros = *micros;
  return f;
}

}  // namespace stance::load
