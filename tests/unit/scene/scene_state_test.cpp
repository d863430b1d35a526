#include "scene/scene_state.hpp"

#include <random>
#include <set>
#include <string>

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

// A frame's solve report says whether the solve was tried again from rest: from contorted
// postures (random within the limits) the standing behaviours' solve can stick, and the retry
// from rest is what the frame then shows.
TEST(Frame, SaysWhetherTheSolveWasTriedAgainFromRest) {
  const auto figure = scene_figure(HumanParameters{});
  const Model& model = figure->model;
  Scene scene("test", figure, initial_state(*figure, "test"));
  apply_posture(model, scene.state.posture, scene.data);
  const Data rest = scene.data;
  SolverOptions options;
  options.max_seconds = 5.0;  // the retry runs in what the first try leaves: no build reaches it
  std::mt19937_64 rng(0x5eed0003);
  std::set<std::string> seen;
  for (int k = 0; k < 30; ++k) {
    scene.data = rest;
    for (int i = 0; i < model.ndofs(); ++i) {
      scene.data.q[i] =
          std::uniform_real_distribution<double>(model.dof_lower[i], model.dof_upper[i])(rng);
    }
    scene.report = solve_scene(*figure, scene.state, scene.data, options);
    const std::string restart = frame_json(scene, FrameFields{})["solve"]["restart"];
    EXPECT_EQ(restart, !scene.report.restarted     ? "none"
                       : scene.report.restart_kept ? "kept"
                                                   : "discarded")
        << k;
    seen.insert(restart);
  }
  EXPECT_EQ(seen.count("none"), 1u);
  EXPECT_EQ(seen.count("kept"), 1u);
}

}  // namespace
}  // namespace stance
