#include "figure/figure_json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.hpp"
#include "figure_spec_expect.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

using nlohmann::json;

const std::string kHumanFile = std::string(STANCE_SOURCE_DIR) + "/server/figures/human.json";

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A file in the test's temporary directory, removed when the test ends.
class TempFile {
 public:
  explicit TempFile(const std::string& name)
      : path_(std::filesystem::path(::testing::TempDir()) / ("stance_figure_json_" + name)) {}
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
  std::string path() const { return path_.string(); }
  void write(const std::string& text) const { std::ofstream(path_, std::ios::binary) << text; }

 private:
  std::filesystem::path path_;
};

/// A small valid figure file: base -> arm (two DOFs, one a translation) -> hand, one site.
json small_figure() {
  return json::parse(R"({
    "format": "stance.figure", "version": 1, "name": "small",
    "root_segment": "base", "root_position": [0, 1, 0], "root_orientation": [0, 0, 0, 1],
    "default_root_site": "tip",
    "metadata": {"stature_m": "1"},
    "groups": {"legs": ["j1", "j2"]},
    "segments": [{"name": "base", "mass": 2.5, "com": [0, 0.1, 0]},
                 {"name": "arm", "mass": 1, "com": [0, -0.2, 0]},
                 {"name": "hand", "mass": 0.5, "com": [0, -0.05, 0]}],
    "joints": [{"name": "j1", "parent": "base", "child": "arm", "position": [0.2, 0, 0],
                "orientation": [0, 0, 0.6, 0.8],
                "dofs": [{"name": "flexion", "kind": "rotation", "axis": [1, 0, 0],
                          "lower": -1.5, "upper": 2, "rest": 0.25},
                         {"name": "slide", "kind": "translation", "axis": [0, 1, 0],
                          "lower": -0.1, "upper": 0.1}]},
               {"name": "j2", "parent": "arm", "child": "hand", "position": [0, -0.4, 0],
                "dofs": []}],
    "sites": [{"name": "tip", "segment": "hand", "position": [0, -0.1, 0]}]})");
}

TEST(FigureJson, ParsesEveryFieldAndAppliesDefaults) {
  const FigureSpec spec = parse_figure_json(small_figure());
  EXPECT_EQ(spec.name, "small");
  EXPECT_EQ(spec.root_segment, "base");
  testing::expect_near(spec.root_position, Vec3(0, 1, 0), 0.0, "root_position");
  EXPECT_EQ(spec.default_root_site, "tip");
  EXPECT_EQ(spec.metadata.at("stature_m"), "1");
  EXPECT_EQ(spec.groups.at("legs"), (std::vector<std::string>{"j1", "j2"}));
  ASSERT_EQ(spec.segments.size(), 3u);
  EXPECT_EQ(spec.segments[0].mass, 2.5);
  ASSERT_EQ(spec.joints.size(), 2u);
  // [x, y, z, w] order: z = 0.6, w = 0.8.
  EXPECT_EQ(spec.joints[0].orientation.z(), 0.6);
  EXPECT_EQ(spec.joints[0].orientation.w(), 0.8);
  EXPECT_EQ(spec.joints[0].orientation.x(), 0.0);
  ASSERT_EQ(spec.joints[0].dofs.size(), 2u);
  EXPECT_EQ(spec.joints[0].dofs[0].rest, 0.25);
  EXPECT_EQ(spec.joints[0].dofs[1].kind, DofKind::kTranslation);
  // Defaults: absent rest is 0, absent orientation is the identity.
  EXPECT_EQ(spec.joints[0].dofs[1].rest, 0.0);
  EXPECT_TRUE(spec.joints[1].orientation.coeffs().isApprox(Quat::Identity().coeffs(), 0.0));
  EXPECT_TRUE(spec.joints[1].dofs.empty());
  EXPECT_TRUE(spec.sites[0].orientation.coeffs().isApprox(Quat::Identity().coeffs(), 0.0));
}

TEST(FigureJson, OptionalTopLevelFieldsMayBeAbsent) {
  json j = small_figure();
  for (const char* key : {"root_orientation", "default_root_site", "metadata", "groups", "sites"}) {
    j.erase(key);
  }
  const FigureSpec spec = parse_figure_json(j);
  EXPECT_TRUE(spec.root_orientation.coeffs().isApprox(Quat::Identity().coeffs(), 0.0));
  EXPECT_EQ(spec.default_root_site, "");
  EXPECT_TRUE(spec.metadata.empty());
  EXPECT_TRUE(spec.groups.empty());
  EXPECT_TRUE(spec.sites.empty());
}

TEST(FigureJson, HumanFileRoundTripIsExact) {
  const std::string text = read_text(kHumanFile);
  ASSERT_FALSE(text.empty()) << kHumanFile;
  const FigureSpec spec = load_figure_file(kHumanFile);
  // spec -> JSON gives back the file's JSON value, and the file's exact text.
  EXPECT_EQ(figure_to_json(spec), json::parse(text));
  EXPECT_EQ(figure_to_text(spec), text);
  // JSON -> spec -> JSON -> spec keeps every number bit for bit.
  testing::expect_specs_near(parse_figure_json(figure_to_json(spec)), spec, 0.0);
  testing::expect_specs_near(parse_figure_text(figure_to_text(spec)), spec, 0.0);
}

