// Robustness of the behaviours and their solver (issue #7): seeded random sequences of thousands
// of manipulations, reach goals and timeline actions, singular postures (straight knees, arms at
// full reach) and contradictory goals included. After every step: no NaN, the iteration and time
// caps held, every DOF within its limits, the dominant foot planted where its goal puts it, the
// free foot flat and at its goal when that goal is within the legs' reach, and the centre of mass
// over the balance point whenever the goals allow it (see `unachievable` for the rule).
//
// Size: kCiSteps per test (fewer under a sanitizer); STANCE_ROBUSTNESS_STEPS=N runs N instead
// (e.g. 100000, for a maintainer). Each test ends by printing one machine-readable line,
//   robustness-result test=... seed=... steps=... solves=... max_iterations=... ...
// on stdout.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "behavior/manipulations.hpp"
#include "behavior/posture_solver.hpp"
#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "support/human.hpp"
#include "support/posture_invariants.hpp"
#include "support/sanitizers.hpp"
#include "timeline/playback.hpp"
#include "timeline/timeline.hpp"

namespace stance {
namespace {

#ifdef STANCE_TEST_ASAN
constexpr long kCiSteps = 150;  // ASan+UBSan run the same sequences about 8x slower
constexpr int kBadInputWalks = 3;
#else
constexpr long kCiSteps = 2000;
constexpr int kBadInputWalks = 8;
#endif

// The tolerances of the behaviour tests (behaviors_test.cpp): balance within 2 mm, a planted
// foot within 1 mm and its sole flat within half a degree.
constexpr double kBalanceTolerance = 0.002;
constexpr double kFootTolerance = 1e-3;
constexpr double kFlatTolerance = 0.5 * M_PI / 180.0;
// The root is placed, not solved: the dominant foot is exactly at its goal (to rounding).
constexpr double kRootTolerance = 1e-9;
// Solver options of the drivers: the defaults with the wall-clock cap raised to 1 s, so that the
// 200-iteration cap ends a solve and a seed replays the same way on any machine; the wall-clock
// cap is still checked, allowing one iteration's overshoot (it is tested between iterations).
constexpr double kMaxSeconds = 1.0;
constexpr double kOvershootAllowance = 0.25;
// A foot goal this close to the floor is on it (compute_support's touch tolerance): a foot made
// dominant where it stands keeps the solver's few-micrometre error in its goal.
constexpr double kOnFloor = 0.005;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

long steps_to_run(long ci_steps) {
  const char* env = std::getenv("STANCE_ROBUSTNESS_STEPS");
  if (env == nullptr || *env == '\0') return ci_steps;
  char* end = nullptr;
  const long n = std::strtol(env, &end, 10);
  if (end == env || *end != '\0' || n < 1) {
    ADD_FAILURE() << "STANCE_ROBUSTNESS_STEPS must be a positive integer, not '" << env << "'";
    return ci_steps;
  }
  return n;
}

// Angle between two unit vectors, rad.
double angle_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }

// Field-by-field equality of behaviours (a manipulation that throws must change none).
bool same_behaviors(const Behaviors& a, const Behaviors& b) {
  for (int f = 0; f < 2; ++f) {
    const FootGoal &x = a.feet[f], &y = b.feet[f];
    if (x.ball != y.ball || x.heading != y.heading || x.heading_free != y.heading_free ||
        x.heel_raise != y.heel_raise) {
      return false;
    }
  }
  const BalanceSettings &s = a.balance, &t = b.balance;
  const SpineDistribution &d = a.distribution, &e = b.distribution;
  return a.dominant == b.dominant && s.mode == t.mode && s.method == t.method &&
         s.point == t.point && s.weight == t.weight && s.hold_height == t.hold_height &&
         s.height == t.height && s.tolerance == t.tolerance &&
         s.max_outer_iterations == t.max_outer_iterations && a.pelvis_hold == b.pelvis_hold &&
         a.pelvis_orientation == b.pelvis_orientation && a.torso_hold == b.torso_hold &&
         a.torso_orientation == b.torso_orientation && a.head_hold == b.head_hold &&
         a.head_orientation == b.head_orientation && a.bend_active == b.bend_active &&
         a.bend.forward == b.bend.forward && a.bend.lateral == b.bend.lateral &&
         a.bend.axial == b.bend.axial && d.from == e.from && d.to == e.to &&
         d.initiator == e.initiator && d.resistor == e.resistor && d.resistance == e.resistance &&
         d.spread == e.spread && d.zero_interpolation == e.zero_interpolation &&
         a.weights.foot == b.weights.foot && a.weights.balance == b.weights.balance &&
         a.weights.hold == b.weights.hold;
}

// The maxima and counts a test prints in its summary line.
struct Summary {
  long steps = 0;                           // random operations applied (or frames checked)
  long solves = 0;                          // posture solves
  long rejected = 0;                        // operations that threw FieldError as documented
  long replays = 0;                         // frames evaluated again and compared bit for bit
  long failed_steps = 0;                    // steps after which a check failed
  int max_iterations = 0;                   // most iterations of one IK solve
  int max_balance_rounds = 0;               // most rounds of the balance loop
  double max_seconds = 0.0;                 // longest IK solve, s
  long time_limit_hits = 0;                 // solves ended by the wall-clock cap
  long nonfinite = 0;                       // non-finite values found
  long limit_violations = 0;                // DOFs found outside their limits
  long achievable = 0;                      // steps whose goals allow balance (COM checked)
  double max_com_error = 0.0;               // over those steps, m
  double max_com_error_far_reach = 0.0;     // steps where only a reach (<= 5 arm lengths) is out
                                            // of reach, m
  double max_com_error_absurd_reach = 0.0;  // the same with a reach 1e3 - 1e8 m away, m
  double max_com_error_round_cap = 0.0;     // steps where only the paper's loop found no fixed
                                            // point, m
  long round_cap_com_off = 0;               // those with the COM beyond the balance bound
  double max_foot_error = 0.0;      // free foot from its goal when within the legs' reach, m
  double max_flat_error = 0.0;      // free foot's sole from flat (same steps), rad
  double max_flat_error_any = 0.0;  // the same whenever the feet goals alone allow it (no
                                    // reach 1e3 m or more away), rad
  double max_root_error = 0.0;      // dominant foot from its goal, m
  std::map<std::string, long> unachievable;  // steps not COM-checked, by reason

  void solve(const PostureReport& r, const testing::InvariantViolations& v) {
    ++solves;
    max_iterations = std::max(max_iterations, r.solve.iterations);
    max_balance_rounds = std::max(max_balance_rounds, r.balance_iterations);
    max_seconds = std::max(max_seconds, r.solve.seconds);
    if (r.solve.status == SolveStatus::kTimeLimit) ++time_limit_hits;
    nonfinite += v.nonfinite;
    limit_violations += v.limit_violations;
  }

