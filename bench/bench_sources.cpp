// Cost of the radiative source terms (physics/source_terms, SourceTerms::apply, paper Sect. 2.4)
// per active gas particle against the cost of the hydro step on the same particles (issue 10:
// the sources may add at most 20% to a hydro step of the radiative zoom). One engine run per case
// on a periodic 32^3 lattice of gas with a sine flow (30 km/s), so that half the gas is
// convergent and, in the dense regimes (n_H = 1 cm^-3, star forming), the KWH criteria let the
// cold part of it form stars. BM_SourcesStep/VARIANT/REGIME:
//   VARIANT 0   no sources: the hydro step alone (density, gradients, forces, lists, tree, kicks)
//           1   cooling only
//           2   cooling + star formation + SNII + SNIa feedback
//   REGIME  0   "floor": all gas at the 1e4 K floor, the steady state of a cool core (the flow
//               re-heats it slightly: ~2 implicit sub-steps back to the floor; with feedback, the
//               heated neighbours of new stars collapse back)
//           1   "collapse": T log-uniform in 1e4 .. 1e7 K, so that most of the gas cools through
//               the 1e5 K peak to the floor during the run (t_cool << dt: the implicit solver's
//               ~100 sub-steps per collapse), the worst case of the solver
//           2   "ICM": n_H = 1e-3 cm^-3, T log-uniform in 1e7 .. 1e8 K (t_cool >> dt: one sub-step),
//               the state of nearly all the gas of the zoom cluster; no star formation (n_H < 0.1)
// Global time steps, so every particle is active in every step. The costs are process CPU times
// of the engine's own phase timers in the same run (robust on a shared machine): counters
//   sources_us   CPU us per active gas particle and step in the "sources" phase
//   hydro_us     CPU us per active gas particle and step in every other phase (output excluded)
//   ratio        sources_us / hydro_us (the 20% target is ratio <= 0.2)
//   stars        star particles at the end of the run
// Args: benchmark flags; OMP_NUM_THREADS (default 1); ISPH_COOLING_DIR must point at the Sutherland & Dopita tables.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

#include "core/config.hpp"
#include "core/initial_conditions.hpp"
#include "core/units.hpp"
#include "eos/eos.hpp"
#include "ics/arrangement.hpp"
#include "integrate/simulation.hpp"

using namespace isph;

namespace {

constexpr int kRes = 32;          // 32^3 gas particles
constexpr double kL = 32.0;       // box side [kpc/h]: spacing 1 kpc/h, m_gas ~ 1e8 Msun at n_H = 1
constexpr double kHubble = 0.7;
constexpr int kSteps = 6;

InitialConditions gas_lattice(int regime) {
  const UnitSystem u = UnitSystem::gadget(kHubble);
  const double n_H = regime == 2 ? 1e-3 : 1.0;  // cm^-3
  const double rho = n_H * cgs::m_p / eos::kHydrogenFraction / u.density_g_cm3();
  const double d = kL / kRes;
  const ics::Points pts = ics::cubic_lattice({kRes, kRes, kRes}, {d, d, d});
  InitialConditions ic;
  Particles& p = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = pts.size();
  p.resize(counts);
  ic.internal_energy.resize(pts.size());
  // Flow amplitude: 30 km/s (Mach ~0.3 at 1e4 K), convergent where cos(2 pi x / L) > 0.
  const double v0 = 30.0 * 1e5 / u.velocity_cm_s;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    p.x[k] = pts.x[k];
    p.y[k] = pts.y[k];
    p.z[k] = pts.z[k];
    p.vx[k] = -v0 * std::sin(2 * std::numbers::pi * p.x[k] / kL);
    p.mass[k] = rho * d * d * d;
    p.id[k] = k + 1;
    // Floor, or log-uniform T in [1e4, 1e7] or [1e7, 1e8] K from a golden-ratio sequence (deterministic, no spatial pattern).
    const double f = std::fmod(0.6180339887498949 * double(k), 1.0);
    const double T = regime == 0 ? 1e4 : regime == 1 ? std::pow(10.0, 4.0 + 3.0 * f) : std::pow(10.0, 7.0 + f);
    const double mu = T > 1e5 ? eos::mu_ionised() : eos::mu_neutral();
    ic.internal_energy[k] = eos::IdealGas{}.u_from_temperature(T, mu) / u.specific_energy_cgs();
  }
  p.box.length = {kL, kL, kL};
  p.box.periodic = {true, true, true};
  ic.description = "bench_sources gas lattice";
  return ic;
}

void BM_SourcesStep(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  const int regime = static_cast<int>(state.range(1));
  const std::string on_cool = variant >= 1 ? "true" : "false", on_sf = variant >= 2 ? "true" : "false";
  const std::string toml =
      "[run]\nunits = \"gadget\"\nhubble = 0.7\nt_end = 1.0\nmax_steps = " + std::to_string(kSteps) +
      "\n[output]\ndir = \"out/bench_sources\"\nsnapshot_interval = 0\nenergy_interval = 1\n"
      "[hydro]\ngradients = \"integral\"\n[integrator]\nglobal_steps = true\n"
      "[cooling]\nenabled = " + on_cool + "\n[star_formation]\nenabled = " + on_sf +
      "\n[feedback]\nenabled = " + on_sf + "\n";
  double sources = 0, rest = 0, updates = 0, stars = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto cfg = Config::load_string(toml, "bench_sources.toml", run_schema());
    integrate::RunOptions opt;
    opt.quiet = true;
    integrate::Simulation sim(std::move(cfg), opt, gas_lattice(regime));
    const auto ph0 = sim.phase_cpu_seconds();
    const auto d0 = sim.hydro_stats().density_particles;
    state.ResumeTiming();
    sim.run();
    state.PauseTiming();
    for (const auto& [k, v] : sim.phase_cpu_seconds()) {
      const double dv = v - (ph0.count(k) ? ph0.at(k) : 0.0);
      if (k == "snapshots" || k == "energy log") continue;  // output, not the step
      (k == "sources" ? sources : rest) += dv;
    }
    updates += double(sim.hydro_stats().density_particles - d0);
    stars += double(sim.particles().count_of(static_cast<int>(PartType::Star)));
    state.ResumeTiming();
  }
  const double it = double(state.iterations());
  state.counters["sources_us"] = 1e6 * sources / updates;
  state.counters["hydro_us"] = 1e6 * rest / updates;
  state.counters["ratio"] = sources / rest;
  state.counters["updates"] = updates / it;
  state.counters["stars"] = stars / it;
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_SourcesStep)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

// One OpenMP thread unless OMP_NUM_THREADS says otherwise (the library never sets the thread
// count; idle threads spinning in libgomp would count in the process CPU time).
int main(int argc, char** argv) {
  if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