TEST(FigureJson, RandomFiguresRoundTripExactlyThroughText) {
  // Random axes, quaternions and masses have full 17-digit mantissas.
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const FigureSpec spec = testing::make_random_figure(seed);
    testing::expect_specs_near(parse_figure_text(figure_to_text(spec)), spec, 0.0);
    testing::expect_specs_near(parse_figure_json(figure_to_json(spec)), spec, 0.0);
  }
}

TEST(FigureJson, SaveThenLoadIsExact) {
  const TempFile file("save.json");
  const FigureSpec spec = testing::make_random_figure(7);
  save_figure_file(spec, file.path());
  testing::expect_specs_near(load_figure_file(file.path()), spec, 0.0);
  EXPECT_EQ(read_text(file.path()), figure_to_text(spec));
}

struct MalformedCase {
  const char* description;
  std::function<void(json&)> mutate;
  std::string field;
  std::string problem;
};

class MalformedFigure : public ::testing::TestWithParam<MalformedCase> {};

TEST_P(MalformedFigure, GivesFieldErrorWithPath) {
  const MalformedCase& c = GetParam();
  json j = small_figure();
  c.mutate(j);
  try {
    parse_figure_json(j);
    FAIL() << c.description << ": no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), c.field) << c.description;
    EXPECT_EQ(e.problem(), c.problem) << c.description;
    EXPECT_EQ(std::string(e.what()), c.field.empty() ? c.problem : c.field + ": " + c.problem);
  }
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

INSTANTIATE_TEST_SUITE_P(
    Table, MalformedFigure,
    ::testing::Values(
        MalformedCase{"not an object",
                      [](json& j) {
                        j = json::array({1, 2});
                      },
                      "", "expected an object"},
        MalformedCase{"missing format", [](json& j) { j.erase("format"); }, "format", "missing"},
        MalformedCase{"bad format", [](json& j) { j["format"] = "stance.scene"; }, "format",
                      "unknown format 'stance.scene' (stance.figure)"},
        MalformedCase{"format not a string", [](json& j) { j["format"] = 1; }, "format",
                      "expected a string"},
        MalformedCase{"bad version", [](json& j) { j["version"] = 2; }, "version",
                      "unsupported version 2 (1)"},
        MalformedCase{"version as text", [](json& j) { j["version"] = "1"; }, "version",
                      "expected a number"},
        MalformedCase{"missing figure name", [](json& j) { j.erase("name"); }, "name", "missing"},
        MalformedCase{"missing segment name", [](json& j) { j["segments"][1].erase("name"); },
                      "segments[1].name", "missing"},
        MalformedCase{"mass of the wrong type", [](json& j) { j["segments"][2]["mass"] = "1 kg"; },
                      "segments[2].mass", "expected a number"},
        MalformedCase{"mass null", [](json& j) { j["segments"][0]["mass"] = nullptr; },
                      "segments[0].mass", "expected a number"},
        MalformedCase{"axis of 2 numbers",
                      [](json& j) {
                        j["joints"][0]["dofs"][1]["axis"] = json::array({0, 1});
                      },
                      "joints[0].dofs[1].axis", "expected an array of 3 numbers"},
        MalformedCase{"axis with a string",
                      [](json& j) {
                        j["joints"][0]["dofs"][0]["axis"] = json::array({1, "0", 0});
                      },
                      "joints[0].dofs[0].axis", "expected an array of 3 numbers"},
        MalformedCase{"position not an array", [](json& j) { j["joints"][1]["position"] = 0.4; },
                      "joints[1].position", "expected an array of 3 numbers"},
        MalformedCase{"NaN in a CM", [](json& j) { j["segments"][0]["com"][2] = kNaN; },
                      "segments[0].com[2]", "not a finite number"},
        MalformedCase{"infinite limit", [](json& j) { j["joints"][0]["dofs"][0]["upper"] = kInf; },
                      "joints[0].dofs[0].upper", "not a finite number"},
        MalformedCase{"infinite quaternion component",
                      [](json& j) { j["root_orientation"][3] = -kInf; }, "root_orientation[3]",
                      "not a finite number"},
        MalformedCase{"quaternion of 3 numbers",
                      [](json& j) {
                        j["joints"][0]["orientation"] = json::array({0, 0, 1});
                      },
                      "joints[0].orientation", "expected an array of 4 numbers [x, y, z, w]"},
        MalformedCase{"unknown kind", [](json& j) { j["joints"][0]["dofs"][0]["kind"] = "foo"; },
                      "joints[0].dofs[0].kind", "unknown kind 'foo' (rotation, translation)"},
        MalformedCase{"missing kind", [](json& j) { j["joints"][0]["dofs"][1].erase("kind"); },
                      "joints[0].dofs[1].kind", "missing"},
        MalformedCase{"missing lower limit",
                      [](json& j) { j["joints"][0]["dofs"][0].erase("lower"); },
                      "joints[0].dofs[0].lower", "missing"},
        MalformedCase{"dof not an object", [](json& j) { j["joints"][0]["dofs"][0] = "flexion"; },
                      "joints[0].dofs[0]", "expected an object"},
        MalformedCase{"joints not an array", [](json& j) { j["joints"] = json::object(); },
                      "joints", "expected an array"},
        MalformedCase{"missing dofs", [](json& j) { j["joints"][1].erase("dofs"); },
                      "joints[1].dofs", "missing"},
        MalformedCase{"misspelt optional field",
                      [](json& j) {
                        j["joints"][1]["orientaton"] = json::array({0, 0, 0, 1});
                      },
                      "joints[1].orientaton", "unknown field"},
        MalformedCase{"unknown top-level field", [](json& j) { j["units"] = "m"; }, "units",
                      "unknown field"},
        MalformedCase{"site segment not a string", [](json& j) { j["sites"][0]["segment"] = 3; },
                      "sites[0].segment", "expected a string"},
        MalformedCase{"group member not a string", [](json& j) { j["groups"]["legs"][1] = 2; },
                      "groups.legs[1]", "expected a string"},
        MalformedCase{"group not an array", [](json& j) { j["groups"]["legs"] = "j1"; },
                      "groups.legs", "expected an array"},
        MalformedCase{"metadata value not text", [](json& j) { j["metadata"]["stature_m"] = 1.75; },
                      "metadata.stature_m", "expected a string"},
        MalformedCase{"metadata not an object", [](json& j) { j["metadata"] = json::array(); },
                      "metadata", "expected an object"}));

TEST(FigureJson, NumberTooLargeForADoubleIsRejected) {
  // JSON has no NaN or Inf literals; a literal that overflows a double (1e999) is refused by the
  // parser as a number overflow, reported like any other text that is not valid JSON.
  std::string text = small_figure().dump();
  const std::string mass = "\"mass\":2.5";
  ASSERT_NE(text.find(mass), std::string::npos);
  text.replace(text.find(mass), mass.size(), "\"mass\":1e999");
  try {
    parse_figure_text(text);
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "");
    EXPECT_EQ(e.problem(), "not valid JSON: number overflow parsing '1e999'");
  }
}