  void print(const std::string& test, std::uint64_t seed) const {
    std::ostringstream reasons;
    for (const auto& [reason, n] : unachievable)
      reasons << (reasons.tellp() ? "," : "") << reason << ':' << n;
    std::printf(
        "robustness-result test=%s seed=%llu steps=%ld failed_steps=%ld solves=%ld rejected=%ld "
        "replays=%ld "
        "max_iterations=%d max_balance_rounds=%d max_solve_s=%.4f time_limit_hits=%ld nan=%ld "
        "limit_violations=%ld com_checked=%ld max_com_error_m=%.6f max_com_error_far_reach_m=%.6f "
        "max_com_error_absurd_reach_m=%.6f max_com_error_round_cap_m=%.6f round_cap_com_off=%ld "
        "max_free_foot_error_m=%.6f max_free_foot_tilt_rad=%.6f "
        "max_free_foot_tilt_feet_ok_rad=%.6f max_root_error_m=%.3g "
        "unachievable=%s\n",
        test.c_str(), static_cast<unsigned long long>(seed), steps, failed_steps, solves, rejected,
        replays, max_iterations, max_balance_rounds, max_seconds, time_limit_hits, nonfinite,
        limit_violations, achievable, max_com_error, max_com_error_far_reach,
        max_com_error_absurd_reach, max_com_error_round_cap, round_cap_com_off, max_foot_error,
        max_flat_error, max_flat_error_any, max_root_error,
        reasons.str().empty() ? "none" : reasons.str().c_str());
    std::fflush(stdout);
  }
};

// One caller goal: a position reach of a hand or the head.
struct Reach {
  bool active = false;
  Vec3 target = Vec3::Zero();  // world, m
  std::string kind;            // how the target was drawn ("near", "full", "far", ...)
};

// The random driver: one figure, its behaviours and up to three reach goals.
// The seeded random draws both fixtures make.
struct RandomDraws {
  std::mt19937_64 rng_;
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  Vec3 direction() {
    Vec3 v;
    do v = Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    while (v.squaredNorm() > 1.0 || v.squaredNorm() < 1e-4);
    return v.normalized();
  }
};

class RobustnessTest : public ::testing::TestWithParam<BalanceMethod>, protected RandomDraws {
 protected:
  RobustnessTest() : model_(testing::human_model()), data_(model_), ws_(model_) {
    reset_posture(model_, data_, ws_.rig, behaviors_);
    behaviors_.balance.method = GetParam();
    options_.max_seconds = kMaxSeconds;
    reach_site_ = {model_.site_id("left_palm"), model_.site_id("right_palm"),
                   model_.site_id("eyes_midpoint")};
    base_joint_ = {model_.joint_id("shoulder_left"), model_.joint_id("shoulder_right"),
                   model_.joint_id("v18")};
    forward_kinematics(model_, data_);
    for (int i = 0; i < 3; ++i) {
      chain_length_[i] =
          (site_pose(model_, data_, reach_site_[i]).p - data_.p_WJ[base_joint_[i]]).norm();
    }
    rest_com_height_ = data_.p_W_com.y();
    for (int f = 0; f < 2; ++f) {
      ankle_in_ball_[f] = site_pose(model_, data_, ws_.rig.ball[f]).inverse() *
                          data_.p_WJ[model_.joint_id(f == 0 ? "ankle_left" : "ankle_right")];
    }
    // The free ball seen from the dominant one at rest (left dominant), in its heading frame.
    rest_offset_ =
        site_pose(model_, data_, ws_.rig.ball[1]).p - site_pose(model_, data_, ws_.rig.ball[0]).p;
  }

  // An angle: mostly moderate, sometimes past every limit, sometimes absurd.
  double angle() {
    const int c = pick(10);
    if (c < 7) return uniform(-0.4, 0.4);
    if (c < 9) return uniform(-M_PI, M_PI);
    return uniform(-1e3, 1e3);
  }
  Foot foot() { return chance(0.5) ? Foot::kLeft : Foot::kRight; }

  const Vec3& ball_goal(Foot f) const { return behaviors_.feet[static_cast<int>(f)].ball; }

  // A place for `f`'s ball: near where a stance puts it, overlapping the other foot, far, or
  // absurdly far. Its y is 0 (on the floor) except for a lifted free foot.
  Vec3 foot_place(Foot f, std::string& kind) {
    const Foot other = other_foot(f);
    const double h = behaviors_.feet[static_cast<int>(other)].heading;
    const Vec3 offset = (f == Foot::kRight ? 1.0 : -1.0) * rest_offset_;
    const Vec3 from = ball_goal(other);
    const int c = pick(10);
    Vec3 p;
    if (c < 6) {
      kind = "stance";
      p = from + rot_y(h) * (offset + Vec3(uniform(-0.10, 0.15) * offset.normalized().x(), 0.0,
                                           uniform(-0.25, 0.25)));
    } else if (c < 7) {
      kind = "overlap";
      p = from + Vec3(uniform(-0.04, 0.04), 0.0, uniform(-0.04, 0.04));
    } else if (c < 9) {
      kind = "far";
      const double a = uniform(0, 2 * M_PI);
      p = from + uniform(1.0, 5.0) * Vec3(std::cos(a), 0.0, std::sin(a));
    } else {
      kind = "absurd";
      const double a = uniform(0, 2 * M_PI);
      p = from + std::pow(10.0, uniform(3.0, 8.0)) * Vec3(std::cos(a), 0.0, std::sin(a));
    }
    p.y() = 0.0;
    return p;
  }

  // A target for reach goal i (0 left hand, 1 right hand, 2 head), drawn around where its chain
  // starts (shoulder, or C7-T1 for the head).
  Vec3 reach_target(int i, std::string& kind) {
    const Vec3 base = data_.p_WJ[base_joint_[i]];
    const double L = chain_length_[i];
    const int c = pick(10);
    if (i == 2) {
      const Vec3 eyes = site_pose(model_, data_, reach_site_[2]).p;
      if (c < 6) {
        kind = "near";
        return eyes + uniform(0.0, 0.08) * direction();
      }
      if (c < 9) {
        kind = "far";
        return base + uniform(1.5, 4.0) * L * direction();
      }
      kind = "absurd";
      return base + std::pow(10.0, uniform(3.0, 8.0)) * direction();
    }
    if (c < 2) {
      kind = "hold";  // where the hand is: at rest the arm hangs straight (singular)
      return site_pose(model_, data_, reach_site_[i]).p;
    }
    if (c < 4) {
      kind = "near";
      return base + uniform(0.3, 0.85) * L * direction();
    }
    if (c < 6) {
      kind = "full";  // the arm straight: the elbow at its limit, a singular posture
      return base + L * direction();
    }
    if (c < 9) {
      kind = "far";
      return base + uniform(1.5, 5.0) * L * direction();
    }
    kind = "absurd";
    return base + std::pow(10.0, uniform(3.0, 8.0)) * direction();
  }

