// Second-order velocity structure functions (paper eq. 28).
#include <gtest/gtest.h>

#include "support/lattice.hpp"

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>

#include "analysis/cluster.hpp"
#include "analysis/dataset.hpp"
#include "analysis/random_fields.hpp"
#include "analysis/spectrum.hpp"
#include "analysis/structure_functions.hpp"
#include "tree/octree.hpp"

using namespace isph;
using namespace isph::analysis;

namespace {
constexpr double kPi = std::numbers::pi;

Particles lattice(int n, bool periodic) { return testsupport::unit_lattice(n, periodic, 1.0 / n); }

tree::Octree make_tree(const Particles& p) {
  tree::Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.n_gas(), p.box);
  return t;
}
}  // namespace

TEST(StructureFunctions, LinearFieldIsExactAndLongitudinal) {
  // u = A x (open box): Delta u = A r, so |Delta u|^2 = A^2 r^2 for every pair, all longitudinal.
  Particles p = lattice(16, false);
  const double A = 3.0;
  for (std::size_t j = 0; j < p.n_gas(); ++j) {
    p.vx[j] = A * p.x[j];
    p.vy[j] = A * p.y[j];
    p.vz[j] = A * p.z[j];
  }
  const tree::Octree t = make_tree(p);
  for (std::size_t M : {std::size_t(0), std::size_t(200)})
    for (VelocityWeight w : {VelocityWeight::Unit, VelocityWeight::SqrtRho}) {
      StructureParams sp;
      sp.fraction = 0.2;
      sp.r_min = 0.1;
      sp.r_max = 0.9;
      sp.n_bins = 12;
      sp.weight = w;
      sp.max_partners = M;
      const StructureFunctions s = structure_functions(p, t, sp);
      EXPECT_EQ(s.n_sub, std::size_t(std::llround(0.2 * 4096)));
      for (int b = 0; b < sp.n_bins; ++b) {
        ASSERT_GT(s.n_pairs[b], 0u) << b;  // r_min = 0.1 > lattice spacing: no empty bins
        const double ref = A * A * s.r2_mean[b];
        EXPECT_NEAR(s.S2[b], ref, 1e-12 * ref) << b;
        EXPECT_NEAR(s.S2_par[b], ref, 1e-12 * ref) << b;
        EXPECT_NEAR(s.S2_perp[b], 0.0, 1e-12 * ref) << b;
        EXPECT_GE(s.r_mean[b], s.r_lo[b]);
        EXPECT_LE(s.r_mean[b], s.r_hi[b]);
      }
    }
}

TEST(StructureFunctions, DensityWeightKeepsVelocityUnits) {
  // w = sqrt(rho / <rho>_sample): rescaling every density by 1e3 (another density unit) changes
  // nothing, and a density that doubles in one half of the box weights that half's velocities by
  // sqrt(4/3) and the other's by sqrt(2/3) (<rho> = 1.5 rho_low): for u = A x, S2 of each pair
  // is then |w_i A x_i - w_s A x_s|^2, summed here directly.
  Particles p = lattice(12, false);
  const double A = 2.0;
  for (std::size_t j = 0; j < p.n_gas(); ++j) {
    p.vx[j] = A * p.x[j];
    p.vy[j] = A * p.y[j];
    p.vz[j] = A * p.z[j];
    p.gas.rho[j] = p.x[j] < 0.5 ? 1.0 : 2.0;
  }
  const tree::Octree t = make_tree(p);
  StructureParams sp;
  sp.fraction = 1.0;
  sp.r_min = 0.1;
  sp.r_max = 0.9;
  sp.n_bins = 4;
  sp.weight = VelocityWeight::SqrtRho;
  const StructureFunctions a = structure_functions(p, t, sp);
  for (std::size_t j = 0; j < p.n_gas(); ++j) p.gas.rho[j] *= 1e3;
  const StructureFunctions b = structure_functions(p, t, sp);
  // The reference: all pairs (s, i), s != i, binned as the code bins them.
  const std::size_t n = p.n_gas();
  double mean = 0;
  for (std::size_t j = 0; j < n; ++j) mean += p.gas.rho[j];
  mean /= double(n);
  std::vector<double> sum(sp.n_bins), cnt(sp.n_bins);
  for (std::size_t s0 = 0; s0 < n; ++s0)
    for (std::size_t i = 0; i < n; ++i) {
      if (i == s0) continue;
      const Vec3 d = p.pos(i) - p.pos(s0);
      const double r = norm(d);
      if (r < sp.r_min || r >= sp.r_max) continue;
      const int bin = int(std::log(r / sp.r_min) / std::log(sp.r_max / sp.r_min) * sp.n_bins);
      const double wi = std::sqrt(p.gas.rho[i] / mean), ws = std::sqrt(p.gas.rho[s0] / mean);
      const Vec3 du = p.vel(i) * wi - p.vel(s0) * ws;
      sum[bin] += dot(du, du);
      cnt[bin] += 1;
    }
  for (int k = 0; k < sp.n_bins; ++k) {
    EXPECT_NEAR(b.S2[k], a.S2[k], 1e-12 * a.S2[k]) << k;
    EXPECT_NEAR(a.S2[k], sum[k] / cnt[k], 1e-9 * a.S2[k]) << k;
  }
}