TEST(FigureJson, TextThatIsNotJsonIsNamed) {
  try {
    parse_figure_text("{\"format\": \"stance.figure\",");
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "");
    EXPECT_EQ(e.problem().rfind("not valid JSON: ", 0), 0u) << e.what();
    EXPECT_EQ(e.problem().find("[json.exception"), std::string::npos) << e.what();
  }
}

TEST(FigureJson, FileThatIsNotJsonIsNamedByItsPath) {
  const TempFile file("garbage.json");
  file.write("this is not a figure\n");
  try {
    load_figure_file(file.path());
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), file.path());
    EXPECT_EQ(e.problem().rfind("not valid JSON: ", 0), 0u) << e.what();
  }
}

TEST(FigureJson, EmptyFileIsNotJson) {
  const TempFile file("empty.json");
  file.write("");
  try {
    load_figure_file(file.path());
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), file.path());
    EXPECT_EQ(e.problem().rfind("not valid JSON: ", 0), 0u) << e.what();
  }
}

TEST(FigureJson, FieldErrorsInAFileKeepTheirFieldPath) {
  const TempFile file("bad_mass.json");
  json j = small_figure();
  j["segments"][1]["mass"] = true;
  file.write(j.dump());
  try {
    load_figure_file(file.path());
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "segments[1].mass");
    EXPECT_EQ(e.problem(), "expected a number");
  }
}

TEST(FigureJson, MissingFileCannotBeOpened) {
  const std::string path = ::testing::TempDir() + "/stance_no_such_dir/none.json";
  try {
    load_figure_file(path);
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), path);
    EXPECT_EQ(e.problem(), "cannot open file");
  }
  try {
    load_figure_file(::testing::TempDir());
    FAIL() << "a directory loaded";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.problem(), "cannot open file");
  }
}

TEST(FigureJson, SaveToAMissingDirectoryFails) {
  const std::string path = ::testing::TempDir() + "/stance_no_such_dir/out.json";
  try {
    save_figure_file(parse_figure_json(small_figure()), path);
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), path);
    EXPECT_EQ(e.problem(), "cannot open file for writing");
  }
}

TEST(FigureJson, WritingANonFiniteNumberIsAFieldError) {
  FigureSpec spec = parse_figure_json(small_figure());
  spec.joints[0].dofs[1].axis.y() = kNaN;
  try {
    figure_to_json(spec);
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "joints[0].dofs[1].axis[1]");
    EXPECT_EQ(e.problem(), "not a finite number");
  }
  spec = parse_figure_json(small_figure());
  spec.segments[2].mass = kInf;
  EXPECT_THROW(figure_to_text(spec), FieldError);
}

TEST(FigureJson, WrittenFileStartsWithFormatAndVersion) {
  const std::string text = figure_to_text(parse_figure_json(small_figure()));
  EXPECT_EQ(text.rfind("{\n  \"format\": \"stance.figure\",\n  \"version\": 1,\n", 0), 0u) << text;
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace stance