  // Why the current goals may not allow balance, or "" when they do: the first of these that
  // applies, each a joint limit, a singularity or a limit of a method, with its reason (the COM
  // is checked only when none applies; the summary counts the steps under each):
  //  - the dominant foot off the floor (made dominant while lifted): nothing supports the figure;
  //  - the free foot's ball more than 0.6 m from the dominant one (beyond the hips' abduction
  //    range), less than 0.12 m from it (the soles, 0.1 m wide, would intersect: the model has
  //    no collisions), lifted off the floor, or with its heading held more than 0.6 rad from the
  //    dominant foot's (beyond the hips' rotation range);
  //  - a heel raised by more than 0.87 rad, the ankle's plantarflexion range;
  //  - a pelvis hold tilted more than 0.52 rad from upright (with both feet down a sideways tilt
  //    needs one hip adducted that far, its limit) or turned more than 0.785 rad from the facing
  //    (the hips' rotation limit);
  //  - a COM height goal with the torso bent or a reach active: how high the COM can be on
  //    straight legs then depends on the trunk's shape (a bend folds it, a reach carries an arm
  //    and, with the paper's method, turns the pelvis), which the next rule does not compute;
  //  - a COM height goal less than 1 cm below the straight-kneed stance leaning over the balance
  //    point, or above it (the knees straight: singular; rise_onto_toes from straight knees asks
  //    for exactly that height), or more than 0.15 m below the rest height (the squat flat feet
  //    allow with the ankle's 20 degrees of dorsiflexion);
  //  - a fixed balance point outside the support polygon or within 1 cm of its edge;
  //  - last, a hand goal farther from the shoulder than the straight arm's length, or a head
  //    goal more than 0.1 m from the eyes (the trunk and legs must lean towards it and pull the
  //    COM), or a hand goal within 5 % of the arm's length (the straight arm, singular, meets it
  //    only while the shoulder stays put, so it pulls as soon as anything else moves it);
  //  - last of all, with the fixed-point method, a loop that used all its rounds without a fixed
  //    point (balance_iterations == max_outer_iterations) where every rule above allows balance:
  //    the rest of the body kept moving mass between rounds (conflicting holds and reaches), and
  //    the method reports no fixed point. How far off its COM ends is measured
  //    (max_com_error_round_cap_m), not bounded: the paper's loop has no answer for it.
  // The rules of `unachievable` on the feet alone (the first four).
  std::string feet_unachievable() const {
    const Foot dom = behaviors_.dominant, free = other_foot(dom);
    const FootGoal& fd = behaviors_.feet[static_cast<int>(dom)];
    const FootGoal& ff = behaviors_.feet[static_cast<int>(free)];
    if (std::abs(fd.ball.y()) > kOnFloor) return "dominant_foot_off_floor";
    const Vec3 d = ff.ball - fd.ball;
    const double spread = std::hypot(d.x(), d.z());
    if (spread > 0.6) return "feet_too_far_apart";
    if (spread < 0.12) return "feet_overlap";
    if (std::abs(ff.ball.y()) > kOnFloor) return "free_foot_lifted";
    if (!ff.heading_free) {
      const double turn = std::remainder(ff.heading - fd.heading, 2 * M_PI);
      if (std::abs(turn) > 0.6) return "free_foot_turned";
    }
    if (fd.heel_raise > 0.87 || ff.heel_raise > 0.87) return "heel_beyond_ankle";
    return "";
  }

  std::string unachievable(const PostureReport& r) {
    if (std::string feet = feet_unachievable(); !feet.empty()) return feet;
    const Foot dom = behaviors_.dominant, free = other_foot(dom);
    const FootGoal& fd = behaviors_.feet[static_cast<int>(dom)];
    const FootGoal& ff = behaviors_.feet[static_cast<int>(free)];
    if (behaviors_.pelvis_hold) {
      const Mat3& R = behaviors_.pelvis_orientation;
      const double facing = 0.5 * (fd.heading + ff.heading);
      const double twist = std::remainder(std::atan2(R(0, 2), R(2, 2)) - facing, 2 * M_PI);
      if (angle_between(R.col(1), Vec3::UnitY()) > 0.52 || std::abs(twist) > 0.785) {
        return "pelvis_hold_beyond_hips";
      }
    }
    if (behaviors_.balance.hold_height &&
        (behaviors_.bend_active ||
         std::any_of(reach_.begin(), reach_.end(), [](const Reach& g) { return g.active; }))) {
      return "com_height_with_bend_or_reach";
    }
    if (behaviors_.balance.hold_height) {
      // Straight-kneed and upright over the ankles the COM is at the rest height plus what the
      // lower heel raise lifts the ankles by; leaning (about the ankles) to put it over a point
      // s away from their midpoint costs H - sqrt(H^2 - s^2).
      const double raise = std::min(fd.heel_raise, ff.heel_raise);
      const Vec3& a = ws_.rig.ankle_from_ball;
      const double L = a.norm(), phi = std::asin(a.y() / L);
      const double H = rest_com_height_ + L * (std::sin(phi + raise) - std::sin(phi));
      const Vec3 ankles = 0.5 * (foot_goal_pose(behaviors_.feet[0]) * ankle_in_ball_[0] +
                                 foot_goal_pose(behaviors_.feet[1]) * ankle_in_ball_[1]);
      const double s = (floor_projection(r.balance_point) - floor_projection(ankles)).norm();
      const double top = s < H ? std::sqrt(H * H - s * s) : 0.0;
      if (behaviors_.balance.height > top - 0.01) return "com_above_straight_knees";
      if (behaviors_.balance.height < rest_com_height_ - 0.15) return "com_below_squat";
    }
    if (behaviors_.balance.mode == BalanceMode::kFixed &&
        signed_margin(r.support.vertices, floor_projection(r.balance_point)) < 0.01) {
      return "balance_point_outside_support";
    }
    // Last, so that these reasons mean "everything but a reach allows balance".
    for (int i = 0; i < 3; ++i) {
      if (!reach_[i].active) continue;
      const double dist = (reach_[i].target - data_.p_WJ[base_joint_[i]]).norm();
      if (i < 2 && dist > chain_length_[i]) return "reach_beyond_arm";
      if (i < 2 && dist > 0.95 * chain_length_[i]) return "reach_at_full_extension";
      if (i == 2 && (reach_[i].target - site_pose(model_, data_, reach_site_[2]).p).norm() > 0.1) {
        return "head_beyond_neck";
      }
    }
    if (behaviors_.balance.method == BalanceMethod::kFixedPoint &&
        r.balance_iterations >= behaviors_.balance.max_outer_iterations) {
      return "fixed_point_loop_at_round_cap";
    }
    return "";
  }

