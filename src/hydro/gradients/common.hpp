#pragma once
// Shared pieces of the two gradient schemes: the vector type they return and the kernel
// evaluations in terms of 1/h (no division in the inner loops).
#include <algorithm>

#include "kernels/sph_kernels.hpp"

namespace isph::hydro::gradients {

struct G3 {
  double x, y, z;
};

// hydro.isph_pair_terms = "central" (cen = 1): the pair vector's component along Delta = r_j - r_i,
// (a . Delta) Delta / r^2, so that every pair force acts along the line of centres (angular
// momentum exact; the non-central part of eq. 11's A_ij, from an anisotropic C_i, pumps particle
// noise at density jumps: docs/VALIDATION.md, the hydrostatic square). cen = 0: a unchanged.
// kern = 1 (hydro.isph_jump_target = "kernel"): the target is the kernel gradient kg Delta
// instead, kg = -W'(r, h) / r, standard SPH's grad_i W_ij, whose magnitude depends on the pair
// alone (the projection's r^ . C_i r^ still depends on i's other neighbours); both targets agree
// with A_ij on an isotropic lattice (sum_j V_j Delta_b t_a = delta_ab). Arithmetic, not a select,
// so that the loops stay vectorised.
inline G3 central_part(const G3& a, double cen, double kern, double kg, double dx, double dy, double dz,
                       double rinv) {
  const double s = (1.0 - kern) * (a.x * dx + a.y * dy + a.z * dz) * rinv * rinv + kern * kg;
  return {a.x + cen * (s * dx - a.x), a.y + cen * (s * dy - a.y), a.z + cen * (s * dz - a.z)};
}

// The weight cen of a pair's central projection (hydro.isph_pair_terms): full 0, central 1,
// "jumps" max(psi_i, psi_j) with psi the particles' spacing-jump weights (GasFields::jump_weight):
// the central form where a kernel straddles a spacing jump at continuous pressure (lattice
// contacts; not shocks), eq. (11)'s full A_ij elsewhere. Symmetric in i and j, so the pair forces stay
// antisymmetric; arithmetic, not a select, so that the loops stay vectorised.
struct CentralRule {
  double base = 0, use_psi = 0;  // full 0, 0; central 1, 0; jumps 0, 1
  double kernel = 0;             // the target: 0 the central projection, 1 the kernel gradient
  bool any() const { return base > 0 || use_psi > 0; }
};
inline double central_weight(const CentralRule& c, double psi_i, double psi_j) {
  return std::min(1.0, c.base + c.use_psi * std::max(psi_i, psi_j));
}
// 0 up to lo, 1 from hi, linear between (the switches of hydro::compute_jump_weights).
inline double ramp(double q, double lo, double hi) { return std::min(1.0, std::max(0.0, (q - lo) / (hi - lo))); }
// The ramp of a kernel's ratio largest / smallest (of its neighbours' volumes or pressures).
inline double jump_weight_of(double largest, double smallest, double lo, double hi) {
  return ramp(largest / smallest, lo, hi);
}

// W(r, h) and dW/dr(r, h) with hinv = 1/h precomputed.
template <class K>
inline double w_of(double r, double hinv) {
  return K::norm * hinv * hinv * hinv * K::f(r * hinv);
}
template <class K>
inline double dwdr_of(double r, double hinv) {
  const double h2 = hinv * hinv;
  return K::norm * h2 * h2 * K::df(r * hinv);
}

}  // namespace isph::hydro::gradients
