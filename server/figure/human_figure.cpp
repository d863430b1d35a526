#include "figure/human_figure.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/check.hpp"
#include "figure/anthropometric_tables.hpp"

namespace stance {
namespace {

namespace anthro = anthropometry;

constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Vertebral segments bottom to top; vertebra k lies between joints v(k+1) and v(k+2).
constexpr std::array<std::string_view, anthro::kVertebralSegmentCount> kVertebraNames{
    "L5", "L4", "L3", "L2", "L1", "T12", "T11", "T10", "T9",
    "T8", "T7", "T6", "T5", "T4", "T3",  "T2",  "T1"};
/// Index of L3, the lowest vertebra of de Leva's middle trunk (navel ~ L3/L4).
constexpr int kFirstMiddleTrunkVertebra = 2;
/// Index of T9, the lowest vertebra of de Leva's upper trunk (xiphoid ~ T9/T10).
constexpr int kFirstUpperTrunkVertebra = 8;
/// Index of T4, which carries the chest site.
constexpr int kChestVertebra = 13;

enum class Side { kLeft, kRight };

/// "left" or "right".
std::string side_name(Side side) { return side == Side::kLeft ? "left" : "right"; }

/// A left-side world point moved to `side`: the right side is the mirror x -> -x.
Vec3 on_side(const Vec3& p_W_left, Side side) {
  return side == Side::kLeft ? p_W_left : Vec3(-p_W_left.x(), p_W_left.y(), p_W_left.z());
}

Vec3 to_vec3(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

Vec3 midpoint(const Vec3& a, const Vec3& b) { return 0.5 * (a + b); }

/// Shortest text that reads back as `value` ("1.75", "73").
std::string shortest_text(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

/// The DOFs of a midline joint, limits in radians, rest 0.
std::vector<DofSpec> midline_dofs(const anthro::MidlineJointLimits& limits) {
  std::vector<DofSpec> dofs;
  for (int i = 0; i < limits.dof_count; ++i) {
    const anthro::MidlineDofLimits& dof = limits.dofs[static_cast<std::size_t>(i)];
    dofs.push_back(DofSpec{std::string(dof.name), DofKind::kRotation, to_vec3(dof.axis),
                           dof.min_deg * kDegToRad, dof.max_deg * kDegToRad, 0.0});
  }
  return dofs;
}

/// The DOFs of limb joint type `joint` ("shoulder"...) on `side`, limits in radians, rest 0.
std::vector<DofSpec> limb_dofs(std::string_view joint, Side side) {
  for (const anthro::LimbJointLimits& limits : anthro::kLimbJointLimits) {
    if (limits.joint != joint) continue;
    std::vector<DofSpec> dofs;
    for (int i = 0; i < limits.dof_count; ++i) {
      const anthro::LimbDofLimits& dof = limits.dofs[static_cast<std::size_t>(i)];
      const auto& axis = side == Side::kLeft ? dof.axis_left : dof.axis_right;
      dofs.push_back(DofSpec{std::string(dof.name), DofKind::kRotation, to_vec3(axis),
                             dof.min_deg * kDegToRad, dof.max_deg * kDegToRad, 0.0});
    }
    return dofs;
  }
  STANCE_ASSERT(false && "limb joint type missing from kLimbJointLimits");
  return {};
}

/// Collects segments, joints and sites given by their world rest positions. All rest frames are
/// parallel to the world, so a position in a segment frame is the world position minus the
/// segment's origin, and a joint's offset is child origin minus parent origin.
class FigureAssembler {
 public:
  explicit FigureAssembler(FigureSpec& spec) : spec_(spec) {}

  /// The root segment, its frame origin and CM in world, mass in kg.
  void add_root(const std::string& segment, const Vec3& p_W_origin, double mass,
                const Vec3& p_W_com) {
    spec_.root_segment = segment;
    spec_.root_position = p_W_origin;
    spec_.root_orientation = Quat::Identity();
    add_segment(segment, p_W_origin, mass, p_W_com);
  }

  /// Joint `joint` at world point p_W_joint from `parent` (already added) to the new segment
  /// `child`, whose frame origin is the joint centre.
  void add_joint(const std::string& joint, const std::string& parent, const std::string& child,
                 const Vec3& p_W_joint, std::vector<DofSpec> dofs, double mass,
                 const Vec3& p_W_com) {
    spec_.joints.push_back(JointSpec{joint, parent, child, p_W_joint - origin(parent),
                                     Quat::Identity(), std::move(dofs)});
    add_segment(child, p_W_joint, mass, p_W_com);
  }

  /// Site `site` fixed to `segment` at world rest point p_W_site, orientation identity.
  void add_site(const std::string& site, const std::string& segment, const Vec3& p_W_site) {
    spec_.sites.push_back(SiteSpec{site, segment, p_W_site - origin(segment), Quat::Identity()});
  }

 private:
  void add_segment(const std::string& segment, const Vec3& p_W_origin, double mass,
                   const Vec3& p_W_com) {
    p_W_origin_[segment] = p_W_origin;
    spec_.segments.push_back(SegmentSpec{segment, mass, p_W_com - p_W_origin});
  }

  const Vec3& origin(const std::string& segment) const {
    const auto it = p_W_origin_.find(segment);
    STANCE_ASSERT(it != p_W_origin_.end());
    return it->second;
  }

  FigureSpec& spec_;
  std::map<std::string, Vec3> p_W_origin_;  ///< rest frame origin of each segment added, m
};

/// Throws FieldError for a parameter out of its range (NaN and infinities included).
void check_parameters(const HumanParameters& params) {
  if (!(std::isfinite(params.stature_m) && params.stature_m >= 1.0 && params.stature_m <= 2.3)) {
    throw FieldError("stature_m", "must be between 1.0 and 2.3 m");
  }
  if (!(std::isfinite(params.mass_kg) && params.mass_kg >= 25.0 && params.mass_kg <= 250.0)) {
    throw FieldError("mass_kg", "must be between 25 and 250 kg");
  }
  if (params.sex != Sex::kMale && params.sex != Sex::kFemale) {
    throw FieldError("sex", "unknown sex");
  }
}

}  // namespace

const char* sex_name(Sex sex) { return sex == Sex::kFemale ? "female" : "male"; }

FigureSpec build_human_figure(const HumanParameters& params) {
  check_parameters(params);
  const anthro::DeLevaTable& deleva =
      params.sex == Sex::kFemale ? anthro::kDeLevaFemale : anthro::kDeLevaMale;
  const anthro::DefaultFigureEstimates& est = anthro::kDefaultFigure;
  const anthro::DrillisContiniTable& dc = anthro::kDrillisContini;
  const anthro::FootGeometry& foot = anthro::kFootGeometry;
  const double stature = params.stature_m;
  // Metre estimates of the 1.75 m default figure scale with stature.
  const double scale = stature / est.reference_stature_m;
  // A de Leva length at this stature: the reference subject's length as a stature fraction.
  const auto length = [&](const anthro::DeLevaSegment& segment) {
    return segment.length_m / deleva.reference_stature_m * stature;
  };
  const Vec3 up = Vec3::UnitY();

  // ---- Mass fractions (of body mass), by the default figure's allocation rules ----
  std::map<std::string, double> fraction;
  fraction["pelvis"] = est.pelvis_share_of_lower_trunk * deleva.lower_trunk.mass_fraction;
  fraction["L5"] = est.l5_share_of_lower_trunk * deleva.lower_trunk.mass_fraction;
  fraction["L4"] = est.l4_share_of_lower_trunk * deleva.lower_trunk.mass_fraction;
  // Middle trunk to L3..T10 and upper trunk (less the clavicles) to T9..T1, by vertebral height.
  const auto share_by_height = [&](int first, int end, double trunk_fraction) {
    double total_height = 0.0;
    for (int k = first; k < end; ++k) total_height += est.vertebral_relative_heights[k];
    for (int k = first; k < end; ++k) {
      fraction[std::string(kVertebraNames[k])] =
          trunk_fraction * est.vertebral_relative_heights[k] / total_height;
    }
  };
  share_by_height(kFirstMiddleTrunkVertebra, kFirstUpperTrunkVertebra,
                  deleva.middle_trunk.mass_fraction);
  share_by_height(kFirstUpperTrunkVertebra, anthro::kVertebralSegmentCount,
                  deleva.upper_trunk.mass_fraction - 2.0 * est.clavicle_mass_fraction);
  fraction["neck"] = est.neck_mass_fraction;
  fraction["atlas"] = 0.0;
  fraction["head"] = deleva.head.mass_fraction - est.neck_mass_fraction;
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::string s = "_" + side_name(side);
    fraction["clavicle" + s] = est.clavicle_mass_fraction;
    fraction["upper_arm" + s] = deleva.upper_arm.mass_fraction;
    fraction["forearm" + s] = deleva.forearm.mass_fraction;
    fraction["hand" + s] = deleva.hand.mass_fraction;
    fraction["thigh" + s] = deleva.thigh.mass_fraction;
    fraction["shank" + s] = deleva.shank.mass_fraction;
    fraction["foot" + s] = (1.0 - est.toes_share_of_foot) * deleva.foot.mass_fraction;
    fraction["toes" + s] = est.toes_share_of_foot * deleva.foot.mass_fraction;
  }
  // Normalise so that the segments add up to the requested body mass exactly.
  double fraction_sum = 0.0;
  for (const auto& [name, f] : fraction) fraction_sum += f;
  const auto mass = [&](const std::string& segment) {
    return fraction.at(segment) / fraction_sum * params.mass_kg;
  };

  // ---- Legs (left side; the right is its mirror) ----
  const Vec3 p_W_ankle(est.hip_joint_lateral_m * scale, dc.ankle_height * stature, 0.0);
  const Vec3 p_W_knee = p_W_ankle + length(deleva.shank) * up;
  const Vec3 p_W_hip = p_W_knee + length(deleva.thigh) * up;
  const Vec3 p_W_midh(0.0, p_W_hip.y(), 0.0);
  const Vec3 p_W_thigh_com =
      p_W_hip - deleva.thigh.com_fraction_from_origin * length(deleva.thigh) * up;
  const Vec3 p_W_shank_com =
      p_W_knee - deleva.shank.com_fraction_from_origin * length(deleva.shank) * up;

  // ---- Foot: z of a point `along` foot lengths from the heel, the ankle at z = 0 ----
  const double foot_length = length(deleva.foot);
  const auto foot_z = [&](double along) {
    return (along - foot.ankle_joint_centre_along) * foot_length;
  };
  const double x_ankle = p_W_ankle.x();
  const double half_heel = 0.5 * foot.heel_breadth_of_length * foot_length;
  const double half_ball = 0.5 * dc.foot_breadth * stature;
  const Vec3 p_W_toe_joint(x_ankle, foot.toe_joint_height_m * scale,
                           foot_z(foot.toe_joint_axis_along));
  // Toes CM at 0.86 foot lengths; the rear-foot CM keeps the whole-foot CM at de Leva's.
  const double toes_share = est.toes_share_of_foot;
  const double z_toes_com = foot_z(est.toes_com_along);
  const double z_foot_com = foot_z(deleva.foot.com_fraction_from_origin);
  const Vec3 p_W_toes_com(x_ankle, est.toes_com_height_m * scale, z_toes_com);
  const Vec3 p_W_rear_foot_com(x_ankle, est.rear_foot_com_height_m * scale,
                               (z_foot_com - toes_share * z_toes_com) / (1.0 - toes_share));

  // ---- Arms ----
  const Vec3 p_W_sternoclavicular = to_vec3(est.sternoclavicular_left_m) * scale;
  const Vec3 p_W_shoulder(est.shoulder_joint_lateral_m * scale, est.shoulder_joint_height_m * scale,
                          0.0);
  const Vec3 p_W_elbow = p_W_shoulder - length(deleva.upper_arm) * up;
  const Vec3 p_W_wrist = p_W_elbow - length(deleva.forearm) * up;
  const Vec3 p_W_clavicle_com = midpoint(p_W_sternoclavicular, p_W_shoulder);
  const Vec3 p_W_upper_arm_com =
      p_W_shoulder - deleva.upper_arm.com_fraction_from_origin * length(deleva.upper_arm) * up;
  const Vec3 p_W_forearm_com =
      p_W_elbow - deleva.forearm.com_fraction_from_origin * length(deleva.forearm) * up;
  const Vec3 p_W_hand_com =
      p_W_wrist - deleva.hand.com_fraction_from_origin * length(deleva.hand) * up;
  const Vec3 p_W_palm = p_W_wrist - est.palm_along_hand * length(deleva.hand) * up;
  const Vec3 p_W_fingertip = p_W_wrist - length(deleva.hand_to_fingertip) * up;

  // ---- Spine: straight from L5/S1 to C7/T1, split by vertebral height ----
  std::array<Vec3, anthro::kVertebralSegmentCount + 1> p_W_vertebral_joint;
  p_W_vertebral_joint.front() =
      p_W_midh + Vec3(0.0, est.l5_s1_above_midh_m, -est.l5_s1_behind_midh_m) * scale;
  p_W_vertebral_joint.back() =
      Vec3(0.0, est.c7_t1_height_of_stature * stature, -est.c7_t1_behind_m * scale);
  {
    double total_height = 0.0;
    for (const double h : est.vertebral_relative_heights) total_height += h;
    const Vec3 spine = p_W_vertebral_joint.back() - p_W_vertebral_joint.front();
    double below = 0.0;
    for (int k = 1; k < anthro::kVertebralSegmentCount; ++k) {
      below += est.vertebral_relative_heights[k - 1];
      p_W_vertebral_joint[k] = p_W_vertebral_joint.front() + (below / total_height) * spine;
    }
  }
  const Vec3 anterior = est.vertebral_com_anterior_m * scale * Vec3::UnitZ();

  // ---- Neck and head ----
  const Vec3 p_W_atlanto_axial(0.0, est.atlanto_axial_height_m * scale,
                               -est.atlanto_axial_behind_m * scale);
  const Vec3 p_W_atlanto_occipital(0.0, est.atlanto_occipital_height_m * scale,
                                   -est.atlanto_occipital_behind_m * scale);
  const Vec3 p_W_vertex(0.0, dc.vertex_height * stature, 0.0);
  const Vec3 p_W_neck_com = midpoint(p_W_vertebral_joint.back(), p_W_atlanto_axial);
  const Vec3 p_W_head_com(
      0.0, p_W_vertex.y() - deleva.head.com_fraction_from_origin * length(deleva.head),
      est.head_com_anterior_m * scale);
  const Vec3 p_W_left_eye(est.eye_lateral_m * scale, dc.eye_height * stature,
                          est.eye_anterior_m * scale);

  // ---- Assemble: pelvis, spine, head, then each side's arm and leg ----
  FigureSpec spec;
  spec.name = "human";
  FigureAssembler figure(spec);
  figure.add_root("pelvis", p_W_midh, mass("pelvis"),
                  p_W_midh + est.pelvis_com_above_midh_m * scale * up);
  std::string parent = "pelvis";
  for (int k = 0; k < anthro::kVertebralSegmentCount; ++k) {
    const std::string child(kVertebraNames[k]);
    const Vec3 p_W_com = midpoint(p_W_vertebral_joint[k], p_W_vertebral_joint[k + 1]) + anterior;
    const anthro::MidlineJointLimits& limits = anthro::kVertebralJointLimits[k];
    figure.add_joint(std::string(limits.joint), parent, child, p_W_vertebral_joint[k],
                     midline_dofs(limits), mass(child), p_W_com);
    parent = child;
  }
  figure.add_joint(std::string(anthro::kVertebralJointLimits.back().joint), "T1", "neck",
                   p_W_vertebral_joint.back(), midline_dofs(anthro::kVertebralJointLimits.back()),
                   mass("neck"), p_W_neck_com);
  figure.add_joint(std::string(anthro::kHeadJointLimits[0].joint), "neck", "atlas",
                   p_W_atlanto_axial, midline_dofs(anthro::kHeadJointLimits[0]), mass("atlas"),
                   p_W_atlanto_axial);
  figure.add_joint(std::string(anthro::kHeadJointLimits[1].joint), "atlas", "head",
                   p_W_atlanto_occipital, midline_dofs(anthro::kHeadJointLimits[1]), mass("head"),
                   p_W_head_com);
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::string s = "_" + side_name(side);
    const auto add = [&](std::string_view type, const std::string& from, const std::string& to,
                         const Vec3& p_W_joint_left, const Vec3& p_W_com_left) {
      figure.add_joint(std::string(type) + s, from, to, on_side(p_W_joint_left, side),
                       limb_dofs(type, side), mass(to), on_side(p_W_com_left, side));
    };
    add("sternoclavicular", "T1", "clavicle" + s, p_W_sternoclavicular, p_W_clavicle_com);
    add("shoulder", "clavicle" + s, "upper_arm" + s, p_W_shoulder, p_W_upper_arm_com);
    add("elbow", "upper_arm" + s, "forearm" + s, p_W_elbow, p_W_forearm_com);
    add("wrist", "forearm" + s, "hand" + s, p_W_wrist, p_W_hand_com);
    add("hip", "pelvis", "thigh" + s, p_W_hip, p_W_thigh_com);
    add("knee", "thigh" + s, "shank" + s, p_W_knee, p_W_shank_com);
    add("ankle", "shank" + s, "foot" + s, p_W_ankle, p_W_rear_foot_com);
    add("toes", "foot" + s, "toes" + s, p_W_toe_joint, p_W_toes_com);
  }

