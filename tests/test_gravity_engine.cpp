// Self-gravity in the driver: a Plummer sphere stays in equilibrium (Lagrangian radii, energy),
// a small Evrard collapse conserves energy, restarts with gravity are bit-identical, DM-only and
// gas runs share the time bins, and inconsistent gravity settings stop a run before it writes.
// Long versions: validate_gravity.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/error.hpp"
#include "integrate/simulation.hpp"
#include "ics/problems.hpp"
#include "io/snapshot.hpp"
#include "support/engine_runs.hpp"
#include "support/gravity_runs.hpp"

using namespace isph;
using namespace isph::testsupport;
namespace fs = std::filesystem;

namespace {
integrate::RunOptions quiet() {
  integrate::RunOptions o;
  o.quiet = true;
  return o;
}

const char* kPlummer = R"(
[run]
t_end = 4.0
[ics]
problem = "plummer"
plummer.particles = 2000
[output]
dir = "x"
energy_interval = 0.5
[integrator]
dt_max = 0.05
[gravity]
enabled = true
softening_length = 0.03
)";
}  // namespace

TEST(GravityEngine, PlummerSphereStaysInEquilibrium) {
  auto cfg = run_config(kPlummer, "grav_plummer");
  const std::string dir = cfg.get_string("output.dir");
  integrate::Simulation sim(cfg, quiet());
  const std::vector<double> fr{0.1, 0.5, 0.9};
  const auto r0 = lagrangian_radii(sim.particles(), fr);
  const double e0 = sim.energy().total();
  sim.run();
  const auto r1 = lagrangian_radii(sim.particles(), fr);
  const double e1 = sim.energy().total();
  std::printf("Plummer N=2000 t=4: r10 %.3f -> %.3f, r50 %.3f -> %.3f, r90 %.3f -> %.3f, dE/E %.2e, %lld steps\n",
              r0[0], r1[0], r0[1], r1[1], r0[2], r1[2], (e1 - e0) / std::abs(e0),
              static_cast<long long>(sim.steps()));
  // Virial equilibrium of the sampled ICs: 2K + W ~ 0; exact Plummer energy -3 pi / 64.
  EXPECT_NEAR(e0, -3 * std::numbers::pi / 64, 0.03);
  // N = 2000 samples are a few per cent off virial equilibrium (2K/|W| = 0.985 for one seed) and
  // relax a little: measured r50 -5%, r90 -0.6%, r10 -5% by t = 4 (validate_gravity: N = 20000
  // stays within 2% for 20 time units). A wrong force law changes them by far more.
  EXPECT_NEAR(r1[1] / r0[1], 1.0, 0.08);
  EXPECT_NEAR(r1[2] / r0[2], 1.0, 0.05);
  EXPECT_NEAR(r1[0] / r0[0], 1.0, 0.12);  // 200 particles: sampling noise
  EXPECT_LT(std::abs(e1 - e0) / std::abs(e0), 5e-3);
  // energy.csv has the potential energy in it.
  const auto rows = read_energy_csv(dir + "/energy.csv");
  ASSERT_GE(rows.size(), 8u);
  EXPECT_LT(rows.front().potential, -0.3);
  EXPECT_NEAR(rows.front().total, e0, 1e-12);
}

namespace {
void check_restart(const std::string& base, const std::string& name) {
  auto cfg_a = run_config(base, name + "_a");
  const std::string dir_a = cfg_a.get_string("output.dir");
  integrate::Simulation a(cfg_a, quiet());
  a.run();
  auto cfg_b = run_config(base, name + "_b");
  integrate::RunOptions ro = quiet();
  ro.restart_snapshot = dir_a + "/snapshot_001.hdf5";
  integrate::Simulation b(cfg_b, ro);
  b.run();
  const Particles& pa = a.particles();
  const Particles& pb = b.particles();
  EXPECT_EQ(a.steps(), b.steps());
  ASSERT_EQ(testsupport::first_difference(pa, pb), "");
}
}  // namespace

