#pragma once
// Shared pieces of the two gradient schemes: the vector type they return and the kernel
// evaluations in terms of 1/h (no division in the inner loops).
#include "kernels/sph_kernels.hpp"

namespace isph::hydro::gradients {

struct G3 {
  double x, y, z;
};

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
