// Halo finding on 10^6 dark-matter particles in a periodic box at the mean matter density
// (0.3 rho_c, h = 0.7, z = 0): 60% of the particles in NFW halos (c = 7, truncated at 2 r200)
// whose particle counts follow dN/dn ~ n^-1.9 between 40 and 40000, 40% uniform.
//   BM_Fof/T     find_fof_groups (b = 0.2, (V/N)^(1/3)), T threads
//   BM_Halos/T   find_halos: FoF + tree + shrinking-sphere centres + SO (M200, M500), T threads
// Counters: ns_per_particle (of the whole set), groups, halos.
// Usage: build/bench/bench_halos [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/dataset.hpp"
#include "halos/catalogue.hpp"

using namespace isph;

namespace {

constexpr std::size_t kN = 1000000;
constexpr double kPi = std::numbers::pi;

double mu(double x) { return std::log1p(x) - x / (1 + x); }

const analysis::Dataset& dataset() {
  static const analysis::Dataset d = [] {
    analysis::Dataset d;
    d.units = analysis::physical_units();
    d.hubble = 0.7;
    d.has_hubble = true;
    d.omega_m = 0.3;
    d.omega_lambda = 0.7;
    d.cosmological = true;
    d.path = "bench";
    const double rc = analysis::critical_density(d), mp = 1e9;
    const double L = std::cbrt(double(kN) * mp / (0.3 * rc));
    Particles& p = d.particles;
    p.resize({0, kN, 0, 0, 0, 0});
    p.box.length = {L, L, L};
    p.box.periodic = {true, true, true};
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> U(0, 1);
    std::size_t i = 0;
    const std::size_t n_halo = kN * 6 / 10;
    const double c = 7, xmax = 2 * c;
    while (i < n_halo) {
      // n from dN/dn ~ n^-1.9 on [40, 40000] (inverse CDF).
      const double a = -0.9, lo = std::pow(40.0, a), hi = std::pow(40000.0, a);
      std::size_t n = std::size_t(std::pow(lo + U(rng) * (hi - lo), 1 / a));
      n = std::min(n, n_halo - i);
      const double m200 = double(n) * mp * mu(c) / mu(xmax);
      const double rs = std::cbrt(3 * m200 / (4 * kPi * 200 * rc)) / c;
      const Vec3 ctr{L * U(rng), L * U(rng), L * U(rng)};
      for (std::size_t k = 0; k < n; ++k, ++i) {
        const double t = U(rng) * mu(xmax);
        double l = 0, h = xmax;
        for (int it = 0; it < 50; ++it) ((mu(0.5 * (l + h)) < t) ? l : h) = 0.5 * (l + h);
        const double r = 0.5 * (l + h) * rs, cz = 2 * U(rng) - 1, ph = 2 * kPi * U(rng), s = std::sqrt(1 - cz * cz);
        const Vec3 q = ctr + Vec3{r * s * std::cos(ph), r * s * std::sin(ph), r * cz};
        p.x[i] = p.box.wrap(q.x, 0);
        p.y[i] = p.box.wrap(q.y, 1);
        p.z[i] = p.box.wrap(q.z, 2);
      }
    }
    for (; i < kN; ++i) {
      p.x[i] = L * U(rng);
      p.y[i] = L * U(rng);
      p.z[i] = L * U(rng);
    }
    for (std::size_t k = 0; k < kN; ++k) {
      p.mass[k] = mp;
      p.id[k] = k + 1;
    }
    return d;
  }();
  return d;
}

using clk = std::chrono::steady_clock;

void BM_Fof(benchmark::State& st) {
  const auto& d = dataset();
  omp_set_num_threads(int(st.range(0)));
  double ns = 0, groups = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    const auto r = halos::find_fof_groups(d);
    ns += std::chrono::duration<double, std::nano>(clk::now() - t0).count();
    groups = double(r.groups.size());
  }
  st.counters["ns_per_particle"] = ns / double(st.iterations()) / double(kN);
  st.counters["groups"] = groups;
}

void BM_Halos(benchmark::State& st) {
  const auto& d = dataset();
  omp_set_num_threads(int(st.range(0)));
  double ns = 0, groups = 0, halos = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    const auto c = halos::find_halos(d);
    ns += std::chrono::duration<double, std::nano>(clk::now() - t0).count();
    groups = double(c.fof.groups.size());
    halos = double(c.halos.size());
  }
  st.counters["ns_per_particle"] = ns / double(st.iterations()) / double(kN);
  st.counters["groups"] = groups;
  st.counters["halos"] = halos;
}

}  // namespace

BENCHMARK(BM_Fof)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_Halos)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_MAIN();