TEST(GravityEngine, GasRestartIsBitIdentical) {
  check_restart(R"(
[run]
t_end = 0.4
[ics]
problem = "evrard"
resolution = 5
[output]
dir = "x"
snapshot_interval = 0.2
[integrator]
dt_max = 0.05
[gravity]
enabled = true
softening_length = 0.02
)", "grav_restart_gas");
}

TEST(GravityEngine, RestartIsBitIdentical) {
  const std::string base = R"(
[run]
t_end = 0.4
[ics]
problem = "plummer"
plummer.particles = 500
[output]
dir = "x"
snapshot_interval = 0.2
[integrator]
dt_max = 0.05
[gravity]
enabled = true
softening_length = 0.05
)";
  check_restart(base, "grav_restart_dm");
}

namespace {
// Small Evrard collapse to t = 1.5 (past the bounce); returns (min E_pot, max E_th, max |E - E0|).
// tag: the output directory's suffix, unique per call site (ctest runs tests in parallel).
std::array<double, 3> small_evrard(const std::string& gradients, const std::string& tag,
                                   const std::vector<std::string>& extra = {}) {
  auto cfg = run_config(R"(
[run]
t_end = 1.5
[ics]
problem = "evrard"
resolution = 6
[output]
dir = "x"
energy_interval = 0.05
[integrator]
dt_max = 0.05
[gravity]
enabled = true
softening_length = 0.02
)", "grav_evrard_" + gradients + "_" + tag,
                        [&] {
                          std::vector<std::string> set{"hydro.gradients=\"" + gradients + "\""};
                          set.insert(set.end(), extra.begin(), extra.end());
                          return set;
                        }());
  const std::string dir = cfg.get_string("output.dir");
  integrate::Simulation sim(cfg, quiet());
  const auto e0 = sim.energy();
  // Initial energies: thermal = 0.05 exactly; potential of rho ~ 1/r is -2/3 G M^2 / R.
  EXPECT_NEAR(e0.thermal, 0.05, 0.005);
  EXPECT_NEAR(e0.potential, -2.0 / 3.0, 0.04);
  sim.run();
  const auto rows = read_energy_csv(dir + "/energy.csv");
  double wmin = 0, thmax = 0, drift = 0;
  for (const auto& r : rows) {
    wmin = std::min(wmin, r.potential);
    thmax = std::max(thmax, r.thermal);
    drift = std::max(drift, std::abs(r.total - rows.front().total));
  }
  std::string set;
  for (const auto& e : extra) set += e + " ";
  std::printf("Evrard %s %s N=%zu to t=1.5: E0 %.4f, min E_pot %.3f, max E_th %.3f, max |dE| %.4f (%lld steps)\n",
              gradients.c_str(), set.c_str(), sim.particles().size(), rows.front().total, wmin, thmax, drift,
              static_cast<long long>(sim.steps()));
  return {wmin, thmax, drift};
}
}  // namespace

// Drift on demand with self-gravity (integrator.drift_on_demand): every position is drifted each
// step (the gravity tree reads them all), h as the gas tree's searches reach it. Against the
// drift of every h at every step: the same Evrard collapse to rounding (individual steps, to
// t = 0.8: into the collapse).
TEST(GravityEngine, DriftOnDemandOfTheGasMatchesTheFullDrift) {
  auto run = [](bool on) {
    auto cfg = run_config(R"(
[run]
t_end = 0.8
[ics]
problem = "evrard"
resolution = 5
[output]
dir = "x"
[integrator]
dt_max = 0.05
[gravity]
enabled = true
softening_length = 0.02
)", on ? "grav_drift_on_demand_on" : "grav_drift_on_demand_off",
                          {std::string("integrator.drift_on_demand=") + (on ? "true" : "false")});
    auto sim = std::make_unique<integrate::Simulation>(cfg, quiet());
    sim->run();
    return sim;
  };
  const auto a = run(true), b = run(false);
  EXPECT_EQ(a->steps(), b->steps());
  const auto d = testsupport::difference_by_id(a->particles(), b->particles());
  std::printf("Evrard, drift on demand against the full drift: max |dx| %.2e, |dv| %.2e of v_max %.3g, A %.2e, "
              "h %.2e (relative), %lld steps\n", d.dx, d.dv, d.v_max, d.entropy, d.h, static_cast<long long>(a->steps()));
  EXPECT_LT(d.dx, 1e-9);
  EXPECT_LT(d.dv, 1e-7 * d.v_max);
  EXPECT_LT(d.entropy, 1e-7);
  EXPECT_LT(d.h, 1e-9);
}

