// JSON forms of actions and timelines: round trips, patches, and errors naming the field.
#include "timeline/action_json.hpp"

#include <gtest/gtest.h>

#include "common/check.hpp"
#include "support/human.hpp"

namespace stance {
namespace {

using Json = nlohmann::json;

std::string error_field(const Json& j, const std::string& prefix = "") {
  try {
    action_from_json(j, prefix);
  } catch (const FieldError& e) {
    return e.field();
  }
  return "(accepted)";
}

TEST(ActionJson, ReadsTheProtocolForm) {
  const Json j = Json::parse(R"({
      "kind": "reach", "site": "right_palm", "start": 0.5, "end": 1.5,
      "target": {"position": [0.1, 1.2, 0.4], "orientation": [0, 0, 0.7071068, 0.7071068]},
      "weight": {"kind": "ease_in_out", "scale": 2, "ramp": 0.1},
      "profile": {"kind": "ease_in_out", "accel": 0.4}, "label": "wave"})");
  const Action a = action_from_json(j);
  EXPECT_EQ(a.kind, ActionKind::kReach);
  EXPECT_EQ(a.site, "right_palm");
  EXPECT_EQ(a.start, 0.5);
  EXPECT_EQ(a.end, 1.5);
  EXPECT_EQ(*a.target.position, Vec3(0.1, 1.2, 0.4));
  EXPECT_NEAR(a.target.orientation->norm(), 1.0, 1e-15);  // normalised
  EXPECT_NEAR(a.target.orientation->z(), std::sqrt(0.5), 1e-7);
  EXPECT_EQ(a.weight.kind, WeightKind::kEaseInOut);
  EXPECT_EQ(a.weight.scale, 2.0);
  EXPECT_EQ(a.weight.ramp, 0.1);
  EXPECT_EQ(a.profile.kind, ProfileKind::kEaseInOut);
  EXPECT_EQ(a.profile.accel, 0.4);
  EXPECT_EQ(a.label, "wave");
  EXPECT_NO_THROW(validate_action(testing::human_model(), a));
}

TEST(ActionJson, RoundTripsEveryKind) {
  std::vector<Action> actions(7);
  for (int k = 0; k < 7; ++k) actions[k].kind = static_cast<ActionKind>(k);
  actions[0].target.bend = SpineBend{0.3, -0.1, 0.05};
  actions[0].distribution = "neck_curl";
  actions[1].target.orientation = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY()));
  actions[2].target.position = Vec3(0.1, 0.8, 0.05);
  actions[2].target.com_height = true;
  actions[3].foot = Foot::kRight;
  actions[3].target.position = Vec3(-0.1, 0.05, 0.3);
  actions[3].target.heading = 0.4;
  actions[4].target.angle = 0.5;
  actions[5].site = "left_palm";
  actions[5].target.position = Vec3(0.3, 1.1, 0.4);
  actions[6].site = "eyes_midpoint";
  actions[6].goal.kind = ConstraintKind::kAim;
  actions[6].goal.site_axis = Vec3::UnitZ();
  actions[6].target.position = Vec3(0, 1.6, 3);
  actions[6].weight = WeightFunction{WeightKind::kDecrease, 3.0, 0.2, 0.25};
  for (std::size_t i = 0; i < actions.size(); ++i) {
    actions[i].id = static_cast<int>(i) + 1;
    actions[i].start = 0.25 * static_cast<double>(i);
    actions[i].end = actions[i].start + 1.0;
    const Json j = action_to_json(actions[i]);
    const Action back = action_from_json(Json::parse(j.dump()));
    EXPECT_TRUE(back == actions[i]) << j.dump();
  }
  Timeline tl;
  tl.actions = actions;
  tl.next_id = 12;
  tl.settings.frame_rate = 30.0;
  tl.settings.cross_fade = false;
  const Timeline back = timeline_from_json(Json::parse(timeline_to_json(tl).dump()));
  ASSERT_EQ(back.actions.size(), actions.size());
  EXPECT_TRUE(back.actions[6] == actions[6]);
  EXPECT_EQ(back.next_id, 12);
  EXPECT_EQ(back.settings.frame_rate, 30.0);
  EXPECT_FALSE(back.settings.cross_fade);
  EXPECT_NO_THROW(validate_timeline(testing::human_model(), back));
}

