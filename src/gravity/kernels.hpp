#pragma once
// Radial Green's functions of the gravity solvers and their derivatives, for the multipole
// expansion of tree nodes (tree_gravity.cpp). For phi(r) = -G g(r) per unit mass, with
// g1 = g'/r, g2 = g1'/r, g3 = g2'/r the expansion of sum_j m_j g(|d - s_j|) about the centre of
// mass (d = x_target - com, S = sum m s s^T) is, to second order,
//   Phi = -G [M g + (tr S g1 + d.S.d g2) / 2]
//   a   =  G [M g1 d + (tr S g2 d + 2 g2 S d + g3 (d.S.d) d) / 2].
#include <cmath>
#include <numbers>
#include <vector>

namespace isph::gravity::detail {

template <class T>
struct RadialT {
  T g, g1, g2, g3;
};
using Radial = RadialT<double>;

// Newtonian 1/r (T = float: the tree's single-precision evaluation).
template <class T>
inline RadialT<T> newtonian(T r) {
  const T ir = T(1) / r, ir2 = ir * ir, ir3 = ir2 * ir;
  return {ir, -ir3, T(3) * ir3 * ir2, T(-15) * ir3 * ir2 * ir2};
}

// TreePM short range (Springel 2005, eq. 20): g = erfc(r / 2 r_s) / r.
// With E = erfc(r / 2 r_s), e = exp(-r^2 / 4 r_s^2), c = 1 / (r_s sqrt(pi)), b = 1 / (2 r_s^2):
//   g1 = -E/r^3 - c e/r^2,  g2 = 3E/r^5 + 3 c e/r^4 + c b e/r^2,
//   g3 = -15E/r^7 - 15 c e/r^6 - 5 c b e/r^4 - c b^2 e/r^2.
inline Radial truncated_from(double r, double rs, double E, double e) {
  const double c = 1.0 / (rs * std::sqrt(std::numbers::pi)), b = 0.5 / (rs * rs);
  const double ir = 1.0 / r, ir2 = ir * ir;
  const double ce = c * e;
  return {E * ir, -E * ir2 * ir - ce * ir2,
          3 * E * ir2 * ir2 * ir + 3 * ce * ir2 * ir2 + ce * b * ir2,
          -15 * E * ir2 * ir2 * ir2 * ir - 15 * ce * ir2 * ir2 * ir2 - 5 * ce * b * ir2 * ir2 - ce * b * b * ir2};
}

inline Radial truncated(double r, double rs) {
  return truncated_from(r, rs, std::erfc(0.5 * r / rs), std::exp(-0.25 * r * r / (rs * rs)));
}

// E(x) = erfc(x / 2) and e(x) = exp(-x^2 / 4), x = r / r_s, tabulated for the tree walk (erfc
// and exp cost ~4x a Newtonian term). Linear interpolation on 8192 intervals over [0, x_max]:
// absolute error < 1e-8 (read by truncation_lookup below, which gives 0 beyond x_max).
struct TruncationTable {
  static constexpr int kN = 8192;
  double x_max = 0, inv_dx = 0;
  std::vector<double> E, e;
  void build(double xm) {
    if (xm == x_max) return;
    x_max = xm;
    inv_dx = kN / xm;
    E.resize(kN + 2);
    e.resize(kN + 2);
    for (int k = 0; k <= kN + 1; ++k) {
      const double x = k / inv_dx;
      E[k] = std::erfc(0.5 * x);
      e[k] = std::exp(-0.25 * x * x);
    }
  }
};

// E and e of a TruncationTable at x = r / r_s, branch-free for the vectorised tree loops (E_tab
// = table.E.data(), e_tab = table.e.data(), inv_dx = table.inv_dx): 0 beyond x_max. The tree
// builds the table to x_max = 2 r_cut / r_s + 1, twice the cutoff: only nodes whose box reaches
// within r_cut of a target group get here, and their centres of mass lie beyond 2 r_cut only for
// nodes larger than r_cut (erfc(r_cut / r_s) ~ 1e-3 at the default r_cut). (The clamp is on the
// integer index: GCC 12 vectorises that form, not a clamp of x, nor loads through the table.)
inline void truncation_lookup(const double* __restrict E_tab, const double* __restrict e_tab, double inv_dx,
                              double x, double& Ev, double& ev) {
  constexpr int kN = TruncationTable::kN;
  const double t = x * inv_dx;
  int k = static_cast<int>(t);
  const bool in = k < kN;
  k = in ? k : kN;
  const double f = t - k;
  const double Ei = E_tab[k] + f * (E_tab[k + 1] - E_tab[k]), ei = e_tab[k] + f * (e_tab[k + 1] - e_tab[k]);
  Ev = in ? Ei : 0.0;
  ev = in ? ei : 0.0;
}

// Short-range truncation factors for a particle pair: force and potential multipliers.
inline void truncation_factors(double r, double rs, double& force, double& pot) {
  const double u = 0.5 * r / rs;
  pot = std::erfc(u);
  force = pot + 2.0 * u / std::sqrt(std::numbers::pi) * std::exp(-u * u);
}

}  // namespace isph::gravity::detail
