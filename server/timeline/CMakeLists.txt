# Actions, the timeline, the clock, playback and macros (issue #4), on top of the behaviours.
add_library(stance_timeline
  action.cpp
  timeline.cpp
  clock.cpp
  playback.cpp
  macros.cpp
  action_json.cpp)
target_link_libraries(stance_timeline PUBLIC stance_behavior nlohmann_json::nlohmann_json)
