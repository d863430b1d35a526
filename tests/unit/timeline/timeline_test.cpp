// The timeline: create, modify, delete and list actions (validated, atomic), frames, cross-fade
// windows and the picture a UI draws.
#include "timeline/timeline.hpp"

#include <gtest/gtest.h>

#include "common/check.hpp"
#include "support/human.hpp"

namespace stance {
namespace {

class TimelineTest : public ::testing::Test {
 protected:
  TimelineTest() : model_(testing::human_model()) {}

  static Action reach(double start, double end, const char* site = "right_palm") {
    Action a;
    a.kind = ActionKind::kReach;
    a.site = site;
    a.start = start;
    a.end = end;
    a.target.position = Vec3(-0.2, 1.3, 0.4);
    return a;
  }

  Model model_;
  Timeline timeline_;
};

TEST_F(TimelineTest, CreateModifyDeleteList) {
  const int a = add_action(timeline_, model_, reach(0.0, 1.0));
  const int b = add_action(timeline_, model_, reach(0.5, 2.0, "left_palm"));
  EXPECT_EQ(a, 1);
  EXPECT_EQ(b, 2);
  ASSERT_EQ(timeline_.actions.size(), 2u);
  EXPECT_DOUBLE_EQ(timeline_duration(timeline_), 2.0);

  Action changed = *find_action(timeline_, a);
  changed.end = 3.0;
  modify_action(timeline_, model_, changed);
  EXPECT_DOUBLE_EQ(find_action(timeline_, a)->end, 3.0);
  EXPECT_DOUBLE_EQ(timeline_duration(timeline_), 3.0);

  remove_action(timeline_, a);
  EXPECT_EQ(find_action(timeline_, a), nullptr);
  ASSERT_EQ(timeline_.actions.size(), 1u);
  // Ids are never reused.
  EXPECT_EQ(add_action(timeline_, model_, reach(0.0, 1.0)), 3);
  Action explicit_id = reach(0.0, 1.0);
  explicit_id.id = 10;
  EXPECT_EQ(add_action(timeline_, model_, explicit_id), 10);
  EXPECT_EQ(add_action(timeline_, model_, reach(0.0, 1.0)), 11);
}

TEST_F(TimelineTest, BadEditsThrowAndChangeNothing) {
  add_action(timeline_, model_, reach(0.0, 1.0));
  const Timeline before = timeline_;
  auto expect_unchanged = [&] {
    ASSERT_EQ(timeline_.actions.size(), before.actions.size());
    for (std::size_t i = 0; i < before.actions.size(); ++i) {
      EXPECT_TRUE(timeline_.actions[i] == before.actions[i]);
    }
    EXPECT_EQ(timeline_.next_id, before.next_id);
  };
  Action bad = reach(1.0, 0.5);
  EXPECT_THROW(add_action(timeline_, model_, bad), FieldError);
  expect_unchanged();
  Action duplicate = reach(0.0, 1.0);
  duplicate.id = 1;
  EXPECT_THROW(add_action(timeline_, model_, duplicate), FieldError);
  expect_unchanged();
  // Several at once: the second is bad, so none is added, and the error names it.
  const std::vector<Action> batch = {reach(0.0, 1.0), reach(2.0, 2.0)};
  try {
    add_actions(timeline_, model_, batch);
    ADD_FAILURE() << "accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "[1].end");
  }
  expect_unchanged();
  Action unknown = reach(0.0, 1.0);
  unknown.id = 99;
  EXPECT_THROW(modify_action(timeline_, model_, unknown), FieldError);
  Action bad_site = timeline_.actions[0];
  bad_site.site = "tail";
  EXPECT_THROW(modify_action(timeline_, model_, bad_site), FieldError);
  EXPECT_THROW(remove_action(timeline_, 99), FieldError);
  expect_unchanged();
}

TEST_F(TimelineTest, ValidateTimelineNamesTheAction) {
  timeline_.actions = {reach(0.0, 1.0), reach(0.0, 1.0)};
  timeline_.actions[0].id = 1;
  timeline_.actions[1].id = 1;
  try {
    validate_timeline(model_, timeline_);
    ADD_FAILURE();
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "actions[1].id");
  }
  timeline_.actions[1].id = 2;
  timeline_.actions[1].weight.kind = static_cast<WeightKind>(7);
  try {
    validate_timeline(model_, timeline_);
    ADD_FAILURE();
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "actions[1].weight.kind");
  }
  timeline_.actions[1].weight.kind = WeightKind::kConstant;
  timeline_.settings.frame_rate = 0.5;
  EXPECT_THROW(validate_timeline(model_, timeline_), FieldError);
}

TEST_F(TimelineTest, FramesOfActions) {
  const TimelineSettings s;  // 60 Hz
  EXPECT_EQ(frame_at(s, 0.0), 0);
  EXPECT_EQ(frame_at(s, 1.0), 60);
  EXPECT_EQ(frame_at(s, 1.0 - 1e-12), 60);  // snapped to the frame
  EXPECT_EQ(frame_at(s, 1.01), 60);
  Action a = reach(0.5, 1.0);
  EXPECT_EQ(action_start_frame(a, s), 30);
  EXPECT_EQ(action_end_frame(a, s), 60);
  a.start = 0.501;
  a.end = 0.502;  // shorter than a frame: one frame, at its end value
  EXPECT_EQ(action_start_frame(a, s), 31);
  EXPECT_EQ(action_end_frame(a, s), 31);
}

