// Multi-scale filter benchmarks (Valdarnini 2019, Sect. 4.2): a 100^3 lattice (jittered) in a
// unit box, r200 = 1/6 so that the 6 r200 cube covers the box, rho = 1, h from N_nn = 32,
// velocity = large-scale shear (wavelength 0.5) + uncorrelated Gaussian noise.
//   BM_TopHatFast/N1/T       fast top-hat th1 (all iterations to convergence), N1^3 particles, T threads
//   BM_TopHatReference/N1/T  paper-faithful HOC iteration, same roots (use a smaller N1)
// Counters: iterations (mean), converged fraction, particles, ns_per_particle (shown in s).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>

#include "analysis/filters/filters.hpp"
#include "tree/octree.hpp"

using namespace isph;
using namespace isph::analysis;

namespace {

Particles make_particles(int n1) {
  Particles P;
  const std::size_t n = static_cast<std::size_t>(n1) * n1 * n1;
  P.resize({n, 0, 0, 0, 0, 0}, Storage::Analysis);
  const double a = 1.0 / n1, h = 0.5 * a * std::cbrt(24.0 / std::numbers::pi);
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::normal_distribution<double> nd(0.0, 0.1);
  std::size_t k = 0;
  for (int iz = 0; iz < n1; ++iz)
    for (int iy = 0; iy < n1; ++iy)
      for (int ix = 0; ix < n1; ++ix, ++k) {
        P.x[k] = (ix + 0.5 + u(g)) * a;
        P.y[k] = (iy + 0.5 + u(g)) * a;
        P.z[k] = (iz + 0.5 + u(g)) * a;
        P.vx[k] = 0.5 * std::sin(4 * std::numbers::pi * P.y[k]) + nd(g);
        P.vy[k] = nd(g);
        P.vz[k] = nd(g);
        P.mass[k] = a * a * a;
        P.gas.rho[k] = 1;
        P.gas.h[k] = h;
        P.id[k] = k;
      }
  P.permute(0, tree::morton_order(P.x.data(), P.y.data(), P.z.data(), n, P.box));  // as load_dataset does
  return P;
}

const Particles& particles(int n1) {
  static int cached_n1 = -1;
  static Particles P;
  if (cached_n1 != n1) {
    P = make_particles(n1);
    cached_n1 = n1;
  }
  return P;
}

void run(benchmark::State& state, bool reference) {
  const int n1 = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const Particles& P = particles(n1);
  FilterParams p;
  p.method = FilterMethod::TopHat1;
  p.r200 = 1.0 / 6.0;
  p.centre = {0.5, 0.5, 0.5};
  p.th_reference = reference;
  omp_set_num_threads(threads);
  FilterResult r;
  for (auto _ : state) {
    r = run_filter(P, p);
    benchmark::DoNotOptimize(r.dv.data());
  }
  double it = 0;
  for (int v : r.iterations) it += v;
  state.counters["iterations"] = it / r.size();
  state.counters["converged"] = double(r.n_converged()) / r.size();
  state.counters["particles"] = double(r.size());
  state.counters["ns_per_particle"] = benchmark::Counter(
      double(r.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_TopHatFast(benchmark::State& s) { run(s, false); }
void BM_TopHatReference(benchmark::State& s) { run(s, true); }

}  // namespace

BENCHMARK(BM_TopHatFast)->Args({100, 2})->Args({40, 2})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TopHatReference)->Args({40, 2})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

BENCHMARK_MAIN();
