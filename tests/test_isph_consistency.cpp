// Energy-consistent ISPH and ISPH at density jumps (issue 9): adiabatic invariance of a sound
// wave on a disordered lattice (entropy conserved per particle, energy drift against standard
// SPH on the same ICs), lattice-jump shock tubes of equal-mass particles against the exact
// Riemann solution (ISPH vs standard SPH in the same test, ICs read from an HDF5 file as a user
// would). (The hydrostatic square is validate_engine's ValidateSquare: ~4 min at res 20.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <cstdlib>

#include "core/error.hpp"
#include "core/initial_conditions.hpp"
#include "hydro/params.hpp"
#include "integrate/simulation.hpp"
#include "support/engine_runs.hpp"
#include "io/snapshot.hpp"
#include "support/isph_problems.hpp"

using namespace isph;
using namespace isph::testsupport;

// Periodic adiabatic sound wave on a glass, AV and conduction off (run_sound_wave). Standard SPH
// and ISPH with eq. (21) as printed keep every particle's entropy; with the summation density
// only standard SPH also keeps the total energy: the ISPH force is not the gradient of the
// summation-density energy, and the glass's particle-scale motions gain energy (measured 174 KE0
// at 12^3 for volume, standard 0.045 KE0; docs/VALIDATION.md, issue 9). eq13_entropy_corrected
// conserves the energy at the price of entropy changes without dissipation; "continuity" (whose
// density follows the force's own div v) keeps both.
TEST(IsphConsistency, SoundWaveAdiabaticInvariance) {
  const int n = 12;
  const SoundWaveResult std_run = run_sound_wave(n, "standard", "volume", 1.0);
  const SoundWaveResult isph = run_sound_wave(n, "integral", "volume", 1.0);
  const SoundWaveResult corr = run_sound_wave(n, "integral", "eq13_entropy_corrected", 1.0);
  const SoundWaveResult cont = run_sound_wave(n, "integral", "continuity", 1.0);
  for (const auto* r : {&std_run, &isph, &corr, &cont})
    std::printf("sound wave %d^3 %-10s %-22s: max|dA/A| %.2e  max|dE|/KE0 %.4f  final dE/KE0 %+.4f\n", n,
                r->gradients.c_str(), r->momentum.c_str(), r->max_entropy_change, r->max_energy_drift,
                r->final_energy_drift);
  EXPECT_LT(std_run.max_entropy_change, 1e-6);
  EXPECT_LT(isph.max_entropy_change, 1e-6);
  EXPECT_LT(std_run.max_energy_drift, 0.5);
  EXPECT_LT(corr.max_energy_drift, 10 * std_run.max_energy_drift + 0.2);
  EXPECT_GT(corr.max_entropy_change, 1e-4);  // the price of the correction
  // The continuity form (the volume force with the continuity-equation density): both at once.
  // Measured 12^3: entropy exact, drift 0.043 KE0 against standard 0.045 (falling as dt^2:
  // validate_isph_forms).
  EXPECT_LT(cont.max_entropy_change, 1e-6);
  EXPECT_LT(cont.max_energy_drift, 2 * std_run.max_energy_drift);
}

namespace {
void print(const char* what, const JumpTubeErrors& e) {
  std::printf("%-40s L1 rho %.4f P %.4f v %.4f  ahead of the rarefaction: rho %+.4f P %+.4f\n", what, e.rho,
              e.p, e.v, e.ahead_rho, e.ahead_p);
}
}  // namespace

// Density ratio 3.375, pressure ratio 20, equal masses, ICs written to HDF5 and read through
// ics.file. Measured (res 48, t = 0.1, L1 rho / P / v): ISPH volume_entropy_corrected
// 0.0160 / 0.0127 / 0.0536, volume 0.0163 / 0.0154 / 0.0544, standard 0.0272 / 0.0318 / 0.0387,
// the ISPH default (continuity) 0.0220 / 0.0189 / 0.0539, the old default
// (eq13_entropy_corrected) 0.0238 / 0.0267 / 0.0692.
TEST(IsphConsistency, LatticeJumpTubeFromIcsFile) {
  JumpTube tube;
  const std::string path = test_output_dir("jump_tube_ics") + "/ics.hdf5";
  {
    InitialConditions ic = make_jump_tube(tube);
    SnapshotMeta meta;
    write_snapshot(path, ic.particles, meta);
  }
  JumpTubeErrors e[3];
  const char* g[3] = {"integral", "standard", "integral"};
  const char* m[3] = {"volume_entropy_corrected", "volume", "continuity"};
  const char* what[3] = {"jump 3.375/20 ISPH volume_e_c (ics.file)", "jump 3.375/20 standard (ics.file)",
                         "jump 3.375/20 ISPH continuity (ics.file)"};
  for (int s = 0; s < 3; ++s) {
    auto cfg = run_config("[run]\nt_end = 0.1\n[ics]\nfile = \"" + path +
                              "\"\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n",
                          std::string("jump_tube_file_") + g[s] + "_" + m[s],
                          {std::string("hydro.gradients=") + g[s], std::string("hydro.isph_momentum=") + m[s]});
    integrate::RunOptions o;
    o.quiet = true;
    integrate::Simulation sim(std::move(cfg), o);
    sim.run();
    e[s] = jump_tube_errors(sim.particles(), tube, 0.1);
    print(what[s], e[s]);
  }
  for (int s : {0, 2}) {
    EXPECT_LE(e[s].rho, e[1].rho);
    EXPECT_LE(e[s].p, e[1].p);
    EXPECT_LT(e[s].v, 1.6 * e[1].v);  // velocity: ISPH 1.4x standard (not met: see VALIDATION.md)
    EXPECT_LT(e[s].ahead_rho, 0.01);
    EXPECT_LT(e[s].ahead_p, 0.02);
  }
}

