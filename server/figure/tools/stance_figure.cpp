/// stance-figure: writes the Stance human figure for a stature, body mass and sex as a figure
/// file (figure_json.hpp), to standard output or to a file.
///
///   stance-figure [--stature 1.75] [--mass 73] [--sex male|female] [-o out.json]
///
/// Exit status 0 on success; 1 for a parameter out of range or a file that cannot be written; the
/// CLI11 status (non-zero) for malformed arguments.

#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "common/check.hpp"
#include "figure/figure_json.hpp"
#include "figure/human_figure.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Writes the Stance human figure (figure JSON, metres and radians)."};
  stance::HumanParameters params;
  std::string sex = "male";
  std::string output;
  app.add_option("--stature", params.stature_m, "Standing height, m, 1.0 to 2.3")
      ->capture_default_str();
  app.add_option("--mass", params.mass_kg, "Body mass, kg, 25 to 250")->capture_default_str();
  app.add_option("--sex", sex, "Which de Leva (1996) table: male or female")
      ->check(CLI::IsMember({"male", "female"}))
      ->capture_default_str();
  app.add_option("-o,--output", output, "Output file (default: standard output)");
  CLI11_PARSE(app, argc, argv);

  params.sex = sex == "female" ? stance::Sex::kFemale : stance::Sex::kMale;
  try {
    const stance::FigureSpec spec = stance::build_human_figure(params);
    if (output.empty()) {
      std::cout << stance::figure_to_text(spec);
      std::cout.flush();
      if (!std::cout) {
        std::cerr << "stance-figure: cannot write to standard output\n";
        return 1;
      }
    } else {
      stance::save_figure_file(spec, output);
    }
  } catch (const stance::FieldError& e) {
    std::cerr << "stance-figure: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