  // Applies one random operation; returns its description. A FieldError it throws must leave
  // the behaviours and the posture unchanged (checked here).
  std::string apply_random_operation() {
    std::ostringstream op;
    const Behaviors before = behaviors_;
    const Eigen::VectorXd q_before = data_.q;
    try {
      switch (pick(15)) {
        case 0: {
          const SpineBend bend{angle(), angle(), angle()};
          static const char* kNames[] = {"whole_spine", "lower_back", "upper_back", "neck_curl"};
          const char* name = kNames[pick(4)];
          op << "bend_torso(" << bend.forward << ", " << bend.lateral << ", " << bend.axial << ", "
             << name << ")";
          bend_torso(behaviors_, bend, spine_distribution(name));
          break;
        }
        case 1: {
          const double f = angle(), l = angle(), t = angle();
          op << "rotate_pelvis(" << f << ", " << l << ", " << t << ")";
          rotate_pelvis(behaviors_, f, l, t);
          break;
        }
        case 2: {
          // Within the feet mostly; sometimes far outside the support polygon, sometimes up or
          // down (a squat, or a rise the straight knees cannot give).
          Vec3 delta(uniform(-0.08, 0.08), 0.0, uniform(-0.08, 0.08));
          if (chance(0.25)) delta = Vec3(uniform(-2, 2), 0.0, uniform(-2, 2));
          if (chance(0.3)) delta.y() = uniform(-0.25, 0.1);
          if (chance(0.05)) delta.y() = uniform(-5, -1);  // below the floor: rejected
          op << "move_com(" << delta.transpose() << ")";
          move_com(behaviors_, data_.p_W_com, delta);
          break;
        }
        case 3: {
          const Foot f = foot();
          std::string kind;
          Vec3 p = foot_place(f, kind);
          const bool lift = f != behaviors_.dominant && chance(0.05);
          if (lift) p.y() = uniform(0.01, 0.3);
          std::optional<double> heading;
          if (chance(0.4)) {
            heading = behaviors_.feet[static_cast<int>(other_foot(f))].heading +
                      (chance(0.8) ? uniform(-0.5, 0.5) : angle());
          }
          op << "move_foot(" << foot_name(f) << ", " << kind << (lift ? " lifted" : "") << ", "
             << p.transpose() << ", heading " << (heading ? std::to_string(*heading) : "free")
             << ")";
          move_foot(behaviors_, f, p, heading);
          break;
        }
        case 4: {
          const Foot f = foot();
          const double a = chance(0.85) ? uniform(0.0, 1.2) : uniform(-1.0, 3.0);
          op << "raise_heel(" << foot_name(f) << ", " << a << ")";
          raise_heel(behaviors_, f, a);
          break;
        }
        case 5: {
          const Foot f = chance(0.8) ? other_foot(behaviors_.dominant) : behaviors_.dominant;
          op << "set_dominant_foot(" << foot_name(f) << ")";
          set_dominant_foot(model_, data_, ws_.rig, behaviors_, f);
          break;
        }
        case 6: {
          const int which = pick(3);
          bool& hold = which == 0   ? behaviors_.pelvis_hold
                       : which == 1 ? behaviors_.torso_hold
                                    : behaviors_.head_hold;
          hold = !hold;
          // A hold turned on holds what is there now.
          const int site = which == 0 ? ws_.rig.pelvis : which == 1 ? ws_.rig.chest : ws_.rig.head;
          Mat3& R = which == 0   ? behaviors_.pelvis_orientation
                    : which == 1 ? behaviors_.torso_orientation
                                 : behaviors_.head_orientation;
          if (hold) R = site_pose(model_, data_, site).R;
          op << "toggle "
             << (which == 0   ? "pelvis"
                 : which == 1 ? "torso"
                              : "head")
             << " hold " << (hold ? "on" : "off");
          break;
        }
        case 7:
        case 8:
        case 9: {
          const int i = pick(3);
          if (reach_[i].active && chance(0.6)) {
            reach_[i].active = false;
            op << "remove reach " << i;
          } else {
            reach_[i].target = reach_target(i, reach_[i].kind);
            reach_[i].active = true;
            op << "reach " << i << " " << reach_[i].kind << " " << reach_[i].target.transpose();
          }
          break;
        }
        case 10: {
          // Contradictory goals: both hands pulled apart, each past its reach.
          const double d = uniform(1.0, 3.0);
          const Vec3 lateral =
              rot_y(0.5 * (behaviors_.feet[0].heading + behaviors_.feet[1].heading)) *
              Vec3::UnitX();
          for (int i = 0; i < 2; ++i) {
            reach_[i].active = true;
            reach_[i].kind = "apart";
            reach_[i].target =
                data_.p_WJ[base_joint_[i]] + (i == 0 ? d : -d) * chain_length_[i] * lateral;
          }
          op << "pull the hands apart by " << d << " arm lengths";
          break;
        }
        case 11: {
          const int mode = pick(6);
          if (mode < 2) {
            behaviors_.balance.mode = BalanceMode::kFloat;
            behaviors_.balance.weight = uniform(0.0, 1.0);
            op << "balance float " << behaviors_.balance.weight;
          } else if (mode == 2) {
            behaviors_.balance.mode = BalanceMode::kOff;
            op << "balance off";
          } else {
            behaviors_.balance.mode = BalanceMode::kFixed;
            behaviors_.balance.hold_height = false;
            const FloorPoint mid = 0.5 * (last_left_centre_ + last_right_centre_);
            behaviors_.balance.point = Vec3(mid.x(), 0.0, mid.y());
            op << "balance fixed between the feet";
          }
          break;
        }
        case 12: {
          const double rise = chance(0.8) ? uniform(0.005, 0.06) : uniform(-0.1, 1.0);
          op << "rise_onto_toes(" << rise << ")";
          rise_onto_toes(behaviors_, ws_.rig, data_.p_W_com, rise);
          break;
        }
        default: {
          op << "reset";
          const BalanceMethod method = behaviors_.balance.method;
          reset_posture(model_, data_, ws_.rig, behaviors_);
          behaviors_.balance.method = method;
          for (Reach& r : reach_) r.active = false;
          break;
        }
      }
    } catch (const FieldError& e) {
      op << " -> rejected: " << e.what();
      ++summary_.rejected;
      EXPECT_TRUE(same_behaviors(before, behaviors_)) << "a rejected manipulation changed the "
                                                         "behaviours";
      EXPECT_EQ(q_before, data_.q);
    }
    return op.str();
  }

  // Solves and checks everything that must hold after the step (see the file comment).
  void solve_and_check() {
    free_foot_flat_ = false;
    goals_.clear();
    for (int i = 0; i < 3; ++i) {
      if (!reach_[i].active) continue;
      Constraint c;
      c.site = reach_site_[i];
      c.target_position = reach_[i].target;
      c.name = "reach";
      goals_.push_back(c);
    }
    try {
      solve_posture(model_, data_, behaviors_, goals_, options_, ws_);
    } catch (const FieldError& e) {
      ADD_FAILURE() << "solve_posture rejected the behaviours the manipulations made: " << e.what();
      return;
    }
    const PostureReport& r = ws_.report;
    const bool dominant_on_floor =
        std::abs(behaviors_.feet[static_cast<int>(behaviors_.dominant)].ball.y()) <= kOnFloor;
    const testing::InvariantViolations v = testing::expect_posture_invariants(
        model_, data_, r, ws_.constraints.size(), 1e-12, dominant_on_floor);
    summary_.solve(r, v);
    // The caps.
    EXPECT_LE(r.solve.iterations, options_.max_iterations);
    EXPECT_GE(r.balance_iterations, 1);
    EXPECT_LE(r.balance_iterations, GetParam() == BalanceMethod::kFixedPoint
                                        ? behaviors_.balance.max_outer_iterations
                                        : 1);
    EXPECT_LE(r.solve.seconds, options_.max_seconds + kOvershootAllowance);
    if (r.solve.status == SolveStatus::kTimeLimit) {
      EXPECT_GE(r.solve.seconds, options_.max_seconds);
    }
    // The dominant foot: exactly at its goal, and where it was unless its goal was moved.
    const Foot dom = behaviors_.dominant, free = other_foot(dom);
    const Pose X_dom = site_pose(model_, data_, ws_.rig.ball[static_cast<int>(dom)]);
    const Pose goal = foot_goal_pose(behaviors_.feet[static_cast<int>(dom)]);
    const double root_error = std::max((X_dom.p - goal.p).norm(), (X_dom.R - goal.R).norm());
    summary_.max_root_error = std::max(summary_.max_root_error, root_error);
    EXPECT_LE(root_error, kRootTolerance) << "dominant foot off its goal";
    last_left_centre_ = r.support.left_centre;
    last_right_centre_ = r.support.right_centre;
    // Measured only: how flat the free foot is whenever its goal is within the legs' reach,
    // whatever the other goals, short of a reach 1e3 m or more away.
    {
      const FootGoal& fg = behaviors_.feet[static_cast<int>(free)];
      const Pose X_free = site_pose(model_, data_, ws_.rig.ball[static_cast<int>(free)]);
      const bool absurd_reach = std::any_of(reach_.begin(), reach_.end(), [](const Reach& g) {
        return g.active && g.kind == "absurd";
      });
      if (feet_unachievable().empty() && fg.heading_free && !absurd_reach) {
        const Vec3 fwd = X_free.R.col(2);
        const Vec3 normal =
            rot_y(std::atan2(fwd.x(), fwd.z())) * rot_x(fg.heel_raise) * Vec3::UnitY();
        summary_.max_flat_error_any =
            std::max(summary_.max_flat_error_any, angle_between(X_free.R.col(1), normal));
      }
    }
    // Balance: whenever the goals allow it.
    const std::string why = unachievable(r);
    if (behaviors_.balance.mode == BalanceMode::kOff) {
      ++summary_.unachievable["balance_off"];
      return;
    }
    if (!why.empty()) {
      ++summary_.unachievable[why];
      if (why == "reach_beyond_arm" || why == "reach_at_full_extension" ||
          why == "head_beyond_neck") {
        const bool absurd = std::any_of(reach_.begin(), reach_.end(), [](const Reach& g) {
          return g.active && g.kind == "absurd";
        });
        double& max =
            absurd ? summary_.max_com_error_absurd_reach : summary_.max_com_error_far_reach;
        max = std::max(max, r.balance_error);
      }
      if (why == "fixed_point_loop_at_round_cap") {
        summary_.max_com_error_round_cap =
            std::max(summary_.max_com_error_round_cap, r.balance_error);
        if (r.balance_error > kBalanceTolerance) ++summary_.round_cap_com_off;
      }
      return;
    }
    ++summary_.achievable;
    summary_.max_com_error = std::max(summary_.max_com_error, r.balance_error);
    EXPECT_LE(r.balance_error, kBalanceTolerance) << "COM off the balance point";
    // The free foot: at its goal and flat (or at its heel raise, about its heading).
    const FootGoal& fg = behaviors_.feet[static_cast<int>(free)];
    const Pose X_free = site_pose(model_, data_, ws_.rig.ball[static_cast<int>(free)]);
    const double foot_error = (X_free.p - fg.ball).norm();
    const Vec3 forward = X_free.R.col(2);
    const double heading = fg.heading_free ? std::atan2(forward.x(), forward.z()) : fg.heading;
    const double tilt =
        fg.heading_free
            ? angle_between(X_free.R.col(1), rot_y(heading) * rot_x(fg.heel_raise) * Vec3::UnitY())
            : Eigen::AngleAxisd(X_free.R.transpose() * foot_goal_pose(fg).R).angle();
    summary_.max_foot_error = std::max(summary_.max_foot_error, foot_error);
    summary_.max_flat_error = std::max(summary_.max_flat_error, tilt);
    EXPECT_LE(foot_error, kFootTolerance) << "free foot off its goal";
    EXPECT_LE(tilt, kFlatTolerance) << "free foot not flat";
    free_foot_flat_ = tilt <= kFlatTolerance;
  }

