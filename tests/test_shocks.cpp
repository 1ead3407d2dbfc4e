// Shock finder of Appendix A (analysis/shocks.hpp) on engine runs: planar shocks of Mach 1.5 and
// 3 driven into gas at rest (rho = 1, P = 1) by post-shock gas set up with the exact
// Rankine-Hugoniot state (support/shock_tube.hpp; Mach 10 is in validate_shocks), and a smooth
// subsonic flow that must give no detections.
#include <gtest/gtest.h>

#include "support/shock_tube.hpp"

TEST(ShockFinder, RankineHugoniotHelper) {
  const RH s = rankine_hugoniot(3.0);
  // Mass and momentum flux across the shock in its rest frame.
  EXPECT_NEAR(1.0 * s.vs, s.r * (s.vs - s.u2), 1e-12);
  EXPECT_NEAR(1.0 + s.vs * s.vs, s.p2 + s.r * (s.vs - s.u2) * (s.vs - s.u2), 1e-12);
}

TEST(ShockFinder, Mach1p5) { expect_mach(1.5, "shock_m1p5"); }
TEST(ShockFinder, Mach3) { expect_mach(3.0, "shock_m3"); }

// Bulk motions (the point of eq. A8): a uniform boost of the whole flow leaves the upstream-frame
// Mach numbers unchanged; the literal lab-frame A9 changes by the boost over c_u.
TEST(ShockFinder, GalileanInvariance) {
  const ShockRun& r = run_shock(3.0, "shock_m3");
  Particles p = r.particles;
  const double boost = 2.0;
  for (std::size_t i = 0; i < p.n_gas(); ++i) p.vx[i] += boost;
  tree::Octree tree;
  tree.build(p.x.data(), p.y.data(), p.z.data(), p.n_gas(), p.box);
  const analysis::ShockResult b = analysis::find_shocks(p, tree, analysis::ShockParams{});
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.n_gas(); ++i) {
    ASSERT_NEAR(b.mask.mach[i], r.result.mask.mach[i], 1e-9 * (1 + r.result.mask.mach[i]));
    n += b.mask.mach[i] > 0;
  }
  EXPECT_EQ(n, r.result.n_shocks);
  analysis::ShockParams lab;
  lab.frame = analysis::MachFrame::Lab;
  const analysis::ShockResult a = analysis::find_shocks(r.particles, tree, lab);
  // Upstream at rest: the literal A9 agrees with the default at the detected front particles.
  std::vector<double> rel;
  for (std::size_t i = 0; i < p.n_gas(); ++i)
    if (r.result.mask.mach[i] > 0 && a.mask.mach[i] > 0)
      rel.push_back(std::abs(a.mask.mach[i] - r.result.mask.mach[i]) / r.result.mask.mach[i]);
  ASSERT_FALSE(rel.empty());
  EXPECT_LT(median(rel), 0.05);
}

// A smooth subsonic random velocity field on a uniform periodic lattice, evolved by the engine:
// no particle may be flagged as a shock.
TEST(ShockFinder, SubsonicSmoothFieldHasNoShocks) {
  const int n1 = 20;
  const double d = 1.0 / n1;
  InitialConditions ic;
  Particles& P = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = std::size_t(n1) * n1 * n1;
  P.resize(counts);
  P.box.periodic = {true, true, true};
  ic.internal_energy.resize(counts[0]);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 2 * std::numbers::pi);
  struct Mode { int kx, ky, kz; double ph[3]; };
  std::vector<Mode> modes;
  for (int kx = -2; kx <= 2; ++kx)
    for (int ky = -2; ky <= 2; ++ky)
      for (int kz = -2; kz <= 2; ++kz)
        if (kx * kx + ky * ky + kz * kz > 0 && kx * kx + ky * ky + kz * kz <= 4)
          modes.push_back({kx, ky, kz, {U(rng), U(rng), U(rng)}});
  const double c = std::sqrt(kGamma), amp = 0.03 * c / std::sqrt(double(modes.size()));
  std::size_t k = 0;
  for (int i = 0; i < n1; ++i)
    for (int j = 0; j < n1; ++j)
      for (int l = 0; l < n1; ++l, ++k) {
        P.x[k] = (i + 0.5) * d; P.y[k] = (j + 0.5) * d; P.z[k] = (l + 0.5) * d;
        double v[3] = {0, 0, 0};
        for (const Mode& m : modes) {
          const double a = 2 * std::numbers::pi * (m.kx * P.x[k] + m.ky * P.y[k] + m.kz * P.z[k]);
          for (int q = 0; q < 3; ++q) v[q] += amp * std::sin(a + m.ph[q]);
        }
        P.vx[k] = v[0]; P.vy[k] = v[1]; P.vz[k] = v[2];
        P.mass[k] = d * d * d;
        P.id[k] = k + 1;
        P.gas.h[k] = ics::smoothing_eta(32) * d;
        P.gas.rho[k] = 1;
        ic.internal_energy[k] = 1.0 / (kGamma - 1);
      }
  ic.has_smoothing_length = true;
  integrate::Simulation sim(tube_config("shock_subsonic", 0.1), quiet(), std::move(ic));
  sim.run();
  Particles p = sim.particles();
  double vmax = 0;
  for (std::size_t i = 0; i < p.n_gas(); ++i)
    vmax = std::max(vmax, std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]));
  tree::Octree tree;
  analysis::prepare_shock_fields(p, tree, hydro::HydroParams{});
  const analysis::ShockResult R = analysis::find_shocks(p, tree, analysis::ShockParams{});
  std::size_t shocked = 0;
  for (std::size_t i = 0; i < p.n_gas(); ++i) shocked += R.mask.shocked(i);
  std::printf("[subsonic] max |v|/c = %.3f, M_i > 0: %zu, M_i > 1.2: %zu, rejected by jump %zu\n",
              vmax / c, R.n_shocks, shocked, R.count(analysis::ShockFlag::Jump));
  EXPECT_LT(vmax / c, 0.5);
  EXPECT_EQ(R.n_shocks, 0u);
  EXPECT_EQ(shocked, 0u);
}
