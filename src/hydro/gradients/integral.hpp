#pragma once
// ISPH gradient scheme (Garcia-Senz et al. 2012; paper Sect. 2.2, eqs. 5-12).
// With Delta = r_j - r_i (minimum image) and r = |Delta|:
//   A_ij(h_i)  = C(i) Delta W(r, h_i)        eq. (11)
//   A~_ij(h_j) = C(j) Delta W(r, h_j)        eq. (12)  (= -A_ji(h_j), the same Delta)
// C = tau^-1 with tau of eq. (9). Particles whose tau is ill-conditioned (isph_fallback = 1)
// have C = 0 and use the kernel gradient instead, expressed without a branch:
//   A_ij(h_i) = [C(i) W(r, h_i) + fb_i (-dW/dr(r, h_i) / r)] Delta,
// which is the standard grad_i W_ij(h_i) when fb_i = 1 and C(i) = 0.
// Antisymmetry: A~_ji(h_i) = C(i) (r_i - r_j) W(r, h_i) = -A_ij(h_i), so every pair force built
// from (A_ij(h_i), A~_ij(h_j)) is antisymmetric and momentum is conserved exactly.
#include "hydro/gradients/common.hpp"
#include "hydro/params.hpp"

namespace isph::hydro::gradients {

struct Integral {
  static constexpr GradientScheme kind = GradientScheme::Integral;
  static constexpr bool needs_matrix = true;  // tau / C of eq. (9) must be computed first

  // Volume element of the velocity-gradient estimates (14)-(15): m_j / rho_j, the weight of
  // eqs. (8)-(9). With I_b = sum_j (m_j/rho_j) (f_j - f_i) Delta_b W and the same weights in
  // tau, grad f = C I is exact for linear f (C tau = 1), whether or not eq. (10) holds.
  static inline double volume(double mj, double /*rho_i*/, double rho_j) { return mj / rho_j; }

  // The vector replacing grad_i W_ij for particle k's data (k = i: A_ij(h_i); k = j: A~_ij(h_j)).
  // c0..c5 = C(k) as xx, xy, xz, yy, yz, zz, times cs (cs = 1/h_k^2 turns the stored h_k^2 C of
  // GasFields::c into C); fb = isph_fallback[k]; hinv = 1/h_k; rinv = 1/r (0 for r = 0).
  template <class K>
  static inline G3 A(double c0, double c1, double c2, double c3, double c4, double c5, double fb,
                     double dx, double dy, double dz, double r, double rinv, double hinv, double cs = 1.0) {
    const double w = cs * w_of<K>(r, hinv);
    const double g = -fb * dwdr_of<K>(r, hinv) * rinv;
    return {(c0 * w + g) * dx + c1 * w * dy + c2 * w * dz,
            c1 * w * dx + (c3 * w + g) * dy + c4 * w * dz,
            c2 * w * dx + c4 * w * dy + (c5 * w + g) * dz};
  }
};

}  // namespace isph::hydro::gradients