TEST_F(TimelineTest, CrossFadeFadesTheActionThatEndsFirstOverTheOverlap) {
  timeline_.actions = {reach(0.0, 2.0), reach(1.0, 3.0), reach(1.5, 2.5, "left_palm"),
                       reach(0.2, 0.6), reach(0.0, 3.0)};
  for (int i = 0; i < 5; ++i) timeline_.actions[i].id = i + 1;
  const auto windows = cross_fade_windows(timeline_);
  // 1 overlaps 2 (ends first): fades over [1, 2]; it also sits inside 5.
  ASSERT_EQ(windows[0].size(), 2u);
  EXPECT_DOUBLE_EQ(windows[0][0].begin, 1.0);
  EXPECT_DOUBLE_EQ(windows[0][0].end, 2.0);
  EXPECT_DOUBLE_EQ(windows[0][1].begin, 0.0);
  // 2 ends with 5: not faded. The left palm shares no channel.
  EXPECT_TRUE(windows[1].empty());
  EXPECT_TRUE(windows[2].empty());
  // 4 is nested inside 1 and 5: fades over its whole life.
  ASSERT_EQ(windows[3].size(), 2u);
  EXPECT_DOUBLE_EQ(windows[3][0].begin, 0.2);
  EXPECT_DOUBLE_EQ(windows[3][0].end, 0.6);
  EXPECT_TRUE(windows[4].empty());

  const std::vector<FadeWindow> one = {FadeWindow{1.0, 2.0}};
  EXPECT_DOUBLE_EQ(fade_factor(one, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(fade_factor(one, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(fade_factor(one, 1.5), 0.5);
  EXPECT_DOUBLE_EQ(fade_factor(one, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(effective_weight(timeline_.actions[1], windows[1], 3.5), 0.0);
  timeline_.actions[0].weight.scale = 4.0;
  EXPECT_DOUBLE_EQ(effective_weight(timeline_.actions[0], one, 1.5), 2.0);

  timeline_.settings.cross_fade = false;
  for (const auto& w : cross_fade_windows(timeline_)) EXPECT_TRUE(w.empty());
}

TEST_F(TimelineTest, ActiveActionsAndThePicture) {
  add_action(timeline_, model_, reach(0.0, 2.0));               // 1: right palm, lane 0
  add_action(timeline_, model_, reach(1.0, 3.0));               // 2: right palm, lane 1
  add_action(timeline_, model_, reach(2.5, 4.0));               // 3: right palm, lane 0 again
  add_action(timeline_, model_, reach(0.5, 1.0, "left_palm"));  // 4
  Action heel;
  heel.kind = ActionKind::kRaiseHeel;
  heel.foot = Foot::kRight;
  heel.start = 3.0;
  heel.end = 3.5;
  heel.target.angle = 0.3;
  add_action(timeline_, model_, heel);  // 5

  EXPECT_EQ(active_actions(timeline_, 1.5), (std::vector<int>{1, 2}));
  EXPECT_EQ(active_actions(timeline_, 0.75), (std::vector<int>{1, 4}));
  EXPECT_EQ(active_actions(timeline_, 3.0), (std::vector<int>{2, 3, 5}));
  EXPECT_TRUE(active_actions(timeline_, 5.0).empty());

  const TimelinePicture p = timeline_picture(timeline_, 5);
  EXPECT_DOUBLE_EQ(p.duration, 4.0);
  ASSERT_EQ(p.tracks.size(), 3u);
  EXPECT_EQ(p.tracks[0].body_part, "right_palm");
  EXPECT_EQ(p.tracks[0].lanes, 2);
  ASSERT_EQ(p.tracks[0].items.size(), 3u);
  EXPECT_EQ(p.tracks[0].items[0].lane, 0);
  EXPECT_EQ(p.tracks[0].items[1].lane, 1);
  EXPECT_EQ(p.tracks[0].items[2].lane, 0);
  EXPECT_EQ(p.tracks[1].body_part, "left_palm");
  EXPECT_EQ(p.tracks[2].body_part, "right_foot");
  // Action 1 fades over [1, 2] (2 outlives it): its envelope falls from 1 to 0.
  const PictureItem& first = p.tracks[0].items[0];
  ASSERT_EQ(first.fades.size(), 1u);
  ASSERT_EQ(first.weight.size(), 5u);
  EXPECT_DOUBLE_EQ(first.weight[0], 1.0);
  EXPECT_DOUBLE_EQ(first.weight[2], 1.0);  // t = 1.0, the start of the overlap
  EXPECT_DOUBLE_EQ(first.weight[3], 0.5);  // t = 1.5
  EXPECT_DOUBLE_EQ(first.weight[4], 0.0);
  // Action 2 overlaps 3, which outlives it: it fades over [2.5, 3].
  EXPECT_EQ(p.tracks[0].items[1].fades.size(), 1u);
  EXPECT_TRUE(p.tracks[0].items[2].fades.empty());
}

}  // namespace
}  // namespace stance