TEST(GravityEngine, EvrardCollapseConservesEnergyStandardSPH) {
  const auto [wmin, thmax, drift] = small_evrard("standard", "std");
  EXPECT_LT(wmin, -1.8);  // the collapse happened
  EXPECT_GT(thmax, 0.9);
  EXPECT_LT(drift, 0.01);  // measured 0.0009 (0.15% of abs(E); 0.0017 in session 3)
}

TEST(GravityEngine, EvrardCollapseISPH) {
  // The default ISPH form (hydro.isph_momentum = continuity) collapses nearly as deep as standard
  // SPH (min W -2.23 against -2.28; the old default eq13_entropy_corrected reached only -1.70);
  // measured max |dE| 0.0057 (0.9% of |E|; standard SPH 0.0009; 0.0047 with session 16's tree
  // groups, 0.0053 with 10x more accurate gravity: the gravity's errors shift it by +-0.0005;
  // 0.0117 in session 6, before the limiter ratio 2 and the current C of inactive neighbours).
  const auto [wmin, thmax, drift] = small_evrard("integral", "isph");
  EXPECT_LT(wmin, -2.0);
  EXPECT_GT(thmax, 1.0);
  EXPECT_LT(drift, 0.008);
}

TEST(GravityEngine, EvrardIsphUsesTheCurrentMatricesOfInactiveNeighbours) {
  // Individual time steps: an active particle's pair vectors use C_j of its inactive neighbours.
  // Kept from j's own last step unchanged (the behaviour until session 12) the pair forces were
  // those of no synchronous evaluation and the energy error was first order in the neighbours'
  // steps (N = 5616: 2.17% against 0.39% with global steps). "current" recomputes C_j at the
  // current positions; "scaled" keeps j's h^2 C and divides by its drifted h^2 (exact for a
  // homologous compression, no search; the default). Gravity here is 10x more accurate than the
  // default (alpha 0.0005) and in double precision, so that its errors neither add to nor cancel
  // the hydro's: with the default alpha the ratios below moved by up to a third when the tree's
  // target groups changed (session 17), and with the single-precision terms (~1e-6 relative) by
  // a fifth (session 18: global 0.0021, scaled 0.0074 with full pair terms). Measured max |dE| (N = 912; docs/VALIDATION.md "Session 17"), full pair terms:
  // current 0.0045, scaled 0.0062, global 0.0026; the default "jumps": current 0.0051, scaled
  // 0.0053, global 0.0027 (the unscaled C of the last step: 0.0081 with the default gravity).
  const std::string full = "hydro.isph_pair_terms=\"full\"", grav = "gravity.alpha=0.0005",
                    dbl = "gravity.single_precision=false";
  const auto cur = small_evrard("integral", "current", {grav, dbl, full, "hydro.isph_inactive_matrices=\"current\""});
  const auto sc = small_evrard("integral", "scaled", {grav, dbl, full, "hydro.isph_inactive_matrices=\"scaled\""});
  const auto glob = small_evrard("integral", "global", {grav, dbl, full, "integrator.global_steps=true"});
  EXPECT_LT(cur[2], 2.0 * glob[2]);
  EXPECT_LT(sc[2], 2.8 * glob[2]);
  const auto cur_j = small_evrard("integral", "current_jumps", {grav, dbl, "hydro.isph_inactive_matrices=\"current\""});
  const auto sc_j = small_evrard("integral", "scaled_jumps", {grav, dbl, "hydro.isph_inactive_matrices=\"scaled\""});
  const auto glob_j = small_evrard("integral", "global_jumps", {grav, dbl, "integrator.global_steps=true"});
  EXPECT_LT(cur_j[2], 2.2 * glob_j[2]);
  EXPECT_LT(sc_j[2], 2.3 * glob_j[2]);
}

