#pragma once
// Standard SPH kernel gradients (paper eq. 3), behind the same interface as gradients::Integral.
// With Delta = r_j - r_i and r = |Delta|:
//   A_ij(h_i)  = grad_i W_ij(h_i) = dW/dr(r, h_i) (r_i - r_j)/r = -dW/dr(r, h_i) Delta / r
//   A~_ij(h_j) = grad_i W_ij(h_j) = -dW/dr(r, h_j) Delta / r
// A~_ji(h_i) = -A_ij(h_i): pair forces are antisymmetric as in the integral scheme.
#include "hydro/gradients/common.hpp"
#include "hydro/params.hpp"

namespace isph::hydro::gradients {

struct Standard {
  static constexpr GradientScheme kind = GradientScheme::Standard;
  static constexpr bool needs_matrix = false;

  // Classic SPH estimator of eqs. (14)-(15): (1/rho_i) sum_j m_j ...
  static inline double volume(double mj, double rho_i, double /*rho_j*/) { return mj / rho_i; }

  template <class K>
  static inline G3 A(double, double, double, double, double, double, double, double dx, double dy,
                     double dz, double r, double rinv, double hinv, double /*cs*/ = 1.0) {
    const double g = -dwdr_of<K>(r, hinv) * rinv;
    return {g * dx, g * dy, g * dz};
  }
};

}  // namespace isph::hydro::gradients
