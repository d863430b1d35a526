#include "behavior/support_polygon.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"

namespace stance {
namespace {

// A turn through less than this angle (its sine) counts as going straight on, so rounding in
// nearly collinear input does not leave a vertex in the middle of an edge.
constexpr double kStraightTurnSine = 1e-12;

// True when o -> a -> b turns counter-clockwise seen from above by more than kStraightTurnSine.
bool turns_counter_clockwise(const FloorPoint& o, const FloorPoint& a, const FloorPoint& b) {
  const FloorPoint oa = a - o;
  const FloorPoint ob = b - o;
  return floor_cross(oa, ob) > kStraightTurnSine * oa.norm() * ob.norm();
}

// Distance from p to the segment [a, b] (a point when a == b), m.
double segment_distance(const FloorPoint& p, const FloorPoint& a, const FloorPoint& b) {
  const FloorPoint e = b - a;
  const double length2 = e.squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(e) / length2, 0.0, 1.0) : 0.0;
  return (a + t * e - p).norm();
}

std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// Throws FieldError("contacts", ...) unless every site id of one foot is a site of the model.
void check_foot(const Model& model, const std::vector<int>& sites, const char* foot) {
  if (sites.empty()) throw FieldError("contacts", std::string(foot) + " foot has no contact sites");
  for (const int site : sites) {
    if (site < 0 || site >= model.nsites()) {
      throw FieldError("contacts", std::string(foot) + " foot contact site id " +
                                       std::to_string(site) + " is not a site of the model");
    }
  }
}

// Appends the touching contacts of one foot to the report and sets its centre and flag.
void add_foot(const Model& model, const Data& data, const std::vector<int>& sites, double floor_y,
              double touch_tolerance, SupportReport& report, FloorPoint& centre, bool& on_floor) {
  FloorPoint touching_sum = FloorPoint::Zero();
  FloorPoint all_sum = FloorPoint::Zero();
  int touching = 0;
  for (const int site : sites) {
    // Height above the floor decides the touch; the floor projection is what the polygon uses.
    const Vec3 p_W = site_pose(model, data, site).p;
    const FloorPoint point = floor_projection(p_W);
    all_sum += point;
    if (p_W.y() - floor_y <= touch_tolerance) {
      report.contact_sites.push_back(site);
      report.contact_points.push_back(point);
      touching_sum += point;
      ++touching;
    }
  }
  // The centre of the touching part of the sole, or of the whole sole of a foot in the air.
  on_floor = touching > 0;
  centre = on_floor ? FloorPoint(touching_sum / touching)
                    : FloorPoint(all_sum / static_cast<double>(sites.size()));
}

}  // namespace

