// The support polygon: the hull and margin geometry against their definitions, then the default
// figure standing, with a heel raised, leaning over its toes and with a foot in the air.
#include "behavior/support_polygon.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "common/check.hpp"
#include "figure/figure_json.hpp"
#include "kinematics/center_of_mass.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "solver/solver.hpp"
#include "support/allocation_counter.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The turn a -> b -> c about world +Y, from the 3D cross product of the lifted edges: the
// orientation convention stated independently of floor_cross.
double turn_about_up(const FloorPoint& a, const FloorPoint& b, const FloorPoint& c) {
  const Vec3 e1(b.x() - a.x(), 0.0, b.y() - a.y());
  const Vec3 e2(c.x() - b.x(), 0.0, c.y() - b.y());
  return e1.cross(e2).y();
}

bool contains(const std::vector<FloorPoint>& points, const FloorPoint& p) {
  return std::find(points.begin(), points.end(), p) != points.end();
}

// `hull` is the convex hull of `points` when its vertices are distinct input points, every turn
// is strictly counter-clockwise seen from above, the turns add up to one full revolution and no
// input point is outside. These properties define the hull without collinear vertices uniquely.
void expect_hull_of(const std::vector<FloorPoint>& points, const std::vector<FloorPoint>& hull) {
  const std::size_t n = hull.size();
  ASSERT_GE(n, 3u);
  double scale = 0.0;
  for (const FloorPoint& p : points) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  double winding = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const FloorPoint& a = hull[i];
    const FloorPoint& b = hull[(i + 1) % n];
    const FloorPoint& c = hull[(i + 2) % n];
    EXPECT_TRUE(contains(points, a)) << "vertex " << i << " is not an input point";
    for (std::size_t j = i + 1; j < n; ++j) EXPECT_NE(a, hull[j]) << "repeated vertex " << i;
    const double turn = turn_about_up(a, b, c);
    EXPECT_GT(turn, 0.0) << "vertex " << (i + 1) % n << " is not a strict CCW turn";
    const Vec3 e1(b.x() - a.x(), 0.0, b.y() - a.y());
    const Vec3 e2(c.x() - b.x(), 0.0, c.y() - b.y());
    winding += std::atan2(turn, e1.dot(e2));
  }
  EXPECT_NEAR(winding, 2.0 * std::numbers::pi, 1e-9);
  for (const FloorPoint& p : points) {
    EXPECT_GE(signed_margin(hull, p), -1e-12 * scale) << "outside: " << p.transpose();
  }
}

// ---- convex_hull ----

TEST(ConvexHull, HandlesNoOneAndTwoPoints) {
  std::vector<FloorPoint> hull{FloorPoint(9.0, 9.0)};
  convex_hull({}, hull);
  EXPECT_TRUE(hull.empty());

  const std::vector<FloorPoint> one{FloorPoint(0.3, -0.2)};
  convex_hull(one, hull);
  ASSERT_EQ(hull.size(), 1u);
  EXPECT_EQ(hull[0], one[0]);

  const std::vector<FloorPoint> same{FloorPoint(0.3, -0.2), FloorPoint(0.3, -0.2),
                                     FloorPoint(0.3, -0.2)};
  convex_hull(same, hull);
  ASSERT_EQ(hull.size(), 1u);
  EXPECT_EQ(hull[0], same[0]);

  const std::vector<FloorPoint> two{FloorPoint(1.0, 2.0), FloorPoint(-1.0, 0.5)};
  convex_hull(two, hull);
  ASSERT_EQ(hull.size(), 2u);
  EXPECT_EQ(hull[0], two[1]);  // the smaller (x, z) first
  EXPECT_EQ(hull[1], two[0]);
}

TEST(ConvexHull, CollinearPointsGiveTheSegmentsEnds) {
  std::vector<FloorPoint> line;
  for (int i : {3, 0, 4, 1, 1, 2, 4}) line.emplace_back(0.5 * i, -0.25 * i);
  std::vector<FloorPoint> hull;
  convex_hull(line, hull);
  ASSERT_EQ(hull.size(), 2u);
  EXPECT_EQ(hull[0], FloorPoint(0.0, 0.0));
  EXPECT_EQ(hull[1], FloorPoint(2.0, -1.0));
}

