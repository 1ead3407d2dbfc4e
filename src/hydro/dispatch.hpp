#pragma once
// The one run-time switch of the hydro loops: calls fn(K{}, S{}) with the kernel class K
// (hydro.kernel) and the gradient scheme S (hydro.gradients: ISPH or standard), so each loop is
// instantiated per (kernel, scheme) and no flag is tested inside it.
#include "hydro/gradients/integral.hpp"
#include "hydro/gradients/standard.hpp"
#include "hydro/params.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::hydro {

template <class Fn>
void with_kernel_and_scheme(const HydroParams& hp, Fn&& fn) {
  kernels::with_kernel(hp.kernel, [&](auto k) {
    switch (hp.gradients) {
      case GradientScheme::Integral: fn(k, gradients::Integral{}); break;
      case GradientScheme::Standard: fn(k, gradients::Standard{}); break;
    }
  });
}

}  // namespace isph::hydro
