#include "scene/scene_state.hpp"

#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "behavior/manipulations.hpp"
#include "common/check.hpp"
#include "scene/json_io.hpp"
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
    const std::string restart =
        nlohmann::json::parse(frame_text(scene, FrameFields{}))["solve"]["restart"];
    EXPECT_EQ(restart, !scene.report.restarted     ? "none"
                       : scene.report.restart_kept ? "kept"
                                                   : "discarded")
        << k;
    seen.insert(restart);
  }
  EXPECT_EQ(seen.count("none"), 1u);
  EXPECT_EQ(seen.count("kept"), 1u);
}

// The frame text (written directly, not through a JSON tree): valid JSON with the members in name
// order as nlohmann::json writes them, every number reading back as exactly the double it was,
// each field set giving exactly its members, and a scene name escaped.
TEST(Frame, TextIsExactJsonInNameOrderForEveryFieldSet) {
  const auto figure = scene_figure(HumanParameters{});
  const Model& model = figure->model;
  Scene scene("a \"quoted\" name\n", figure, initial_state(*figure, "test"));
  apply_posture(model, scene.state.posture, scene.data);
  bend_torso(scene.state.behaviors, SpineBend{0.3, 0.1, 0.05}, spine_distribution("whole_spine"));
  scene.report = solve_scene(*figure, scene.state, scene.data, SolverOptions{});
  scene.frame_seq = 41;
  scene.state.rev = 7;
  const Data& d = scene.data;
  for (int mask = 0; mask < 128; ++mask) {
    FrameFields f;
    f.root = mask & 1, f.q = mask & 2, f.com = mask & 4, f.balance = mask & 8;
    f.support_polygon = mask & 16, f.solve = mask & 32, f.segments = mask & 64;
    const std::string text = frame_text(scene, f);
    ASSERT_TRUE(nlohmann::json::accept(text)) << text;
    const nlohmann::json j = nlohmann::json::parse(text);
    // Name order: the keys of the parsed object (which nlohmann::json keeps sorted) appear in the
    // text in that order.
    std::vector<std::string> keys;
    for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
    std::size_t at = 0;
    for (const std::string& k : keys) {
      const std::size_t found = text.find("\"" + k + "\":", at);
      ASSERT_NE(found, std::string::npos) << k;
      at = found;
    }
    std::set<std::string> expected = {"scene", "seq", "t", "rev"};
    if (f.root) expected.insert("root");
    if (f.q) expected.insert("q");
    if (f.com) expected.insert("com");
    if (f.balance) expected.insert("balance");
    if (f.support_polygon) expected.insert("support_polygon");
    if (f.solve) expected.insert("solve");
    if (f.segments) expected.insert("segments");
    EXPECT_EQ(std::set<std::string>(keys.begin(), keys.end()), expected) << mask;
    EXPECT_EQ(j["scene"], scene.id);
    EXPECT_EQ(j["seq"], 41);
    EXPECT_EQ(j["rev"], 7);
    if (f.q) {
      ASSERT_EQ(j["q"].size(), static_cast<std::size_t>(model.ndofs()));
      for (int i = 0; i < model.ndofs(); ++i) EXPECT_EQ(j["q"][i].get<double>(), d.q[i]) << i;
    }
    if (f.com) {
      for (int i = 0; i < 3; ++i) EXPECT_EQ(j["com"][i].get<double>(), d.p_W_com[i]);
    }
    if (f.root) {
      const Pose& X = d.X_WS[model.root_segment];
      for (int i = 0; i < 3; ++i) EXPECT_EQ(j["root"]["position"][i].get<double>(), X.p[i]);
      EXPECT_EQ(j["root"]["orientation"], io::quaternion_json(X.R));
    }
    if (f.segments) {
      ASSERT_EQ(j["segments"].size(), static_cast<std::size_t>(model.nsegments()));
      const Pose& X = d.X_WS[model.nsegments() - 1];
      const nlohmann::json q = io::quaternion_json(X.R);
      const nlohmann::json& last = j["segments"].back();
      for (int i = 0; i < 3; ++i) EXPECT_EQ(last[i].get<double>(), X.p[i]);
      for (int i = 0; i < 4; ++i) EXPECT_EQ(last[3 + i], q[i]);
    }
    if (f.balance) {
      EXPECT_EQ(j["balance"]["error"].get<double>(), scene.report.balance_error);
      EXPECT_EQ(j["balance"]["inside"], scene.report.support.com_inside);
      EXPECT_EQ(j["balance"]["margin"].get<double>(), scene.report.support.margin);
    }
    if (f.support_polygon) {
      ASSERT_EQ(j["support_polygon"].size(), scene.report.support.vertices.size());
      EXPECT_EQ(j["support_polygon"][0][2].get<double>(), scene.report.support.vertices[0].y());
    }
    if (f.solve) {
      EXPECT_EQ(j["solve"]["status"], to_string(scene.report.solve.status));
      EXPECT_EQ(j["solve"]["iterations"], scene.report.solve.iterations);
      EXPECT_EQ(j["solve"]["energy"].get<double>(), scene.report.solve.energy);
      EXPECT_EQ(j["solve"]["micros"].get<double>(), scene.report.solve.seconds * 1e6);
    }
  }
}

}  // namespace
}  // namespace stance
