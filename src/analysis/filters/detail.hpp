#pragma once
// Internal helpers shared by the filter families (not part of the public API).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "analysis/filters/filters.hpp"
#include "tree/octree.hpp"

namespace isph::analysis::filters_detail {

// The particles filtered and used: gas inside the cube of side L_c (Sect. 4.2), positions relative
// to the cube corner (minimum image about the centre when the box is periodic), in Morton order.
struct Selection {
  std::vector<uint32_t> gidx;  // gas index
  std::vector<double> x, y, z, vx, vy, vz, m, h;
  double L = 0;                // cube side L_c
  double h_min = 0;
  std::size_t size() const { return gidx.size(); }
};

Selection select_cube(const Particles& P, const FilterParams& p);
// Octree over the selection (open box of side L).
void build_tree(const Selection& s, tree::Octree& t);
// Result arrays sized for the selection, index/id filled.
FilterResult make_result(const Particles& P, const Selection& s);
// Reorders the result rows to ascending gas index.
void sort_by_gas_index(FilterResult& r);

// Squared separation, always evaluated by this one function so that the reference and the fast
// top-hat see bit-identical distances (the .cpp files using it disable FP contraction).
inline double dist2(const Selection& s, std::size_t i, std::size_t j) {
  const double dx = s.x[j] - s.x[i];
  const double dy = s.y[j] - s.y[i];
  const double dz = s.z[j] - s.z[i];
  return dx * dx + dy * dy + dz * dz;
}

// Top-hat grid length H^n = H^0 + n Delta H and squared search radius (n_filter H^n / 2)^2,
// eq. (37); shared by the reference and the fast top-hat.
inline double th_H(double H0, double dH, int n) { return H0 + static_cast<double>(n) * dH; }
inline double th_R2(double H, int n_filter) {
  const double R = 0.5 * static_cast<double>(n_filter) * H;
  return R * R;
}

// Eq. (33) with the conventions documented in filters.hpp. `n` is the iteration (0-based).
inline bool converged_eq33(int n, double dv, double dv_prev, double eps) {
  if (n == 0) return false;  // dv^(-1) "arbitrarily large"
  if (!(dv_prev > 0)) return false;
  return std::fabs(dv - dv_prev) <= eps * dv_prev;
}

FilterResult run_tsc(const Particles& P, const FilterParams& p);
FilterResult run_tophat(const Particles& P, const FilterParams& p, int n_filter, const ShockMask* shocks);
FilterResult run_bspline(const Particles& P, const FilterParams& p);

}  // namespace isph::analysis::filters_detail
