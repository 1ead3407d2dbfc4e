#pragma once
// Header-only (the test support library links isph_core only). Test problems of the energy-consistent ISPH work (issue 9), shared by test_isph_consistency and
// validate_engine: the periodic adiabatic sound wave on a disordered lattice and the lattice-jump
// shock tube of equal-mass particles.
#include <stdexcept>
#include <string>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <fstream>
#include <sstream>

#include "hydro/params.hpp"
#include "ics/arrangement.hpp"
#include "integrate/simulation.hpp"
#include "support/engine_runs.hpp"
#include "support/riemann_exact.hpp"


namespace isph::testsupport {

struct SoundWaveResult {
  std::string gradients, momentum;
  double max_entropy_change = 0;  // max_i |A_i(t_end) / A_i(0) - 1|
  double max_energy_drift = 0;    // max over the energy rows of |E(t) - E(0)| / KE(0)
  double final_energy_drift = 0;  // (E(t_end) - E(0)) / KE(0)
};
// n^3 particles on a glass (ics::make_block, seed 7) in the periodic unit cube, rho = 1 (equal masses), P = 1, gamma = 5/3, v_x = 0.01 sin(2 pi x);
// AV and conduction off, run to t_end with `hydro.gradients` and `hydro.isph_momentum`.


inline SoundWaveResult run_sound_wave(int n, const std::string& gradients, const std::string& momentum,
                               double t_end, std::vector<std::string> extra = {}) {
  constexpr double kGamma = 5.0 / 3.0;
  InitialConditions ic;
  Particles& p = ic.particles;
  const std::size_t N = std::size_t(n) * n * n;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = N;
  p.resize(counts);
  p.box.length = {1, 1, 1};
  p.box.periodic = {true, true, true};
  ic.internal_energy.resize(N);
  const double d = 1.0 / n, m = d * d * d;
  const double eta = hydro::smoothing_eta(32);
  const std::size_t nn = static_cast<std::size_t>(n);
  const ics::Points pts = ics::make_block(ics::Arrangement::Glass, {nn, nn, nn}, {d, d, d}, {}, 7);
  for (std::size_t k = 0; k < N; ++k) {
    p.x[k] = p.box.wrap(pts.x[k], 0);
    p.y[k] = p.box.wrap(pts.y[k], 1);
    p.z[k] = p.box.wrap(pts.z[k], 2);
    p.vx[k] = 0.01 * std::sin(2 * std::numbers::pi * p.x[k]);
    p.mass[k] = m;
    p.id[k] = k + 1;
    p.gas.h[k] = eta * d;
    ic.internal_energy[k] = 1.0 / (kGamma - 1);  // P = 1 at rho = 1
  }
  ic.has_smoothing_length = true;
  ic.description = "sound wave";
  const std::string name = "sound_" + gradients + "_" + momentum + "_" + std::to_string(n);
  auto cfg = run_config("[run]\nt_end = " + std::to_string(t_end) +
                            "\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n"
                            "[hydro]\nviscosity = \"constant\"\nalpha_min = 0.0\nalpha_max = 0.0\n"
                            "conduction = false\n",
                        name, [&] {
                          extra.push_back("hydro.gradients=" + gradients);
                          extra.push_back("hydro.isph_momentum=" + momentum);
                          return extra;
                        }());
  const std::string dir = cfg.get_string("output.dir");
  integrate::RunOptions o;
  o.quiet = true;
  integrate::Simulation sim(std::move(cfg), o, std::move(ic));
  const auto& g = sim.particles().gas;
  // Entropies by particle ID (the driver reorders particles).
  std::vector<double> a0(N + 1);
  for (std::size_t i = 0; i < N; ++i) a0[sim.particles().id[i]] = g.entropy[i];
  const auto e0 = sim.energy();
  SoundWaveResult r{gradients, momentum};
  const double ke0 = e0.kinetic;
  sim.run();
  const auto e1 = sim.energy();
  r.final_energy_drift = (e1.total() - e0.total()) / ke0;
  // Largest drift over the run from energy.csv (a row every step; column 5 = total).
  std::ifstream in(dir + "/energy.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string f;
    for (int c = 0; c < 5 && std::getline(ss, f, ','); ++c) {}
    r.max_energy_drift = std::max(r.max_energy_drift, std::abs(std::stod(f) - e0.total()) / ke0);
  }
  for (std::size_t i = 0; i < N; ++i)
    r.max_entropy_change = std::max(r.max_entropy_change, std::abs(g.entropy[i] / a0[sim.particles().id[i]] - 1));
  return r;
}


// Lattice-jump shock tube: periodic x in [0, 2); dense gas (rho_d = 1, P_d) on a cubic lattice of
// spacing d = 1/res on [0.5, 1.5), sparse gas on a cubic lattice of spacing k d (k = 3/2: density
// ratio 3.375; k = 2: 8) elsewhere; equal masses m = d^3; cross-section nc d x nc d (nc a
// multiple of the sparse count). Both interfaces launch a shock into the sparse gas and a
// rarefaction into the dense gas.
struct JumpTube {
  int res = 48;
  int k_num = 3, k_den = 2;  // spacing ratio k = k_num / k_den
  int nc = 12;               // dense particles across (nc k_den / k_num sparse ones)
  double p_dense = 1.0, p_sparse = 0.05;
  double rho_sparse() const { const double k = double(k_num) / k_den; return 1.0 / (k * k * k); }
};

inline InitialConditions make_jump_tube(const JumpTube& t) {
  constexpr double kGamma = 5.0 / 3.0;
  const double d = 1.0 / t.res, ds = d * t.k_num / t.k_den;
  if ((t.res * t.k_den) % t.k_num || (t.nc * t.k_den) % t.k_num)
    throw std::invalid_argument("make_jump_tube: counts not divisible by the spacing ratio");
  const int nxs = t.res * t.k_den / t.k_num, ncs = t.nc * t.k_den / t.k_num;
  const std::size_t n = std::size_t(t.res) * t.nc * t.nc + std::size_t(nxs) * ncs * ncs;
  InitialConditions ic;
  Particles& P = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = n;
  P.resize(counts);
  P.box.length = {2.0, t.nc * d, t.nc * d};
  P.box.periodic = {true, true, true};
  ic.internal_energy.resize(n);
  const double m = d * d * d, eta = hydro::smoothing_eta(32);
  std::size_t q = 0;
  auto block = [&](int nx, int ny, double sp, double x0, double rho, double pr) {
    for (int a = 0; a < nx; ++a)
      for (int b = 0; b < ny; ++b)
        for (int c = 0; c < ny; ++c, ++q) {
          P.x[q] = P.box.wrap(x0 + (a + 0.5) * sp, 0);
          P.y[q] = (b + 0.5) * sp;
          P.z[q] = (c + 0.5) * sp;
          P.mass[q] = m;
          P.id[q] = q + 1;
          P.gas.h[q] = eta * sp;
          P.gas.rho[q] = rho;
          P.gas.entropy[q] = P.gas.entropy_pred[q] = pr / std::pow(rho, kGamma);
          ic.internal_energy[q] = pr / ((kGamma - 1) * rho);
        }
  };
  block(t.res, t.nc, d, 0.5, 1.0, t.p_dense);
  block(nxs, ncs, ds, 1.5, t.rho_sparse(), t.p_sparse);
  ic.has_smoothing_length = true;
  ic.has_density = true;
  ic.description = "lattice-jump shock tube";
  return ic;
}

struct JumpTubeErrors {
  double rho = 0, p = 0, v = 0;  // L1 against the exact Riemann solution
  double ahead_rho = 0, ahead_p = 0;  // max rho/rho_d - 1, P/P_d - 1 in the dense gas ahead of
                                      // the rarefaction heads (|x - 1| < 0.5 - c_d t - 0.05)
};
// The interface at x = 1.5 has the dense gas on its left; x < 1 is folded onto it (x -> 2 - x,
// v -> -v).
inline JumpTubeErrors jump_tube_errors(const Particles& p, const JumpTube& tube, double t) {
  constexpr double g = 5.0 / 3.0;
  exact::RiemannSolver rs({1.0, 0.0, tube.p_dense}, {tube.rho_sparse(), 0.0, tube.p_sparse}, g);
  const double head = 0.5 - std::sqrt(g * tube.p_dense) * t - 0.05;
  JumpTubeErrors e;
  for (std::size_t i = 0; i < p.n_gas(); ++i) {
    double x = p.x[i], v = p.vx[i];
    if (x < 1.0) {
      x = 2.0 - x;
      v = -v;
    }
    const auto s = rs.at(x, t, 1.5);
    const double rho = p.gas.rho[i], pr = p.gas.entropy[i] * std::pow(rho, g);
    e.rho += std::abs(rho - s.rho);
    e.p += std::abs(pr - s.p);
    e.v += std::abs(v - s.u);
    if (std::abs(x - 1.0) < head) {
      e.ahead_rho = std::max(e.ahead_rho, rho - 1.0);
      e.ahead_p = std::max(e.ahead_p, pr / tube.p_dense - 1.0);
    }
  }
  const double n = double(p.n_gas());
  e.rho /= n;
  e.p /= n;
  e.v /= n;
  return e;
}

// Runs the tube to t_end with the given hydro overrides (from ICs in memory).
inline JumpTubeErrors run_jump_tube(const JumpTube& tube, double t_end, const std::string& name,
                                    std::vector<std::string> overrides) {
  auto cfg = run_config("[run]\nt_end = " + std::to_string(t_end) +
                            "\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n",
                        name, std::move(overrides));
  integrate::RunOptions o;
  o.quiet = true;
  integrate::Simulation sim(std::move(cfg), o, make_jump_tube(tube));
  sim.run();
  return jump_tube_errors(sim.particles(), tube, t_end);
}

}  // namespace isph::testsupport
