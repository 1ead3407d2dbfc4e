#pragma once
// Second-order velocity structure functions, eq. (28): S2(r) = <|u(x + r) - u(x)|^2>, with the
// longitudinal (Delta u_par = Delta u . r_hat) and transverse (Delta u_perp = |Delta u x r_hat|)
// parts, S2 = S2_par + S2_perp. Following Sect. 4.1: the sample is the gas within sample_radius
// (r200) of the cluster centre; a seeded random subsample of N_s = fraction * N_sample of it is
// drawn (the paper: N_s ~ N_gas / 10); for each subsample particle s ALL the pairs (s, i) with i
// in the sample, i != s and r_min <= r_si <= r_max (r200) are binned in n_bins logarithmic bins,
// and the bin means are the final averages. (sample_radius = 0: every gas particle is in the
// sample.) With fraction = 1 this is the all-pairs mean over the sample (test_structure_functions
// compares the subsample estimator with it on the GADGET-4 cluster).
// Velocities are weighted as for the spectrum (w = 1 or sqrt(rho / <rho>), <rho> the mean density of
// the sample, so that S2 keeps velocity^2 units: Delta u = w_i u_i - w_s u_s).
//
// Cost: O(N_s N_sample), ~ 0.1 N_sample^2 (2000 gas in r200: 4e5 pairs). For much bigger
// samples max_partners = M > 0 bounds it (not the paper, off by default): each s takes ALL
// partners within r_near,s (tree query), the largest bin edge with (4 pi / 3) r_near^3 n_s <= M
// (n_s = rho_s / m_s, the local particle density), plus M partners drawn uniformly at random from
// the sample, of which those with r_near,s <= r <= r_max are kept with weight N_sample / M (the
// inverse sampling probability): bin means are then ratio estimators of the all-pairs means,
// exact in the bins below r_near,s.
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
  std::size_t max_partners = 0;      // 0: all pairs within r_max (paper); M > 0: bounded (see above)
  Vec3 centre{0, 0, 0};              // cluster centre
  double sample_radius = 0;          // the sample: gas within this radius of centre (r200); 0: all gas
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
  std::size_t n_sample = 0;         // gas particles in the sample (within sample_radius)
};

// tree: built over the gas positions (points 0..n_gas-1 of p.x, p.y, p.z) and p.box.
// For a periodic box r_max must not exceed tree.max_radius() (half the box).
StructureFunctions structure_functions(const Particles& p, const tree::Octree& tree,
                                       const StructureParams& sp);

}  // namespace isph::analysis
