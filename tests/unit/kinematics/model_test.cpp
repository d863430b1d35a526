#include "kinematics/model.hpp"

#include <gtest/gtest.h>

#include "common/check.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

// A small valid figure: base -> a -> b, with one site.
FigureSpec small_spec() {
  FigureSpec spec;
  spec.name = "small";
  spec.root_segment = "base";
  spec.segments = {
      {"base", 1.0, Vec3::Zero()}, {"a", 2.0, Vec3(0, 0.1, 0)}, {"b", 1.0, Vec3::Zero()}};
  JointSpec ja{"ja",
               "base",
               "a",
               Vec3(0, 0.5, 0),
               Quat::Identity(),
               {{"x", DofKind::kRotation, Vec3::UnitX(), -1.0, 1.0, 0.0},
                {"y", DofKind::kRotation, Vec3::UnitY(), -1.0, 1.0, 0.0}}};
  JointSpec jb{"jb",
               "a",
               "b",
               Vec3(0, 0.4, 0),
               Quat::Identity(),
               {{"slide", DofKind::kTranslation, Vec3::UnitY(), -0.1, 0.1, 0.0}}};
  // Listed child-first, to check that build_model orders joints parents-first.
  spec.joints = {jb, ja};
  spec.sites = {{"tip", "b", Vec3(0, 0.2, 0), Quat::Identity()}};
  spec.default_root_site = "tip";
  return spec;
}

struct BadSpecCase {
  const char* what;
  void (*corrupt)(FigureSpec&);
  const char* field;
  const char* problem_part;
};

class BadFigureTest : public ::testing::TestWithParam<BadSpecCase> {};

