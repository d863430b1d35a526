# stance-load: the server's load tester (a WebSocket client; links nothing of the server).
# stance_load_core is its logic without the program, for the unit tests (tests/unit/load).
add_library(stance_load_core
  move_tracker.cpp
  server_stats.cpp
  ws_connection.cpp
  load_run.cpp
  loopback_floor.cpp)
target_include_directories(stance_load_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stance_load_core
  PUBLIC stance_build_flags nlohmann_json::nlohmann_json Boost::headers Threads::Threads
  PRIVATE fmt::fmt stance_io_build_flags)

add_executable(stance-load main.cpp)
target_link_libraries(stance-load PRIVATE stance_load_core CLI11::CLI11 stance_io_build_flags)

# stance-loopback-floor: the same round trip over loopback TCP with no server code in it.
add_executable(stance-loopback-floor floor_main.cpp)
target_link_libraries(stance-loopback-floor PRIVATE stance_load_core CLI11::CLI11 stance_io_build_flags)