  // One bad input to a manipulation or to the solve, with the field its documentation names.
  struct BadInput {
    const char* what;   // description
    const char* field;  // the FieldError's field (a prefix of it for the solve's constraints)
    std::function<void()> apply;
  };

  std::vector<BadInput> bad_inputs() {
    Behaviors& b = behaviors_;
    const Vec3 com = data_.p_W_com;
    const BehaviorRig& rig = ws_.rig;
    auto distribution = [] { return spine_distribution("whole_spine"); };
    std::vector<BadInput> v = {
        {"bend NaN forward", "forward",
         [&b, distribution] {
           bend_torso(b, SpineBend{kNan, 0, 0}, distribution());
         }},
        {"bend inf lateral", "lateral",
         [&b, distribution] {
           bend_torso(b, SpineBend{0, kInf, 0}, distribution());
         }},
        {"bend -inf axial", "axial",
         [&b, distribution] {
           bend_torso(b, SpineBend{0, 0, -kInf}, distribution());
         }},
        {"bend unknown distribution", "distribution",
         [&b] {
           bend_torso(b, SpineBend{0.3, 0, 0}, spine_distribution("sideways"));
         }},
        {"pelvis NaN forward", "forward", [&b] { rotate_pelvis(b, kNan, 0, 0); }},
        {"pelvis inf lateral", "lateral", [&b] { rotate_pelvis(b, 0, kInf, 0); }},
        {"pelvis NaN twist", "twist", [&b] { rotate_pelvis(b, 0, 0, kNan); }},
        {"COM from NaN", "com", [&b] { move_com(b, Vec3(kNan, 1, 0), Vec3(0.1, 0, 0)); }},
        {"COM by inf", "delta", [&b, com] { move_com(b, com, Vec3(kInf, 0, 0)); }},
        {"COM below the floor", "delta",
         [&b, com] {
           // Down by more than the height held (or the COM's, if none): below the floor.
           const double from = b.balance.hold_height ? b.balance.height : com.y();
           move_com(b, com, Vec3(0.05, -from - 1.0, 0.05));
         }},
        {"rise NaN", "rise", [&b, &rig, com] { rise_onto_toes(b, rig, com, kNan); }},
        {"rise negative", "rise", [&b, &rig, com] { rise_onto_toes(b, rig, com, -0.02); }},
        {"rise zero", "rise", [&b, &rig, com] { rise_onto_toes(b, rig, com, 0.0); }},
        // How far the feet allow a rise is only known with the COM above the floor.
        {"rise 10 m", com.y() > 0.1 ? "rise" : "com",
         [&b, &rig, com] { rise_onto_toes(b, rig, com, 10.0); }},
        {"rise from inf", "com", [&b, &rig] { rise_onto_toes(b, rig, Vec3(0, kInf, 0), 0.02); }},
        {"rise from the floor", "com",
         [&b, &rig] { rise_onto_toes(b, rig, Vec3(0, 0.05, 0.1), 0.02); }},
        {"foot to NaN", "position",
         [&b] { move_foot(b, Foot::kRight, Vec3(0, kNan, 0), std::nullopt); }},
        {"foot to inf", "position", [&b] { move_foot(b, Foot::kLeft, Vec3(kInf, 0, 0), 0.2); }},
        {"foot heading inf", "heading",
         [&b] { move_foot(b, Foot::kLeft, Vec3(0.1, 0, 0.1), kInf); }},
        {"heel NaN", "angle", [&b] { raise_heel(b, Foot::kLeft, kNan); }},
        {"heel negative", "angle", [&b] { raise_heel(b, Foot::kRight, -0.1); }},
        {"heel 1.3 rad", "angle", [&b] { raise_heel(b, Foot::kRight, 1.3); }},
        {"heel inf", "angle", [&b] { raise_heel(b, Foot::kLeft, kInf); }},
        {"solve a NaN goal", "constraints[0]",
         [this] {
           Constraint c;
           c.site = reach_site_[1];
           c.target_position = Vec3(0, kNan, 0);
           solve_posture(model_, data_, behaviors_, std::span(&c, 1), options_, ws_);
         }},
        {"solve with -1 iterations", "max_iterations",
         [this] {
           SolverOptions o = options_;
           o.max_iterations = -1;
           solve_posture(model_, data_, behaviors_, {}, o, ws_);
         }},
        {"solve a heel raised 2 rad", "feet.left.heel_raise",
         [this] {
           Behaviors bad = behaviors_;
           bad.feet[0].heel_raise = 2.0;
           solve_posture(model_, data_, bad, {}, options_, ws_);
         }},
    };
    return v;
  }

  // Applies `bad` and checks that it throws FieldError naming its field and changes nothing:
  // neither the behaviours nor the posture (DOFs, root, every segment).
  void expect_rejected_without_change(const BadInput& bad) {
    SCOPED_TRACE(bad.what);
    const Behaviors before = behaviors_;
    const Eigen::VectorXd q = data_.q;
    const int root = data_.root_site;
    const Pose X_root = data_.X_W_root;
    const std::vector<Pose> X_WS = data_.X_WS;
    try {
      bad.apply();
      ADD_FAILURE() << "accepted";
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field().rfind(bad.field, 0), 0u) << e.what();
    }
    ++summary_.rejected;
    EXPECT_TRUE(same_behaviors(before, behaviors_)) << "the behaviours changed";
    EXPECT_EQ(q, data_.q);
    EXPECT_EQ(root, data_.root_site);
    EXPECT_EQ(X_root.p, data_.X_W_root.p);
    EXPECT_EQ(X_root.R, data_.X_W_root.R);
    for (std::size_t k = 0; k < X_WS.size(); ++k) {
      EXPECT_EQ(X_WS[k].p, data_.X_WS[k].p) << "segment " << k;
    }
  }