TEST_P(BadFigureTest, NamesTheFieldAndTheProblem) {
  FigureSpec spec = small_spec();
  GetParam().corrupt(spec);
  try {
    build_model(spec);
    FAIL() << "expected a FieldError for " << GetParam().what;
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), GetParam().field) << e.what();
    EXPECT_NE(e.problem().find(GetParam().problem_part), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Model, BadFigureTest,
    ::testing::Values(
        BadSpecCase{"non-unit axis",
                    [](FigureSpec& s) { s.joints[1].dofs[1].axis = Vec3(0, 2, 0); },
                    "joints[1].dofs[1].axis", "not a unit vector"},
        BadSpecCase{"unknown parent", [](FigureSpec& s) { s.joints[0].parent = "nowhere"; },
                    "joints[0].parent", "unknown segment 'nowhere'"},
        BadSpecCase{"unknown child", [](FigureSpec& s) { s.joints[0].child = "ghost"; },
                    "joints[0].child", "unknown segment 'ghost'"},
        BadSpecCase{"duplicate segment", [](FigureSpec& s) { s.segments[2].name = "a"; },
                    "segments[2].name", "duplicate segment 'a'"},
        BadSpecCase{"duplicate joint", [](FigureSpec& s) { s.joints[1].name = "jb"; },
                    "joints[1].name", "duplicate joint 'jb'"},
        BadSpecCase{"duplicate dof", [](FigureSpec& s) { s.joints[1].dofs[1].name = "x"; },
                    "joints[1].dofs[1].name", "duplicate dof 'x'"},
        BadSpecCase{"negative mass", [](FigureSpec& s) { s.segments[1].mass = -1.0; },
                    "segments[1].mass", "negative mass"},
        BadSpecCase{"NaN mass", [](FigureSpec& s) { s.segments[1].mass = std::nan(""); },
                    "segments[1].mass", "not a finite number"},
        BadSpecCase{"min > max",
                    [](FigureSpec& s) {
                      s.joints[1].dofs[0].lower = 1.0;
                      s.joints[1].dofs[0].upper = -1.0;
                    },
                    "joints[1].dofs[0]", "lower > upper"},
        BadSpecCase{"rest outside", [](FigureSpec& s) { s.joints[1].dofs[0].rest = 3.0; },
                    "joints[1].dofs[0].rest", "outside"},
        BadSpecCase{"cycle",
                    [](FigureSpec& s) {
                      s.segments.push_back({"c", 1.0, Vec3::Zero()});
                      s.segments.push_back({"d", 1.0, Vec3::Zero()});
                      s.joints.push_back({"jc", "d", "c", Vec3::Zero(), Quat::Identity(), {}});
                      s.joints.push_back({"jd", "c", "d", Vec3::Zero(), Quat::Identity(), {}});
                    },
                    "joints", "cycle"},
        BadSpecCase{"two parents",
                    [](FigureSpec& s) {
                      s.joints.push_back({"jx", "base", "b", Vec3::Zero(), Quat::Identity(), {}});
                    },
                    "joints[2].child", "already the child"},
        BadSpecCase{"disconnected",
                    [](FigureSpec& s) {
                      s.segments.push_back({"lonely", 1.0, Vec3::Zero()});
                    },
                    "segments[3]", "not reached from the root"},
        BadSpecCase{"root as child", [](FigureSpec& s) { s.joints[0].child = "base"; },
                    "joints[0].child", "root segment"},
        BadSpecCase{"unknown root", [](FigureSpec& s) { s.root_segment = "sky"; }, "root_segment",
                    "unknown segment 'sky'"},
        BadSpecCase{"bad quaternion",
                    [](FigureSpec& s) { s.joints[0].orientation = Quat(2, 0, 0, 0); },
                    "joints[0].orientation", "not a unit quaternion"},
        BadSpecCase{"site on unknown segment", [](FigureSpec& s) { s.sites[0].segment = "x"; },
                    "sites[0].segment", "unknown segment 'x'"},
        BadSpecCase{"unknown default root site",
                    [](FigureSpec& s) { s.default_root_site = "nope"; }, "default_root_site",
                    "unknown site 'nope'"},
        BadSpecCase{"empty name", [](FigureSpec& s) { s.segments[0].name = ""; },
                    "segments[0].name", "empty name"},
        BadSpecCase{"bad group",
                    [](FigureSpec& s) {
                      s.groups["g"] = {"ja", "zz"};
                    },
                    "groups.g[1]", "unknown name 'zz'"},
        BadSpecCase{"infinite joint position",
                    [](FigureSpec& s) { s.joints[0].position.x() = INFINITY; },
                    "joints[0].position", "not a finite vector"},
        // Finite but huge values would overflow the sums of forward kinematics and the centre
        // of mass (found by tests/fuzz/figure_fuzz).
        BadSpecCase{"joint position beyond the figure length",
                    [](FigureSpec& s) { s.joints[0].position.y() = 1e308; }, "joints[0].position",
                    "a coordinate beyond 1000 m"},
        BadSpecCase{"root position beyond the figure length",
                    [](FigureSpec& s) { s.root_position.x() = -2e3; }, "root_position",
                    "a coordinate beyond 1000 m"},
        BadSpecCase{"segment centre of mass beyond the figure length",
                    [](FigureSpec& s) { s.segments[1].com.z() = 1e200; }, "segments[1].com",
                    "a coordinate beyond 1000 m"},
        BadSpecCase{"segment mass above the limit",
                    [](FigureSpec& s) { s.segments[1].mass = 1e308; }, "segments[1].mass",
                    "above 1e6 kg"},
        BadSpecCase{"translation limit beyond the figure length",
                    [](FigureSpec& s) { s.joints[0].dofs[0].upper = 1e308; }, "joints[0].dofs[0]",
                    "translation limit beyond 1000 m"}));

TEST(Model, BuildsFlatArraysParentsFirst) {
  const Model model = build_model(small_spec());
  ASSERT_EQ(model.nsegments(), 3);
  ASSERT_EQ(model.njoints(), 2);
  ASSERT_EQ(model.ndofs(), 3);
  EXPECT_EQ(model.joint_names[0], "ja");  // reordered: ja's parent is the root
  EXPECT_EQ(model.joint_names[1], "jb");
  EXPECT_EQ(model.dof_names[0], "ja.x");
  EXPECT_EQ(model.dof_names[2], "jb.slide");
  EXPECT_EQ(model.dof_begin[1], 2);
  EXPECT_EQ(model.dof_axis_class[1], AxisClass::kY);
  EXPECT_DOUBLE_EQ(model.total_mass, 4.0);
  EXPECT_EQ(model.default_root_site, 0);
  EXPECT_EQ(model.segment_joint[model.segment_id("b")], 1);
  EXPECT_EQ(model.segment_joint[model.root_segment], -1);
  EXPECT_EQ(model.dof_id("jb.slide"), 2);
  EXPECT_THROW(model.site_id("nope"), FieldError);
}

TEST(Model, RandomFiguresBuild) {
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const Model model = build_model(testing::make_random_figure(seed));
    for (int j = 0; j < model.njoints(); ++j) {
      // Parents first: the parent segment is the root or the child of an earlier joint.
      const int parent_joint = model.segment_joint[model.joint_parent[j]];
      EXPECT_LT(parent_joint, j);
    }
  }
}

}  // namespace
}  // namespace stance
