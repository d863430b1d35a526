# Figure files (JSON <-> FigureSpec) and the human-figure builder, on top of kinematics.
add_library(stance_figure
  figure_json.cpp
  human_figure.cpp)
target_link_libraries(stance_figure
  PUBLIC stance_common stance_kinematics nlohmann_json::nlohmann_json)

# stance-figure: writes the human figure for a stature, mass and sex.
add_executable(stance-figure tools/stance_figure.cpp)
target_link_libraries(stance-figure PRIVATE stance_figure CLI11::CLI11)

# Regenerates the committed default figure (not part of `all`): cmake --build <dir> --target
# stance_figure_regenerate. The human_figure test checks that the committed file is current.
add_custom_target(stance_figure_regenerate
  COMMAND stance-figure -o ${PROJECT_SOURCE_DIR}/server/figures/human.json
  DEPENDS stance-figure
  COMMENT "Writing server/figures/human.json"
  VERBATIM)