  // The behaviours' goals and the last solve's constraint errors, for a failure message.
  std::string describe_state() const {
    std::ostringstream o;
    const Behaviors& b = behaviors_;
    o << "dominant " << foot_name(b.dominant) << "\n";
    for (int f = 0; f < 2; ++f) {
      const FootGoal& g = b.feet[f];
      o << "  " << foot_name(static_cast<Foot>(f)) << " ball goal " << g.ball.transpose()
        << " heading " << g.heading << (g.heading_free ? " (free)" : "") << " heel " << g.heel_raise
        << "; actual " << site_pose(model_, data_, ws_.rig.ball[f]).p.transpose() << "\n";
    }
    o << "  balance mode " << static_cast<int>(b.balance.mode) << " point "
      << b.balance.point.transpose() << " hold_height " << b.balance.hold_height << " height "
      << b.balance.height << " (rest COM height " << rest_com_height_ << ")\n";
    o << "  pelvis hold tilt " << angle_between(b.pelvis_orientation.col(1), Vec3::UnitY())
      << " rad; holds pelvis " << b.pelvis_hold << " torso " << b.torso_hold << " head "
      << b.head_hold << "; bend " << (b.bend_active ? "on " : "off ") << b.bend.forward << " "
      << b.bend.lateral << " " << b.bend.axial << "\n";
    for (int i = 0; i < 3; ++i) {
      if (reach_[i].active)
        o << "  reach " << i << " " << reach_[i].kind << " " << reach_[i].target.transpose()
          << "\n";
    }
    const PostureReport& r = ws_.report;
    o << "  solve " << to_string(r.solve.status) << " after " << r.solve.iterations
      << " iterations, " << r.balance_iterations << " rounds, COM " << r.com.transpose()
      << ", balance error " << r.balance_error << ", margin " << r.support.margin << "\n";
    for (std::size_t c = 0; c < r.solve.constraints.size() && c < ws_.constraints.size(); ++c) {
      o << "    " << ws_.constraints[c].name << ": " << r.solve.constraints[c].position_error
        << " m, " << r.solve.constraints[c].angle_error << " rad\n";
    }
    for (const char* dof :
         {"knee_left.flexion", "knee_right.flexion", "ankle_left.dorsiflexion",
          "ankle_right.dorsiflexion", "toes_left.extension", "toes_right.extension"}) {
      o << "    " << dof << " = " << data_.q[model_.dof_id(dof)] << "\n";
    }
    return o.str();
  }

  void run(std::uint64_t seed, long steps) {
    rng_.seed(seed);
    SCOPED_TRACE("seed " + std::to_string(seed) + " (rerun with this seed to replay)");
    // A CI run stops at the first failing step; a long one (STANCE_ROBUSTNESS_STEPS) goes on and
    // counts them.
    const bool long_run = std::getenv("STANCE_ROBUSTNESS_STEPS") != nullptr;
    for (long step = 0; step < steps; ++step) {
      const int failures_before =
          ::testing::UnitTest::GetInstance()->current_test_info()->result()->total_part_count();
      forward_kinematics(model_, data_);
      const Foot dom_before = behaviors_.dominant;
      const std::array<Pose, 2> balls = {site_pose(model_, data_, ws_.rig.ball[0]),
                                         site_pose(model_, data_, ws_.rig.ball[1])};
      const FootGoal goal_before = behaviors_.feet[static_cast<int>(dom_before)];
      const bool was_flat = free_foot_flat_;
      const std::string op = apply_random_operation();
      SCOPED_TRACE("step " + std::to_string(step) + ": " + op);
      // The dominant foot stays where it was unless its goal was moved (move_foot, raise_heel,
      // reset). A switch roots the figure at the other ball where it is: its position is kept
      // exactly, its orientation only as far as the free foot was flat (a foot goal holds a
      // heading and a heel raise, not a tilt).
      const int dom = static_cast<int>(behaviors_.dominant);
      const FootGoal& goal_now = behaviors_.feet[dom];
      const bool switched = behaviors_.dominant != dom_before;
      const bool moved =
          op == "reset" || (!switched && (goal_now.ball != goal_before.ball ||
                                          goal_now.heel_raise != goal_before.heel_raise ||
                                          goal_now.heading != goal_before.heading));
      solve_and_check();
      if (chance(0.1)) {
        const std::vector<BadInput> bad = bad_inputs();
        expect_rejected_without_change(
            bad[static_cast<std::size_t>(pick(static_cast<int>(bad.size())))]);
      }
      if (!moved) {
        const Pose X = site_pose(model_, data_, ws_.rig.ball[dom]);
        EXPECT_LE((X.p - balls[dom].p).norm(), kRootTolerance) << "dominant foot moved";
        const double turn = Eigen::AngleAxisd(balls[dom].R.transpose() * X.R).angle();
        if (!switched) {
          EXPECT_LE(turn, kRootTolerance) << "dominant foot turned";
        } else if (was_flat) {
          EXPECT_LE(turn, kFlatTolerance) << "the new dominant foot turned";
        }
      }
      ++summary_.steps;
      const int parts =
          ::testing::UnitTest::GetInstance()->current_test_info()->result()->total_part_count();
      if (parts > failures_before) {
        ++summary_.failed_steps;
        ADD_FAILURE() << "step failed; state:\n" << describe_state();
        if (!long_run) break;
      }
    }
  }

  Model model_;
  Data data_;
  PostureWorkspace ws_;
  Behaviors behaviors_;
  SolverOptions options_;
  std::array<int, 3> reach_site_{};       // left palm, right palm, eyes
  std::array<int, 3> base_joint_{};       // left shoulder, right shoulder, C7-T1
  std::array<double, 3> chain_length_{};  // straight length from base joint to site, m
  std::array<Reach, 3> reach_;
  std::vector<Constraint> goals_;
  double rest_com_height_ = 0.0;
  Vec3 rest_offset_ = Vec3::Zero();
  std::array<Vec3, 2> ankle_in_ball_{};  // [Foot] ankle centre in the ball frame, rest, m
  FloorPoint last_left_centre_ = FloorPoint::Zero(), last_right_centre_ = FloorPoint::Zero();
  bool free_foot_flat_ = true;  // the free foot was checked flat after the last solve
  Summary summary_;
};

TEST_P(RobustnessTest, RandomManipulationsAndGoalsKeepEveryInvariant) {
  const bool exact = GetParam() == BalanceMethod::kExact;
  const std::uint64_t seed = exact ? 0x5eed0001 : 0x5eed0002;
  // The paper's loop solves up to 8 times per step: a third of the steps take as long.
  run(seed, steps_to_run(exact ? kCiSteps : kCiSteps / 3));
  summary_.print(std::string("manipulations_") +
                     (GetParam() == BalanceMethod::kExact ? "exact" : "fixed_point"),
                 seed);
  EXPECT_EQ(summary_.nonfinite, 0);
  EXPECT_EQ(summary_.limit_violations, 0);
  // The sequence really exercised the balance check and the rejections.
  EXPECT_GT(summary_.achievable, summary_.steps / 10);
  EXPECT_GT(summary_.rejected, 0);
}

