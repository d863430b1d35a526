/// figure_fuzz: libFuzzer target over the figure-file loader. The input is the text of a figure
/// file; it goes through parse_figure_text (figure/figure_json.hpp) and, when that accepts it,
/// build_model (kinematics/model.hpp), Data (which runs forward kinematics and the centre of mass)
/// and forward_kinematics once more.
///
/// Findings (the process aborts, libFuzzer keeps the input):
///  - any exception other than FieldError, which both documented stages throw for bad input (the
///    loader "never throws anything else"; build_model names the offending field), and
///    std::bad_alloc for an input too large to hold;
///  - a FieldError whose message is empty;
///  - a model that builds but whose rest posture has a non-finite segment pose, joint centre, DOF
///    axis or centre of mass;
///  - figure_to_text of an accepted figure that does not read back to the same text (the writer
///    promises that parse_figure_json(figure_to_json(spec)) reproduces spec exactly);
///  - whatever ASan and UBSan report.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include "common/check.hpp"
#include "figure/figure_json.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/data.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/model.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "figure_fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool pose_finite(const stance::Pose& p) { return p.R.allFinite() && p.p.allFinite(); }

// The rest posture of `model` with every quantity forward kinematics fills checked finite.
void check_rest_posture(const stance::Model& model) {
  stance::Data data(model);
  stance::forward_kinematics(model, data);
  const stance::Vec3& com = stance::center_of_mass(model, data);
  for (int s = 0; s < model.nsegments(); ++s) {
    if (!pose_finite(data.X_WS[s])) finding("non-finite segment pose", model.segment_names[s]);
  }
  for (int j = 0; j < model.njoints(); ++j) {
    if (!data.p_WJ[j].allFinite()) finding("non-finite joint centre", model.joint_names[j]);
  }
  if (!data.dof_axis_W.allFinite() || !data.dof_anchor_W.allFinite()) {
    finding("non-finite DOF axis", model.name);
  }
  for (int i = 0; i < model.nsites(); ++i) {
    if (!pose_finite(stance::site_pose(model, data, i))) {
      finding("non-finite site pose", model.site_names[i]);
    }
  }
  if (!com.allFinite()) finding("non-finite centre of mass", model.name);
}

// An accepted figure written out and read back must give the same text.
void check_round_trip(const stance::FigureSpec& spec) {
  std::string text;
  std::string again;
  try {
    text = stance::figure_to_text(spec);
    again = stance::figure_to_text(stance::parse_figure_text(text));
  } catch (const stance::FieldError& e) {
    finding("an accepted figure cannot be written and read back", e.what());
  }
  if (again != text) finding("figure_to_text does not read back", text.substr(0, 2000));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(bytes), size);
  try {
    const stance::FigureSpec spec = stance::parse_figure_text(text);
    check_round_trip(spec);
    const stance::Model model = stance::build_model(spec);
    check_rest_posture(model);
  } catch (const stance::FieldError& e) {
    if (std::string(e.what()).empty()) finding("FieldError without a message", text);
  } catch (const std::bad_alloc&) {
    // An input that does not fit in memory is not a bug of the loader.
  } catch (const std::exception& e) {
    finding("undocumented exception", e.what());
  }
  return 0;
}