TEST(StructureFunctions, BoundedPartnersMatchAllPairs) {
  Particles p = lattice(32, true);
  RandomFieldParams rp;
  rp.n = 32;
  rp.k_max = 16;
  rp.seed = 5;
  assign_gas_velocities(make_gaussian_velocity_field(rp), p);
  const tree::Octree t = make_tree(p);
  StructureParams sp;
  sp.r_min = 0.04;
  sp.r_max = 0.3;
  sp.n_bins = 10;
  sp.max_partners = 0;
  const StructureFunctions all = structure_functions(p, t, sp);
  sp.max_partners = 300;
  const StructureFunctions bnd = structure_functions(p, t, sp);
  sp.n_threads = 1;
  const StructureFunctions bnd1 = structure_functions(p, t, sp);
  double worst = 0;
  for (int b = 0; b < sp.n_bins; ++b) {
    worst = std::max(worst, std::abs(bnd.S2[b] / all.S2[b] - 1));
    EXPECT_NEAR(bnd1.S2[b], bnd.S2[b], 1e-10 * bnd.S2[b]);  // thread-count independent
    EXPECT_NEAR(all.S2_par[b] + all.S2_perp[b], all.S2[b], 1e-12 * all.S2[b]);
  }
  std::printf("bounded (M=300) vs all pairs: max |S2_M/S2_all - 1| = %.4f\n", worst);
  EXPECT_LT(worst, 0.03);
}

