#include "figure/human_figure.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "common/check.hpp"
#include "figure/figure_json.hpp"
#include "figure_spec_expect.hpp"
#include "kinematics/model.hpp"

namespace stance {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// ---- Expected values --------------------------------------------------------------------------
// The project's default figure (1.75 m / 73 kg male; Stance data tables, anthropometry.json ->
// default_figure and foot_geometry), world frame of the rest pose, rounded there to 0.1 mm and
// 1 g. Left side and midline; the right side is the mirror x -> -x.

struct NamedPoint {
  const char* name;
  std::array<double, 3> p_W;  // m
};

struct SegmentExpectation {
  const char* name;
  double mass_kg;
  std::array<double, 3> p_W_com;  // m
};

constexpr NamedPoint kDefaultJointCentres[] = {
    {"v1", {0.0, 0.9889, -0.03}},
    {"v2", {0.0, 1.0266, -0.0311}},
    {"v3", {0.0, 1.0653, -0.0323}},
    {"v4", {0.0, 1.104, -0.0335}},
    {"v5", {0.0, 1.1417, -0.0346}},
    {"v6", {0.0, 1.1773, -0.0356}},
    {"v7", {0.0, 1.2098, -0.0366}},
    {"v8", {0.0, 1.2401, -0.0375}},
    {"v9", {0.0, 1.2684, -0.0384}},
    {"v10", {0.0, 1.2956, -0.0392}},
    {"v11", {0.0, 1.3228, -0.04}},
    {"v12", {0.0, 1.349, -0.0408}},
    {"v13", {0.0, 1.3741, -0.0415}},
    {"v14", {0.0, 1.3982, -0.0423}},
    {"v15", {0.0, 1.4212, -0.043}},
    {"v16", {0.0, 1.4442, -0.0437}},
    {"v17", {0.0, 1.4673, -0.0443}},
    {"v18", {0.0, 1.4892, -0.045}},
    {"atlanto_axial", {0.0, 1.585, -0.015}},
    {"atlanto_occipital", {0.0, 1.6, -0.01}},
    {"sternoclavicular_left", {0.02, 1.43, 0.06}},
    {"shoulder_left", {0.19, 1.4, 0.0}},
    {"elbow_left", {0.19, 1.1168, 0.0}},
    {"wrist_left", {0.19, 0.8466, 0.0}},
    {"hip_left", {0.088, 0.9289, 0.0}},
    {"knee_left", {0.088, 0.5045, 0.0}},
    {"ankle_left", {0.088, 0.0683, 0.0}},
    {"toes_left", {0.088, 0.02, 0.1278}},
};

// One segment a line, as in the source table.
// clang-format off
constexpr SegmentExpectation kDefaultSegments[] = {
    {"pelvis", 4.077, {0.0, 0.9589, 0.0}},
    {"L5", 2.039, {0.0, 1.0077, 0.0194}},
    {"L4", 2.039, {0.0, 1.0459, 0.0183}},
    {"L3", 2.274, {0.0, 1.0847, 0.0171}},
    {"L2", 2.212, {0.0, 1.1229, 0.016}},
    {"L1", 2.089, {0.0, 1.1595, 0.0149}},
    {"T12", 1.905, {0.0, 1.1935, 0.0139}},
    {"T11", 1.782, {0.0, 1.2249, 0.0129}},
    {"T10", 1.659, {0.0, 1.2542, 0.012}},
    {"T9", 1.256, {0.0, 1.282, 0.0112}},
    {"T8", 1.256, {0.0, 1.3092, 0.0104}},
    {"T7", 1.207, {0.0, 1.3359, 0.0096}},
    {"T6", 1.159, {0.0, 1.3615, 0.0088}},
    {"T5", 1.111, {0.0, 1.3861, 0.0081}},
    {"T4", 1.063, {0.0, 1.4097, 0.0074}},
    {"T3", 1.063, {0.0, 1.4327, 0.0067}},
    {"T2", 1.063, {0.0, 1.4558, 0.006}},
    {"T1", 1.014, {0.0, 1.4783, 0.0053}},
    {"neck", 0.73, {0.0, 1.5371, -0.03}},
    {"head", 4.336, {0.0, 1.6279, 0.01}},
    {"clavicle_left", 0.73, {0.105, 1.415, 0.03}},
    {"upper_arm_left", 1.978, {0.19, 1.2366, 0.0}},
    {"forearm_left", 1.183, {0.19, 0.9932, 0.0}},
    {"hand_left", 0.445, {0.19, 0.7781, 0.0}},
    {"thigh_left", 10.337, {0.088, 0.7551, 0.0}},
    {"shank_left", 3.161, {0.088, 0.31, 0.0}},
    {"foot_left", 0.85, {0.088, 0.035, 0.0461}},
    {"toes_left", 0.15, {0.088, 0.012, 0.1738}},
};
// clang-format on

constexpr std::array<double, 3> kDefaultWholeBodyCom = {0.0, 0.9845, 0.0073};

// Sites (default_figure.sites, under this figure's site names) and the left foot's support
// polygon (foot_geometry.default_figure_support_polygon_left_foot_m).
constexpr NamedPoint kDefaultSites[] = {
    {"left_heel", {0.088, 0.0, -0.0493}},
    {"left_ball", {0.088, 0.0, 0.1278}},
    {"left_toe_tip", {0.088, 0.0, 0.2101}},
    {"left_ankle_floor", {0.088, 0.0, 0.0}},
    {"left_palm", {0.19, 0.8032, 0.0}},
    {"left_fingertip", {0.19, 0.6577, 0.0}},
    {"eyes_midpoint", {0.0, 1.638, 0.085}},
    {"left_eye", {0.032, 1.638, 0.085}},
    {"head_vertex", {0.0, 1.75, 0.0}},
    {"pelvis_centre", {0.0, 0.9289, 0.0}},
    {"left_heel_medial", {0.0556, 0.0, -0.0493}},
    {"left_heel_lateral", {0.1204, 0.0, -0.0493}},
    {"left_ball_lateral", {0.1361, 0.0, 0.1154}},
    {"left_toe_lateral", {0.118, 0.0, 0.1634}},
    {"left_toe_hallux", {0.063, 0.0, 0.2101}},
    {"left_ball_medial", {0.0399, 0.0, 0.1401}},
};

const char* const kVertebrae[] = {"L5", "L4", "L3", "L2", "L1", "T12", "T11", "T10", "T9",
                                  "T8", "T7", "T6", "T5", "T4", "T3",  "T2",  "T1"};

// ---- Helpers ----------------------------------------------------------------------------------

Vec3 vec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

/// The right-side name of a left-side one ("hip_left" -> "hip_right", "left_ball" ->
/// "right_ball"); midline names are returned unchanged.
std::string mirrored_name(const std::string& name) {
  if (name.size() > 5 && name.ends_with("_left")) return name.substr(0, name.size() - 5) + "_right";
  if (name.starts_with("left_")) return "right_" + name.substr(5);
  return name;
}

bool is_left(const std::string& name) { return mirrored_name(name) != name; }

Vec3 mirrored(const Vec3& p) { return Vec3(-p.x(), p.y(), p.z()); }

/// Rest-pose world positions of a spec's joints, segment CMs and sites. Valid because every rest
/// frame of the human figure is world-aligned (checked by FramesAreWorldAlignedAtRest).
class RestWorld {
 public:
  explicit RestWorld(const FigureSpec& spec)
      : spec_(spec), origin_(testing::rest_segment_origins(spec)) {
    for (const SegmentSpec& s : spec.segments) segments_[s.name] = &s;
    for (const JointSpec& j : spec.joints) joints_[j.name] = &j;
    for (const SiteSpec& s : spec.sites) sites_[s.name] = &s;
  }
  bool has_joint(const std::string& name) const { return joints_.count(name) != 0; }
  Vec3 joint(const std::string& name) const {
    const JointSpec& j = *joints_.at(name);
    return origin_.at(j.parent) + j.position;
  }
  Vec3 origin(const std::string& segment) const { return origin_.at(segment); }
  Vec3 com(const std::string& segment) const {
    return origin_.at(segment) + segments_.at(segment)->com;
  }
  double mass(const std::string& segment) const { return segments_.at(segment)->mass; }
  Vec3 site(const std::string& name) const {
    const SiteSpec& s = *sites_.at(name);
    return origin_.at(s.segment) + s.position;
  }
  const DofSpec& dof(const std::string& joint, const std::string& dof) const {
    for (const DofSpec& d : joints_.at(joint)->dofs) {
      if (d.name == dof) return d;
    }
    ADD_FAILURE() << "no DOF " << joint << "." << dof;
    return joints_.at(joint)->dofs.front();
  }
  double total_mass() const {
    double m = 0.0;
    for (const SegmentSpec& s : spec_.segments) m += s.mass;
    return m;
  }
  Vec3 whole_body_com() const {
    Vec3 weighted = Vec3::Zero();
    for (const SegmentSpec& s : spec_.segments) weighted += s.mass * com(s.name);
    return weighted / total_mass();
  }