TEST(ConvexHull, SquareDropsInteriorDuplicateAndEdgePoints) {
  const std::vector<FloorPoint> points{
      FloorPoint(0.5, 0.5),  FloorPoint(1.0, 1.0), FloorPoint(0.0, 0.0),   // interior, corners
      FloorPoint(0.5, 0.0),  FloorPoint(1.0, 0.0), FloorPoint(0.0, 1.0),   // edge midpoint
      FloorPoint(1.0, 1.0),  FloorPoint(0.0, 0.5), FloorPoint(0.25, 1.0),  // duplicate, edges
      FloorPoint(1.0, 0.75), FloorPoint(0.2, 0.7), FloorPoint(0.0, 0.0)};
  std::vector<FloorPoint> hull;
  convex_hull(points, hull);
  // Counter-clockwise seen from above turns from +Z towards +X: (0,0) -> (0,1) -> (1,1) -> (1,0).
  const std::vector<FloorPoint> expected{FloorPoint(0.0, 0.0), FloorPoint(0.0, 1.0),
                                         FloorPoint(1.0, 1.0), FloorPoint(1.0, 0.0)};
  EXPECT_EQ(hull, expected);
  expect_hull_of(points, hull);
  EXPECT_GT(floor_cross(hull[1] - hull[0], hull[2] - hull[1]), 0.0);
}

TEST(ConvexHull, RandomCloudsAreEnclosedByAConvexCounterClockwiseHullOfInputPoints) {
  std::mt19937 rng(1991);
  std::uniform_real_distribution<double> uniform(-0.4, 0.4);
  std::normal_distribution<double> normal(0.0, 0.1);
  std::uniform_int_distribution<int> grid(-3, 3);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
  std::vector<FloorPoint> points;
  std::vector<FloorPoint> hull;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3 + trial * 25;
    points.clear();
    for (int i = 0; i < n; ++i) {
      switch (trial % 4) {
        case 0:  // uniform in a square
          points.emplace_back(uniform(rng), uniform(rng));
          break;
        case 1:  // a Gaussian blob
          points.emplace_back(normal(rng), normal(rng));
          break;
        case 2:  // a coarse integer grid: many duplicates and collinear points
          points.emplace_back(0.1 * grid(rng), 0.1 * grid(rng));
          break;
        default: {  // on a circle: every distinct point is a vertex
          const double a = angle(rng);
          points.emplace_back(0.3 * std::cos(a), 0.3 * std::sin(a));
        }
      }
    }
    SCOPED_TRACE("trial " + std::to_string(trial) + ", " + std::to_string(n) + " points");
    convex_hull(points, hull);
    // A coarse grid may, rarely, give fewer than three distinct non-collinear points.
    if (trial % 4 == 2 && hull.size() < 3) continue;
    expect_hull_of(points, hull);
    // The hull starts at the lexicographically smallest point.
    for (const FloorPoint& p : points) {
      EXPECT_TRUE(hull[0].x() < p.x() || (hull[0].x() == p.x() && hull[0].y() <= p.y()));
    }
  }
}

// ---- signed_margin ----

TEST(SignedMargin, UnitSquareAtKnownPoints) {
  const std::vector<FloorPoint> corners{FloorPoint(1.0, 0.0), FloorPoint(0.0, 0.0),
                                        FloorPoint(1.0, 1.0), FloorPoint(0.0, 1.0)};
  std::vector<FloorPoint> square;
  convex_hull(corners, square);
  EXPECT_NEAR(signed_margin(square, FloorPoint(0.5, 0.5)), 0.5, 1e-15);    // centre
  EXPECT_NEAR(signed_margin(square, FloorPoint(0.2, 0.6)), 0.2, 1e-15);    // nearest edge x = 0
  EXPECT_NEAR(signed_margin(square, FloorPoint(0.5, 0.0)), 0.0, 1e-15);    // on an edge
  EXPECT_NEAR(signed_margin(square, FloorPoint(1.0, 1.0)), 0.0, 1e-15);    // on a corner
  EXPECT_NEAR(signed_margin(square, FloorPoint(0.5, 1.3)), -0.3, 1e-15);   // outside an edge
  EXPECT_NEAR(signed_margin(square, FloorPoint(-0.3, 0.5)), -0.3, 1e-15);  // outside an edge
  EXPECT_NEAR(signed_margin(square, FloorPoint(1.3, 1.4)), -0.5, 1e-15);   // near a corner
  EXPECT_NEAR(signed_margin(square, FloorPoint(-0.6, -0.8)), -1.0, 1e-15);
}

