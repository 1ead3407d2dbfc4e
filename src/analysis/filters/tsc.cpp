// TSC filter with a fixed filtering length (Valdarnini 2019, Sect. 4.2, Table 2 note a):
// H = H_fix = r200/10, G = m_j W_TSC(x_i - x_j, H) in eq. (31), one pass, no iteration.
//
// Kernel form. Table 1 lists sigma^2/H^2 = 1/9 with D = 1 for the TSC: through eq. (34) with
// D = 1 this is the variance per axis of a separable (product) kernel, as for the top-hat row
// (1/12, D = 1: the cubic cell of side H). The Hockney & Eastwood (1988) TSC of cell width Delta,
//   w(s) = 3/4 - s^2 (|s| < 1/2),  (3/2 - |s|)^2 / 2 (1/2 <= |s| < 3/2),  0 otherwise,  s = x/Delta,
// is the quadratic B-spline (top-hat convolved three times) with per-axis variance Delta^2/4 and
// support radius 3 Delta/2. sigma^2 = H^2/9 then fixes Delta = 2H/3, i.e. support radius H per
// axis, consistent with eq. (35) (H_B ~ H_TH ~ H_TSC as support radii). So
//   W_TSC(x, H) = w(3 dx / 2H) w(3 dy / 2H) w(3 dz / 2H),
// whose Fourier transform is prod_k sinc^3(k_k Delta / 2) with Delta = 2H/3.
#include <omp.h>

#include <cmath>

#include "analysis/filters/detail.hpp"

namespace isph::analysis::filters_detail {

namespace {
inline double tsc_w(double s) {
  s = std::fabs(s);
  if (s < 0.5) return 0.75 - s * s;
  if (s < 1.5) {
    const double t = 1.5 - s;
    return 0.5 * t * t;
  }
  return 0.0;
}
}  // namespace

FilterResult run_tsc(const Particles& P, const FilterParams& p) {
  const Selection s = select_cube(P, p);
  FilterResult r = make_result(P, s);
  const std::size_t n = s.size();
  if (n == 0) return r;
  const double H = p.tsc_H_r200 * p.r200;
  if (!(H > 0)) throw std::invalid_argument("tsc filter: H_fix must be > 0");
  const double inv_delta = 1.5 / H;        // 1 / Delta, Delta = 2H/3
  const double R = std::sqrt(3.0) * H * (1 + 1e-12);  // the cube |dx_k| < H lies inside
  tree::Octree t;
  build_tree(s, t);
#pragma omp parallel for schedule(dynamic, 256)
  for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
    const std::size_t i = static_cast<std::size_t>(ii);
    double M = 0, Sx = 0, Sy = 0, Sz = 0;
    t.for_each_in_radius(Vec3{s.x[i], s.y[i], s.z[i]}, R, [&](uint32_t j, const Vec3& d, double) {
      const double w = tsc_w(d.x * inv_delta) * tsc_w(d.y * inv_delta) * tsc_w(d.z * inv_delta);
      if (w <= 0) return;
      const double g = s.m[j] * w;  // G = m_j W_TSC
      M += g;
      Sx += g * s.vx[j];
      Sy += g * s.vy[j];
      Sz += g * s.vz[j];
    });
    const double mx = Sx / M, my = Sy / M, mz = Sz / M;  // eq. (31); i itself has w = 27/64 > 0
    const double ex = s.vx[i] - mx, ey = s.vy[i] - my, ez = s.vz[i] - mz;
    r.H[i] = H;
    r.vmean_x[i] = mx;
    r.vmean_y[i] = my;
    r.vmean_z[i] = mz;
    r.dv[i] = std::sqrt(ex * ex + ey * ey + ez * ez);  // eq. (32)
    r.iterations[i] = 1;
    r.converged[i] = 1;
  }
  if (p.progress) p.progress(1.0);
  sort_by_gas_index(r);
  return r;
}

}  // namespace isph::analysis::filters_detail
