#pragma once
/// JsonWriter: JSON text appended straight to a string, for the messages the server sends many
/// times a second (frames), where building a nlohmann::json tree first costs more than the solve.
/// Numbers are written with std::to_chars (the shortest text that reads back as the same double);
/// non-finite numbers as null, as nlohmann::json does. Commas are placed by the writer; the
/// caller opens and closes objects and arrays in order and names every member of an object.
///
///   JsonWriter w(text);
///   w.begin_object();
///   w.key("rev");  w.number(std::uint64_t{12});
///   w.key("com");  w.numbers({x, y, z});
///   w.end_object();

#include <charconv>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace stance {

class JsonWriter {
 public:
  explicit JsonWriter(std::string& out) : out_(out) {}

  void begin_object() { open('{'); }
  void end_object() { close('}'); }
  void begin_array() { open('['); }
  void end_array() { close(']'); }

  /// The next member's name: a fixed identifier without characters that need escaping.
  void key(std::string_view name) {
    separate();
    out_ += '"';
    out_ += name;
    out_ += "\":";
    after_key_ = true;
  }

  void number(double v) {
    separate();
    if (!std::isfinite(v)) {
      out_ += "null";
      return;
    }
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
    out_.append(buffer, end);
  }
  template <std::integral Integer>
  void number(Integer v) {
    separate();
    char buffer[24];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
    out_.append(buffer, end);
  }
  void boolean(bool v) {
    separate();
    out_ += v ? "true" : "false";
  }
  /// Any text, escaped as JSON requires.
  void string(std::string_view v) {
    separate();
    out_ += nlohmann::json(v).dump();
  }
  /// A string known to need no escaping (a constant such as a status name).
  void plain_string(std::string_view v) {
    separate();
    out_ += '"';
    out_ += v;
    out_ += '"';
  }

  /// An array of numbers.
  void numbers(std::span<const double> values) {
    begin_array();
    for (double v : values) number(v);
    end_array();
  }
  void numbers(std::initializer_list<double> values) {
    numbers(std::span<const double>(values.begin(), values.size()));
  }

 private:
  void open(char bracket) {
    separate();
    out_ += bracket;
    first_ = true;
  }
  void close(char bracket) {
    out_ += bracket;
    first_ = false;
  }
  // A comma before every value but the first of its object or array (a member's value follows
  // its key directly).
  void separate() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_) out_ += ',';
    first_ = false;
  }

  std::string& out_;
  bool first_ = true;       ///< nothing written yet in the innermost object or array
  bool after_key_ = false;  ///< a key was just written: its value follows without a comma
};

/// Adds the member `key` (a fixed identifier that needs no escaping) with `value`, JSON text, at
/// the end of `object`, a JSON object's text.
inline void add_member(std::string& object, std::string_view key, std::string_view value) {
  const std::size_t open = object.find_first_not_of(" \t\n\r");
  if (open == std::string::npos || object[open] != '{' || object.back() != '}' ||
      object.size() - open < 2) {
    throw std::invalid_argument("add_member: not a JSON object's text");
  }
  object.pop_back();
  if (object[object.find_last_not_of(" \t\n\r")] != '{') object += ',';  // not empty
  object += '"';
  object += key;
  object += "\":";
  object += value;
  object += '}';
}

}  // namespace stance