TEST(SignedMargin, DegenerateHullsHaveNoInside) {
  const std::vector<FloorPoint> segment{FloorPoint(0.0, 0.0), FloorPoint(2.0, 0.0)};
  EXPECT_NEAR(signed_margin(segment, FloorPoint(1.0, 0.5)), -0.5, 1e-15);
  EXPECT_NEAR(signed_margin(segment, FloorPoint(1.0, -0.5)), -0.5, 1e-15);
  EXPECT_NEAR(signed_margin(segment, FloorPoint(3.0, 0.0)), -1.0, 1e-15);
  EXPECT_NEAR(signed_margin(segment, FloorPoint(-0.3, 0.4)), -0.5, 1e-15);
  EXPECT_EQ(signed_margin(segment, FloorPoint(1.0, 0.0)), 0.0);
  const std::vector<FloorPoint> point{FloorPoint(1.0, 1.0)};
  EXPECT_NEAR(signed_margin(point, FloorPoint(1.3, 1.4)), -0.5, 1e-15);
  EXPECT_EQ(signed_margin({}, FloorPoint(0.0, 0.0)), -std::numeric_limits<double>::infinity());
}

TEST(SignedMargin, IsOneLipschitzAndMatchesTheInsideTest) {
  // Across random points near a random hull: |m(p) - m(q)| <= |p - q|, and the sign agrees with
  // the hull of the vertices plus p (p is inside exactly when adding it leaves the hull as is).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<FloorPoint> cloud(12);
  for (FloorPoint& p : cloud) p = FloorPoint(u(rng), 0.5 * u(rng));
  std::vector<FloorPoint> hull;
  convex_hull(cloud, hull);
  std::vector<FloorPoint> with_p;
  std::vector<FloorPoint> hull_with_p;
  for (int i = 0; i < 500; ++i) {
    const FloorPoint p(1.5 * u(rng), 1.5 * u(rng));
    const FloorPoint q = p + 0.01 * FloorPoint(u(rng), u(rng));
    EXPECT_LE(std::abs(signed_margin(hull, p) - signed_margin(hull, q)), (p - q).norm() + 1e-15);
    with_p = hull;
    with_p.push_back(p);
    convex_hull(with_p, hull_with_p);
    const bool inside = signed_margin(hull, p) > 0.0;
    EXPECT_EQ(inside, hull_with_p == hull) << p.transpose();
  }
}

// ---- foot_contacts ----

TEST(FootContacts, ReadsTheSoleSitesOfBothFeet) {
  const Model model = testing::human_model();
  const FootContacts contacts = foot_contacts(model);
  ASSERT_EQ(contacts.left.size(), model.groups.at("left_foot_contacts").size());
  ASSERT_EQ(contacts.right.size(), model.groups.at("right_foot_contacts").size());
  for (std::size_t i = 0; i < contacts.left.size(); ++i) {
    EXPECT_EQ(model.site_names[contacts.left[i]], model.groups.at("left_foot_contacts")[i]);
    EXPECT_EQ(model.site_names[contacts.right[i]], model.groups.at("right_foot_contacts")[i]);
  }
}

