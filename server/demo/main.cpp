// stance-demo: loads the default human figure (or a figure file), prints its summary, and solves
// a demo reach with both feet planted, balance and pelvis hold on, printing the result.
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "behavior/standing.hpp"
#include "common/check.hpp"
#include "figure/figure_json.hpp"
#include "figure/human_figure.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "solver/solver.hpp"

namespace {

void print_vec(const char* label, const stance::Vec3& v) {
  std::printf("  %-28s [% .4f, % .4f, % .4f] m\n", label, v.x(), v.y(), v.z());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Stance demo: the default figure standing, reaching forward while balanced"};
  std::string figure_path;
  stance::HumanParameters human;
  std::string sex = "male";
  std::string method = "lm";
  app.add_option("--figure", figure_path, "figure JSON file (default: the built-in human)");
  app.add_option("--stature", human.stature_m, "stature of the built-in human, m");
  app.add_option("--mass", human.mass_kg, "body mass of the built-in human, kg");
  app.add_option("--sex", sex, "male or female")->check(CLI::IsMember({"male", "female"}));
  app.add_option("--method", method, "solver: lm or bfgs")->check(CLI::IsMember({"lm", "bfgs"}));
  double max_seconds = stance::SolverOptions{}.max_seconds;
  app.add_option("--max-seconds", max_seconds, "wall-clock cap of the solve, s")
      ->check(CLI::Range(1e-6, 3600.0))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  human.sex = sex == "female" ? stance::Sex::kFemale : stance::Sex::kMale;

  try {
    const stance::FigureSpec spec = figure_path.empty() ? stance::build_human_figure(human)
                                                        : stance::load_figure_file(figure_path);
    const stance::Model model = stance::build_model(spec);
    stance::Data data(model);

    int vertebral = 0;
    if (auto it = model.groups.find("spine_joints"); it != model.groups.end()) {
      vertebral = static_cast<int>(it->second.size());
    }
    std::printf("Figure '%s'\n", model.name.c_str());
    std::printf("  joints %d, DOFs %d, segments %d (vertebral joints %d), sites %d\n",
                model.njoints(), model.ndofs(), model.nsegments(), vertebral, model.nsites());
    std::printf("  total mass %.2f kg, centre of mass height %.4f m\n", model.total_mass,
                data.p_W_com.y());
    std::printf("  rooted at '%s'\n", model.site_names[data.root_site].c_str());

    // Both feet planted, balanced, pelvis held; the right hand reaches 0.5 m in front of the
    // chest at shoulder height.
    std::vector<stance::Constraint> cs = stance::standing_constraints(model, data);
    stance::Constraint reach;
    reach.kind = stance::ConstraintKind::kPosition;
    reach.site = model.site_id("right_palm");
    reach.name = "right_hand_reach";
    const stance::Vec3 chest = stance::site_pose(model, data, model.site_id("chest")).p;
    const double shoulder_height = data.p_WJ[model.joint_id("shoulder_right")].y();
    reach.target_position = stance::Vec3(-0.15, shoulder_height, chest.z() + 0.5);
    cs.push_back(reach);

    stance::SolverOptions options;
    options.method =
        method == "bfgs" ? stance::SolverMethod::kBfgs : stance::SolverMethod::kLevenbergMarquardt;
    options.position_tolerance = 1e-3;
    options.angle_tolerance = 0.5 * M_PI / 180.0;
    options.max_seconds = max_seconds;
    const stance::SolveResult result = stance::solve(model, data, cs, options);

    std::printf("\nDemo reach (%s): status %s, %d iterations, %.1f us, energy %.3g -> %.3g\n",
                stance::to_string(result.method), stance::to_string(result.status),
                result.iterations, result.seconds * 1e6, result.initial_energy, result.energy);
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const auto& rep = result.constraints[i];
      std::printf("  %-28s position error %.2e m, angle error %.2e rad%s\n", cs[i].name.c_str(),
                  rep.position_error, rep.angle_error, rep.satisfied ? "" : "  (not met)");
    }
    print_vec("hand goal", reach.target_position);
    print_vec("hand", stance::site_pose(model, data, reach.site).p);
    print_vec("centre of mass", data.p_W_com);
    print_vec("balance point", cs[stance::kBalance].target_position);
    print_vec("left ball (root)", stance::site_pose(model, data, model.site_id("left_ball")).p);
    print_vec("right ball", stance::site_pose(model, data, model.site_id("right_ball")).p);
    return result.status == stance::SolveStatus::kConverged ? 0 : 1;
  } catch (const stance::FieldError& e) {
    std::fprintf(stderr, "stance-demo: %s\n", e.what());
    return 2;
  }
}