// Found by the random driver: a free foot with its heel raised and its heading free turns only
// about the vertical (R = Ry(h) Rx(raise)), never about its tilted sole normal, which would roll
// it onto its edge; here the pelvis and a hand reach twist the free leg.
TEST_P(RobustnessTest, ARaisedFreeHeelTurnsOnlyAboutTheVertical) {
  for (const double twist : {-0.6, -0.3, 0.3, 0.6}) {
    SCOPED_TRACE("twist " + std::to_string(twist));
    reset_posture(model_, data_, ws_.rig, behaviors_);
    behaviors_.balance.method = GetParam();
    raise_heel(behaviors_, Foot::kRight, 0.8);
    rotate_pelvis(behaviors_, 0.0, 0.0, twist);
    reach_[0] = Reach{true, data_.p_WJ[base_joint_[0]] + Vec3(-0.3 * twist, -0.2, 0.4), "near"};
    solve_and_check();
    const Pose X = site_pose(model_, data_, ws_.rig.ball[1]);
    EXPECT_LE(std::abs(std::asin(X.R.col(0).y())), kFlatTolerance) << "the foot rolled";
    EXPECT_NEAR(std::asin(-X.R.col(2).y()), 0.8, kFlatTolerance) << "the heel is not at 0.8 rad";
    EXPECT_LE((X.p - behaviors_.feet[1].ball).norm(), kFootTolerance);
  }
}

// Every bad input, at rest and then in random postures a random walk reaches, throws the error
// its documentation names and changes nothing.
TEST_P(RobustnessTest, BadInputsThrowTheDocumentedErrorAndChangeNothing) {
  const std::uint64_t seed = GetParam() == BalanceMethod::kExact ? 0xbad0001 : 0xbad0002;
  rng_.seed(seed);
  SCOPED_TRACE("seed " + std::to_string(seed));
  solve_and_check();
  for (int walk = 0; walk < kBadInputWalks; ++walk) {
    SCOPED_TRACE("after " + std::to_string(walk * 10) + " random steps");
    for (const BadInput& bad : bad_inputs()) expect_rejected_without_change(bad);
    for (int step = 0; step < 10; ++step) {
      apply_random_operation();
      solve_and_check();
    }
  }
}

// Random timelines of overlapping actions of every kind (extreme targets and weights, actions
// shorter than a frame, edits, undos), played frame by frame and seeked at random.
class TimelineRobustnessTest : public ::testing::Test, protected RandomDraws {
 protected:
  TimelineRobustnessTest() : model_(testing::human_model()), rest_(model_), ws_(model_) {
    reset_posture(model_, rest_, ws_.rig, base_);
  }

  Quat rotation(double max_angle) {
    return Quat(Eigen::AngleAxisd(uniform(0.0, max_angle), direction()));
  }
  // A point `scale` away from `p`: near (m), far (m) or absurd (1e3 - 1e6 m).
  Vec3 around(const Vec3& p, double near) {
    const int c = pick(10);
    if (c < 7) return p + uniform(0.0, near) * direction();
    if (c < 9) return p + uniform(1.0, 3.0) * direction();
    return p + std::pow(10.0, uniform(3.0, 6.0)) * direction();
  }

  Action random_action(double horizon) {
    Action a;
    const double rest_com_height = rest_.p_W_com.y();
    switch (pick(7)) {
      case 0:
        a.kind = ActionKind::kBendTorso;
        for (int d = 0; d < 3; ++d)
          a.target.bend[d] = chance(0.7) ? uniform(-0.6, 0.6) : uniform(-M_PI, M_PI);
        a.distribution =
            std::array{"whole_spine", "lower_back", "upper_back", "neck_curl"}[pick(4)];
        break;
      case 1:
        a.kind = ActionKind::kRotatePelvis;
        a.target.orientation = rotation(chance(0.7) ? 0.5 : M_PI) * Quat(base_.pelvis_orientation);
        break;
      case 2:
        a.kind = ActionKind::kMoveCom;
        a.target.position = base_.balance.point + Vec3(uniform(-0.1, 0.1), 0, uniform(-0.1, 0.1)) *
                                                      (chance(0.8) ? 1.0 : 20.0);
        if (chance(0.3)) {
          a.target.com_height = true;
          a.target.position->y() = uniform(rest_com_height - 0.3, rest_com_height + 0.1);
        }
        break;
      case 3: {
        a.kind = ActionKind::kMoveFoot;
        a.foot = chance(0.5) ? Foot::kLeft : Foot::kRight;
        Vec3 p = around(base_.feet[static_cast<int>(a.foot)].ball, 0.25);
        p.y() = chance(0.8) ? 0.0 : uniform(0.0, 0.3);
        a.target.position = p;
        if (chance(0.4)) a.target.heading = uniform(-1.0, 1.0);
        break;
      }
      case 4:
        a.kind = ActionKind::kRaiseHeel;
        a.foot = chance(0.5) ? Foot::kLeft : Foot::kRight;
        a.target.angle = uniform(0.0, kMaxHeelRaise);
        break;
      case 5: {
        a.kind = ActionKind::kReach;
        a.site = std::array{"left_palm", "right_palm", "right_fingertip", "eyes_midpoint"}[pick(4)];
        const Vec3 at = site_pose(model_, rest_, model_.site_id(a.site)).p;
        const int c = pick(3);
        if (c != 1) a.target.position = around(at + Vec3(0, 0.2, 0.2), 0.4);
        if (c != 0) a.target.orientation = rotation(M_PI);
        break;
      }
      default: {
        a.kind = ActionKind::kConstraint;
        const int c = pick(4);
        if (c == 0) {
          a.goal.kind = ConstraintKind::kAim;
          a.site = "eyes_midpoint";
          a.goal.site_axis = Vec3::UnitZ();
          a.target.position = around(Vec3(0, 1.6, 1.0), 1.0);
        } else if (c == 1) {
          // A straight elbow or knee (at its limit), or anywhere in range.
          a.goal.kind = ConstraintKind::kDofValue;
          a.goal.dof = std::array{"elbow_right.flexion", "elbow_left.flexion", "knee_left.flexion",
                                  "knee_right.flexion"}[pick(4)];
          const int dof = model_.dof_id(a.goal.dof);
          a.target.value = chance(0.5) ? model_.dof_lower[dof]
                                       : uniform(model_.dof_lower[dof], model_.dof_upper[dof]);
        } else if (c == 2) {
          a.goal.kind = ConstraintKind::kComOverPoint;
          a.target.position = around(base_.balance.point, 0.1);
        } else {
          a.goal.kind = ConstraintKind::kPointOnPlane;
          a.site = "right_palm";
          a.goal.line_axis = Vec3::UnitY();
          a.target.position = Vec3(0, uniform(0.0, 2.5), 0);
        }
        break;
      }
    }
    a.start = uniform(0.0, horizon);
    a.end = a.start + (chance(0.1) ? uniform(1e-4, 0.02) : uniform(0.1, 2.0));
    a.weight.kind = static_cast<WeightKind>(pick(4));
    a.weight.scale = std::array{1.0, 1.0, 1.0, 10.0, 300.0, 1e4, 1e6}[pick(7)];
    a.weight.low = uniform(0.0, 1.0);
    a.weight.ramp = uniform(0.05, 0.5);
    a.profile.kind = chance(0.5) ? ProfileKind::kLinear : ProfileKind::kEaseInOut;
    a.profile.accel = uniform(0.05, 0.5);
    return a;
  }