TEST(FootContacts, ThrowsForAMissingGroupOrANameThatIsNotASite) {
  const Model random = build_model(testing::make_random_figure(3));
  try {
    foot_contacts(random);
    FAIL() << "expected FieldError";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "groups.left_foot_contacts");
  }
  FigureSpec spec = load_figure_file(std::string(STANCE_SOURCE_DIR) + "/server/figures/human.json");
  std::vector<std::string>& right = spec.groups.at("right_foot_contacts");
  right.push_back("foot_right");  // a segment, not a site
  const Model model = build_model(spec);
  try {
    foot_contacts(model);
    FAIL() << "expected FieldError";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "groups.right_foot_contacts[" + std::to_string(right.size() - 1) + "]");
  }
  spec.groups.at("right_foot_contacts").clear();
  EXPECT_THROW(foot_contacts(build_model(spec)), FieldError);
}

// ---- compute_support on the default figure ----

class HumanSupport : public ::testing::Test {
 protected:
  // Heights above the floor of the named sites, m.
  double height(const std::string& site) const {
    return site_pose(model_, data_, model_.site_id(site)).p.y();
  }
  FloorPoint floor_point(const std::string& site) const {
    return floor_projection(site_pose(model_, data_, model_.site_id(site)).p);
  }
  bool is_contact(const std::string& site) const {
    const std::vector<int>& sites = report_.contact_sites;
    return std::find(sites.begin(), sites.end(), model_.site_id(site)) != sites.end();
  }

  Model model_ = testing::human_model();
  Data data_{model_};
  FootContacts contacts_ = foot_contacts(model_);
  SupportReport report_;
};

TEST_F(HumanSupport, AtRestBothFeetSupportAndTheCentreOfMassIsInside) {
  compute_support(model_, data_, contacts_, report_);
  const std::size_t ncontacts = contacts_.left.size() + contacts_.right.size();
  ASSERT_EQ(report_.contact_sites.size(), ncontacts);
  ASSERT_EQ(report_.contact_points.size(), ncontacts);
  EXPECT_TRUE(report_.left_on_floor);
  EXPECT_TRUE(report_.right_on_floor);
  // Every contact is on the floor; the report lists left then right, in group order.
  for (std::size_t i = 0; i < contacts_.left.size(); ++i) {
    EXPECT_EQ(report_.contact_sites[i], contacts_.left[i]);
    EXPECT_NEAR(site_pose(model_, data_, contacts_.left[i]).p.y(), 0.0, 1e-9);
  }
  // The polygon spans both feet: its x and z extents are those of the contact sites.
  double site_min_x = 1e9, site_max_x = -1e9, site_min_z = 1e9, site_max_z = -1e9;
  for (const FloorPoint& p : report_.contact_points) {
    site_min_x = std::min(site_min_x, p.x());
    site_max_x = std::max(site_max_x, p.x());
    site_min_z = std::min(site_min_z, p.y());
    site_max_z = std::max(site_max_z, p.y());
  }
  double min_x = 1e9, max_x = -1e9, min_z = 1e9, max_z = -1e9;
  for (const FloorPoint& v : report_.vertices) {
    min_x = std::min(min_x, v.x());
    max_x = std::max(max_x, v.x());
    min_z = std::min(min_z, v.y());
    max_z = std::max(max_z, v.y());
  }
  EXPECT_EQ(min_x, site_min_x);
  EXPECT_EQ(max_x, site_max_x);
  EXPECT_EQ(min_z, site_min_z);
  EXPECT_EQ(max_z, site_max_z);
  EXPECT_NEAR(max_x, floor_point("left_ball_lateral").x(), 1e-12);   // the outer ball corners
  EXPECT_NEAR(min_x, floor_point("right_ball_lateral").x(), 1e-12);  // are the widest points
  EXPECT_NEAR(min_z, floor_point("left_heel_medial").y(), 1e-12);    // heels at the back
  EXPECT_GT(max_x, 0.12);
  EXPECT_LT(min_x, -0.12);
  EXPECT_GT(max_z - min_z, 0.2);  // heel to toe
  expect_hull_of(report_.contact_points, report_.vertices);
  // The outer heel corners are corners of the polygon; the inner ones lie on its back edge
  // (the heels are level), so they are not vertices.
  for (const char* heel : {"left_heel_lateral", "right_heel_lateral"}) {
    EXPECT_TRUE(contains(report_.vertices, floor_point(heel))) << heel;
  }
  for (const char* heel : {"left_heel_medial", "right_heel_medial"}) {
    EXPECT_FALSE(contains(report_.vertices, floor_point(heel))) << heel;
    EXPECT_NEAR(signed_margin(report_.vertices, floor_point(heel)), 0.0, 1e-12) << heel;
  }
  // The centre of mass is over the middle of the stance, a few centimetres inside.
  EXPECT_EQ(report_.com, floor_projection(data_.p_W_com));
  EXPECT_TRUE(report_.com_inside);
  EXPECT_GT(report_.margin, 0.02);
  EXPECT_LT(report_.margin, 0.15);
  EXPECT_EQ(report_.margin, signed_margin(report_.vertices, report_.com));
  // The feet are mirror images: centres mirrored in x, level in z.
  EXPECT_NEAR(report_.left_centre.x(), -report_.right_centre.x(), 1e-12);
  EXPECT_NEAR(report_.left_centre.y(), report_.right_centre.y(), 1e-12);
  EXPECT_GT(report_.left_centre.x(), 0.05);  // the left foot is on the +X side
}