  // ---- Sites ----
  figure.add_site("pelvis_centre", "pelvis", p_W_midh);
  figure.add_site(
      "chest", std::string(kVertebraNames[kChestVertebra]),
      midpoint(p_W_vertebral_joint[kChestVertebra], p_W_vertebral_joint[kChestVertebra + 1]) +
          est.chest_anterior_of_spine_m * scale * Vec3::UnitZ());
  figure.add_site("eyes_midpoint", "head", Vec3(0.0, p_W_left_eye.y(), p_W_left_eye.z()));
  figure.add_site("left_eye", "head", p_W_left_eye);
  figure.add_site("right_eye", "head", on_side(p_W_left_eye, Side::kRight));
  figure.add_site("head_vertex", "head", p_W_vertex);
  std::map<std::string, std::vector<std::string>> foot_contacts;
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::string s = side_name(side);
    const std::string foot_segment = "foot_" + s;
    const std::string toes_segment = "toes_" + s;
    // Sole points (y = 0 at rest); the medial side of the left foot is toward -x.
    const auto sole = [&](double x, double along) {
      return on_side(Vec3(x, 0.0, foot_z(along)), side);
    };
    figure.add_site(s + "_heel", foot_segment, sole(x_ankle, 0.0));
    figure.add_site(s + "_ball", foot_segment, sole(x_ankle, foot.toe_joint_axis_along));
    figure.add_site(s + "_ankle_floor", foot_segment, sole(x_ankle, foot.ankle_joint_centre_along));
    figure.add_site(s + "_heel_medial", foot_segment, sole(x_ankle - half_heel, 0.0));
    figure.add_site(s + "_heel_lateral", foot_segment, sole(x_ankle + half_heel, 0.0));
    figure.add_site(s + "_ball_medial", foot_segment,
                    sole(x_ankle - half_ball, foot.mtp1_medial_ball_along));
    figure.add_site(s + "_ball_lateral", foot_segment,
                    sole(x_ankle + half_ball, foot.mtp5_lateral_ball_along));
    figure.add_site(s + "_toe_tip", toes_segment, sole(x_ankle, foot.toe_tip_along));
    figure.add_site(s + "_toe_hallux", toes_segment,
                    sole(x_ankle - foot.hallux_tip_medial_m * scale, foot.toe_tip_along));
    figure.add_site(
        s + "_toe_lateral", toes_segment,
        sole(x_ankle + foot.toe_lateral_tip_lateral_m * scale, foot.toe_lateral_tip_along));
    figure.add_site(s + "_palm", "hand_" + s, on_side(p_W_palm, side));
    figure.add_site(s + "_fingertip", "hand_" + s, on_side(p_W_fingertip, side));
    // Contact points in order around the sole (a convex polygon).
    foot_contacts[s] = {s + "_heel_medial", s + "_heel_lateral", s + "_ball_lateral",
                        s + "_toe_lateral", s + "_toe_tip",      s + "_toe_hallux",
                        s + "_ball_medial"};
  }
  spec.default_root_site = "left_ball";

