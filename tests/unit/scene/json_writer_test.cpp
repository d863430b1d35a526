// JSON text written without a nlohmann::json tree: JsonWriter (frames) and add_member (responses
// that splice a frame's text in). Each is checked against what nlohmann::json reads back.
#include "scene/json_writer.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace stance {
namespace {

using nlohmann::json;

TEST(JsonWriterTest, WritesWhatNlohmannReadsBack) {
  std::string text;
  JsonWriter w(text);
  w.begin_object();
  w.key("rev");
  w.number(std::uint64_t{12});
  w.key("com");
  w.numbers({0.1, -2.5, 1e-300});
  w.key("bad");
  w.number(std::numeric_limits<double>::quiet_NaN());
  w.key("name");
  w.string("a \"quoted\"\nline");
  w.key("ok");
  w.boolean(true);
  w.key("empty");
  w.begin_array();
  w.end_array();
  w.end_object();
  EXPECT_EQ(json::parse(text), json({{"rev", 12},
                                     {"com", {0.1, -2.5, 1e-300}},
                                     {"bad", nullptr},
                                     {"name", "a \"quoted\"\nline"},
                                     {"ok", true},
                                     {"empty", json::array()}}));
}

TEST(JsonWriterTest, AddMemberAppendsToAnObjectsText) {
  std::string object = R"({"rev":3})";
  add_member(object, "frame", R"({"q":[1,2]})");
  EXPECT_EQ(object, R"({"rev":3,"frame":{"q":[1,2]}})");
  EXPECT_EQ(json::parse(object), json({{"rev", 3}, {"frame", {{"q", {1, 2}}}}}));
  std::string empty = "{}";
  add_member(empty, "sites", "{}");
  EXPECT_EQ(empty, R"({"sites":{}})");
  std::string spaced = "{ }";
  add_member(spaced, "a", "1");
  EXPECT_EQ(json::parse(spaced), json({{"a", 1}}));
}

TEST(JsonWriterTest, AddMemberRefusesWhatIsNotAnObject) {
  for (std::string bad : {"", "}", "[1]", "3", "x}", "  "}) {
    EXPECT_THROW(add_member(bad, "a", "1"), std::invalid_argument) << bad;
  }
}

}  // namespace
}  // namespace stance
