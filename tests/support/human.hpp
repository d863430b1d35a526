#pragma once
/// The default human figure as shipped in server/figures/human.json, for tests.

#include <string>

#include "figure/figure_json.hpp"
#include "kinematics/model.hpp"

namespace stance::testing {

/// Builds the Model of the committed default figure file.
inline Model human_model() {
  return build_model(
      load_figure_file(std::string(STANCE_SOURCE_DIR) + "/server/figures/human.json"));
}

}  // namespace stance::testing
