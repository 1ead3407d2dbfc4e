#pragma once
// SPH smoothing kernels W(r, h) in 3D with compact support zeta*h (paper eq. 1; zeta = 2 for M4).
// Each kernel is a class of static inline functions of q = r/h so that the hot loops can be
// instantiated per kernel (see with_kernel) and vectorised; none holds state.
//   W(r, h)      = norm / h^3 * f(q)
//   dW/dr        = norm / h^4 * f'(q)
//   dW/dh        = -norm / h^4 * (3 f(q) + q f'(q))
// Wendland kernels (Dehnen & Aly 2012) use the same support 2h so that N_nn of eq. (2) keeps its
// meaning across kernels.
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace isph::kernels {

enum class KernelKind { M4, WendlandC2, WendlandC4 };

KernelKind kernel_from_name(const std::string& name);  // "m4", "wendland_c2", "wendland_c4"
const char* kernel_name(KernelKind k);

// Cubic B-spline M4 (Monaghan & Lattanzio 1985).
struct M4 {
  static constexpr double zeta = 2.0;
  static constexpr double norm = 1.0 / std::numbers::pi;
  static constexpr KernelKind kind = KernelKind::M4;
  static inline double f(double q) {
    if (q < 1.0) return 1.0 - 1.5 * q * q + 0.75 * q * q * q;
    if (q < 2.0) {
      const double t = 2.0 - q;
      return 0.25 * t * t * t;
    }
    return 0.0;
  }
  static inline double df(double q) {
    if (q < 1.0) return -3.0 * q + 2.25 * q * q;
    if (q < 2.0) {
      const double t = 2.0 - q;
      return -0.75 * t * t;
    }
    return 0.0;
  }
};

// Wendland C2 in 3D, support 2h: f(q) = (21/16) (1 - q/2)^4 (1 + 2q).
struct WendlandC2 {
  static constexpr double zeta = 2.0;
  static constexpr double norm = 21.0 / (16.0 * std::numbers::pi);
  static constexpr KernelKind kind = KernelKind::WendlandC2;
  static inline double f(double q) {
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t;
    return t2 * t2 * (1.0 + 2.0 * q);
  }
  static inline double df(double q) {
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    return -5.0 * q * t * t * t;  // d/dq[(1-q/2)^4 (1+2q)]
  }
};

// Wendland C4 in 3D, support 2h: f(q) = (495/256) (1 - q/2)^6 (1 + 3q + 35 q^2 / 12).
struct WendlandC4 {
  static constexpr double zeta = 2.0;
  static constexpr double norm = 495.0 / (256.0 * std::numbers::pi);
  static constexpr KernelKind kind = KernelKind::WendlandC4;
  static inline double f(double q) {
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t, t6 = t2 * t2 * t2;
    return t6 * (1.0 + 3.0 * q + (35.0 / 12.0) * q * q);
  }
  static inline double df(double q) {
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double t5 = t * t * t * t * t;
    // d/dq [t^6 (1 + 3q + 35q^2/12)] = -(14/3) q (1 + 5q/2) t^5
    return -(14.0 / 3.0) * q * (1.0 + 2.5 * q) * t5;
  }
};

template <class K>
inline double W(double r, double h) {
  const double hinv = 1.0 / h;
  return K::norm * hinv * hinv * hinv * K::f(r * hinv);
}
template <class K>
inline double dW_dr(double r, double h) {
  const double hinv = 1.0 / h, h2 = hinv * hinv;
  return K::norm * h2 * h2 * K::df(r * hinv);
}
template <class K>
inline double dW_dh(double r, double h) {
  const double hinv = 1.0 / h, h2 = hinv * hinv, q = r * hinv;
  return -K::norm * h2 * h2 * (3.0 * K::f(q) + q * K::df(q));
}

// Calls fn(K{}) with the kernel class for `kind`: one runtime switch outside the hot loop.
template <class Fn>
decltype(auto) with_kernel(KernelKind kind, Fn&& fn) {
  switch (kind) {
    case KernelKind::M4: return fn(M4{});
    case KernelKind::WendlandC2: return fn(WendlandC2{});
    case KernelKind::WendlandC4: return fn(WendlandC4{});
  }
  throw std::logic_error("with_kernel: unknown kernel");
}

}  // namespace isph::kernels
