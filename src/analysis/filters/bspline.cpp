// B-spline multi-filters (Valdarnini 2019, Sect. 4.2, Table 2 rows SPH: H_B^Delta, H_B^eta, and
// note d: H_B^Delta(mw)). For each particle the neighbours are found with a tree search at each
// iteration; H_i^0 = zeta h_i; eq. (31) with
//   G = m_j W(|x_ij|, H_i^n / zeta)   (M4, support radius H_i^n: the SPH density weighting)
// or, for bspline-mw, G = m_j over the same sphere |x_ij| < H_i^n (the mass-weighted B-spline
// filtering of Sect. 5.1.2, "by setting G = m_j"). dv from eq. (32), test eq. (33); if it fails,
// eq. (38): H_i^n = H_i^(n-1) + f_H r200 (constant, f_H = 5e-3) or H_i^(n-1) (1 + eta) (relative,
// eta = 0.05). The root H_i is a kernel-support radius (Sect. 5.1.1: twice the TH grid-size scale).
#include <omp.h>

#include <atomic>
#include <cmath>

#include "analysis/filters/detail.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::analysis::filters_detail {

FilterResult run_bspline(const Particles& P, const FilterParams& p) {
  const Selection s = select_cube(P, p);
  FilterResult r = make_result(P, s);
  const std::size_t n = s.size();
  if (n == 0) return r;
  const bool relative = p.method == FilterMethod::BSplineEta;
  const bool mass_weighted = p.method == FilterMethod::BSplineMW;
  const double dH = p.bs_f_H * p.r200;
  if (relative ? !(p.bs_eta > 0) : !(dH > 0))
    throw std::invalid_argument("B-spline filter: need f_H > 0 (constant) or eta > 0 (relative)");
  using K = kernels::M4;
  tree::Octree t;
  build_tree(s, t);
  std::atomic<std::size_t> n_done{0};
#pragma omp parallel for schedule(dynamic, 64)
  for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
    const std::size_t i = static_cast<std::size_t>(ii);
    const Vec3 pi{s.x[i], s.y[i], s.z[i]};
    double H = K::zeta * s.h[i];  // H_i^0 = zeta h_i
    double dv_prev = 0;
    int cnt_prev = 0;
    for (int it = 0; it < p.max_iterations; ++it) {
      double M = 0, Sx = 0, Sy = 0, Sz = 0;
      int cnt = 0;
      const double hk = H / K::zeta;
      t.for_each_in_radius(pi, H, [&](uint32_t j, const Vec3&, double d2) {
        const double g = mass_weighted ? s.m[j] : s.m[j] * kernels::W<K>(std::sqrt(d2), hk);
        M += g;
        Sx += g * s.vx[j];
        Sy += g * s.vy[j];
        Sz += g * s.vz[j];
        ++cnt;
      });
      const double mx = Sx / M, my = Sy / M, mz = Sz / M;  // eq. (31)
      const double ex = s.vx[i] - mx, ey = s.vy[i] - my, ez = s.vz[i] - mz;
      const double dv = std::sqrt(ex * ex + ey * ey + ez * ez);  // eq. (32)
      // With G = m_j an unchanged neighbour set gives an identical dv (see filters.hpp).
      const bool test = !(mass_weighted && p.skip_unchanged_sets && it > 0 && cnt == cnt_prev);
      const bool conv = test && converged_eq33(it, dv, dv_prev, p.eps);  // eq. (33)
      if (test) dv_prev = dv;
      cnt_prev = cnt;
      if (conv || it == p.max_iterations - 1) {
        r.H[i] = H;
        r.vmean_x[i] = mx;
        r.vmean_y[i] = my;
        r.vmean_z[i] = mz;
        r.dv[i] = dv;
        r.iterations[i] = it + 1;
        r.converged[i] = conv ? 1 : 0;
        break;
      }
      H = relative ? H * (1.0 + p.bs_eta) : H + dH;  // eq. (38)
    }
    const std::size_t d = n_done.fetch_add(1, std::memory_order_relaxed) + 1;
    if (p.progress && omp_get_thread_num() == 0 && (d & 4095) == 0) p.progress(double(d) / double(n));
  }
  if (p.progress) p.progress(1.0);
  sort_by_gas_index(r);
  return r;
}

}  // namespace isph::analysis::filters_detail
