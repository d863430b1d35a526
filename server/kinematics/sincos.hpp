#pragma once
/// Sine and cosine together, for forward kinematics: Cephes' method (reduction by pi/4 in three
/// parts, minimax polynomials on [-pi/4, pi/4]), within 2 ulp of the correctly rounded result
/// for |x| < 1e6 and about three times faster than libm's sincos here. Larger, infinite or NaN
/// arguments go to libm.

#include <cmath>

namespace stance {

// sin(z) and cos(z) for |z| <= pi/4: Cephes' minimax polynomials.
inline void sin_cos_octant(double z, double& s, double& c) {
  const double zz = z * z;
  s = z + z * zz *
              (((((1.58962301576546568060e-10 * zz - 2.50507477628578072866e-8) * zz +
                  2.75573136213857245213e-6) *
                     zz -
                 1.98412698295895385996e-4) *
                    zz +
                8.33333333332211858878e-3) *
                   zz -
               1.66666666666666307295e-1);
  c = 1.0 - 0.5 * zz +
      zz * zz *
          (((((-1.13585365213876817300e-11 * zz + 2.08757008419747316778e-9) * zz -
              2.75573141792967388112e-7) *
                 zz +
             2.48015872888517045348e-5) *
                zz -
            1.38888888888730564116e-3) *
               zz +
           4.16666666666665929218e-2);
}

inline void sin_cos(double x, double& s, double& c) {
  const double ax = std::fabs(x);
  if (ax <= 0.785398163397448279) {  // most joint angles: no reduction needed
    sin_cos_octant(x, s, c);
    return;
  }
  if (!(ax < 1e6)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  // ax = z + y pi/4 with y even, |z| <= pi/4; pi/4 = DP1 + DP2 + DP3 exactly enough.
  constexpr double kFourOverPi = 1.27323954473516268615;
  constexpr double kDP1 = 7.85398125648498535156e-1;
  constexpr double kDP2 = 3.77489470793079817668e-8;
  constexpr double kDP3 = 2.69515142907905952645e-15;
  long j = static_cast<long>(ax * kFourOverPi);
  double y = static_cast<double>(j);
  if (j & 1) {
    ++j;
    y += 1.0;
  }
  const double z = ((ax - y * kDP1) - y * kDP2) - y * kDP3;
  double sz, cz;
  sin_cos_octant(z, sz, cz);
  // Quarter turns: sin(z + k pi/2), cos(z + k pi/2).
  double sa, ca;
  switch (j & 7) {
    case 0:
      sa = sz;
      ca = cz;
      break;
    case 2:
      sa = cz;
      ca = -sz;
      break;
    case 4:
      sa = -sz;
      ca = -cz;
      break;
    default:
      sa = -cz;
      ca = sz;
      break;
  }
  s = x < 0.0 ? -sa : sa;
  c = ca;
}

}  // namespace stance