  // ---- Groups and provenance ----
  std::vector<std::string>& spine = spec.groups["spine_joints"];
  for (const anthro::MidlineJointLimits& limits : anthro::kVertebralJointLimits) {
    spine.emplace_back(limits.joint);
  }
  std::vector<std::string>& vertebrae = spec.groups["vertebral_segments"];
  for (const std::string_view name : kVertebraNames) vertebrae.emplace_back(name);
  spec.groups["head_joints"] = {"atlanto_axial", "atlanto_occipital"};
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::string s = side_name(side);
    spec.groups[s + "_leg"] = {"hip_" + s, "knee_" + s, "ankle_" + s};
    spec.groups[s + "_arm"] = {"sternoclavicular_" + s, "shoulder_" + s, "elbow_" + s,
                               "wrist_" + s};
    spec.groups[s + "_foot_contacts"] = foot_contacts[s];
  }
  spec.metadata["stature_m"] = shortest_text(params.stature_m);
  spec.metadata["mass_kg"] = shortest_text(params.mass_kg);
  spec.metadata["sex"] = sex_name(params.sex);
  spec.metadata["sources"] =
      "de Leva 1996 (J. Biomech. 29(9):1223-1230, Table 4) lengths, masses, CMs; Drillis & "
      "Contini 1966 heights, foot breadth; AAOS 1965 limb ranges; White & Panjabi 1990 spine and "
      "head ranges; Neumann 2010 sternoclavicular ranges; Stance estimates for placements, mass "
      "allocation and foot geometry";
  return spec;
}

}  // namespace stance
