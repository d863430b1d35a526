#pragma once
/// The published body-dimension and joint-range tables the human-figure builder uses, copied into
/// the project as constants so that nothing reads a data file at build or run time. Each table
/// names its source (author, year, title, table) and how far it can be trusted. Units are as in the
/// sources: metres, kilograms, degrees, and dimensionless fractions named after what they are a
/// fraction of. World frame of every position: +Y up, +Z forward, +X the figure's left, origin on
/// the floor midway between the ankle joint centres, rest pose (all DOFs zero).

#include <array>
#include <string_view>

namespace stance::anthropometry {

// ---- de Leva (1996) -----------------------------------------------------------------------------

/// One segment row of de Leva's Table 4 for one sex.
struct DeLevaSegment {
  double length_m;                  ///< mean origin-to-other length of the reference subject, m
  double mass_fraction;             ///< segment mass / body mass
  double com_fraction_from_origin;  ///< CM distance from the origin landmark / length
};

/// The rows of de Leva's Table 4 the builder uses, for one sex. Landmarks (origin -> other):
/// VERT vertex, MIDG mid-gonion, SUPR suprasternale, XYPH xiphion, OMPH omphalion, MIDH midpoint of
/// the hip joint centres, SJC/EJC/WJC/HJC/KJC shoulder/elbow/wrist/hip/knee joint centres, MET3
/// 3rd metacarpale, DAC3 tip of the middle finger, LMAL lateral malleolus, HEEL pternion, TTIP tip
/// of the longest toe. A length as a fraction of stature is `length_m / reference_stature_m`.
/// Radii of gyration are not copied: a FigureSpec carries no inertia.
struct DeLevaTable {
  double reference_stature_m;       ///< stature of the reference subject, m
  double reference_mass_kg;         ///< body mass of the reference subject, kg
  DeLevaSegment head;               ///< VERT -> MIDG (head plus neck)
  DeLevaSegment trunk;              ///< SUPR -> MIDH (= upper + middle + lower trunk)
  DeLevaSegment upper_trunk;        ///< SUPR -> XYPH
  DeLevaSegment middle_trunk;       ///< XYPH -> OMPH
  DeLevaSegment lower_trunk;        ///< OMPH -> MIDH
  DeLevaSegment upper_arm;          ///< SJC -> EJC
  DeLevaSegment forearm;            ///< EJC -> WJC
  DeLevaSegment hand;               ///< WJC -> MET3
  DeLevaSegment hand_to_fingertip;  ///< WJC -> DAC3 (alternate definition; same mass as hand)
  DeLevaSegment thigh;              ///< HJC -> KJC
  DeLevaSegment shank;              ///< KJC -> LMAL
  DeLevaSegment foot;               ///< HEEL -> TTIP
};

/// Source: de Leva P. (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
/// J. Biomech. 29(9):1223-1230, Table 4 (main segment definitions; hand WJC-DAC3 from the
/// alternate definitions at the bottom of the table), male columns. It adjusts the data of
/// Zatsiorsky V.M., Seluyanov V.N., Chugunova L.G. (1990), "Methods of determining
/// mass-inertial characteristics of human body segments". Confidence: high (every number checked
/// against a public transcription of Table 4). Reference subject 1.741 m / 73.0 kg.
inline constexpr DeLevaTable kDeLevaMale{
    .reference_stature_m = 1.741,
    .reference_mass_kg = 73.0,
    .head = {0.2033, 0.0694, 0.5976},
    .trunk = {0.5319, 0.4346, 0.4486},
    .upper_trunk = {0.1707, 0.1596, 0.2999},
    .middle_trunk = {0.2155, 0.1633, 0.4502},
    .lower_trunk = {0.1457, 0.1117, 0.6115},
    .upper_arm = {0.2817, 0.0271, 0.5772},
    .forearm = {0.2689, 0.0162, 0.4574},
    .hand = {0.0862, 0.0061, 0.79},
    .hand_to_fingertip = {0.1879, 0.0061, 0.3624},
    .thigh = {0.4222, 0.1416, 0.4095},
    .shank = {0.434, 0.0433, 0.4459},
    .foot = {0.2581, 0.0137, 0.4415},
};

/// Source: de Leva P. (1996), as for kDeLevaMale, female columns. Confidence: high. Reference
/// subject 1.735 m / 61.9 kg. Two quirks of the table, kept as published: the female shank
/// (0.4323 m) is almost as long as the male one while the thigh is much shorter, and the mass
/// fractions add up to 0.9999.
inline constexpr DeLevaTable kDeLevaFemale{
    .reference_stature_m = 1.735,
    .reference_mass_kg = 61.9,
    .head = {0.2002, 0.0668, 0.5894},
    .trunk = {0.5293, 0.4257, 0.4151},
    .upper_trunk = {0.1425, 0.1545, 0.2077},
    .middle_trunk = {0.2053, 0.1465, 0.4512},
    .lower_trunk = {0.1815, 0.1247, 0.492},
    .upper_arm = {0.2751, 0.0255, 0.5754},
    .forearm = {0.2643, 0.0138, 0.4559},
    .hand = {0.078, 0.0056, 0.7474},
    .hand_to_fingertip = {0.1701, 0.0056, 0.3427},
    .thigh = {0.3685, 0.1478, 0.3612},
    .shank = {0.4323, 0.0481, 0.4416},
    .foot = {0.2283, 0.0129, 0.4014},
};

/// True when the three trunk sub-regions add up to the whole trunk's mass fraction.
constexpr bool trunk_subdivision_consistent(const DeLevaTable& t) {
  const double sum =
      t.upper_trunk.mass_fraction + t.middle_trunk.mass_fraction + t.lower_trunk.mass_fraction;
  return sum - t.trunk.mass_fraction < 1e-9 && t.trunk.mass_fraction - sum < 1e-9;
}
static_assert(trunk_subdivision_consistent(kDeLevaMale));
static_assert(trunk_subdivision_consistent(kDeLevaFemale));

// ---- Drillis & Contini (1966) -------------------------------------------------------------------

/// Landmark heights and segment dimensions as fractions of stature (surface landmarks, standing).
struct DrillisContiniTable {
  double vertex_height;    ///< top of the head
  double eye_height;       ///< eyes
  double shoulder_height;  ///< acromion (not used for the joint centre; see the estimates)
  double wrist_height;     ///< wrist (consistency check of the arm lengths)
  double hip_height;       ///< hip (consistency check of the leg lengths)
  double ankle_height;     ///< ankle joint centre above the floor
  double foot_length;      ///< foot length (de Leva's HEEL-TTIP is used instead)
  double foot_breadth;     ///< foot breadth across the metatarsal heads
};

/// Source: Drillis R., Contini R. (1966), "Body segment parameters", Report 1166-03, Office of
/// Vocational Rehabilitation, New York University School of Engineering and Science; as reproduced
/// in Winter D.A. (2009), "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley,
/// Fig. 4.1. Confidence: high (checked against a public transcription of Winter's proportions).
inline constexpr DrillisContiniTable kDrillisContini{
    .vertex_height = 1.0,
    .eye_height = 0.936,
    .shoulder_height = 0.818,
    .wrist_height = 0.485,
    .hip_height = 0.530,
    .ankle_height = 0.039,
    .foot_length = 0.152,
    .foot_breadth = 0.055,
};

// ---- Foot geometry ------------------------------------------------------------------------------

/// Positions along and across the foot. "Along" fractions are of de Leva's HEEL-TTIP foot length,
/// measured forward from the heel; metre values are those of the 1.75 m default figure and are
/// scaled with stature.
struct FootGeometry {
  double ankle_joint_centre_along;   ///< ankle joint centre (its projection on the sole)
  double toe_joint_axis_along;       ///< metatarsophalangeal axis (toe joint centre, ball site)
  double mtp5_lateral_ball_along;    ///< 5th metatarsal head (lateral ball corner)
  double mtp1_medial_ball_along;     ///< 1st metatarsal head (medial ball corner)
  double toe_tip_along;              ///< tip of the longest toe (= de Leva's TTIP)
  double toe_lateral_tip_along;      ///< tip of the 5th toe (lateral toe corner)
  double heel_breadth_of_length;     ///< heel breadth / foot length
  double toe_joint_height_m;         ///< toe joint axis above the floor, m at 1.75 m
  double hallux_tip_medial_m;        ///< hallux tip medial of the ankle line, m at 1.75 m
  double toe_lateral_tip_lateral_m;  ///< 5th-toe tip lateral of the ankle line, m at 1.75 m
};

/// Source: estimate (this project's; Stance data README "Foot geometry"), built on Drillis &
/// Contini (1966) foot breadth and ankle height and de Leva (1996) foot length. The ankle at 0.19
/// foot lengths fits Dempster's foot CM midway between malleolus and 2nd metatarsal head together
/// with de Leva's CM at 0.44; the ball at 0.73 (MTP1) / 0.635 (MTP5) follows the shoe-last
/// convention of about 72-73 % / 63-64 % (not re-checked). The 5th-toe tip at 0.82 foot lengths,
/// 0.030 m lateral, and the hallux tip 0.025 m medial are read back from the default figure's
/// support polygon. Confidence: medium-low.
inline constexpr FootGeometry kFootGeometry{
    .ankle_joint_centre_along = 0.19,
    .toe_joint_axis_along = 0.6825,
    .mtp5_lateral_ball_along = 0.635,
    .mtp1_medial_ball_along = 0.73,
    .toe_tip_along = 1.0,
    .toe_lateral_tip_along = 0.82,
    .heel_breadth_of_length = 0.25,
    .toe_joint_height_m = 0.02,
    .hallux_tip_medial_m = 0.025,
    .toe_lateral_tip_lateral_m = 0.030,
};

// ---- Default-figure placements and mass allocation ----------------------------------------------

/// Number of vertebral segments (L5 .. T1, bottom to top).
inline constexpr int kVertebralSegmentCount = 17;

/// Placements of the 1.75 m default figure that no table gives, in metres at that stature (the
/// builder scales them by stature / reference_stature_m), plus the mass-allocation rules.
struct DefaultFigureEstimates {
  double reference_stature_m;                     ///< stature the metre values below belong to, m
  double hip_joint_lateral_m;                     ///< hip joint centres at +-x, m
  double shoulder_joint_lateral_m;                ///< shoulder joint centres at +-x, m
  double shoulder_joint_height_m;                 ///< shoulder joint centre height, m (z = 0)
  std::array<double, 3> sternoclavicular_left_m;  ///< left SC joint (x, y, z), m
  double l5_s1_above_midh_m;                      ///< L5/S1 joint above MIDH, m
  double l5_s1_behind_midh_m;                     ///< L5/S1 joint behind MIDH, m
  double c7_t1_height_of_stature;                 ///< C7/T1 joint height / stature
  double c7_t1_behind_m;                          ///< C7/T1 joint behind the world origin, m
  double atlanto_axial_height_m;                  ///< C1/C2 joint height, m
  double atlanto_axial_behind_m;                  ///< C1/C2 joint behind the origin, m
  double atlanto_occipital_height_m;              ///< Occ/C1 joint height, m
  double atlanto_occipital_behind_m;              ///< Occ/C1 joint behind the origin, m
  /// Relative heights (vertebral body plus disc) of L5 .. T1, bottom to top; the straight spine
  /// from L5/S1 to C7/T1 is split in these proportions.
  std::array<double, kVertebralSegmentCount> vertebral_relative_heights;
  double pelvis_com_above_midh_m;      ///< pelvis CM above MIDH, m
  double vertebral_com_anterior_m;     ///< vertebral CM anterior of its joints' midpoint, m
  double head_com_anterior_m;          ///< head CM z, m (height from de Leva)
  double rear_foot_com_height_m;       ///< rear-foot CM height, m
  double toes_com_height_m;            ///< toes CM height, m
  double toes_com_along;               ///< toes CM along the foot (fraction of length from heel)
  double eye_anterior_m;               ///< eyes z, m (height from Drillis & Contini)
  double eye_lateral_m;                ///< eyes at +-x, m
  double chest_anterior_of_spine_m;    ///< chest (sternum front) site anterior of the spine, m
  double palm_along_hand;              ///< palm centre along WJC -> MET3 (fraction)
  double pelvis_share_of_lower_trunk;  ///< pelvis mass / de Leva lower-trunk mass
  double l5_share_of_lower_trunk;      ///< L5 mass / lower-trunk mass
  double l4_share_of_lower_trunk;      ///< L4 mass / lower-trunk mass
  double clavicle_mass_fraction;       ///< each clavicle's mass / body mass (from upper trunk)
  double neck_mass_fraction;           ///< neck mass / body mass (from de Leva's head)
  double toes_share_of_foot;           ///< toes mass / foot mass
};

/// Source: estimate (this project's default adult male, 1.75 m / 73 kg; Stance data README "How
/// the default_figure was built" and `default_figure.allocation_rules_estimate`), built from de
/// Leva (1996) and Drillis & Contini (1966). Allocation rules: pelvis = 0.50 x lower trunk, L5 and
/// L4 = 0.25 x lower trunk each (navel ~ L3/L4); T10..L3 share the middle trunk by vertebral height
/// (xiphoid ~ T9/T10); each clavicle takes 0.010 of body mass from the upper trunk and T1..T9 share
/// the rest by height; the neck (C2-C7 lumped) takes 0.010 of body mass from de Leva's head; toes
/// = 0.15 x foot mass at 0.86 foot lengths, the rear-foot CM moved back so that the whole-foot CM
/// stays at de Leva's; vertebral CMs at their joints' midpoint, 0.05 m anterior. The palm at
/// half the hand length, the neck CM midway between C7/T1 and C1/C2, the clavicle CM midway
/// between its joints, and the chest site are read back from the default figure or the site
/// list. Confidence: medium (self-consistent, but many placements are estimates).
inline constexpr DefaultFigureEstimates kDefaultFigure{
    .reference_stature_m = 1.75,
    .hip_joint_lateral_m = 0.088,
    .shoulder_joint_lateral_m = 0.19,
    .shoulder_joint_height_m = 1.40,
    .sternoclavicular_left_m = {0.02, 1.43, 0.06},
    .l5_s1_above_midh_m = 0.06,
    .l5_s1_behind_midh_m = 0.03,
    .c7_t1_height_of_stature = 0.851,
    .c7_t1_behind_m = 0.045,
    .atlanto_axial_height_m = 1.585,
    .atlanto_axial_behind_m = 0.015,
    .atlanto_occipital_height_m = 1.600,
    .atlanto_occipital_behind_m = 0.01,
    .vertebral_relative_heights = {36, 37, 37, 36, 34, 31, 29, 27, 26, 26, 25, 24, 23, 22, 22, 22,
                                   21},
    .pelvis_com_above_midh_m = 0.03,
    .vertebral_com_anterior_m = 0.05,
    .head_com_anterior_m = 0.01,
    .rear_foot_com_height_m = 0.035,
    .toes_com_height_m = 0.012,
    .toes_com_along = 0.86,
    .eye_anterior_m = 0.085,
    .eye_lateral_m = 0.032,
    .chest_anterior_of_spine_m = 0.10,
    .palm_along_hand = 0.5,
    .pelvis_share_of_lower_trunk = 0.50,
    .l5_share_of_lower_trunk = 0.25,
    .l4_share_of_lower_trunk = 0.25,
    .clavicle_mass_fraction = 0.010,
    .neck_mass_fraction = 0.010,
    .toes_share_of_foot = 0.15,
};

// ---- Joint ranges -------------------------------------------------------------------------------

/// One DOF of a limb joint: axes for the left and the right side (the right axis is the mirror
/// (x, -y, -z) of the left, so one anatomical motion is positive on both sides).
struct LimbDofLimits {
  std::string_view name;             ///< DOF name, e.g. "flexion"
  std::array<double, 3> axis_left;   ///< unit rotation axis in the parent frame, left side
  std::array<double, 3> axis_right;  ///< unit rotation axis in the parent frame, right side
  double min_deg;                    ///< lower limit, deg
  double max_deg;                    ///< upper limit, deg
};

/// A limb joint type (one per side in the figure) and its ordered DOFs, R = R(dof1) R(dof2)...
struct LimbJointLimits {
  std::string_view joint;  ///< joint type, e.g. "shoulder"; the figure appends "_left"/"_right"
  int dof_count;           ///< number of used entries of `dofs`
  std::array<LimbDofLimits, 3> dofs;  ///< DOFs in order
};

/// Source: American Academy of Orthopaedic Surgeons (1965), "Joint Motion: Method of Measuring and
/// Recording", AAOS, Chicago; the same normative values in Greene W.B., Heckman J.D. (eds.) (1994),
/// "The Clinical Measurement of Joint Motion", AAOS. Confidence: high for the main values
/// (recalled, widely reproduced textbook values); estimates: the shoulder adduction limit (-30 deg)
/// and the choice of zero of each joint. Sternoclavicular: Neumann D.A. (2010), "Kinesiology of
/// the Musculoskeletal System", 2nd ed., Mosby, approximate values recalled; confidence
/// low-medium (estimate). Axes, signs and DOF order: Stance joint_limits.json `limb_joints`.
/// Parent -> child: sternoclavicular T1 -> clavicle, shoulder clavicle -> upper_arm, elbow
/// upper_arm -> forearm, wrist forearm -> hand (forearm pronation placed at the wrist), hip pelvis
/// -> thigh, knee thigh -> shank, ankle shank -> foot (talocrural and subtalar lumped), toes foot
/// -> toes (one axis through the MTP joints, 1st MTP limits).
inline constexpr std::array<LimbJointLimits, 8> kLimbJointLimits{{
    {"sternoclavicular",
     2,
     {{{"elevation", {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, -10.0, 45.0},
       {"protraction", {0.0, -1.0, 0.0}, {0.0, 1.0, 0.0}, -25.0, 25.0}}}},
    {"shoulder",
     3,
     {{{"flexion", {-1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, -60.0, 180.0},
       {"abduction", {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, -30.0, 180.0},
       {"internal_rotation", {0.0, -1.0, 0.0}, {0.0, 1.0, 0.0}, -90.0, 70.0}}}},
    {"elbow", 1, {{{"flexion", {-1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, 0.0, 150.0}}}},
    {"wrist",
     3,
     {{{"pronation", {0.0, -1.0, 0.0}, {0.0, 1.0, 0.0}, -80.0, 80.0},
       {"flexion", {0.0, 0.0, -1.0}, {0.0, 0.0, 1.0}, -70.0, 80.0},
       {"radial_deviation", {-1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, -30.0, 20.0}}}},
    {"hip",
     3,
     {{{"flexion", {-1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, -30.0, 120.0},
       {"abduction", {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, -30.0, 45.0},
       {"internal_rotation", {0.0, -1.0, 0.0}, {0.0, 1.0, 0.0}, -45.0, 45.0}}}},
    {"knee", 1, {{{"flexion", {1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.0, 135.0}}}},
    {"ankle",
     2,
     {{{"dorsiflexion", {-1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, -50.0, 20.0},
       {"inversion", {0.0, 0.0, -1.0}, {0.0, 0.0, 1.0}, -15.0, 35.0}}}},
    {"toes", 1, {{{"extension", {-1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}, -45.0, 70.0}}}},
}};

/// One DOF of a midline (vertebral or head) joint.
struct MidlineDofLimits {
  std::string_view name;       ///< DOF name, e.g. "lateral_bend"
  std::array<double, 3> axis;  ///< unit rotation axis in the parent frame
  double min_deg;              ///< lower limit, deg
  double max_deg;              ///< upper limit, deg
};

/// A midline joint and its ordered DOFs.
struct MidlineJointLimits {
  std::string_view joint;                ///< joint name, e.g. "v1"
  std::string_view level;                ///< anatomical level, e.g. "L5-S1"
  int dof_count;                         ///< number of used entries of `dofs`
  std::array<MidlineDofLimits, 3> dofs;  ///< DOFs in order
};

/// Vertebral joints v1 (L5-S1, pelvis -> L5) .. v17 (T1-T2, T2 -> T1) and v18 (C7-T1, T1 -> neck,
/// the lumped neck base: C1-C2 flexion/extension and lateral bend, all motions of C2-C3 .. C7-T1,
/// Occ-C1 lateral bend and axial rotation). DOFs flexion (+X), lateral_bend (-Z), axial_rotation
/// (+Y). Source: White A.A., Panjabi M.M. (1990), "Clinical Biomechanics of the Spine", 2nd ed.,
/// J.B. Lippincott (1st ed. 1978), representative values of the per-level range-of-rotation
/// tables (recalled, not re-checked); the flexion/extension split of the combined value (flexion
/// share Occ-C1 0.4, C1-C2..C7-T1 0.5, T1-T2..T11-T12 0.6, T12-L1..L4-L5 0.7, L5-S1 0.6) and the
/// v18 lumping are estimates. Confidence: medium. Per-level sums exceed the AAOS regional totals
/// (thoracolumbar lateral bend 107 deg against 35); the Monheit distribution uses only ratios.
inline constexpr std::array<MidlineJointLimits, 18> kVertebralJointLimits{{
    {"v1",
     "L5-S1",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -6.8, 10.2},
       {"lateral_bend", {0.0, 0.0, -1.0}, -3.0, 3.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -1.0, 1.0}}}},
    {"v2",
     "L4-L5",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -4.8, 11.2},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v3",
     "L3-L4",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -4.5, 10.5},
       {"lateral_bend", {0.0, 0.0, -1.0}, -8.0, 8.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v4",
     "L2-L3",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -4.2, 9.8},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v5",
     "L1-L2",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -3.6, 8.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v6",
     "T12-L1",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -3.6, 8.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -8.0, 8.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v7",
     "T11-T12",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -4.8, 7.2},
       {"lateral_bend", {0.0, 0.0, -1.0}, -9.0, 9.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v8",
     "T10-T11",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -3.6, 5.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -7.0, 7.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -2.0, 2.0}}}},
    {"v9",
     "T9-T10",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -2.4, 3.6},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -4.0, 4.0}}}},
    {"v10",
     "T8-T9",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -2.4, 3.6},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -7.0, 7.0}}}},
    {"v11",
     "T7-T8",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -2.4, 3.6},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -8.0, 8.0}}}},
    {"v12",
     "T6-T7",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -2.0, 3.0},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -8.0, 8.0}}}},
    {"v13",
     "T5-T6",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -1.6, 2.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -8.0, 8.0}}}},
    {"v14",
     "T4-T5",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -1.6, 2.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -8.0, 8.0}}}},
    {"v15",
     "T3-T4",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -1.6, 2.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -8.0, 8.0}}}},
    {"v16",
     "T2-T3",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -1.6, 2.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -8.0, 8.0}}}},
    {"v17",
     "T1-T2",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -1.6, 2.4},
       {"lateral_bend", {0.0, 0.0, -1.0}, -6.0, 6.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -9.0, 9.0}}}},
    {"v18",
     "C7-T1",
     3,
     {{{"flexion", {1.0, 0.0, 0.0}, -55.5, 55.5},
       {"lateral_bend", {0.0, 0.0, -1.0}, -61.0, 61.0},
       {"axial_rotation", {0.0, 1.0, 0.0}, -37.0, 37.0}}}},
}};

/// Head joints: atlanto_axial (C1-C2, neck -> atlas, the massless ~0.015 m atlas) axial rotation
/// +-40 deg; atlanto_occipital (Occ-C1, atlas -> head) flexion +10 / extension -15 deg (25 deg
/// combined). Source: White A.A., Panjabi M.M. (1990), "Clinical Biomechanics of the Spine", 2nd
/// ed., J.B. Lippincott; the flexion/extension split is an estimate. Confidence: medium.
inline constexpr std::array<MidlineJointLimits, 2> kHeadJointLimits{{
    {"atlanto_axial", "C1-C2", 1, {{{"axial_rotation", {0.0, 1.0, 0.0}, -40.0, 40.0}}}},
    {"atlanto_occipital", "Occ-C1", 1, {{{"flexion", {1.0, 0.0, 0.0}, -15.0, 10.0}}}},
}};

}  // namespace stance::anthropometry
