#include "analysis/random_fields.hpp"

#include <omp.h>

#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>

#include "analysis/spectrum.hpp"

namespace isph::analysis {

VelocityField make_gaussian_velocity_field(const RandomFieldParams& rp) {
  const int n = rp.n;
  if (n < 2 || n % 2) throw std::invalid_argument("make_gaussian_velocity_field: n must be even");
  if (!(rp.k_max <= n / 2) || !(rp.k_min > 0) || rp.k_min > rp.k_max)
    throw std::invalid_argument("make_gaussian_velocity_field: need 0 < k_min <= k_max <= n/2");
  const int nt = rp.n_threads > 0 ? rp.n_threads : omp_get_max_threads();
  const std::size_t ncell = std::size_t(n) * n * n;
  const int nzc = n / 2 + 1;
  const std::size_t nk = std::size_t(n) * n * nzc;

  std::mt19937_64 rng(rp.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<double> real(ncell);
  std::vector<std::complex<double>> uk[3];
  for (int c = 0; c < 3; ++c) {
    for (auto& v : real) v = gauss(rng);
    uk[c].resize(nk);
    detail::fft_r2c_3d(n, real.data(), uk[c].data(), nt);
  }
  // Filter: amplitude k^-(slope+2)/2 inside [k_min, k_max], then the projection. Both are even
  // in k and real, so Hermitian symmetry (hence a real field) is preserved.
#pragma omp parallel for num_threads(nt) schedule(static)
  for (int i = 0; i < n; ++i) {
    const double kx = i <= n / 2 ? i : i - n;
    for (int j = 0; j < n; ++j) {
      const double ky = j <= n / 2 ? j : j - n;
      for (int kz = 0; kz < nzc; ++kz) {
        const std::size_t q = (std::size_t(i) * n + j) * nzc + kz;
        const double k2 = kx * kx + ky * ky + double(kz) * kz, k = std::sqrt(k2);
        if (k < rp.k_min || k > rp.k_max) {
          uk[0][q] = uk[1][q] = uk[2][q] = 0;
          continue;
        }
        const double amp = std::pow(k, -0.5 * (rp.slope + 2));
        std::complex<double> a = amp * uk[0][q], b = amp * uk[1][q], c = amp * uk[2][q];
        if (rp.projection != Projection::None) {
          const std::complex<double> d = (kx * a + ky * b + double(kz) * c) / k2;  // (k.u)/k^2
          if (rp.projection == Projection::Compressive) {
            a = kx * d;
            b = ky * d;
            c = double(kz) * d;
          } else {
            a -= kx * d;
            b -= ky * d;
            c -= double(kz) * d;
          }
        }
        uk[0][q] = a;
        uk[1][q] = b;
        uk[2][q] = c;
      }
    }
  }
  VelocityField f;
  f.n = n;
  f.side = rp.side;
  f.origin = rp.origin;
  std::vector<double>* out[3] = {&f.ux, &f.uy, &f.uz};
  double sum2 = 0;
  for (int c = 0; c < 3; ++c) {
    out[c]->resize(ncell);
    detail::fft_c2r_3d(n, uk[c].data(), out[c]->data(), nt);
    for (double v : *out[c]) sum2 += v * v;
  }
  const double rms = std::sqrt(sum2 / double(ncell));
  const double s = rms > 0 ? rp.rms / rms : 0.0;
  for (int c = 0; c < 3; ++c)
    for (double& v : *out[c]) v *= s;
  return f;
}

Vec3 sample(const VelocityField& f, const Vec3& x) {
  const int n = f.n;
  const double id = n / f.side;
  int i0[3];
  double w[3];
  for (int a = 0; a < 3; ++a) {
    const double t = (x[a] - f.origin[a]) * id;
    const double fl = std::floor(t);
    w[a] = t - fl;
    long m = long(fl) % n;
    if (m < 0) m += n;
    i0[a] = int(m);
  }
  Vec3 r;
  for (int dx = 0; dx < 2; ++dx)
    for (int dy = 0; dy < 2; ++dy)
      for (int dz = 0; dz < 2; ++dz) {
        const double wt = (dx ? w[0] : 1 - w[0]) * (dy ? w[1] : 1 - w[1]) * (dz ? w[2] : 1 - w[2]);
        if (wt == 0) continue;
        const std::size_t q = f.index((i0[0] + dx) % n, (i0[1] + dy) % n, (i0[2] + dz) % n);
        r.x += wt * f.ux[q];
        r.y += wt * f.uy[q];
        r.z += wt * f.uz[q];
      }
  return r;
}

void assign_gas_velocities(const VelocityField& f, Particles& p, double scale) {
  const std::size_t ng = p.n_gas();
  const bool pred = p.gas.vpx.size() >= ng && p.gas.vpy.size() >= ng && p.gas.vpz.size() >= ng;
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < ng; ++j) {
    const Vec3 v = scale * sample(f, p.pos(j));
    p.vx[j] = v.x;
    p.vy[j] = v.y;
    p.vz[j] = v.z;
    if (pred) {
      p.gas.vpx[j] = v.x;
      p.gas.vpy[j] = v.y;
      p.gas.vpz[j] = v.z;
    }
  }
}

Grid to_grid(const VelocityField& f) {
  const double d = f.side / f.n;
  Grid g(f.n, 3, f.side, Vec3{f.origin.x - 0.5 * d, f.origin.y - 0.5 * d, f.origin.z - 0.5 * d});
  const std::size_t nc = g.cells();
  std::copy(f.ux.begin(), f.ux.end(), g.data.begin());
  std::copy(f.uy.begin(), f.uy.end(), g.data.begin() + nc);
  std::copy(f.uz.begin(), f.uz.end(), g.data.begin() + 2 * nc);
  return g;
}

}  // namespace isph::analysis