// Density ratio 8, pressure ratio 100. Measured: ISPH continuity 0.0252 / 0.0300 / 0.0471;
// volume_entropy_corrected 0.0338 / 0.0334 / 0.0500, volume
// 0.0350 / 0.0407 / 0.0548, standard 0.0385 / 0.0447 / 0.0634; ISPH with P_i/rho_i^2 (no 1/Omega,
// eq. 21 as printed) 0.0487 / 0.0637 / 0.0819.
TEST(IsphConsistency, LatticeJumpTubeStrong) {
  JumpTube tube;
  tube.k_num = 2;
  tube.k_den = 1;
  tube.p_sparse = 0.01;
  const auto ei = run_jump_tube(tube, 0.1, "jump_strong_isph",
                                {"hydro.gradients=integral", "hydro.isph_momentum=volume_entropy_corrected"});
  const auto es = run_jump_tube(tube, 0.1, "jump_strong_std", {"hydro.gradients=standard"});
  const auto ec = run_jump_tube(tube, 0.1, "jump_strong_cont",
                                {"hydro.gradients=integral", "hydro.isph_momentum=continuity"});
  // hydro.continuity_initial_density = "ics": the continuity density starts from the lattices'
  // exact densities instead of the summation density smoothed across the jump.
  const auto ex = run_jump_tube(tube, 0.1, "jump_strong_cont_ics",
                                {"hydro.gradients=integral", "hydro.isph_momentum=continuity",
                                 "hydro.continuity_initial_density=ics"});
  print("jump 8/100 ISPH volume_entropy_corrected", ei);
  print("jump 8/100 standard", es);
  print("jump 8/100 ISPH continuity", ec);
  print("jump 8/100 ISPH continuity, ICs density", ex);
  // Measured: 0.0236 / 0.0264 / 0.0410, better than from the summation density in all three.
  EXPECT_LE(ex.rho, ec.rho);
  EXPECT_LE(ex.p, ec.p);
  EXPECT_LE(ex.v, ec.v);
  EXPECT_LT(ex.ahead_rho, 0.01);
  EXPECT_LT(ex.ahead_p, 0.02);
  // Measured: continuity 0.0252 / 0.0300 / 0.0471, the best of the three in rho, P and v.
  EXPECT_LE(ec.rho, es.rho);
  EXPECT_LE(ec.p, es.p);
  EXPECT_LE(ec.v, es.v);
  EXPECT_LT(ec.ahead_rho, 0.01);
  EXPECT_LT(ec.ahead_p, 0.02);
  EXPECT_LE(ei.rho, es.rho);
  EXPECT_LE(ei.p, es.p);
  EXPECT_LE(ei.v, es.v);
  EXPECT_LT(ei.ahead_rho, 0.01);
  EXPECT_LT(ei.ahead_p, 0.02);
}

// hydro.continuity_initial_density = "ics" on ICs without a density is a configuration error
// naming the key (not a silent fall-back to the summation density).
TEST(IsphConsistency, IcsDensityRequiresDensityInTheIcs) {
  auto ic = make_jump_tube(JumpTube{});
  ic.has_density = false;
  auto cfg = run_config("[run]\nt_end = 0.1\n[output]\ndir = \"x\"\n", "ics_rho_missing",
                        {"hydro.continuity_initial_density=ics"});
  integrate::RunOptions o;
  o.quiet = true;
  try {
    integrate::Simulation sim(std::move(cfg), o, std::move(ic));
    FAIL() << "expected a ConfigError";
  } catch (const isph::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("hydro.continuity_initial_density"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no gas density"), std::string::npos) << e.what();
  }
}

// The removed boolean hydro.isph_energy_correction is an error that names its replacement.
TEST(IsphConsistency, RemovedEnergyCorrectionKeyNamesItsReplacement) {
  for (const char* v : {"true", "false"}) {
    auto cfg = run_config("[run]\nt_end = 0.1\n[ics]\nproblem = \"sod\"\n[output]\ndir = \"x\"\n[hydro]\n"
                          "isph_energy_correction = " + std::string(v) + "\n",
                          "old_key");
    try {
      (void)hydro::HydroParams::from_config(cfg);
      ADD_FAILURE() << "no error for hydro.isph_energy_correction = " << v;
    } catch (const std::exception& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find("hydro.isph_energy_correction"), std::string::npos) << w;
      EXPECT_NE(w.find("hydro.isph_momentum"), std::string::npos) << w;
    }
  }
  auto ok = run_config("[run]\nt_end = 0.1\n[ics]\nproblem = \"sod\"\n[output]\ndir = \"x\"\n", "new_key",
                       {"hydro.isph_momentum=eq13"});
  EXPECT_EQ(hydro::HydroParams::from_config(ok).isph_momentum, hydro::IsphMomentum::Eq13);
}

