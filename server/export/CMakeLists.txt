# Exporters of postures and timelines to interchange formats (BVH), on top of kinematics.
add_library(stance_export
  bvh.cpp)
target_link_libraries(stance_export PUBLIC stance_kinematics)