TEST_F(HumanSupport, ARaisedHeelDropsItsPointsFromThePolygon) {
  // Rooted at left_ball (the default), the right foot pivots 20 degrees heel-up about its ball,
  // the lateral (X) axis through right_ball: a pose goal on right_ball (same position, sole
  // rotated by +20 deg about +X, which lifts what is behind the ball) solved with only the right
  // leg's hip, knee and ankle free. The toes extend by the same 20 degrees so they stay flat.
  // The solve flexes the hip and knee (about 20 and 35 degrees) and plantarflexes the ankle a
  // little. Then the heel corners rise about 6 cm, the ball corners stay within the 5 mm
  // tolerance (+-4 mm: they are 12 mm ahead of and behind the ball) and the toe points touch.
  compute_support(model_, data_, contacts_, report_);
  const double flat_margin = report_.margin;
  const int right_ball = model_.site_id("right_ball");
  const Pose X_ball = site_pose(model_, data_, right_ball);
  Constraint pivot;
  pivot.kind = ConstraintKind::kPose;
  pivot.site = right_ball;
  pivot.target_position = X_ball.p;
  pivot.target_rotation =
      Eigen::AngleAxisd(20.0 * kDeg, Vec3::UnitX()).toRotationMatrix() * X_ball.R;
  pivot.name = "right_heel_up";
  SolverOptions options;
  options.max_seconds = 2.0;
  options.frozen.assign(model_.ndofs(), 1);
  for (const char* joint : {"hip_right", "knee_right", "ankle_right"}) {
    const int j = model_.joint_id(joint);
    for (int k = 0; k < model_.dof_count[j]; ++k) options.frozen[model_.dof_begin[j] + k] = 0;
  }
  data_.q[model_.dof_id("toes_right.extension")] = 20.0 * kDeg;
  const SolveResult result = solve(model_, data_, std::span<const Constraint>(&pivot, 1), options);
  ASSERT_EQ(result.status, SolveStatus::kConverged);
  EXPECT_GT(data_.q[model_.dof_id("knee_right.flexion")], 10.0 * kDeg);

  EXPECT_GT(height("right_heel_medial"), 0.05);
  EXPECT_GT(height("right_heel_lateral"), 0.05);
  for (const char* site : {"right_ball_medial", "right_ball_lateral", "right_toe_tip",
                           "right_toe_hallux", "right_toe_lateral"}) {
    EXPECT_LT(std::abs(height(site)), 0.005) << site;
  }

  compute_support(model_, data_, contacts_, report_);
  EXPECT_EQ(report_.contact_sites.size(), contacts_.left.size() + contacts_.right.size() - 2);
  EXPECT_FALSE(is_contact("right_heel_medial"));
  EXPECT_FALSE(is_contact("right_heel_lateral"));
  for (const char* site : {"right_ball_medial", "right_ball_lateral", "right_toe_tip",
                           "left_heel_medial", "left_heel_lateral"}) {
    EXPECT_TRUE(is_contact(site)) << site;
  }
  EXPECT_TRUE(report_.right_on_floor);
  expect_hull_of(report_.contact_points, report_.vertices);
  // The polygon lost the right heel's corner: the raised heel now projects outside it.
  for (const char* heel : {"right_heel_medial", "right_heel_lateral"}) {
    EXPECT_FALSE(contains(report_.vertices, floor_point(heel))) << heel;
    EXPECT_LT(signed_margin(report_.vertices, floor_point(heel)), -0.01) << heel;
  }
  // The back edge now runs from the left heel's inner corner to the right ball, so that corner
  // becomes a vertex, and the centre of mass (still over the ankles) is much nearer the edge.
  EXPECT_TRUE(contains(report_.vertices, floor_point("left_heel_medial")));
  EXPECT_TRUE(report_.com_inside);
  EXPECT_LT(report_.margin, 0.5 * flat_margin);
  // The right foot's centre moves forward onto its ball and toes.
  EXPECT_GT(report_.right_centre.y(), report_.left_centre.y() + 0.05);
}

