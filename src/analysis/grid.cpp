#include "analysis/grid.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace isph::analysis {

Grid::Grid(int n_, int ncomp_, double side_, const Vec3& lo_)
    : n(n_), ncomp(ncomp_), side(side_), lo(lo_),
      data(std::size_t(ncomp_) * n_ * n_ * n_, 0.0) {}

namespace {

inline int wrap_index(int i, int n) {
  i %= n;
  return i < 0 ? i + n : i;
}

template <class K>
// Memory: besides the output grid (nc + 1 values per cell) only two ints per particle and the
// slab lists are allocated; positions relative to the cube, h_eff and m/rho are recomputed.
// `mult` (may be null) multiplies every field of particle j (the sqrt(rho) weight).
Grid deposit_k(const Particles& p, std::span<const double* const> fields, const double* mult,
               const GridParams& gp) {
  const int n = gp.n;
  const int nc = int(fields.size());
  const double d = gp.side / n, id = 1.0 / d;
  const Vec3 lo{gp.centre.x - 0.5 * gp.side, gp.centre.y - 0.5 * gp.side,
                gp.centre.z - 0.5 * gp.side};
  const std::size_t ng = p.n_gas();
  const Box& box = p.box;
  bool wrap[3];
  for (int a = 0; a < 3; ++a)
    wrap[a] = box.periodic[a] && std::abs(gp.side - box.length[a]) <= 1e-12 * gp.side;
  const double h_floor = gp.h_floor_cells * d;

  // Particle position relative to the cube's lower corner, and the smoothing length used.
  auto rel = [&](std::size_t j, int a) {
    const double xs = a == 0 ? p.x[j] : a == 1 ? p.y[j] : p.z[j];
    return box.periodic[a] ? Box::nearest(xs - gp.centre[a], box.length[a]) + 0.5 * gp.side : xs - lo[a];
  };
  auto h_eff = [&](std::size_t j) { return std::max(p.gas.h[j], h_floor); };
  // First/last (unwrapped) x-plane of each particle.
  std::vector<int> i0(ng), i1(ng);
  for (std::size_t j = 0; j < ng; ++j) {
    const double rx = rel(j, 0), s = K::zeta * h_eff(j);
    i0[j] = int(std::ceil((rx - s) * id - 0.5));
    i1[j] = int(std::floor((rx + s) * id - 0.5));
    if (!wrap[0]) {
      i0[j] = std::max(i0[j], 0);
      i1[j] = std::min(i1[j], n - 1);
    }
  }

  // Slabs of g x-planes; each particle listed in every slab its x-range touches (CSR lists).
  const int nt = gp.n_threads > 0 ? gp.n_threads : omp_get_max_threads();
  const int g = std::max(1, (n + 8 * nt - 1) / (8 * nt));
  const int ns = (n + g - 1) / g;
  auto for_slabs = [&](std::size_t j, auto&& fn) {
    if (i1[j] < i0[j]) return;
    if (i1[j] - i0[j] + 1 >= n) {
      for (int s = 0; s < ns; ++s) fn(s);
      return;
    }
    const int a = wrap_index(i0[j], n), b = wrap_index(i1[j], n);
    if (a <= b) {
      for (int s = a / g; s <= b / g; ++s) fn(s);
    } else {
      for (int s = a / g; s < ns; ++s) fn(s);
      for (int s = 0; s <= b / g; ++s) fn(s);
    }
  };
  std::vector<std::size_t> off(ns + 1, 0);
  for (std::size_t j = 0; j < ng; ++j) for_slabs(j, [&](int s) { ++off[s + 1]; });
  for (int s = 0; s < ns; ++s) off[s + 1] += off[s];
  std::vector<uint32_t> list(off[ns]);
  {
    std::vector<std::size_t> pos(off.begin(), off.end() - 1);
    for (std::size_t j = 0; j < ng; ++j)
      for_slabs(j, [&](int s) { list[pos[s]++] = uint32_t(j); });
  }

  const std::size_t ncell = std::size_t(n) * n * n;
  Grid out(n, nc, gp.side, lo);
  out.kernel_sum.assign(ncell, 0.0);
  double* const acc = out.data.data();
  double* const wsum = out.kernel_sum.data();

#pragma omp parallel num_threads(nt)
  {
    std::vector<int> jy, kz;
    std::vector<double> dy2, dz2;
    std::vector<double> fj(nc);
#pragma omp for schedule(dynamic, 1)
    for (int s = 0; s < ns; ++s) {
      const int plane_lo = s * g, plane_hi = std::min(n, plane_lo + g);
      for (std::size_t e = off[s]; e < off[s + 1]; ++e) {
        const uint32_t j = list[e];
        const double h = h_eff(j), hinv = 1.0 / h, sup = K::zeta * h, sup2 = sup * sup;
        const double pref = p.mass[j] / p.gas.rho[j] * K::norm * hinv * hinv * hinv;
        const double mj = mult ? mult[j] : 1.0;
        for (int c = 0; c < nc; ++c) fj[c] = mj * fields[c][j];
        const double rxj = rel(j, 0);
        // y and z cell ranges (wrapped or clipped), with squared offsets.
        auto range = [&](double r, bool wr, std::vector<int>& idx, std::vector<double>& d2) {
          idx.clear();
          d2.clear();
          int a = int(std::ceil((r - sup) * id - 0.5)), b = int(std::floor((r + sup) * id - 0.5));
          if (!wr) {
            a = std::max(a, 0);
            b = std::min(b, n - 1);
          }
          for (int q = a; q <= b; ++q) {
            const double dd = (q + 0.5) * d - r;
            idx.push_back(wr ? wrap_index(q, n) : q);
            d2.push_back(dd * dd);
          }
        };
        range(rel(j, 1), wrap[1], jy, dy2);
        range(rel(j, 2), wrap[2], kz, dz2);
        for (int iu = i0[j]; iu <= i1[j]; ++iu) {
          const int i = wrap[0] ? wrap_index(iu, n) : iu;
          if (i < plane_lo || i >= plane_hi) continue;
          const double dx = (iu + 0.5) * d - rxj, dx2 = dx * dx;
          for (std::size_t b = 0; b < jy.size(); ++b) {
            const double dxy2 = dx2 + dy2[b];
            if (dxy2 >= sup2) continue;
            const std::size_t row = (std::size_t(i) * n + jy[b]) * n;
            for (std::size_t c3 = 0; c3 < kz.size(); ++c3) {
              const double r2 = dxy2 + dz2[c3];
              if (r2 >= sup2) continue;
              const double w = pref * K::f(std::sqrt(r2) * hinv);
              const std::size_t q = row + std::size_t(kz[c3]);
              for (int c = 0; c < nc; ++c) acc[c * ncell + q] += w * fj[c];
              wsum[q] += w;
            }
          }
        }
      }
    }
  }

  std::size_t empty = 0;
#pragma omp parallel for num_threads(nt) reduction(+ : empty) schedule(static)
  for (std::size_t q = 0; q < ncell; ++q) {
    const double ws = wsum[q];
    if (ws == 0) ++empty;
    if (gp.interp == GridInterp::Normalised) {
      const double scale = ws > 0 ? 1.0 / ws : 0.0;
      for (int c = 0; c < nc; ++c) acc[c * ncell + q] *= scale;
    }
  }
  out.n_empty = empty;
  return out;
}

}  // namespace