TEST(ActionJson, APatchChangesOnlyWhatItNames) {
  Action base;
  base.id = 4;
  base.site = "right_palm";
  base.target.position = Vec3(0.1, 1.0, 0.3);
  base.target.orientation = Quat::Identity();
  const Action patched = action_from_json(
      Json::parse(R"({"end": 2.5, "weight": {"scale": 5}, "target": {"orientation": null}})"), "",
      &base);
  EXPECT_EQ(patched.id, 4);
  EXPECT_EQ(patched.end, 2.5);
  EXPECT_EQ(patched.weight.scale, 5.0);
  EXPECT_EQ(patched.weight.kind, WeightKind::kConstant);
  EXPECT_EQ(*patched.target.position, *base.target.position);
  EXPECT_FALSE(patched.target.orientation.has_value());
}

TEST(ActionJson, ErrorsNameTheField) {
  EXPECT_EQ(error_field(Json::parse(R"({"start": 0})")), "kind");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "jump"})")), "kind");
  EXPECT_EQ(
      error_field(Json::parse(R"({"kind": "reach", "weight": {"kind": "wobbly"}})"), "actions[3]"),
      "actions[3].weight.kind");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "reach", "start": "soon"})")), "start");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "reach", "target": {"position": [1, 2]}})")),
            "target.position");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "reach", "target": {"orientation": [0,0,0,2]}})")),
            "target.orientation");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "reach", "colour": "red"})")), "colour");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "move_foot", "foot": "middle"})")), "foot");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "reach", "profile": {"kind": "bounce"}})")),
            "profile.kind");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "constraint", "goal": {"kind": "glue"}})")),
            "goal.kind");
  EXPECT_EQ(error_field(Json::parse(R"({"kind": "reach", "id": -2})")), "id");
  EXPECT_EQ(error_field(Json::parse(R"([1, 2])")), "");
  try {
    timeline_from_json(Json::parse(R"({"actions": [{"kind": "reach"}, {"kind": "x"}]})"));
    ADD_FAILURE();
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "actions[1].kind");
  }
  try {
    timeline_from_json(Json::parse(R"({"settings": {"frame_rate": 0}})"));
    ADD_FAILURE();
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "settings.frame_rate");
  }
}

TEST(ActionJson, PictureAndClock) {
  const Model model = testing::human_model();
  Timeline tl;
  Action a;
  a.site = "right_palm";
  a.target.position = Vec3(0, 1, 0.4);
  a.start = 0.0;
  a.end = 2.0;
  add_action(tl, model, a);
  a.start = 1.0;
  a.end = 3.0;
  add_action(tl, model, a);
  const Json p = picture_to_json(timeline_picture(tl, 3));
  EXPECT_EQ(p["duration"], 3.0);
  ASSERT_EQ(p["tracks"].size(), 1u);
  EXPECT_EQ(p["tracks"][0]["body_part"], "right_palm");
  EXPECT_EQ(p["tracks"][0]["lanes"], 2);
  EXPECT_EQ(p["tracks"][0]["items"][0]["fades"], Json::parse("[[1.0, 2.0]]"));
  EXPECT_EQ(p["tracks"][0]["items"][0]["weight"], Json::parse("[1.0, 1.0, 0.0]"));
  EXPECT_EQ(p["tracks"][0]["items"][1]["lane"], 1);
  const Json c = clock_to_json(set_loop(run_from(Clock{}, 1.0), true, 0.5, 2.0));
  EXPECT_EQ(c["mode"], "running");
  EXPECT_EQ(c["t"], 1.0);
  EXPECT_EQ(c["loop_end"], 2.0);
}

}  // namespace
}  // namespace stance
