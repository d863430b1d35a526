add_library(stance_behavior
  standing.cpp
  spine.cpp
  support_polygon.cpp
  posture_solver.cpp
  manipulations.cpp)
target_link_libraries(stance_behavior PUBLIC stance_solver)
