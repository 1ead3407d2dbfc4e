// Idealised NFW cluster ICs (ics/cluster.hpp): the hydrostatic model, the particle realisation,
// the GADGET-layout file round trip, and equilibrium under ISPH in the static NFW potential.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <numbers>

#include "core/config.hpp"
#include "external/potentials.hpp"
#include "ics/cluster.hpp"
#include "integrate/simulation.hpp"
#include "io/snapshot.hpp"
#include "support/engine_runs.hpp"

namespace {

using namespace isph;

ics::ClusterParams small_params(std::size_t n) {
  ics::ClusterParams p;
  p.G = UnitSystem::gadget(0.7).G;
  p.H0 = 0.1;
  p.m200 = 1e4;  // 1e14 Msun/h
  p.concentration = 5;
  p.f_gas = 0.15;
  p.n_gas = n;
  p.r_max_r200 = 2.0;
  p.r_core_r200 = 0.02;
  return p;
}

// Mass in log shells between r_lo and r_hi about the origin.
std::vector<double> shell_masses(const Particles& P, double r_lo, double r_hi, int nb) {
  std::vector<double> m(nb, 0.0);
  for (std::size_t i = 0; i < P.n_gas(); ++i) {
    const double r = std::sqrt(P.x[i] * P.x[i] + P.y[i] * P.y[i] + P.z[i] * P.z[i]);
    if (r < r_lo || r >= r_hi) continue;
    const int b = int(std::log(r / r_lo) / std::log(r_hi / r_lo) * nb);
    m[std::min(b, nb - 1)] += P.mass[i];
  }
  return m;
}

TEST(ClusterModel, HydrostaticAndNormalised) {
  const auto m = ics::make_cluster_model(small_params(1000));
  // r200 of M200 = 1e14 Msun/h at z = 0: 754.8 kpc/h; sigma200 = sqrt(G M / r).
  EXPECT_NEAR(m.r200, 754.85, 0.5);
  EXPECT_NEAR(m.sigma200, std::sqrt(m.par.G * 1e4 / m.r200), 1e-9);
  EXPECT_NEAR(m.gas_mass(m.r200), 0.15 * 1e4, 1e-6 * 1e4);
  EXPECT_LT(m.r500, m.r200);
  EXPECT_GT(m.r500, 0.5 * m.r200);
  // dP/dr = -rho G M / r^2 by centred differences at a few radii.
  for (double x : {0.05, 0.2, 0.5, 1.0, 1.5}) {
    const double r = x * m.r200, d = 1e-3 * r;
    const double dpdr = (m.pressure(r + d) - m.pressure(r - d)) / (2 * d);
    const double rhs = -m.gas_density(r) * m.par.G * m.total_mass(r) / (r * r);
    EXPECT_NEAR(dpdr / rhs, 1.0, 2e-3) << "x = " << x;
  }
  // The NFW potential of the run has the same enclosed mass.
  external::Potential pot;
  pot.kind = external::PotentialKind::NFW;
  pot.G = m.par.G;
  pot.mass = 1e4;
  pot.concentration = 5;
  pot.scale = m.r_s;
  for (double x : {0.1, 1.0}) EXPECT_NEAR(pot.enclosed_mass(x * m.r200) / m.total_mass(x * m.r200), 1.0, 1e-12);
}

TEST(ClusterIcs, RealisationFollowsTheProfile) {
  const auto m = ics::make_cluster_model(small_params(20000));
  auto ic = ics::make_cluster_ics(m);
  const auto& P = ic.particles;
  ASSERT_GT(P.n_gas(), 19000u);
  ASSERT_LE(P.n_gas(), 20000u);
  double mtot = 0;
  for (std::size_t i = 0; i < P.n_gas(); ++i) mtot += P.mass[i];
  EXPECT_NEAR(mtot / m.m_gas, 1.0, 1e-12);
  // Shells (particles at one radius): the model's M_g at each shell radius is the mass below the
  // shell plus half the shell, the next shell lies about one local spacing further out, and the
  // shell's points are isotropic (their mean direction ~ 0).
  std::vector<std::pair<double, std::size_t>> rr;
  for (std::size_t i = 0; i < P.n_gas(); ++i)
    rr.emplace_back(std::sqrt(P.x[i] * P.x[i] + P.y[i] * P.y[i] + P.z[i] * P.z[i]), i);
  std::sort(rr.begin(), rr.end());
  const double mp = P.mass[0];
  std::size_t k = 0, n_shells = 0;
  double prev_r = 0;
  while (k < rr.size()) {
    std::size_t e = k;
    Vec3 dsum{0, 0, 0};
    while (e < rr.size() && std::abs(rr[e].first - rr[k].first) <= 1e-9 * rr[k].first) {
      if (rr[e].first > 0) dsum += P.pos(rr[e].second) * (1.0 / rr[e].first);
      ++e;
    }
    const double ns = double(e - k), r = rr[k].first;
    if (r > 0.01 * m.r200 && e < rr.size()) {
      EXPECT_NEAR(m.gas_mass(r) / ((double(k) + 0.5 * ns) * mp), 1.0, 1e-3) << "shell at r = " << r;
      const double spacing = std::cbrt(mp / m.gas_density(r));
      EXPECT_GT(r - prev_r, 0.5 * spacing);
      EXPECT_LT(r - prev_r, 2.0 * spacing);
      if (ns > 50) {
        EXPECT_LT(norm(dsum) / ns, 0.05);
      }
    }
    prev_r = r;
    k = e;
    ++n_shells;
  }
  EXPECT_GT(n_shells, 20u);
  // u from hydrostatic equilibrium, positive and finite.
  for (double u : ic.internal_energy) ASSERT_TRUE(std::isfinite(u) && u > 0);
}

TEST(ClusterIcs, StirringRescaledToTheRequestedRms) {
  auto par = small_params(5000);
  par.turbulence_rms = 0.3;
  par.rotation = 0.1;
  const auto m = ics::make_cluster_model(par);
  auto ic = ics::make_cluster_ics(m, [](const Vec3& x) { return Vec3{std::sin(x.y / 100), 0, 0}; });
  const auto& P = ic.particles;
  const double om = 0.1 * m.sigma200 / m.r200;
  double s2 = 0, mw = 0;
  for (std::size_t i = 0; i < P.n_gas(); ++i) {
    const double r = std::sqrt(P.x[i] * P.x[i] + P.y[i] * P.y[i] + P.z[i] * P.z[i]);
    if (r >= m.r200) continue;
    const double tx = P.vx[i] + om * P.y[i], ty = P.vy[i] - om * P.x[i], tz = P.vz[i];
    s2 += P.mass[i] * (tx * tx + ty * ty + tz * tz);
    mw += P.mass[i];
  }
  EXPECT_NEAR(std::sqrt(s2 / mw) / m.sigma200, 0.3, 1e-9);
}

// Without stirring, ISPH keeps the ICs in equilibrium: after 40 steps (t ~ 0.025 r200/sigma200,
// about a quarter of a core sound crossing) the shell masses inside r500 change by < 10% and the
// mass-weighted radial velocity rms inside r500 stays below 0.02 sigma200 (stirring: 0.25).
TEST(ClusterIcs, StaysInEquilibriumUnderIsph) {
  const auto m = ics::make_cluster_model(small_params(8000));
  auto ic = ics::make_cluster_ics(m);
  const auto before = shell_masses(ic.particles, 0.05 * m.r200, m.r500, 5);
  const std::string toml = R"(
[run]
t_end = 1.0
units = "gadget"
hubble = 0.7
max_steps = 40
[ics]
file = "unused.hdf5"
[integrator]
dt_max = 0.005
[potential]
type = "nfw"
mass = 10000.0
concentration = 5.0
scale = )" + std::to_string(m.r_s) + "\n";
  auto cfg = testsupport::run_config(toml, "cluster_ics_equilibrium");
  integrate::RunOptions opt;
  opt.quiet = true;
  integrate::Simulation sim(std::move(cfg), opt, std::move(ic));
  sim.run();
  EXPECT_EQ(sim.steps(), 40);
  const Particles& P = sim.particles();
  const auto after = shell_masses(P, 0.05 * m.r200, m.r500, 5);
  for (std::size_t b = 0; b < before.size(); ++b)
    EXPECT_NEAR(after[b] / before[b], 1.0, 0.10) << "shell " << b;
  double s2 = 0, mw = 0;
  for (std::size_t i = 0; i < P.n_gas(); ++i) {
    const Vec3 x = P.pos(i);
    const double r = norm(x);
    if (r >= m.r500 || r <= 0) continue;
    const double vr = dot(P.vel(i), x) / r;
    s2 += P.mass[i] * vr * vr;
    mw += P.mass[i];
  }
  const double vr_rms = std::sqrt(s2 / mw) / m.sigma200;
  std::printf("radial velocity rms inside r500 after %lld steps (t = %.4f): %.4f sigma200\n",
              (long long)sim.steps(), sim.time(), vr_rms);
  EXPECT_LT(vr_rms, 0.02);
}

}  // namespace