TEST(StructureFunctions, GaussianFieldMatchesSpectrum) {
  // For a homogeneous isotropic field, S2(l) = 4 int E_1(k) (1 - sin(kl)/(kl)) dk with
  // 1/2 <|u|^2> = int E_1 dk. With eq. (25), E_1 = L_sp sigma_v^2 E (see spectrum.hpp); on the
  // discrete shells int E_1 dk -> sum_b E_1(k_b) Delta k n_modes / (4 pi k_r^2), and sin(kl)/(kl)
  // is evaluated at the shell's mean |k| (Spectrum::k_mean; k_r itself is 40% off in shell 1).
  // The exact discrete form, 2 sum_modes |u(k)|^2 (1 - sin(|k| l)/(|k| l)), is checked too.
  const int n = 64;
  Particles p = lattice(n, true);
  RandomFieldParams rp;
  rp.n = n;
  rp.k_min = 1;
  rp.k_max = 16;
  rp.slope = 5.0 / 3.0;
  rp.seed = 21;
  const VelocityField f = make_gaussian_velocity_field(rp);
  assign_gas_velocities(f, p);  // particles on the nodes: exact samples
  const Spectrum spec = power_spectrum(to_grid(f));
  // Per-mode power for the exact discrete prediction.
  const int nzc = n / 2 + 1;
  std::vector<double> mode_k, mode_p;
  {
    std::vector<std::complex<double>> uk(std::size_t(n) * n * nzc);
    const std::vector<double>* comp[3] = {&f.ux, &f.uy, &f.uz};
    std::vector<double> pw(uk.size(), 0.0);
    for (int c = 0; c < 3; ++c) {
      detail::fft_r2c_3d(n, comp[c]->data(), uk.data(), 1);
      for (std::size_t q = 0; q < uk.size(); ++q) pw[q] += std::norm(uk[q]) / std::pow(double(n), 6);
    }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int kz = 0; kz < nzc; ++kz) {
          const double kx = i <= n / 2 ? i : i - n, ky = j <= n / 2 ? j : j - n;
          const double kk = std::sqrt(kx * kx + ky * ky + double(kz) * kz);
          const std::size_t q = (std::size_t(i) * n + j) * nzc + kz;
          if (kk == 0 || pw[q] == 0) continue;
          mode_k.push_back(2 * kPi * kk);
          mode_p.push_back(pw[q] * ((kz == 0 || kz == n / 2) ? 1.0 : 2.0));
        }
  }
  const tree::Octree t = make_tree(p);
  StructureParams sp;
  sp.r_min = 0.03;
  sp.r_max = 0.45;
  sp.n_bins = 16;
  sp.max_partners = 1000;  // the bounded estimator (BoundedPartnersMatchAllPairs): 64^3 all pairs is slow
  const StructureFunctions s = structure_functions(p, t, sp);
  const double L = 1, dk = 2 * kPi / L;
  double worst = 0, worst_exact = 0;
  for (int b = 0; b < sp.n_bins; ++b) {
    const double l = std::sqrt(s.r2_mean[b]);
    double pred = 0, exact = 0;
    for (std::size_t q = 0; q < spec.k.size(); ++q) {
      const double kr = spec.k_r[q], k = spec.k_mean[q];
      const double E1 = L * spec.sigma_v * spec.sigma_v * spec.E[q];
      pred += 4 * E1 * dk * spec.n_modes[q] / (4 * kPi * kr * kr) * (1 - std::sin(k * l) / (k * l));
    }
    for (std::size_t q = 0; q < mode_k.size(); ++q)
      exact += 2 * mode_p[q] * (1 - std::sin(mode_k[q] * l) / (mode_k[q] * l));
    const bool resolved = l >= 0.05 && l <= 0.4;
    if (resolved) {
      worst = std::max(worst, std::abs(s.S2[b] / pred - 1));
      worst_exact = std::max(worst_exact, std::abs(s.S2[b] / exact - 1));
    }
    std::printf("l=%.4f S2=%.5f shell-pred=%.5f (ratio %.4f) mode-pred=%.5f (ratio %.4f) "
                "S2_par/S2=%.3f pairs=%llu%s\n", l, s.S2[b], pred, s.S2[b] / pred, exact,
                s.S2[b] / exact, s.S2_par[b] / s.S2[b], (unsigned long long)s.n_pairs[b],
                resolved ? "" : " (outside the resolved range)");
  }
  std::printf("Gaussian field: max |S2/S2_pred - 1| over l in [0.05, 0.4]: shell form %.4f, "
              "per-mode form %.4f\n", worst, worst_exact);
  EXPECT_LT(worst, 0.10);
  EXPECT_LT(worst_exact, 0.10);
}

