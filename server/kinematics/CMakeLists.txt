add_library(stance_kinematics
  model.cpp
  data.cpp
  forward_kinematics.cpp
  center_of_mass.cpp
  jacobian.cpp
  reroot.cpp)
target_link_libraries(stance_kinematics PUBLIC stance_common)