 private:
  const FigureSpec& spec_;
  std::map<std::string, Vec3> origin_;
  std::map<std::string, const SegmentSpec*> segments_;
  std::map<std::string, const JointSpec*> joints_;
  std::map<std::string, const SiteSpec*> sites_;
};

double max_abs(const Vec3& v) { return v.cwiseAbs().maxCoeff(); }

/// "v" and 3 -> "v3". (Appending, rather than `"v" + std::to_string(k)`, which trips GCC 12's
/// false -Wrestrict positive.)
std::string numbered(const char* prefix, int k) {
  std::string name = prefix;
  name += std::to_string(k);
  return name;
}

// ---- Structure --------------------------------------------------------------------------------

struct JointExpectation {
  std::string name, parent, child;
  std::vector<std::string> dofs;
};

/// The 36-joint / 88-DOF breakdown of DOMAIN.md §3.2, with joint_limits.json's DOF names.
std::vector<JointExpectation> expected_joints() {
  std::vector<JointExpectation> joints;
  const std::vector<std::string> spine_dofs = {"flexion", "lateral_bend", "axial_rotation"};
  std::string parent = "pelvis";
  for (int k = 0; k < 17; ++k) {
    joints.push_back({numbered("v", k + 1), parent, kVertebrae[k], spine_dofs});
    parent = kVertebrae[k];
  }
  joints.push_back({"v18", "T1", "neck", spine_dofs});
  joints.push_back({"atlanto_axial", "neck", "atlas", {"axial_rotation"}});
  joints.push_back({"atlanto_occipital", "atlas", "head", {"flexion"}});
  for (const std::string side : {"left", "right"}) {
    const std::string s = "_" + side;
    joints.push_back({"sternoclavicular" + s, "T1", "clavicle" + s, {"elevation", "protraction"}});
    joints.push_back({"shoulder" + s,
                      "clavicle" + s,
                      "upper_arm" + s,
                      {"flexion", "abduction", "internal_rotation"}});
    joints.push_back({"elbow" + s, "upper_arm" + s, "forearm" + s, {"flexion"}});
    joints.push_back(
        {"wrist" + s, "forearm" + s, "hand" + s, {"pronation", "flexion", "radial_deviation"}});
    joints.push_back(
        {"hip" + s, "pelvis", "thigh" + s, {"flexion", "abduction", "internal_rotation"}});
    joints.push_back({"knee" + s, "thigh" + s, "shank" + s, {"flexion"}});
    joints.push_back({"ankle" + s, "shank" + s, "foot" + s, {"dorsiflexion", "inversion"}});
    joints.push_back({"toes" + s, "foot" + s, "toes" + s, {"extension"}});
  }
  return joints;
}

class HumanFigure : public ::testing::Test {
 protected:
  const FigureSpec spec_ = build_human_figure({});
  const RestWorld world_{spec_};
};

TEST_F(HumanFigure, HasTheJackCounts) {
  EXPECT_EQ(spec_.segments.size(), 37u);
  EXPECT_EQ(spec_.joints.size(), 36u);
  std::size_t ndofs = 0;
  for (const JointSpec& joint : spec_.joints) ndofs += joint.dofs.size();
  EXPECT_EQ(ndofs, 88u);
  EXPECT_EQ(spec_.groups.at("vertebral_segments").size(), 17u);
  EXPECT_EQ(spec_.groups.at("spine_joints").size(), 18u);
  std::size_t spine_dofs = 0;
  for (const std::string& name : spec_.groups.at("spine_joints")) {
    for (const JointSpec& joint : spec_.joints) {
      if (joint.name == name) spine_dofs += joint.dofs.size();
    }
  }
  EXPECT_EQ(spine_dofs, 54u);
}

TEST_F(HumanFigure, JointsSegmentsAndDofsAreTheProposedBreakdown) {
  const std::vector<JointExpectation> expected = expected_joints();
  ASSERT_EQ(spec_.joints.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const JointSpec& joint = spec_.joints[i];
    EXPECT_EQ(joint.name, expected[i].name);
    EXPECT_EQ(joint.parent, expected[i].parent) << joint.name;
    EXPECT_EQ(joint.child, expected[i].child) << joint.name;
    std::vector<std::string> dofs;
    for (const DofSpec& dof : joint.dofs) dofs.push_back(dof.name);
    EXPECT_EQ(dofs, expected[i].dofs) << joint.name;
  }
  // Segments: the root plus one child per joint, each name once; the atlas is massless.
  EXPECT_EQ(spec_.root_segment, "pelvis");
  std::set<std::string> names;
  for (const SegmentSpec& segment : spec_.segments) names.insert(segment.name);
  EXPECT_EQ(names.size(), 37u);
  EXPECT_EQ(names.count("pelvis"), 1u);
  for (const JointExpectation& joint : expected) EXPECT_EQ(names.count(joint.child), 1u);
  EXPECT_EQ(world_.mass("atlas"), 0.0);
  for (const SegmentSpec& segment : spec_.segments) {
    if (segment.name != "atlas") {
      EXPECT_GT(segment.mass, 0.0) << segment.name;
    }
  }
}

TEST_F(HumanFigure, FramesAreWorldAlignedAtRest) {
  EXPECT_TRUE(spec_.root_orientation.coeffs().isApprox(Quat::Identity().coeffs(), 0.0));
  for (const JointSpec& joint : spec_.joints) {
    EXPECT_TRUE(joint.orientation.coeffs().isApprox(Quat::Identity().coeffs(), 0.0)) << joint.name;
    for (const DofSpec& dof : joint.dofs) {
      EXPECT_EQ(dof.kind, DofKind::kRotation) << joint.name << "." << dof.name;
      EXPECT_EQ(dof.rest, 0.0) << joint.name << "." << dof.name;
      EXPECT_LE(dof.lower, 0.0) << joint.name << "." << dof.name;
      EXPECT_GE(dof.upper, 0.0) << joint.name << "." << dof.name;
      EXPECT_LT(dof.lower, dof.upper) << joint.name << "." << dof.name;
      EXPECT_NEAR(dof.axis.norm(), 1.0, 1e-15) << joint.name << "." << dof.name;
    }
  }
  for (const SiteSpec& site : spec_.sites) {
    EXPECT_TRUE(site.orientation.coeffs().isApprox(Quat::Identity().coeffs(), 0.0)) << site.name;
  }
  // Each segment's origin is the joint centre connecting it to its parent; the pelvis at MIDH.
  EXPECT_EQ(spec_.root_position.x(), 0.0);
  EXPECT_EQ(spec_.root_position.z(), 0.0);
  testing::expect_near(spec_.root_position, world_.joint("hip_left").cwiseProduct(Vec3(0, 1, 1)),
                       1e-15, "MIDH");
  for (const JointSpec& joint : spec_.joints) {
    testing::expect_near(world_.origin(joint.child), world_.joint(joint.name), 1e-15, joint.name);
  }
}

// ---- Joint ranges -----------------------------------------------------------------------------

struct DofExpectation {
  const char* joint;
  const char* dof;
  std::array<double, 3> axis;
  double min_deg, max_deg;
};

// Source: Stance data tables, joint_limits.json (AAOS 1965; Neumann 2010; White & Panjabi 1990).
constexpr DofExpectation kDofSamples[] = {
    {"v1", "flexion", {1, 0, 0}, -6.8, 10.2},
    {"v1", "lateral_bend", {0, 0, -1}, -3, 3},
    {"v7", "lateral_bend", {0, 0, -1}, -9, 9},
    {"v12", "flexion", {1, 0, 0}, -2.0, 3.0},
    {"v17", "axial_rotation", {0, 1, 0}, -9, 9},
    {"v18", "flexion", {1, 0, 0}, -55.5, 55.5},
    {"v18", "lateral_bend", {0, 0, -1}, -61, 61},
    {"atlanto_axial", "axial_rotation", {0, 1, 0}, -40, 40},
    {"atlanto_occipital", "flexion", {1, 0, 0}, -15, 10},
    {"sternoclavicular_left", "elevation", {0, 0, 1}, -10, 45},
    {"sternoclavicular_right", "protraction", {0, 1, 0}, -25, 25},
    {"shoulder_left", "flexion", {-1, 0, 0}, -60, 180},
    {"shoulder_right", "abduction", {0, 0, -1}, -30, 180},
    {"shoulder_right", "internal_rotation", {0, 1, 0}, -90, 70},
    {"elbow_left", "flexion", {-1, 0, 0}, 0, 150},
    {"wrist_right", "pronation", {0, 1, 0}, -80, 80},
    {"wrist_left", "flexion", {0, 0, -1}, -70, 80},
    {"wrist_left", "radial_deviation", {-1, 0, 0}, -30, 20},
    {"hip_left", "flexion", {-1, 0, 0}, -30, 120},
    {"hip_left", "abduction", {0, 0, 1}, -30, 45},
    {"hip_right", "internal_rotation", {0, 1, 0}, -45, 45},
    {"knee_right", "flexion", {1, 0, 0}, 0, 135},
    {"ankle_left", "dorsiflexion", {-1, 0, 0}, -50, 20},
    {"ankle_left", "inversion", {0, 0, -1}, -15, 35},
    {"toes_right", "extension", {-1, 0, 0}, -45, 70},
};

TEST_F(HumanFigure, DofAxesAndLimitsAreTheTablesInRadians) {
  for (const DofExpectation& e : kDofSamples) {
    SCOPED_TRACE(std::string(e.joint) + "." + e.dof);
    const DofSpec& dof = world_.dof(e.joint, e.dof);
    testing::expect_near(dof.axis, vec(e.axis), 0.0, "axis");
    EXPECT_NEAR(dof.lower, e.min_deg * kDeg, 1e-15);
    EXPECT_NEAR(dof.upper, e.max_deg * kDeg, 1e-15);
  }
  // The brief's file example: v1 flexion -0.1187 .. 0.178 rad.
  EXPECT_NEAR(world_.dof("v1", "flexion").lower, -0.1187, 5e-5);
  EXPECT_NEAR(world_.dof("v1", "flexion").upper, 0.178, 5e-4);
}

TEST_F(HumanFigure, RightLimbAxesAreMirrorsOfTheLeft) {
  // A rotation axis mirrors as (x, y, z) -> (x, -y, -z); limits are the same on both sides.
  for (const JointSpec& left : spec_.joints) {
    if (!is_left(left.name)) continue;
    SCOPED_TRACE(left.name);
    for (const DofSpec& dof : left.dofs) {
      const DofSpec& right = world_.dof(mirrored_name(left.name), dof.name);
      testing::expect_near(right.axis, Vec3(dof.axis.x(), -dof.axis.y(), -dof.axis.z()), 0.0,
                           dof.name);
      EXPECT_EQ(right.lower, dof.lower);
      EXPECT_EQ(right.upper, dof.upper);
    }
  }
}

/// Where `p_W` goes when the joint's DOF turns by `angle` at rest (the DOF's axis is in the
/// world-aligned parent frame, about the joint centre).
Vec3 turned(const RestWorld& world, const std::string& joint, const std::string& dof, double angle,
            const Vec3& p_W) {
  const Vec3 centre = world.joint(joint);
  return centre + Eigen::AngleAxisd(angle, world.dof(joint, dof).axis) * (p_W - centre);
}

TEST_F(HumanFigure, PositiveAnglesAreTheNamedAnatomicalMotions) {
  const double a = 0.3;
  for (const std::string side : {"left", "right"}) {
    SCOPED_TRACE(side);
    const std::string s = "_" + side;
    const double lateral = side == "left" ? 1.0 : -1.0;  // +x is lateral on the left
    const Vec3 forward = Vec3::UnitZ();
    // Hip: flexion swings the knee forward, abduction away from the midline, internal rotation
    // turns the front of the thigh toward the midline.
    const Vec3 hip = world_.joint("hip" + s);
    const Vec3 knee = world_.joint("knee" + s);
    EXPECT_GT(turned(world_, "hip" + s, "flexion", a, knee).z(), 0.1);
    EXPECT_GT(lateral * (turned(world_, "hip" + s, "abduction", a, knee) - knee).x(), 0.1);
    EXPECT_LT(
        lateral * (turned(world_, "hip" + s, "internal_rotation", a, hip + forward) - hip).x(),
        -0.2);
    // Knee flexion moves the ankle back; ankle dorsiflexion lifts the toes; inversion turns the
    // sole (its downward normal) toward the midline; toe extension lifts the toe tip.
    const Vec3 ankle = world_.joint("ankle" + s);
    EXPECT_LT(turned(world_, "knee" + s, "flexion", a, ankle).z(), -0.1);
    const Vec3 toe_joint = world_.joint("toes" + s);
    EXPECT_GT(turned(world_, "ankle" + s, "dorsiflexion", a, toe_joint).y(), toe_joint.y() + 0.03);
    EXPECT_LT(
        lateral * (turned(world_, "ankle" + s, "inversion", a, ankle - Vec3::UnitY()) - ankle).x(),
        -0.2);
    const Vec3 toe_tip = world_.site(side + "_toe_tip");
    EXPECT_GT(turned(world_, "toes" + s, "extension", a, toe_tip).y(), toe_tip.y() + 0.02);
    // Shoulder: flexion swings the elbow forward, abduction away from the body, internal
    // rotation turns the front of the arm toward the midline.
    const Vec3 shoulder = world_.joint("shoulder" + s);
    const Vec3 elbow = world_.joint("elbow" + s);
    EXPECT_GT(turned(world_, "shoulder" + s, "flexion", a, elbow).z(), 0.05);
    EXPECT_GT(lateral * (turned(world_, "shoulder" + s, "abduction", a, elbow) - elbow).x(), 0.05);
    EXPECT_LT(
        lateral *
            (turned(world_, "shoulder" + s, "internal_rotation", a, shoulder + forward) - shoulder)
                .x(),
        -0.2);
    // Elbow flexion moves the wrist forward.
    EXPECT_GT(turned(world_, "elbow" + s, "flexion", a, world_.joint("wrist" + s)).z(), 0.05);
    // Wrist: pronation turns the palm (normal toward the thigh, medial) backward; flexion bends
    // the hand toward the palm side; radial deviation tilts it toward the thumb (forward).
    const Vec3 wrist = world_.joint("wrist" + s);
    const Vec3 fingertip = world_.site(side + "_fingertip");
    const Vec3 palm_normal = Vec3(-lateral, 0, 0);
    EXPECT_LT((turned(world_, "wrist" + s, "pronation", a, wrist + palm_normal) - wrist).z(), -0.2);
    EXPECT_LT(lateral * (turned(world_, "wrist" + s, "flexion", a, fingertip) - fingertip).x(),
              -0.02);
    EXPECT_GT(turned(world_, "wrist" + s, "radial_deviation", a, fingertip).z(), 0.02);
    // Sternoclavicular elevation lifts the shoulder, protraction moves it forward.
    EXPECT_GT(turned(world_, "sternoclavicular" + s, "elevation", a, shoulder).y(),
              shoulder.y() + 0.02);
    EXPECT_GT(turned(world_, "sternoclavicular" + s, "protraction", a, shoulder).z(), 0.02);
  }
  // Spine (every vertebral joint): flexion tilts the neck forward, lateral bend toward +x, axial
  // rotation turns the front toward +x.
  const Vec3 neck = world_.joint("atlanto_axial");
  for (int k = 1; k <= 18; ++k) {
    const std::string v = numbered("v", k);
    SCOPED_TRACE(v);
    const Vec3 centre = world_.joint(v);
    EXPECT_GT((turned(world_, v, "flexion", a, neck) - neck).z(), 0.0);
    EXPECT_GT((turned(world_, v, "lateral_bend", a, neck) - neck).x(), 0.0);
    EXPECT_GT((turned(world_, v, "axial_rotation", a, centre + Vec3::UnitZ()) - centre).x(), 0.2);
  }
  // Head: atlanto-axial rotation turns the face to the left, atlanto-occipital flexion nods the
  // face down.
  const Vec3 eyes = world_.site("eyes_midpoint");
  EXPECT_GT(turned(world_, "atlanto_axial", "axial_rotation", a, eyes).x(), 0.02);
  EXPECT_LT(turned(world_, "atlanto_occipital", "flexion", a, eyes).y(), eyes.y() - 0.02);
}

// ---- Agreement with the default figure ---------------------------------------------------------

TEST_F(HumanFigure, ReproducesTheDefaultFigure) {
  double max_joint = 0.0, max_mass = 0.0, max_com = 0.0, max_site = 0.0;
  for (const NamedPoint& e : kDefaultJointCentres) {
    for (const bool mirror : {false, true}) {
      const std::string name = mirror ? mirrored_name(e.name) : e.name;
      if (mirror && name == e.name) continue;
      const Vec3 expected = mirror ? mirrored(vec(e.p_W)) : vec(e.p_W);
      const double d = max_abs(world_.joint(name) - expected);
      EXPECT_LE(d, 1e-3) << name << " at " << world_.joint(name).transpose();
      max_joint = std::max(max_joint, d);
    }
  }
  for (const SegmentExpectation& e : kDefaultSegments) {
    for (const bool mirror : {false, true}) {
      const std::string name = mirror ? mirrored_name(e.name) : e.name;
      if (mirror && name == e.name) continue;
      const Vec3 expected = mirror ? mirrored(vec(e.p_W_com)) : vec(e.p_W_com);
      const double dm = std::abs(world_.mass(name) - e.mass_kg);
      const double dc = max_abs(world_.com(name) - expected);
      EXPECT_LE(dm, 1e-3) << name << " mass " << world_.mass(name);
      EXPECT_LE(dc, 2e-3) << name << " CM " << world_.com(name).transpose();
      max_mass = std::max(max_mass, dm);
      max_com = std::max(max_com, dc);
    }
  }
  for (const NamedPoint& e : kDefaultSites) {
    for (const bool mirror : {false, true}) {
      const std::string name = mirror ? mirrored_name(e.name) : e.name;
      if (mirror && name == e.name) continue;
      const Vec3 expected = mirror ? mirrored(vec(e.p_W)) : vec(e.p_W);
      const double d = max_abs(world_.site(name) - expected);
      EXPECT_LE(d, 1e-3) << name << " at " << world_.site(name).transpose();
      max_site = std::max(max_site, d);
    }
  }
  const double d_body = max_abs(world_.whole_body_com() - vec(kDefaultWholeBodyCom));
  EXPECT_LE(d_body, 5e-3) << world_.whole_body_com().transpose();
  std::cout << "[ measured ] max |difference| from default_figure: joint centres "
            << max_joint * 1e3 << " mm, masses " << max_mass * 1e3 << " g, segment CMs "
            << max_com * 1e3 << " mm, sites " << max_site * 1e3 << " mm, whole-body CM "
            << d_body * 1e3 << " mm (" << world_.whole_body_com().transpose() << ")\n";
}

TEST_F(HumanFigure, MassAndCentreOfMassArePlausible) {
  EXPECT_NEAR(world_.total_mass(), 73.0, 1e-9);
  // Whole-body CM at about 0.563 of stature (a typical standing value), just in front of the
  // ankles and on the midline.
  const Vec3 com = world_.whole_body_com();
  EXPECT_NEAR(com.y(), 0.563 * 1.75, 0.02);
  EXPECT_NEAR(com.x(), 0.0, 1e-12);
  EXPECT_GT(com.z(), 0.0);
  EXPECT_LT(com.z(), 0.02);
  // Drillis & Contini's surface landmarks: hip 0.530 H, wrist 0.485 H; the de Leva lengths put
  // the joint centres at 0.531 H and 0.484 H (the data README's consistency check).
  EXPECT_NEAR(world_.joint("hip_left").y(), 0.530 * 1.75, 0.002 * 1.75);
  EXPECT_NEAR(world_.joint("wrist_left").y(), 0.485 * 1.75, 0.002 * 1.75);
}

TEST_F(HumanFigure, SitesLieWhereTheirNamesSay) {
  // Sole points are on the floor at rest, and each foot's contacts form a convex polygon (in
  // the order listed) that contains the ankle's floor point.
  for (const std::string side : {"left", "right"}) {
    SCOPED_TRACE(side);
    const std::vector<std::string>& contacts = spec_.groups.at(side + "_foot_contacts");
    ASSERT_EQ(contacts.size(), 7u);
    for (const std::string& name : contacts) EXPECT_NEAR(world_.site(name).y(), 0.0, 1e-15) << name;
    for (const std::string name : {"_heel", "_ball", "_ankle_floor"}) {
      EXPECT_NEAR(world_.site(side + name).y(), 0.0, 1e-15) << name;
    }
    const Vec3 inside = world_.site(side + "_ankle_floor");
    double sign = 0.0;
    for (std::size_t i = 0; i < contacts.size(); ++i) {
      const Vec3 a = world_.site(contacts[i]);
      const Vec3 b = world_.site(contacts[(i + 1) % contacts.size()]);
      const Vec3 c = world_.site(contacts[(i + 2) % contacts.size()]);
      // Turn direction at b (x-z plane) and side of the ankle point: all the same sign.
      const double turn = (b - a).x() * (c - b).z() - (b - a).z() * (c - b).x();
      const double edge = (b - a).x() * (inside - a).z() - (b - a).z() * (inside - a).x();
      if (sign == 0.0) sign = turn > 0 ? 1.0 : -1.0;
      EXPECT_GT(sign * turn, 0.0) << contacts[i] << " -> " << contacts[(i + 1) % contacts.size()];
      EXPECT_GT(sign * edge, 0.0) << contacts[i];
    }
    // Ball under the toe joint; heel behind, toe tip ahead of the ankle.
    EXPECT_NEAR(world_.site(side + "_ball").z(), world_.joint("toes_" + side).z(), 1e-15);
    EXPECT_LT(world_.site(side + "_heel").z(), 0.0);
    EXPECT_GT(world_.site(side + "_toe_tip").z(), world_.site(side + "_ball").z());
  }
  // The chest site: on T4, about 0.10 m in front of the spine at T4's height.
  const Vec3 chest = world_.site("chest");
  const Vec3 t4_mid = 0.5 * (world_.joint("v14") + world_.joint("v15"));
  EXPECT_NEAR(chest.y(), t4_mid.y(), 1e-12);
  EXPECT_NEAR(chest.z() - t4_mid.z(), 0.10, 1e-12);
  for (const SiteSpec& site : spec_.sites) {
    if (site.name == "chest") {
      EXPECT_EQ(site.segment, "T4");
    }
    if (site.name == "pelvis_centre") {
      EXPECT_EQ(site.segment, "pelvis");
    }
    if (site.name.find("eye") != std::string::npos || site.name == "head_vertex") {
      EXPECT_EQ(site.segment, "head") << site.name;
    }
  }
  testing::expect_near(world_.site("right_eye"), mirrored(world_.site("left_eye")), 0.0, "eyes");
  EXPECT_EQ(spec_.default_root_site, "left_ball");
}

TEST_F(HumanFigure, GroupsNameTheBehaviourChains) {
  const auto& g = spec_.groups;
  std::vector<std::string> spine;
  for (int k = 1; k <= 18; ++k) spine.push_back(numbered("v", k));
  EXPECT_EQ(g.at("spine_joints"), spine);
  EXPECT_EQ(g.at("vertebral_segments"),
            std::vector<std::string>(std::begin(kVertebrae), std::end(kVertebrae)));
  EXPECT_EQ(g.at("head_joints"), (std::vector<std::string>{"atlanto_axial", "atlanto_occipital"}));
  EXPECT_EQ(g.at("left_leg"), (std::vector<std::string>{"hip_left", "knee_left", "ankle_left"}));
  EXPECT_EQ(g.at("right_arm"), (std::vector<std::string>{"sternoclavicular_right", "shoulder_right",
                                                         "elbow_right", "wrist_right"}));
  // Every name in a group exists as a joint, segment or site.
  std::set<std::string> names;
  for (const SegmentSpec& s : spec_.segments) names.insert(s.name);
  for (const JointSpec& j : spec_.joints) names.insert(j.name);
  for (const SiteSpec& s : spec_.sites) names.insert(s.name);
  for (const auto& [group, members] : g) {
    for (const std::string& member : members) EXPECT_EQ(names.count(member), 1u) << group;
  }
  EXPECT_EQ(spec_.metadata.at("stature_m"), "1.75");
  EXPECT_EQ(spec_.metadata.at("mass_kg"), "73");
  EXPECT_EQ(spec_.metadata.at("sex"), "male");
  EXPECT_FALSE(spec_.metadata.at("sources").empty());
}

// ---- Other bodies ------------------------------------------------------------------------------

TEST(HumanFigureScaling, MaleFiguresAreTheDefaultScaledByStatureAndMass) {
  const FigureSpec reference = build_human_figure({});
  const RestWorld ref(reference);
  for (const auto& [stature, mass] : {std::pair{1.60, 55.0}, std::pair{1.95, 100.0}}) {
    SCOPED_TRACE(stature);
    const FigureSpec spec = build_human_figure({stature, mass, Sex::kMale});
    const RestWorld world(spec);
    const double k = stature / 1.75;
    EXPECT_NEAR(world.total_mass(), mass, 0.1);
    EXPECT_NEAR(world.total_mass(), mass, 1e-9);
    for (const JointSpec& joint : reference.joints) {
      testing::expect_near(world.joint(joint.name), k * ref.joint(joint.name), 1e-12, joint.name);
    }
    for (const SegmentSpec& segment : reference.segments) {
      testing::expect_near(world.com(segment.name), k * ref.com(segment.name), 1e-12, segment.name);
      EXPECT_NEAR(world.mass(segment.name), mass / 73.0 * ref.mass(segment.name), 1e-12);
    }
    for (const SiteSpec& site : reference.sites) {
      testing::expect_near(world.site(site.name), k * ref.site(site.name), 1e-12, site.name);
    }
    // Plausible proportions.
    EXPECT_NEAR(world.joint("hip_left").y(), 0.53 * stature, 0.02 * stature);
    EXPECT_NEAR(world.whole_body_com().y(), 0.563 * stature, 0.02 * stature);
    EXPECT_NEAR(world.site("head_vertex").y(), stature, 1e-12);
    EXPECT_EQ(spec.metadata.at("stature_m"), stature == 1.60 ? "1.6" : "1.95");
  }
}

TEST(HumanFigureScaling, FemaleFigureUsesTheFemaleTable) {
  const double stature = 1.65, mass = 60.0;
  const FigureSpec spec = build_human_figure({stature, mass, Sex::kFemale});
  const RestWorld world(spec);
  EXPECT_EQ(spec.metadata.at("sex"), "female");
  // de Leva's female fractions add up to 0.9999; the figure's masses add up to the body mass.
  EXPECT_NEAR(world.total_mass(), mass, 0.1);
  EXPECT_NEAR(world.total_mass(), mass, 1e-9);
  // Lengths: de Leva (1996) Table 4 female, reference stature 1.735 m (thigh 0.3685 m, shank
  // 0.4323 m, upper arm 0.2751 m, forearm 0.2643 m, foot 0.2283 m).
  const auto length = [&](double reference_m) { return reference_m / 1.735 * stature; };
  EXPECT_NEAR((world.joint("hip_left") - world.joint("knee_left")).norm(), length(0.3685), 1e-12);
  EXPECT_NEAR((world.joint("knee_left") - world.joint("ankle_left")).norm(), length(0.4323), 1e-12);
  EXPECT_NEAR((world.joint("shoulder_right") - world.joint("elbow_right")).norm(), length(0.2751),
              1e-12);
  EXPECT_NEAR((world.joint("elbow_right") - world.joint("wrist_right")).norm(), length(0.2643),
              1e-12);
  EXPECT_NEAR(world.site("left_toe_tip").z() - world.site("left_heel").z(), length(0.2283), 1e-12);
  // Masses: female fractions (thigh 0.1478, head 0.0668 less the neck's 0.010) of 0.9999.
  EXPECT_NEAR(world.mass("thigh_left"), 0.1478 / 0.9999 * mass, 1e-9);
  EXPECT_NEAR(world.mass("head"), (0.0668 - 0.010) / 0.9999 * mass, 1e-9);
  // Proportions. de Leva's female thigh is short (the table's quirk, kept as published), so the
  // hip lands at 0.501 H rather than Drillis & Contini's 0.530 H.
  EXPECT_NEAR(world.joint("hip_left").y(), 0.5006 * stature, 0.001 * stature);
  EXPECT_GT(world.joint("hip_left").y(), 0.49 * stature);
  EXPECT_LT(world.joint("hip_left").y(), 0.55 * stature);
  EXPECT_NEAR(world.whole_body_com().y(), 0.55 * stature, 0.03 * stature);
  // Heights in order up the body and down the arm.
  const std::vector<double> up_the_body = {world.joint("ankle_left").y(),
                                           world.joint("knee_left").y(),
                                           world.joint("hip_left").y(),
                                           world.joint("v1").y(),
                                           world.joint("v18").y(),
                                           world.joint("atlanto_axial").y(),
                                           world.joint("atlanto_occipital").y(),
                                           world.site("eyes_midpoint").y(),
                                           world.site("head_vertex").y()};
  for (std::size_t i = 1; i < up_the_body.size(); ++i) {
    EXPECT_LT(up_the_body[i - 1], up_the_body[i]) << i;
  }
  EXPECT_LT(world.site("left_fingertip").y(), world.joint("wrist_left").y());
  EXPECT_LT(world.joint("wrist_left").y(), world.joint("elbow_left").y());
  EXPECT_LT(world.joint("elbow_left").y(), world.joint("shoulder_left").y());
  EXPECT_NO_THROW(build_human_figure({1.75, 73.0, Sex::kFemale}));
}

struct BadParameters {
  HumanParameters params;
  std::string field;
  std::string problem;
};

TEST(HumanFigureParameters, OutOfRangeValuesThrowFieldError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::string stature = "must be between 1.0 and 2.3 m";
  const std::string mass = "must be between 25 and 250 kg";
  const BadParameters cases[] = {
      {{0.99, 73.0, Sex::kMale}, "stature_m", stature},
      {{2.31, 73.0, Sex::kMale}, "stature_m", stature},
      {{-1.75, 73.0, Sex::kFemale}, "stature_m", stature},
      {{nan, 73.0, Sex::kMale}, "stature_m", stature},
      {{inf, 73.0, Sex::kMale}, "stature_m", stature},
      {{1.75, 24.9, Sex::kMale}, "mass_kg", mass},
      {{1.75, 250.1, Sex::kFemale}, "mass_kg", mass},
      {{1.75, nan, Sex::kMale}, "mass_kg", mass},
      {{1.75, -inf, Sex::kMale}, "mass_kg", mass},
      {{1.75, 73.0, static_cast<Sex>(7)}, "sex", "unknown sex"},
  };
  for (const BadParameters& c : cases) {
    try {
      build_human_figure(c.params);
      ADD_FAILURE() << "no error for " << c.params.stature_m << " m, " << c.params.mass_kg << " kg";
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), c.field);
      EXPECT_EQ(e.problem(), c.problem);
    }
  }
  // The ends of the ranges are accepted.
  EXPECT_NO_THROW(build_human_figure({1.0, 25.0, Sex::kFemale}));
  EXPECT_NO_THROW(build_human_figure({2.3, 250.0, Sex::kMale}));
}

// ---- The committed file and the kinematic model ------------------------------------------------

TEST(HumanFigureFile, CommittedFileIsTheBuildersOutput) {
  const FigureSpec file =
      load_figure_file(std::string(STANCE_SOURCE_DIR) + "/server/figures/human.json");
  testing::expect_specs_near(build_human_figure({}), file, 1e-12);
}

TEST(HumanFigureModel, BuildsAValidModel) {
  for (const Sex sex : {Sex::kMale, Sex::kFemale}) {
    const Model model = build_model(build_human_figure({1.75, 73.0, sex}));
    EXPECT_EQ(model.nsegments(), 37);
    EXPECT_EQ(model.njoints(), 36);
    EXPECT_EQ(model.ndofs(), 88);
    EXPECT_NEAR(model.total_mass, 73.0, 1e-9);
    EXPECT_TRUE(model.find_dof("hip_left.flexion").has_value());
    EXPECT_TRUE(model.find_dof("v18.axial_rotation").has_value());
    ASSERT_GE(model.default_root_site, 0);
    EXPECT_EQ(model.site_names[static_cast<std::size_t>(model.default_root_site)], "left_ball");
  }
}

}  // namespace
}  // namespace stance