// Sect. 4.1 on a real cluster (GADGET-4 lcdm_gas z = 0, largest halo): the code's all-pairs mean
// over the gas within r200 (fraction = 1) against an independent double loop over the same pairs,
// and the paper's N_s = N/10 subsample estimator against that all-pairs sum within its noise
// (spread over 24 subsample seeds).
TEST(StructureFunctions, SubsampleMatchesAllPairsOnGadgetCluster) {
  const std::string path = std::string(ISPH_SHARED_DIR) + "/data/snapshots/gadget4-lcdm-gas/snapshot_004.hdf5";
  const Dataset d = load_dataset(path);
  const ClusterFrame f = find_cluster_frame(d);
  const Particles& p = d.particles;
  const tree::Octree t = make_tree(p);
  StructureParams sp;
  sp.r_min = 0.01 * f.r200;
  sp.r_max = f.r200;
  sp.n_bins = 8;
  sp.centre = f.centre;
  sp.sample_radius = f.r200;
  sp.fraction = 1.0;
  const StructureFunctions all = structure_functions(p, t, sp);
  // Independent brute force: every ordered pair of gas particles within r200 of the centre.
  std::vector<std::size_t> in;
  for (std::size_t j = 0; j < p.n_gas(); ++j)
    if (norm(p.box.separation(p.pos(j), f.centre)) <= f.r200) in.push_back(j);
  ASSERT_EQ(all.n_sample, in.size());
  ASSERT_EQ(all.n_sub, in.size());
  std::vector<double> s2(sp.n_bins, 0.0), cnt(sp.n_bins, 0.0);
  for (std::size_t a : in)
    for (std::size_t b : in) {
      if (a == b) continue;
      const Vec3 dx = p.box.separation(p.pos(b), p.pos(a));
      const double r = norm(dx);
      if (r < sp.r_min || r > sp.r_max) continue;
      int k = 0;
      while (k + 1 < sp.n_bins && r >= all.r_hi[k]) ++k;
      const double du[3] = {p.vx[b] - p.vx[a], p.vy[b] - p.vy[a], p.vz[b] - p.vz[a]};
      s2[k] += du[0] * du[0] + du[1] * du[1] + du[2] * du[2];
      cnt[k] += 1;
    }
  for (int k = 0; k < sp.n_bins; ++k) {
    ASSERT_EQ(double(all.n_pairs[k]), cnt[k]) << k;
    if (cnt[k] > 0) EXPECT_NEAR(all.S2[k], s2[k] / cnt[k], 1e-10 * all.S2[k]) << k;
  }
  // The subsample estimator (N_s = N / 10) over 24 seeds.
  sp.fraction = 0.1;
  const int K = 24;
  std::vector<double> m1(sp.n_bins, 0.0), m2(sp.n_bins, 0.0);
  std::vector<int> used(sp.n_bins, 0);
  for (int seed = 1; seed <= K; ++seed) {
    sp.seed = uint64_t(seed);
    const StructureFunctions sub = structure_functions(p, t, sp);
    EXPECT_EQ(sub.n_sub, std::size_t(std::llround(0.1 * double(in.size()))));
    for (int k = 0; k < sp.n_bins; ++k)
      if (sub.n_pairs[k] > 0) {
        m1[k] += sub.S2[k];
        m2[k] += sub.S2[k] * sub.S2[k];
        ++used[k];
      }
  }
  int tested = 0;
  for (int k = 0; k < sp.n_bins; ++k) {
    if (used[k] < K || cnt[k] < 200) continue;  // bins with enough pairs in every subsample
    const double mean = m1[k] / K, sd = std::sqrt(std::max(m2[k] / K - mean * mean, 0.0));
    std::printf("  bin %d (r/r200 %.3f-%.3f): all pairs S2 = %.5g (km/s)^2 (%g pairs); subsample mean %.5g, "
                "sd %.3g (%.1f%%), (mean - all) / (sd/sqrt(K)) = %.2f\n",
                k, all.r_lo[k] / f.r200, all.r_hi[k] / f.r200, all.S2[k], cnt[k], mean, sd, 100 * sd / all.S2[k],
                (mean - all.S2[k]) / (sd / std::sqrt(double(K))));
    EXPECT_LT(std::fabs(mean - all.S2[k]), 4 * sd / std::sqrt(double(K)) + 1e-12 * all.S2[k]) << k;
    ++tested;
  }
  std::printf("[structure] GADGET-4 cluster: %zu gas within r200 = %.1f kpc, %d bins tested\n", in.size(), f.r200,
              tested);
  EXPECT_GE(tested, 3);
}
