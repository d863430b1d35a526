# One library per layer; each links only the layers below it (see README "Architecture").
add_library(stance_common INTERFACE)
target_include_directories(stance_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stance_common INTERFACE stance_build_flags Eigen3::Eigen)
# Lets tests forbid Eigen heap allocation at run time (Eigen::internal::set_is_malloc_allowed);
# costs nothing unless a test switches the guard on.
target_compile_definitions(stance_common INTERFACE EIGEN_RUNTIME_NO_MALLOC)

add_subdirectory(kinematics)
add_subdirectory(figure)
add_subdirectory(export)
add_subdirectory(solver)
add_subdirectory(behavior)
add_subdirectory(timeline)
add_subdirectory(net)
add_subdirectory(scene)
add_subdirectory(demo)

add_executable(stance-server main.cpp)
target_link_libraries(stance-server PRIVATE stance_scene stance_net CLI11::CLI11 spdlog::spdlog)