  // A valid action with one field broken.
  Action broken_action(const Action& good) {
    Action a = good;
    switch (pick(8)) {
      case 0:
        a.start = chance(0.5) ? -1.0 : kNan;
        break;
      case 1:
        a.end = a.start;
        break;
      case 2:
        a.weight.scale = chance(0.5) ? 0.0 : 2e6;
        break;
      case 3:
        a.profile.accel = 0.7;
        break;
      case 4:
        a.kind = ActionKind::kRaiseHeel;
        a.target.angle = chance(0.5) ? 2.0 : kInf;
        break;
      case 5:
        a.kind = ActionKind::kBendTorso;
        a.target.bend = SpineBend{4.0, 0, 0};
        break;
      case 6:
        a.kind = ActionKind::kReach;
        a.site = "nowhere";
        a.target.position = Vec3::Zero();
        break;
      default:
        a.kind = ActionKind::kMoveFoot;
        a.target.position = Vec3(kNan, 0, 0);
        break;
    }
    return a;
  }

  // Checks a played frame; `seen` holds the posture of every frame evaluated before under the
  // same timeline (playback must give it again, bit for bit).
  void check_frame(const Playback& pb, const TimelineFrame& f,
                   std::map<int, Eigen::VectorXd>& seen) {
    SCOPED_TRACE("frame " + std::to_string(f.frame));
    const PostureReport& r = f.report;
    const Foot dom = f.behaviors.dominant;
    const FootGoal& goal = f.behaviors.feet[static_cast<int>(dom)];
    const testing::InvariantViolations v = testing::expect_posture_invariants(
        model_, f.data, r, r.solve.constraints.size(), 1e-12, std::abs(goal.ball.y()) <= kOnFloor);
    summary_.solve(r, v);
    --summary_.solves;  // counted from frames_simulated instead
    EXPECT_GE(f.frame, 0);
    EXPECT_LE(r.solve.iterations, pb.options.solver.max_iterations);
    EXPECT_LE(r.balance_iterations, f.behaviors.balance.method == BalanceMethod::kFixedPoint
                                        ? f.behaviors.balance.max_outer_iterations
                                        : 1);
    EXPECT_LE(r.solve.seconds, pb.options.solver.max_seconds + kOvershootAllowance);
    const Pose X = site_pose(model_, f.data, ws_.rig.ball[static_cast<int>(dom)]);
    const Pose G = foot_goal_pose(goal);
    const double root_error = std::max((X.p - G.p).norm(), (X.R - G.R).norm());
    summary_.max_root_error = std::max(summary_.max_root_error, root_error);
    EXPECT_LE(root_error, kRootTolerance) << "dominant foot off its goal";
    const auto [it, fresh] = seen.emplace(f.frame, f.data.q);
    if (!fresh) {
      ++summary_.replays;
      EXPECT_TRUE(it->second == f.data.q) << "frame not replayed bit for bit";
    }
    ++summary_.steps;
  }

  Model model_;
  Data rest_;
  PostureWorkspace ws_;
  Behaviors base_;
  Summary summary_;
};

TEST_F(TimelineRobustnessTest, RandomOverlappingTimelinesPlayAndSeekWithinTheCaps) {
  const std::uint64_t seed = 0x5eed0003;
  rng_.seed(seed);
  SCOPED_TRACE("seed " + std::to_string(seed) + " (rerun with this seed to replay)");
  const long steps = steps_to_run(kCiSteps);
  int timelines = 0;
  while (summary_.steps < steps && !HasFailure()) {
    SCOPED_TRACE("timeline " + std::to_string(timelines++));
    Timeline tl;
    tl.settings.frame_rate = std::array{30.0, 60.0, 60.0, 120.0}[pick(4)];
    tl.settings.cross_fade = chance(0.8);
    const double horizon = uniform(0.5, 3.0);
    const int n = 1 + pick(10);
    for (int i = 0; i < n; ++i) add_action(tl, model_, random_action(horizon));
    Behaviors base = base_;
    base.balance.method = chance(0.75) ? BalanceMethod::kExact : BalanceMethod::kFixedPoint;
    Playback pb(model_, rest_, base);
    std::map<int, Eigen::VectorXd> seen;
    int frame = 0;
    for (int op = 0; op < 40 && summary_.steps < steps && !HasFailure(); ++op) {
      const int c = pick(10);
      std::string what;
      if (c < 4) {
        // Play on frame by frame.
        const int k = 1 + pick(20);
        what = "play " + std::to_string(k) + " frames from " + std::to_string(frame);
        SCOPED_TRACE(what);
        for (int j = 0; j < k && !HasFailure(); ++j) {
          check_frame(pb, evaluate_frame(pb, tl, frame), seen);
          frame = std::min(frame + 1, hold_frame(pb) + 5);
        }
        continue;
      }
      if (c < 6) {
        // Seek anywhere, past the end included, by frame or by time.
        frame = pick(hold_frame(pb) + 30);
        SCOPED_TRACE("seek to frame " + std::to_string(frame));
        const TimelineFrame& f = chance(0.5)
                                     ? evaluate_frame(pb, tl, frame)
                                     : evaluate(pb, tl, (frame + 0.5) / tl.settings.frame_rate);
        check_frame(pb, f, seen);
        continue;
      }
      if (c < 7) {
        // An edit: the frames it touches are recomputed.
        const int which = pick(3);
        if (which == 0 || tl.actions.empty()) {
          add_action(tl, model_, random_action(horizon));
        } else if (which == 1) {
          Action a = random_action(horizon);
          a.id = tl.actions[static_cast<std::size_t>(pick(static_cast<int>(tl.actions.size())))].id;
          modify_action(tl, model_, a);
        } else {
          remove_action(
              tl,
              tl.actions[static_cast<std::size_t>(pick(static_cast<int>(tl.actions.size())))].id);
        }
        seen.clear();
        continue;
      }
      if (c < 8) {
        // An edit, a frame under it, and its undo: the old frames come back exactly.
        const Timeline saved = tl;
        add_action(tl, model_, random_action(horizon));
        const TimelineFrame& f = evaluate_frame(pb, tl, pick(hold_frame(pb) + 1));
        std::map<int, Eigen::VectorXd> other;
        check_frame(pb, f, other);
        tl = saved;
        continue;
      }
      if (c < 9) {
        extend_checkpoints(pb, tl, 1 + pick(60));
        continue;
      }
      // Bad input: an invalid action or time is refused and changes nothing.
      SCOPED_TRACE("bad input");
      const Timeline saved = tl;
      EXPECT_THROW(add_action(tl, model_, broken_action(random_action(horizon))), FieldError);
      EXPECT_TRUE(tl.actions == saved.actions);
      EXPECT_EQ(tl.next_id, saved.next_id);
      const int before = pb.current.frame;
      EXPECT_THROW(evaluate(pb, tl, chance(0.5) ? -1.0 : kNan), FieldError);
      EXPECT_EQ(pb.current.frame, before);
      ++summary_.rejected;
    }
    summary_.solves += pb.frames_simulated;
  }
  summary_.print("timelines", seed);
  EXPECT_GT(summary_.replays, 0);  // the determinism check really ran
  EXPECT_EQ(summary_.nonfinite, 0);
  EXPECT_EQ(summary_.limit_violations, 0);
}

INSTANTIATE_TEST_SUITE_P(Balance, RobustnessTest,
                         ::testing::Values(BalanceMethod::kExact, BalanceMethod::kFixedPoint),
                         [](const auto& param_info) {
                           return param_info.param == BalanceMethod::kExact ? "exact"
                                                                            : "fixed_point";
                         });

}  // namespace
}  // namespace stance
