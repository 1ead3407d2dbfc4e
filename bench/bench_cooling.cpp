// Cost of one particle update of the radiative-cooling source term (physics/cooling,
// Cooling::integrate), GADGET units, 4096 particles per iteration with T and n_H spread over the
// regime (so that the table lookups are not one cached branch):
//   BM_IntegrateHotICM/Z      n_H 1e-4..1e-2 cm^-3, T 1e7..1e8 K, dt = 1 Myr: t_cool >> dt (the common case)
//   BM_IntegrateDenseCold/Z   n_H 1..10 cm^-3, T 1e5.5..1e6.5 K, dt = 10 Myr: t_cool << dt, cools to the floor
//   BM_IntegrateAtFloor/Z     dense gas already at 10^4 K: the early exit
//   BM_CoolingRate/Z          du_dt alone (one T(u) + one Lambda(T, Z))
// Z = 0: primordial (one table); Z = 1: 0.3 Z_sun (two tables, log-interpolated). Counters:
// ns_per_update, substeps per update. Tables from $ISPH_COOLING_DIR (no path compiled in).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/units.hpp"
#include "physics/cooling/cooling.hpp"

using namespace isph;
using namespace isph::physics;

namespace {

constexpr int kN = 4096;

const Cooling& cooling() {
  static const UnitSystem units = UnitSystem::gadget(0.7);
  static const Cooling c = [] {
    CoolingParams p;
    p.enabled = true;
    return Cooling(p, units, 5.0 / 3.0);
  }();
  return c;
}

struct Set {
  std::vector<double> rho, u;
  double dt;
};

// n_H in [10^a, 10^b] cm^-3, T in [10^c, 10^d] K, deterministic spread; dt in Myr.
Set make_set(double a, double b, double c, double d, double dt_myr) {
  const UnitSystem units = UnitSystem::gadget(0.7);
  Set s;
  for (int i = 0; i < kN; ++i) {
    const double f = (i * 0.6180339887498949) - std::floor(i * 0.6180339887498949);
    const double g = (i * 0.7548776662466927) - std::floor(i * 0.7548776662466927);
    const double nH = std::pow(10.0, a + (b - a) * f), T = std::pow(10.0, c + (d - c) * g);
    s.rho.push_back(nH * cgs::m_p / 0.76 / units.density_g_cm3());
    s.u.push_back(cooling().u_from_temperature(T));
  }
  s.dt = dt_myr * 1e6 * cgs::yr / units.time_s();
  return s;
}

void run(benchmark::State& state, const Set& s) {
  const double Z = state.range(0) ? 0.3 * 0.02 : 0.0;
  const Cooling& c = cooling();
  long substeps = 0;
  double sink = 0;
  for (auto _ : state) {
    for (int i = 0; i < kN; ++i) {
      const auto r = c.integrate(s.rho[i], s.u[i], Z, 0.0, s.dt);
      substeps += r.substeps;
      sink += r.u;
    }
    benchmark::DoNotOptimize(sink);
  }
  const double n = double(state.iterations()) * kN;
  state.counters["ns_per_update"] = benchmark::Counter(n * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["substeps"] = double(substeps) / n;
}

void BM_IntegrateHotICM(benchmark::State& state) {
  static const Set s = make_set(-4, -2, 7, 8, 1.0);
  run(state, s);
}
void BM_IntegrateDenseCold(benchmark::State& state) {
  static const Set s = make_set(0, 1, 5.5, 6.5, 10.0);
  run(state, s);
}
void BM_IntegrateAtFloor(benchmark::State& state) {
  static const Set s = make_set(0, 1, 4, 4, 10.0);
  run(state, s);
}
void BM_CoolingRate(benchmark::State& state) {
  static const Set s = make_set(-4, -2, 7, 8, 1.0);
  const double Z = state.range(0) ? 0.3 * 0.02 : 0.0;
  const Cooling& c = cooling();
  double sink = 0;
  for (auto _ : state) {
    for (int i = 0; i < kN; ++i) sink += c.du_dt(s.rho[i], s.u[i], Z);
    benchmark::DoNotOptimize(sink);
  }
  const double n = double(state.iterations()) * kN;
  state.counters["ns_per_update"] = benchmark::Counter(n * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_IntegrateHotICM)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IntegrateDenseCold)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IntegrateAtFloor)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CoolingRate)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
