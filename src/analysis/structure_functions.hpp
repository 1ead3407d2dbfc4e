#pragma once
// Second-order velocity structure functions, eq. (28): S2(r) = <|u(x + r) - u(x)|^2>, with the
// longitudinal (Delta u_par = Delta u . r_hat) and transverse (Delta u_perp = |Delta u x r_hat|)
// parts, S2 = S2_par + S2_perp. Following Sect. 4.1, a seeded random subsample of
// N_s = fraction * N_gas gas particles is drawn; for each subsample particle s the pairs (s, i)
// with r_min <= r_si <= r_max over all gas particles i are binned in n_bins logarithmic bins.
// Velocities are weighted as for the spectrum (w = 1 or sqrt(rho): Delta u = w_i u_i - w_s u_s).
//
// Cost. All pairs within r_max (max_partners = 0, the paper's method) costs
// O(N_s N(<r_max)): for a cluster with r_max = r200 that is ~N_s N_gas. The DEFAULT bounds it:
// with max_partners = M > 0, each s takes ALL partners within r_near,s (tree query), the largest
// bin edge with (4 pi / 3) r_near^3 n_s <= M (n_s = rho_s / m_s, the local particle density), plus
// M partners drawn uniformly at random from all gas particles, of which those with
// r_near,s < r <= r_max are kept with weight N_gas / M (the inverse sampling probability). Bin
// means are weighted means, hence unbiased ratio estimators of the all-pairs means; the cost is
// O(N_s M). Pairs at r < r_near,s are always complete, so the small-r bins are exact.
//
// Optionally pairs are weighted by the particle volumes (m/rho)_s (m/rho)_i (volume_weighted),
// otherwise every pair counts equally (paper). OpenMP over subsample particles with per-thread
// histograms; the partner draws of s use an RNG seeded from (seed, s), so results do not depend
// on the thread count (up to summation order).
#include <cstdint>
#include <vector>

#include "analysis/grid.hpp"
#include "core/particles.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {

struct StructureParams {
  double fraction = 0.1;  // N_s / N_gas
  uint64_t seed = 12345;
  double r_min = 0.01, r_max = 1.0;  // bin range (r_max: r200 for clusters)
  int n_bins = 20;                   // logarithmic bins
  VelocityWeight weight = VelocityWeight::Unit;
  bool volume_weighted = false;      // pair weight (m/rho)_s (m/rho)_i
  std::size_t max_partners = 1000;   // M (see above); 0: all pairs within r_max
  int n_threads = 0;                 // 0: omp_get_max_threads()
};

struct StructureFunctions {
  std::vector<double> r_lo, r_hi;   // bin edges
  std::vector<double> r_mean;       // weighted mean separation in the bin
  std::vector<double> r2_mean;      // weighted mean r^2 in the bin
  std::vector<double> S2, S2_par, S2_perp;  // weighted means of |du|^2, du_par^2, du_perp^2
  std::vector<double> weight;       // sum of pair weights in the bin
  std::vector<uint64_t> n_pairs;    // pairs actually evaluated in the bin
  std::size_t n_sub = 0;            // N_s
};

// tree: built over the gas positions (points 0..n_gas-1 of p.x, p.y, p.z) and p.box.
// For a periodic box r_max must not exceed tree.max_radius() (half the box).
StructureFunctions structure_functions(const Particles& p, const tree::Octree& tree,
                                       const StructureParams& sp);

}  // namespace isph::analysis
