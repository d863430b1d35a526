#pragma once
/// The support polygon of Phillips & Badler (1991, §4 "The Center of Mass and Balance"): the
/// convex hull of the foot contacts on the floor, and where the centre of mass projects in it.
/// Plain data and free functions over (const Model&, const Data&); the Model is never changed, the
/// report is written in place and, once its vectors have grown, nothing allocates.
///
/// Floor convention (written once, used everywhere here): the floor is the horizontal plane
/// y = floor_y of the world (+Y up, +Z forward, +X the figure's left). A world point p_W projects
/// to the FloorPoint (p_W.x, p_W.z); FloorPoint::x() is world x and FloorPoint::y() is world z.
/// "Counter-clockwise" means counter-clockwise seen from above, looking down -Y: the boundary
/// turns positively about +Y by the right-hand rule, i.e. for consecutive edges e1, e2,
/// floor_cross(e1, e2) = (e1 x e2) . Y = e1.z e2.x - e1.x e2.z > 0. (Plotted with x to the right
/// and z up, such a polygon looks clockwise, because that plot is the floor seen from below.)

#include <span>
#include <vector>

#include <Eigen/Core>

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"
#include "kinematics/pose.hpp"

namespace stance {

/// A point (or vector) on the floor plane: (world x, world z), m.
using FloorPoint = Eigen::Vector2d;

/// Floor projection of the world point p_W: (p_W.x, p_W.z), m.
inline FloorPoint floor_projection(const Vec3& p_W) { return FloorPoint(p_W.x(), p_W.z()); }

/// The vertical (+Y) component of the cross product of two floor vectors lifted to 3D,
/// (a x b) . Y = a.z b.x - a.x b.z, m^2: positive when b is counter-clockwise from a seen from
/// above.
inline double floor_cross(const FloorPoint& a, const FloorPoint& b) {
  return a.y() * b.x() - a.x() * b.y();
}

/// Convex hull of floor points, written to `hull` (resized to its vertex count): counter-clockwise
/// seen from above (see the file comment), starting at the vertex with the smallest (x, z) in
/// lexicographic order, with no repeated vertices and no vertex on the segment between its
/// neighbours (a turn smaller than 1e-12 rad counts as straight). Every vertex is one of
/// `points`. Degenerate inputs give degenerate hulls: no points -> empty, all points equal -> that
/// one point, all points on a line -> the segment's two end points. `hull` must not alias
/// `points`; it is used as scratch and allocates only while its capacity is below
/// 3 * points.size(). Precondition: the points are finite.
void convex_hull(std::span<const FloorPoint> points, std::vector<FloorPoint>& hull);

/// Signed distance from `p` to the boundary of the convex polygon `hull` (as convex_hull returns
/// it), m: positive inside (the distance to the nearest edge), zero on the boundary, negative
/// outside (minus the distance to the polygon). For a degenerate hull (one point, or a segment of
/// two points) it is minus the distance to that point or segment, never positive; for an empty
/// hull it is -infinity (there is no support at all).
double signed_margin(std::span<const FloorPoint> hull, const FloorPoint& p);

/// The contact sites of each foot, looked up once from the model groups `left_foot_contacts` and
/// `right_foot_contacts` (the sole's heel corners, ball corners and toe points).
struct FootContacts {
  std::vector<int> left;   ///< [nleft] site ids of the left foot's contacts (non-empty)
  std::vector<int> right;  ///< [nright] site ids of the right foot's contacts (non-empty)
};

/// Names of the model groups foot_contacts reads.
inline constexpr const char* kLeftFootContactsGroup = "left_foot_contacts";
inline constexpr const char* kRightFootContactsGroup = "right_foot_contacts";

/// Looks up both feet's contact sites. Throws FieldError("groups.left_foot_contacts", ...) (or the
/// right one) when the group is missing or empty, and FieldError("groups.<group>[i]", ...) when
/// its i-th name is not a site of the model.
FootContacts foot_contacts(const Model& model);

/// What the support polygon tells about balance in one posture. All positions are floor points
/// (world x, world z), m.
struct SupportReport {
  std::vector<FloorPoint> vertices;        ///< hull of contact_points, counter-clockwise
  std::vector<int> contact_sites;          ///< sites touching the floor: left foot's, then right's
  std::vector<FloorPoint> contact_points;  ///< [contact_sites] floor projection of each, m
  FloorPoint com = FloorPoint::Zero();     ///< floor projection of the whole-body CM, m
  double margin = 0.0;      ///< signed_margin(vertices, com), m (> 0 statically balanced)
  bool com_inside = false;  ///< margin > 0: the CM projects strictly inside the polygon
  FloorPoint left_centre = FloorPoint::Zero();   ///< centroid of the left foot's touching
                                                 ///< contacts (of all of them if none touches), m
  FloorPoint right_centre = FloorPoint::Zero();  ///< the same for the right foot, m
  bool left_on_floor = false;                    ///< some contact of the left foot touches
  bool right_on_floor = false;                   ///< some contact of the right foot touches
};

/// Fills `report` with the support polygon of the posture in `data` (needs forward kinematics and
/// center_of_mass up to date). A contact site touches the floor when its height above the floor,
/// y - floor_y, is at most `touch_tolerance` (m); a contact below the floor (a foot pushed into it)
/// touches too, so a small penetration never removes the most loaded points. A raised heel's
/// points therefore drop out of the polygon while the ball and toes stay. With no contact touching
/// the polygon is empty and the margin -infinity. Throws FieldError("floor_y", ...) when floor_y
/// is not finite, FieldError("touch_tolerance", ...) when it is negative or not finite, and
/// FieldError("contacts", ...) when a foot has no contact sites or a site id is out of range;
/// `report` is then unchanged. Allocates nothing once report's vectors have grown to the contact
/// count (vertices to three times it).
void compute_support(const Model& model, const Data& data, const FootContacts& contacts,
                     SupportReport& report, double floor_y = 0.0, double touch_tolerance = 0.005);

/// The balance point for a weight distribution between the feet, on the segment between the foot
/// centres: left_centre + weight * (right_centre - left_centre), m. weight = 0 puts all the weight
/// on the left foot and gives left_centre exactly, 1 all on the right (right_centre exactly), 0.5
/// halfway. Throws FieldError("weight", ...) when weight is outside [0, 1] or not finite.
FloorPoint balance_point_between_feet(const SupportReport& report, double weight);

}  // namespace stance