TEST_F(HumanSupport, LeaningOverTheToesPutsTheCentreOfMassOutside) {
  // The whole figure tips 25 degrees forward about the left ball's lateral axis (on which the
  // right ball also lies), onto the balls of both feet, with the toes extended to stay flat:
  // a rigid lean far past the toes.
  data_.q[model_.dof_id("toes_left.extension")] = 25.0 * kDeg;
  data_.q[model_.dof_id("toes_right.extension")] = 25.0 * kDeg;
  const int left_ball = model_.site_id("left_ball");
  Pose X_W_ball = site_pose(model_, data_, left_ball);
  X_W_ball.R = Eigen::AngleAxisd(25.0 * kDeg, Vec3::UnitX()).toRotationMatrix() * X_W_ball.R;
  set_root(model_, data_, left_ball, X_W_ball);

  compute_support(model_, data_, contacts_, report_);
  EXPECT_TRUE(report_.left_on_floor);
  EXPECT_TRUE(report_.right_on_floor);
  for (const char* site :
       {"left_heel_medial", "left_heel_lateral", "right_heel_medial", "right_heel_lateral"}) {
    EXPECT_FALSE(is_contact(site)) << site;
  }
  EXPECT_TRUE(is_contact("left_toe_tip"));
  EXPECT_TRUE(is_contact("right_ball_medial"));
  EXPECT_FALSE(report_.com_inside);
  EXPECT_LT(report_.margin, -0.2);
  // Minus the distance to the polygon, which is in front of it: at least the gap in z.
  double front = -1e9;
  for (const FloorPoint& v : report_.vertices) front = std::max(front, v.y());
  EXPECT_GT(report_.com.y(), front);
  EXPECT_LE(report_.margin, -(report_.com.y() - front) + 1e-12);
}

TEST_F(HumanSupport, AFootInTheAirIsNotPartOfTheSupport) {
  // Rooted at the left ball, a 30 degree right hip flexion swings the right foot off the floor.
  data_.q[model_.dof_id("hip_right.flexion")] = 30.0 * kDeg;
  forward_kinematics(model_, data_);
  center_of_mass(model_, data_);
  compute_support(model_, data_, contacts_, report_);
  EXPECT_TRUE(report_.left_on_floor);
  EXPECT_FALSE(report_.right_on_floor);
  EXPECT_EQ(report_.contact_sites, contacts_.left);
  // The raised foot's centre is the centroid of all its contacts.
  FloorPoint sum = FloorPoint::Zero();
  for (int site : contacts_.right) sum += floor_projection(site_pose(model_, data_, site).p);
  EXPECT_LT((report_.right_centre - sum / contacts_.right.size()).norm(), 1e-12);
  for (const FloorPoint& v : report_.vertices) EXPECT_GT(v.x(), 0.0);  // left foot only
}