TEST(GravityEngine, InconsistentSettingsWriteNothing) {
  const std::string dir = test_output_dir("grav_bad");
  // A periodic box without a PM mesh.
  auto cfg = Config::load_string("[run]\nt_end = 0.1\n[ics]\nproblem = \"uniform\"\nresolution = 8\n[output]\ndir = \"" +
                                     dir + "\"\n[gravity]\nenabled = true\nsoftening_length = 0.01\n",
                                 "bad.toml", run_schema());
  try {
    integrate::Simulation sim(cfg, quiet());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("pm_grid"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir));
  // Fixed softening without a length.
  auto cfg2 = Config::load_string("[run]\nt_end = 0.1\n[ics]\nproblem = \"plummer\"\n[output]\ndir = \"" + dir +
                                      "\"\n[gravity]\nenabled = true\n",
                                  "bad2.toml", run_schema());
  EXPECT_THROW(integrate::Simulation(cfg2, quiet()), ConfigError);
  EXPECT_FALSE(fs::exists(dir));
}

// Gas and dark matter together: an Evrard gas sphere with a Plummer DM clump at its centre
// (20% of the mass). Both types feel gravity in the same time bins; energy and momentum hold.
TEST(GravityEngine, GasAndDarkMatterTogether) {
  const std::string toml = R"(
[run]
t_end = 0.5
[ics]
problem = "evrard"
resolution = 5
[output]
dir = "x"
energy_interval = 0.05
[integrator]
dt_max = 0.05
[gravity]
enabled = true
softening_length = 0.02
[hydro]
gradients = "standard"
)";
  auto cfg = run_config(toml, "grav_gas_dm");
  InitialConditions gas = ics::make_problem(cfg);
  InitialConditions dm = ics::plummer_sphere(300, 3);
  const std::size_t ng = gas.particles.size(), nd = dm.particles.size();
  InitialConditions ic;
  ic.internal_energy = gas.internal_energy;
  ic.has_smoothing_length = true;
  Particles& P = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = ng;
  counts[1] = nd;
  P.resize(counts);
  P.box = gas.particles.box;
  const double c = dm.particles.box.length.x * 0.5, scale = 0.2;
  for (std::size_t i = 0; i < ng + nd; ++i) {
    const bool g = i < ng;
    const Particles& S = g ? gas.particles : dm.particles;
    const std::size_t j = g ? i : i - ng;
    P.x[i] = g ? S.x[j] : 1 + scale * (S.x[j] - c);
    P.y[i] = g ? S.y[j] : 1 + scale * (S.y[j] - c);
    P.z[i] = g ? S.z[j] : 1 + scale * (S.z[j] - c);
    P.mass[i] = g ? 0.8 * S.mass[j] : 0.2 * S.mass[j];
    P.id[i] = i + 1;
    if (g) {
      P.gas.h[i] = S.gas.h[j];
      ic.internal_energy[i] = gas.internal_energy[j];
    }
  }
  const std::string dir = cfg.get_string("output.dir");
  integrate::Simulation sim(cfg, quiet(), std::move(ic));
  sim.run();
  const auto rows = read_energy_csv(dir + "/energy.csv");
  ASSERT_GE(rows.size(), 5u);
  double drift = 0;
  for (const auto& r : rows) drift = std::max(drift, std::abs(r.total - rows.front().total));
  const Particles& Q = sim.particles();
  Vec3 mom{};
  double vdm = 0, msum = 0;
  for (std::size_t i = 0; i < Q.size(); ++i) {
    mom += Q.vel(i) * Q.mass[i];
    msum += Q.mass[i] * norm(Q.vel(i));
    if (i >= Q.n_gas()) vdm = std::max(vdm, norm(Q.vel(i)));
  }
  std::printf("gas + DM (%zu + %zu): max |dE| %.2e of E0 %.4f, |P| / sum m|v| %.2e\n", ng, nd, drift,
              rows.front().total, norm(mom) / msum);
  EXPECT_LT(drift / std::abs(rows.front().total), 0.01);
  EXPECT_LT(norm(mom) / msum, 1e-2);
  EXPECT_GT(vdm, 0.1);  // the DM clump is bound and moving
}
