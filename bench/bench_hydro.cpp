// Hydro loops on a 64^3 periodic perturbed lattice (M4, N_nn = 32): density (eqs. 1-4),
// gradients (eqs. 9-15, 20) and forces (eqs. 13, 16-23), ISPH and standard, 1 and 2 threads.
// Counters: s_per_particle (time per active particle per loop) and s_per_pair (per neighbour
// interaction; the integral gradients loop visits each pair twice: tau, then gradients).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <memory>
#include <random>

#include "hydro/hydro.hpp"
#include "tree/octree.hpp"

using namespace isph;
using namespace isph::hydro;

namespace {

struct Setup {
  Particles p;
  tree::Octree tree;
  tree::NeighbourList nl;
  std::vector<uint32_t> active;
  std::vector<double> radius;
};

Setup& setup() {
  static std::unique_ptr<Setup> s;
  if (s) return *s;
  s = std::make_unique<Setup>();
  Particles& p = s->p;
  const int n = 64;
  const std::size_t N = std::size_t(n) * n * n;
  p.resize({N, 0, 0, 0, 0, 0});
  p.box.length = {1, 1, 1};
  p.box.periodic = {true, true, true};
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  const double dx = 1.0 / n;
  std::size_t k = 0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c, ++k) {
        p.x[k] = p.box.wrap((a + 0.5 + 0.3 * U(rng)) * dx, 0);
        p.y[k] = p.box.wrap((b + 0.5 + 0.3 * U(rng)) * dx, 1);
        p.z[k] = p.box.wrap((c + 0.5 + 0.3 * U(rng)) * dx, 2);
        p.mass[k] = dx * dx * dx;
        p.gas.entropy_pred[k] = 1.0 + 0.2 * U(rng);
        p.gas.vpx[k] = 0.1 * U(rng);
        p.gas.vpy[k] = 0.1 * U(rng);
        p.gas.vpz[k] = 0.1 * U(rng);
        p.gas.alpha[k] = 0.5;
      }
  const auto perm = tree::morton_order(p.x.data(), p.y.data(), p.z.data(), N, p.box);
  p.permute(0, perm);
  s->active.resize(N);
  for (std::size_t i = 0; i < N; ++i) s->active[i] = uint32_t(i);
  s->tree.build(p.x.data(), p.y.data(), p.z.data(), N, p.box);
  HydroParams hp;
  HydroStats st;
  compute_density(p, s->tree, s->active, hp, st);
  s->radius.resize(N);
  for (std::size_t i = 0; i < N; ++i) s->radius[i] = 2.0 * p.gas.h[i];
  s->tree.set_radii(s->radius.data());
  s->nl = tree::build_symmetric_lists(s->tree, s->radius.data());
  compute_gradients(p, s->nl, s->active, hp, st);
  return *s;
}

HydroParams params(int64_t scheme) {
  HydroParams hp;
  hp.gradients = scheme == 0 ? GradientScheme::Integral : GradientScheme::Standard;
  return hp;
}

void counters(benchmark::State& state, std::size_t N, std::size_t pairs_per_iter) {
  using C = benchmark::Counter;
  state.counters["s_per_particle"] = C(double(N), C::kIsIterationInvariantRate | C::kInvert);
  state.counters["s_per_pair"] = C(double(pairs_per_iter), C::kIsIterationInvariantRate | C::kInvert);
  state.SetLabel(state.range(0) == 0 ? "ISPH" : "standard");
}

void BM_Density(benchmark::State& state) {
  Setup& s = setup();
  omp_set_num_threads(int(state.range(1)));
  const HydroParams hp = params(state.range(0));
  HydroStats st;
  for (auto _ : state) {
    st.reset();
    compute_density(s.p, s.tree, s.active, hp, st);
  }
  counters(state, s.active.size(), st.pairs_density);
}

void BM_Gradients(benchmark::State& state) {
  Setup& s = setup();
  omp_set_num_threads(int(state.range(1)));
  const HydroParams hp = params(state.range(0));
  HydroStats st;
  for (auto _ : state) {
    st.reset();
    compute_gradients(s.p, s.nl, s.active, hp, st);
  }
  counters(state, s.active.size(), st.pairs_gradients);
}

void BM_Forces(benchmark::State& state) {
  Setup& s = setup();
  omp_set_num_threads(int(state.range(1)));
  const HydroParams hp = params(state.range(0));
  HydroStats st;
  compute_gradients(s.p, s.nl, s.active, hp, st);
  for (auto _ : state) {
    st.reset();
    compute_forces(s.p, s.nl, s.active, hp, st);
  }
  counters(state, s.active.size(), st.pairs_forces);
}

}  // namespace

BENCHMARK(BM_Density)->ArgsProduct({{0}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Gradients)->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Forces)->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