Grid deposit(const Particles& p, std::span<const double* const> fields, const GridParams& gp) {
  if (gp.n < 1 || !(gp.side > 0)) throw std::invalid_argument("deposit: need n >= 1 and side > 0");
  if (p.gas.rho.size() < p.n_gas() || p.gas.h.size() < p.n_gas())
    throw std::invalid_argument("deposit: gas rho/h not set");
  return kernels::with_kernel(gp.kernel, [&](auto k) { return deposit_k<decltype(k)>(p, fields, nullptr, gp); });
}

Grid grid_scalar(const Particles& p, std::span<const double> f, const GridParams& gp) {
  if (f.size() < p.n_gas()) throw std::invalid_argument("grid_scalar: field shorter than n_gas");
  const double* fs[1] = {f.data()};
  return deposit(p, fs, gp);
}

Grid grid_density(const Particles& p, const GridParams& gp) {
  return grid_scalar(p, std::span<const double>(p.gas.rho.data(), p.n_gas()), gp);
}

Grid grid_velocity(const Particles& p, VelocityWeight w, const GridParams& gp) {
  const std::size_t ng = p.n_gas();
  if (w == VelocityWeight::Unit) {
    const double* fs[3] = {p.vx.data(), p.vy.data(), p.vz.data()};
    return deposit(p, fs, gp);
  }
  std::vector<double> s(ng);
  for (std::size_t j = 0; j < ng; ++j) s[j] = std::sqrt(p.gas.rho[j]);
  const double* fs[3] = {p.vx.data(), p.vy.data(), p.vz.data()};
  if (gp.n < 1 || !(gp.side > 0)) throw std::invalid_argument("deposit: need n >= 1 and side > 0");
  return kernels::with_kernel(gp.kernel, [&](auto k) { return deposit_k<decltype(k)>(p, fs, s.data(), gp); });
}

}  // namespace isph::analysis
