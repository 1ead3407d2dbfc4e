#pragma once
// Gravitational softening: the cubic-spline softened point mass of Monaghan & Lattanzio (1985)
// in the form of GADGET-2 (Springel 2005, eqs. 4-5 and the force-kernel code): the density of a
// softened particle is the M4 spline W(r, h) with support h = 2.8 eps, so that the potential at
// r = 0 equals that of a Plummer sphere of scale eps (-G m / eps), and the force is exactly
// Newtonian for r >= h. The per-pair softening is max(eps_i, eps_j).
#include <cmath>

#include "core/units.hpp"

namespace isph::gravity {

inline constexpr double kSplineSupport = 2.8;  // h = 2.8 eps (Plummer-equivalent eps)

// Force and potential factors of a unit mass at distance r with spline support h:
// acceleration = -G m f * (x_target - x_source), potential = G m phi (phi < 0).
template <class T>
struct SplineFactorsT {
  T f;    // ~ 1 / r^3 for r >= h
  T phi;  // ~ -1 / r for r >= h
};
using SplineFactors = SplineFactorsT<double>;

// Branch-free (both pieces are evaluated and one is selected), so that the tree's particle
// loops vectorise; r = 0 gives the finite central values. T = float for the tree's
// single-precision evaluation (TreeParams::single_precision).
template <class T>
inline SplineFactorsT<T> spline_softened(T r, T h) {
  const T ir = T(1) / r;
  const T ih = T(1) / h, u = r * ih, u2 = u * u;
  const T ih3 = ih * ih * ih;
  const T iu = T(1) / u;
  const T f_in = ih3 * (T(10.666666666667) + u2 * (T(32.0) * u - T(38.4)));
  const T p_in = ih * (T(-2.8) + u2 * (T(5.333333333333) + u2 * (T(6.4) * u - T(9.6))));
  const T f_mid = ih3 * (T(21.333333333333) - T(48.0) * u + T(38.4) * u2 - T(10.666666666667) * u2 * u -
                         T(0.066666666667) * iu * iu * iu);
  const T p_mid = ih * (T(-3.2) + T(0.066666666667) * iu +
                        u2 * (T(10.666666666667) + u * (T(-16.0) + u * (T(9.6) - T(2.133333333333) * u))));
  const bool newton = r >= h, inner = u < T(0.5);
  return {newton ? ir * ir * ir : (inner ? f_in : f_mid), newton ? -ir : (inner ? p_in : p_mid)};
}

// The softening rule of Sect. 3 of the paper: eps_i = 15 kpc (m_i / 6.2e8 Msun)^(1/3) (physical
// kpc and Msun, no h). The mass is in code units of `units` and so is the result (for GADGET
// units, kpc/h and 1e10 Msun/h, the h factors follow from the UnitSystem). Throws for the
// dimensionless unit system, where kpc and Msun have no meaning.
double mass_scaled_softening(double mass_code, const UnitSystem& units);

}  // namespace isph::gravity
