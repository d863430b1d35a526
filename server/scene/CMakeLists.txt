add_library(stance_scene
  json_io.cpp
  journal_writer.cpp
  scene_state.cpp
  scene_store.cpp
  scene.cpp
  scene_methods.cpp
  scene_service.cpp)
target_link_libraries(stance_scene PUBLIC stance_behavior stance_timeline stance_export stance_net_api stance_figure nlohmann_json::nlohmann_json
                      spdlog::spdlog Boost::headers Threads::Threads)
