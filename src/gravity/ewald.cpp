// Ewald summation reference (see ewald.hpp).
#include "gravity/ewald.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace isph::gravity {

void ewald_summation(const double* x, const double* y, const double* z, const double* mass,
                     std::size_t n, double L, double G, std::span<const uint32_t> targets,
                     Vec3* acc, double* pot) {
  const double pi = std::numbers::pi, alpha = 3.5 / L, V = L * L * L;
  const double kf = 2 * pi / L;
  // Half of k space (h > 0 lexicographically): each pair +-k counted twice.
  struct KVec {
    double kx, ky, kz, w;  // w = 2 * (4 pi / V) exp(-k^2 / 4 alpha^2) / k^2
  };
  std::vector<KVec> ks;
  for (int a = -6; a <= 6; ++a)
    for (int b = -6; b <= 6; ++b)
      for (int c = -6; c <= 6; ++c) {
        const int h2 = a * a + b * b + c * c;
        if (h2 == 0 || h2 > 36) continue;
        if (a < 0 || (a == 0 && b < 0) || (a == 0 && b == 0 && c < 0)) continue;
        const double kx = kf * a, ky = kf * b, kz = kf * c, k2 = kx * kx + ky * ky + kz * kz;
        ks.push_back({kx, ky, kz, 2 * 4 * pi / V * std::exp(-k2 / (4 * alpha * alpha)) / k2});
      }
  // Structure factors C_k = sum m cos(k.x), S_k = sum m sin(k.x).
  const std::size_t nk = ks.size();
  std::vector<double> C(nk, 0.0), S(nk, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t q = 0; q < nk; ++q) {
    double c = 0, s = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const double ph = ks[q].kx * x[j] + ks[q].ky * y[j] + ks[q].kz * z[j];
      c += mass[j] * std::cos(ph);
      s += mass[j] * std::sin(ph);
    }
    C[q] = c;
    S[q] = s;
  }
  const double two_a_sqrtpi = 2 * alpha / std::sqrt(pi);
  const double mean_term = pi / (alpha * alpha * V);
  // Self term: sum over the particle's own images (n != 0) + k-space at 0 - mean - 2 alpha/sqrt(pi).
  double psi_self = -mean_term - two_a_sqrtpi;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const double r = L * std::sqrt(double(a * a + b * b + c * c));
        psi_self += std::erfc(alpha * r) / r;
      }
  for (const KVec& k : ks) psi_self += k.w;
  const int64_t nt = static_cast<int64_t>(targets.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t t = 0; t < nt; ++t) {
    const uint32_t i = targets[t];
    Vec3 a{};
    double psi = mass[i] * psi_self;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
      dx -= L * std::round(dx / L);
      dy -= L * std::round(dy / L);
      dz -= L * std::round(dz / L);
      double fx = 0, fy = 0, fz = 0, ps = -mean_term;
      for (int p = -1; p <= 1; ++p)
        for (int q = -1; q <= 1; ++q)
          for (int r = -1; r <= 1; ++r) {
            const double ex = dx + p * L, ey = dy + q * L, ez = dz + r * L;
            const double r2 = ex * ex + ey * ey + ez * ez, rr = std::sqrt(r2);
            const double er = std::erfc(alpha * rr);
            const double f = (er + two_a_sqrtpi * rr * std::exp(-alpha * alpha * r2)) / (r2 * rr);
            fx -= f * ex;
            fy -= f * ey;
            fz -= f * ez;
            ps += er / rr;
          }
      a.x += mass[j] * fx;
      a.y += mass[j] * fy;
      a.z += mass[j] * fz;
      psi += mass[j] * ps;
    }
    // k space: sum_j m_j sin(k.(x_i - x_j)) = sin(k.x_i) C - cos(k.x_i) S (and cos for psi).
    for (std::size_t q = 0; q < nk; ++q) {
      const double ph = ks[q].kx * x[i] + ks[q].ky * y[i] + ks[q].kz * z[i];
      const double sn = std::sin(ph), cs = std::cos(ph);
      const double sum_sin = sn * C[q] - cs * S[q], sum_cos = cs * C[q] + sn * S[q];
      a.x -= ks[q].w * ks[q].kx * sum_sin;
      a.y -= ks[q].w * ks[q].ky * sum_sin;
      a.z -= ks[q].w * ks[q].kz * sum_sin;
      // The j = i term of sum_cos is the self image, counted in psi_self already.
      psi += ks[q].w * (sum_cos - mass[i]);
    }
    acc[t] = a * G;
    pot[t] = -G * psi;
  }
}

}  // namespace isph::gravity