TEST_F(HumanSupport, TheFloorHeightDecidesWhatTouches) {
  // A floor 10 cm below the feet: nothing touches, no support at all.
  compute_support(model_, data_, contacts_, report_, -0.1);
  EXPECT_TRUE(report_.contact_sites.empty());
  EXPECT_TRUE(report_.vertices.empty());
  EXPECT_FALSE(report_.left_on_floor);
  EXPECT_FALSE(report_.right_on_floor);
  EXPECT_FALSE(report_.com_inside);
  EXPECT_EQ(report_.margin, -std::numeric_limits<double>::infinity());
  // A floor above the soles: pushed into it, every contact touches.
  compute_support(model_, data_, contacts_, report_, 0.01);
  EXPECT_EQ(report_.contact_sites.size(), contacts_.left.size() + contacts_.right.size());
  // A tolerance of a nanometre still counts the soles lying on the floor (up to rounding).
  compute_support(model_, data_, contacts_, report_, 0.0, 1e-9);
  EXPECT_TRUE(report_.left_on_floor && report_.right_on_floor);
}

TEST_F(HumanSupport, BadArgumentsThrowAndLeaveTheReportAlone) {
  compute_support(model_, data_, contacts_, report_);
  const std::vector<int> before = report_.contact_sites;
  auto expect_field = [&](const std::string& field, auto&& call) {
    try {
      call();
      ADD_FAILURE() << "expected FieldError for " << field;
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), field);
    }
    EXPECT_EQ(report_.contact_sites, before);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_field("touch_tolerance",
               [&] { compute_support(model_, data_, contacts_, report_, 0.0, -0.001); });
  expect_field("touch_tolerance",
               [&] { compute_support(model_, data_, contacts_, report_, 0.0, nan); });
  expect_field("floor_y", [&] { compute_support(model_, data_, contacts_, report_, inf); });
  FootContacts bad = contacts_;
  bad.right.clear();
  expect_field("contacts", [&] { compute_support(model_, data_, bad, report_); });
  bad = contacts_;
  bad.left.push_back(model_.nsites());
  expect_field("contacts", [&] { compute_support(model_, data_, bad, report_); });
}

// ---- balance_point_between_feet ----

TEST(BalancePointBetweenFeet, InterpolatesFromTheLeftCentreToTheRight) {
  SupportReport report;
  report.left_centre = FloorPoint(0.09, 0.05);
  report.right_centre = FloorPoint(-0.11, 0.15);
  EXPECT_EQ(balance_point_between_feet(report, 0.0), report.left_centre);
  EXPECT_EQ(balance_point_between_feet(report, 1.0), report.right_centre);
  EXPECT_LT((balance_point_between_feet(report, 0.5) - FloorPoint(-0.01, 0.10)).norm(), 1e-15);
  EXPECT_LT((balance_point_between_feet(report, 0.25) - FloorPoint(0.04, 0.075)).norm(), 1e-15);
  for (double bad : {-0.01, 1.01, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    try {
      balance_point_between_feet(report, bad);
      ADD_FAILURE() << "expected FieldError for weight " << bad;
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), "weight");
    }
  }
}

TEST_F(HumanSupport, BalancePointAtRestIsBetweenTheFeetAndInside) {
  compute_support(model_, data_, contacts_, report_);
  const FloorPoint middle = balance_point_between_feet(report_, 0.5);
  EXPECT_NEAR(middle.x(), 0.0, 1e-12);
  EXPECT_GT(signed_margin(report_.vertices, middle), 0.0);
  // All the weight on one foot: over that foot, inside its own sole.
  std::vector<FloorPoint> left_sole;
  for (int site : contacts_.left) left_sole.push_back(floor_point(model_.site_names[site]));
  std::vector<FloorPoint> left_hull;
  convex_hull(left_sole, left_hull);
  EXPECT_GT(signed_margin(left_hull, balance_point_between_feet(report_, 0.0)), 0.01);
}

// ---- allocation ----

TEST_F(HumanSupport, ComputeSupportAllocatesNothingOnceTheReportHasGrown) {
  compute_support(model_, data_, contacts_, report_);  // grows the report's vectors
  const long before = testing::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 10; ++i) {
    compute_support(model_, data_, contacts_, report_, 0.001 * i);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(testing::allocation_count() - before, 0);
  EXPECT_TRUE(report_.com_inside);
}

}  // namespace
}  // namespace stance