void convex_hull(std::span<const FloorPoint> points, std::vector<FloorPoint>& hull) {
  const std::size_t n = points.size();
  // hull[0, 2n) receives the chain (Andrew's monotone chain pushes at most 2n - 1 points);
  // hull[2n, 3n) holds the sorted input, so no other buffer is needed.
  hull.resize(3 * n);
  if (n == 0) return;
  const auto sorted_begin = hull.begin() + static_cast<std::ptrdiff_t>(2 * n);
  std::copy(points.begin(), points.end(), sorted_begin);
  // Sort lexicographically by (x, z) and drop exact duplicates.
  std::sort(sorted_begin, hull.end(), [](const FloorPoint& a, const FloorPoint& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const std::size_t m =
      static_cast<std::size_t>(std::unique(sorted_begin, hull.end()) - sorted_begin);
  const FloorPoint* sorted = hull.data() + 2 * n;
  if (m == 1) {
    hull[0] = sorted[0];
    hull.resize(1);
    return;
  }
  // First chain, from the smallest point to the largest, keeping only counter-clockwise turns.
  std::size_t k = 0;
  for (std::size_t i = 0; i < m; ++i) {
    while (k >= 2 && !turns_counter_clockwise(hull[k - 2], hull[k - 1], sorted[i])) --k;
    hull[k++] = sorted[i];
  }
  // Second chain, back from the largest to the smallest, on top of the first.
  const std::size_t first_chain = k + 1;
  for (std::size_t i = m - 1; i > 0; --i) {
    while (k >= first_chain && !turns_counter_clockwise(hull[k - 2], hull[k - 1], sorted[i - 1])) {
      --k;
    }
    hull[k++] = sorted[i - 1];
  }
  // The smallest point closes the loop; drop its second copy.
  hull.resize(k - 1);
}

double signed_margin(std::span<const FloorPoint> hull, const FloorPoint& p) {
  const std::size_t n = hull.size();
  // Degenerate hulls have no inside: minus the distance to the point or segment.
  if (n == 0) return -std::numeric_limits<double>::infinity();
  if (n == 1) return -(p - hull[0]).norm();
  if (n == 2) return -segment_distance(p, hull[0], hull[1]);
  // Signed distance to each edge's line, positive on the inner (counter-clockwise) side; inside
  // a convex polygon the nearest of these lines is the nearest boundary point.
  double inside = std::numeric_limits<double>::infinity();
  bool outside = false;
  for (std::size_t i = 0; i < n; ++i) {
    const FloorPoint& a = hull[i];
    const FloorPoint e = hull[(i + 1) % n] - a;
    const double d = floor_cross(e, p - a) / e.norm();
    outside = outside || d < 0.0;
    inside = std::min(inside, d);
  }
  if (!outside) return inside;
  // Outside: minus the distance to the nearest edge segment.
  double distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    distance = std::min(distance, segment_distance(p, hull[i], hull[(i + 1) % n]));
  }
  return -distance;
}

FootContacts foot_contacts(const Model& model) {
  // One foot's group: every name must be a site.
  auto lookup = [&](const char* group) {
    const std::string field = std::string("groups.") + group;
    const auto it = model.groups.find(group);
    if (it == model.groups.end()) throw FieldError(field, "missing: the foot's contact sites");
    if (it->second.empty()) throw FieldError(field, "empty: a foot needs contact sites");
    std::vector<int> sites;
    sites.reserve(it->second.size());
    for (std::size_t i = 0; i < it->second.size(); ++i) {
      sites.push_back(model.site_id(it->second[i], field + "[" + std::to_string(i) + "]"));
    }
    return sites;
  };
  FootContacts contacts;
  contacts.left = lookup(kLeftFootContactsGroup);
  contacts.right = lookup(kRightFootContactsGroup);
  return contacts;
}

void compute_support(const Model& model, const Data& data, const FootContacts& contacts,
                     SupportReport& report, double floor_y, double touch_tolerance) {
  // Check everything before touching the report.
  if (!std::isfinite(floor_y))
    throw FieldError("floor_y", "must be finite, got " + number(floor_y));
  if (!std::isfinite(touch_tolerance) || touch_tolerance < 0.0) {
    throw FieldError("touch_tolerance", "must be finite and >= 0, got " + number(touch_tolerance));
  }
  check_foot(model, contacts.left, "left");
  check_foot(model, contacts.right, "right");
  // The touching contacts of each foot, left then right.
  report.contact_sites.clear();
  report.contact_points.clear();
  add_foot(model, data, contacts.left, floor_y, touch_tolerance, report, report.left_centre,
           report.left_on_floor);
  add_foot(model, data, contacts.right, floor_y, touch_tolerance, report, report.right_centre,
           report.right_on_floor);
  // Their hull, and where the centre of mass falls in it.
  convex_hull(report.contact_points, report.vertices);
  report.com = floor_projection(data.p_W_com);
  report.margin = signed_margin(report.vertices, report.com);
  report.com_inside = report.margin > 0.0;
}

FloorPoint balance_point_between_feet(const SupportReport& report, double weight) {
  if (!std::isfinite(weight) || weight < 0.0 || weight > 1.0) {
    throw FieldError("weight", "must be in [0, 1], got " + number(weight));
  }
  // Written as a weighted sum so that weight 0 and 1 give the foot centres exactly.
  return (1.0 - weight) * report.left_centre + weight * report.right_centre;
}

}  // namespace stance
