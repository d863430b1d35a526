#pragma once
/// The Stance human figure: a 37-segment, 36-joint, 88-DOF Jack-like body (DOMAIN.md §3.2) built
/// for a given stature, body mass and sex by population scaling, as Jack did. Lengths come from de
/// Leva (1996) length fractions of the given sex and from the default figure's stature-fraction
/// estimates (torso, head, shoulders), masses from de Leva mass fractions times body mass with the
/// default figure's allocation rules; see anthropometric_tables.hpp for every number and its
/// source.
///
/// The result is a FigureSpec (plain data); `build_model` turns it into a Model. Rest pose = all
/// DOFs zero: standing, arms hanging with palms facing the thighs, feet flat under the hips. Every
/// segment frame is parallel to the world at rest and has its origin at the joint centre connecting
/// it to its parent (the pelvis: at MIDH, the hip-centre midpoint); world +Y up, +Z forward, +X the
/// figure's left, origin on the floor midway between the ankle joint centres.

#include "kinematics/figure_spec.hpp"

namespace stance {

/// Sex of the de Leva (1996) table the figure is scaled from.
enum class Sex {
  kMale,    ///< de Leva male columns (reference subject 1.741 m / 73.0 kg)
  kFemale,  ///< de Leva female columns (reference subject 1.735 m / 61.9 kg)
};

/// What the human figure is scaled to.
struct HumanParameters {
  double stature_m = 1.75;  ///< standing height, floor to vertex, m, in [1.0, 2.3]
  double mass_kg = 73.0;    ///< body mass, kg, in [25, 250]
  Sex sex = Sex::kMale;     ///< which de Leva table
};

/// Builds the human figure for `params`. With the defaults (male, 1.75 m, 73 kg) it reproduces the
/// project's default figure. Segment masses add up to `mass_kg` exactly (the fractions are
/// normalised by their sum, which is 1.0000 for men and 0.9999 for women in de Leva's table).
/// Throws FieldError(`stature_m`, "must be between 1.0 and 2.3 m"), FieldError(`mass_kg`, "must be
/// between 25 and 250 kg") for out-of-range or non-finite values, FieldError(`sex`, "unknown sex").
FigureSpec build_human_figure(const HumanParameters& params);

/// "male" or "female".
const char* sex_name(Sex sex);

}  // namespace stance
