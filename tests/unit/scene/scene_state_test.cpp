#include "scene/scene_state.hpp"

#include <gtest/gtest.h>

#include "behavior/manipulations.hpp"
#include "common/check.hpp"
#include "scene/scene.hpp"

namespace stance {
namespace {

using nlohmann::json;

TEST(SceneState, JsonRoundTripsExactly) {
  const auto figure = scene_figure(HumanParameters{});
  SceneState s = initial_state(*figure, "test");
  s.posture.q[5] = 0.123456789012345678;
  s.behaviors.torso_hold = true;
  bend_torso(s.behaviors, SpineBend{0.3, -0.1, 0.05}, spine_distribution("lower_back"));
  UserConstraint c;
  c.id = 4;
  c.constraint = constraint_from_json(
      figure->model,
      json{{"kind", "pose"},
           {"site", "right_palm"},
           {"target", {{"position", {0.1, 1.0, 0.4}}, {"orientation", {0, 0, 0.6, 0.8}}}},
           {"weight", 3.0},
           {"dofs", {"shoulder_right", "elbow_right.flexion"}}},
      "");
  s.constraints.push_back(c);
  s.next_constraint_id = 5;
  s.rev = 42;
  const json j = state_to_json(figure->model, s);
  const SceneState back = state_from_json(figure->model, json::parse(j.dump()));
  EXPECT_EQ(state_to_json(figure->model, back), j);
  EXPECT_EQ(back.posture.q, s.posture.q);
  EXPECT_EQ(back.constraints[0].constraint.dof_mask, s.constraints[0].constraint.dof_mask);
}

TEST(SceneState, ConstraintErrorsNameTheField) {
  const auto figure = scene_figure(HumanParameters{});
  const Model& m = figure->model;
  auto field_of = [&](const json& j) {
    try {
      constraint_from_json(m, j, "");
    } catch (const FieldError& e) {
      return e.field();
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of({{"site", "right_palm"}}), "kind");
  EXPECT_EQ(field_of({{"kind", "teleport"}}), "kind");
  EXPECT_EQ(field_of({{"kind", "position"}, {"site", "right_palm"}}), "target.position");
  EXPECT_EQ(
      field_of({{"kind", "position"}, {"site", "right_palm"}, {"target", {{"position", {0, 1}}}}}),
      "target.position");
  EXPECT_EQ(field_of({{"kind", "orientation"},
                      {"site", "right_palm"},
                      {"target", {{"orientation", {0, 0, 0, 1.5}}}}}),
            "target.orientation");
  EXPECT_EQ(field_of({{"kind", "position"},
                      {"site", "right_palm"},
                      {"weight", -1},
                      {"target", {{"position", {0, 1, 0}}}}}),
            "weight");
  EXPECT_EQ(field_of({{"kind", "position"},
                      {"site", "right_palm"},
                      {"dofs", {"tail"}},
                      {"target", {{"position", {0, 1, 0}}}}}),
            "dofs[0]");
  EXPECT_EQ(
      field_of({{"kind", "dof_value"}, {"dof", "knee_left.flexion"}, {"target", {{"value", 1}}}}),
      "no error");
}

TEST(SceneState, ABehaviourPatchIsAllOrNothing) {
  Behaviors b;
  const json before = behaviors_to_json(b);
  EXPECT_THROW(patch_behaviors(json{{"torso_hold", true}, {"balance", {{"weight", 2}}}}, "", b),
               FieldError);
  EXPECT_EQ(behaviors_to_json(b), before);
  patch_behaviors(json{{"torso_hold", true}, {"balance", {{"mode", "float"}, {"weight", 0.2}}}}, "",
                  b);
  EXPECT_TRUE(b.torso_hold);
  EXPECT_EQ(b.balance.mode, BalanceMode::kFloat);
  EXPECT_DOUBLE_EQ(b.balance.weight, 0.2);
}

}  // namespace
}  // namespace stance
