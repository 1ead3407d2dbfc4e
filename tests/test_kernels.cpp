// SPH kernels: normalisation (integral of W over its support = 1), derivatives against finite
// differences, compact support.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "kernels/sph_kernels.hpp"

using namespace isph::kernels;

template <class K>
double radial_integral(double h) {
  // int_0^{zeta h} 4 pi r^2 W dr with composite Simpson (the kernels are piecewise polynomials).
  const int n = 20000;
  const double R = K::zeta * h, dr = R / n;
  double s = 0;
  for (int i = 0; i <= n; ++i) {
    const double r = i * dr, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    s += w * 4 * std::numbers::pi * r * r * W<K>(r, h);
  }
  return s * dr / 3;
}

template <class K>
void check_kernel() {
  for (double h : {0.3, 1.0, 2.7}) EXPECT_NEAR(radial_integral<K>(h), 1.0, 1e-9) << "h=" << h;
  const double h = 0.8;
  for (double q = 0.05; q < 2.0; q += 0.0731) {
    const double r = q * h, e = 1e-6;
    const double fd_r = (W<K>(r + e, h) - W<K>(r - e, h)) / (2 * e);
    const double fd_h = (W<K>(r, h + e) - W<K>(r, h - e)) / (2 * e);
    EXPECT_NEAR(dW_dr<K>(r, h), fd_r, 1e-6 * (1 + std::abs(fd_r))) << "q=" << q;
    EXPECT_NEAR(dW_dh<K>(r, h), fd_h, 1e-6 * (1 + std::abs(fd_h))) << "q=" << q;
  }
  EXPECT_EQ(W<K>(2.0 * h, h), 0.0);
  EXPECT_EQ(W<K>(2.5 * h, h), 0.0);
  EXPECT_GT(W<K>(1.99 * h, h), 0.0);
}

TEST(Kernels, M4) { check_kernel<M4>(); }
TEST(Kernels, WendlandC2) { check_kernel<WendlandC2>(); }
TEST(Kernels, WendlandC4) { check_kernel<WendlandC4>(); }

TEST(Kernels, M4CentralValue) {
  // M4 with support 2h: W(0, h) = 1 / (pi h^3).
  EXPECT_DOUBLE_EQ(W<M4>(0.0, 1.0), 1.0 / std::numbers::pi);
}

TEST(Kernels, Names) {
  EXPECT_EQ(kernel_from_name("m4"), KernelKind::M4);
  EXPECT_EQ(kernel_from_name("wendland_c4"), KernelKind::WendlandC4);
  EXPECT_THROW(kernel_from_name("gauss"), isph::Error);
}
