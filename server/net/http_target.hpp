#pragma once
/// Reading an HTTP request-target ("/path?query"): splitting it, percent-decoding its parts and
/// finding a query parameter. Pure functions over strings.

#include <optional>
#include <string>
#include <string_view>

namespace stance::net {

/// The request-target split at the first '?': path (undecoded) and query (undecoded, without
/// '?', empty when absent).
struct Target {
  std::string_view path;
  std::string_view query;
};
Target split_target(std::string_view target);

/// Percent-decodes `text` ("%2e" -> '.'); with `plus_is_space` (query strings), '+' becomes ' '.
/// Empty when a '%' is not followed by two hex digits, or when the result would contain NUL.
std::optional<std::string> percent_decode(std::string_view text, bool plus_is_space);

/// The decoded value of the first `name=value` pair of `query` whose decoded name is `name`;
/// empty when absent or undecodable ("token" in "a=1&token=x%20y" is "x y").
std::optional<std::string> query_param(std::string_view query, std::string_view name);

}  // namespace stance::net
