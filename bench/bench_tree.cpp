// Tree benchmarks on 64^3 uniform random points in a periodic unit cube:
//   BM_MortonBuild/T      morton_order + permutation + Octree::build, T threads
//   BM_Gather/NN/T        build_gather_lists with radius for ~NN neighbours, T threads
//   BM_Symmetric/NN/T     build_symmetric_lists (radii varying +-10%), T threads
// Counters: ns_per_particle, ns_per_neighbour (time / neighbours found), neighbours (mean).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "core/box.hpp"
#include "tree/octree.hpp"

using namespace isph;
using namespace isph::tree;

namespace {

constexpr std::size_t kN = 64 * 64 * 64;

struct Data {
  std::vector<double> x, y, z;
  Box box;
  Data() {
    box.length = {1, 1, 1};
    box.periodic = {true, true, true};
    std::mt19937_64 g(42);
    std::uniform_real_distribution<double> u(0, 1);
    x.resize(kN);
    y.resize(kN);
    z.resize(kN);
    for (std::size_t i = 0; i < kN; ++i) {
      x[i] = u(g);
      y[i] = u(g);
      z[i] = u(g);
    }
  }
  void sort() {
    const auto p = morton_order(x.data(), y.data(), z.data(), kN, box);
    std::vector<double> a(kN), b(kN), c(kN);
    for (std::size_t k = 0; k < kN; ++k) {
      a[k] = x[p[k]];
      b[k] = y[p[k]];
      c[k] = z[p[k]];
    }
    x.swap(a);
    y.swap(b);
    z.swap(c);
  }
};

const Data& random_data() {
  static Data d;
  return d;
}
const Data& sorted_data() {
  static Data d = [] {
    Data s;
    s.sort();
    return s;
  }();
  return d;
}

double radius_for(double nn) {
  return std::cbrt(3 * nn / (4 * std::numbers::pi * double(kN)));
}

using clk = std::chrono::steady_clock;

void BM_MortonBuild(benchmark::State& st) {
  const Data& d = random_data();
  omp_set_num_threads(int(st.range(0)));
  std::vector<double> a(kN), b(kN), c(kN);
  double ns = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    const auto p = morton_order(d.x.data(), d.y.data(), d.z.data(), kN, d.box);
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < kN; ++k) {
      a[k] = d.x[p[k]];
      b[k] = d.y[p[k]];
      c[k] = d.z[p[k]];
    }
    Octree t;
    t.build(a.data(), b.data(), c.data(), kN, d.box);
    benchmark::DoNotOptimize(t.nodes().data());
    ns += std::chrono::duration<double, std::nano>(clk::now() - t0).count();
  }
  st.counters["ns_per_particle"] = ns / double(st.iterations()) / double(kN);
}

template <bool Sym>
void BM_Lists(benchmark::State& st) {
  const Data& d = sorted_data();
  const double nn = double(st.range(0));
  omp_set_num_threads(int(st.range(1)));
  const double r0 = radius_for(nn);
  std::vector<double> r(kN, r0);
  if (Sym) {
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(0.9, 1.1);
    for (auto& v : r) v = r0 * u(g);
  }
  Octree t;
  t.build(d.x.data(), d.y.data(), d.z.data(), kN, d.box);
  t.set_radii(r.data());
  double ns = 0, found = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    NeighbourList nl = Sym ? build_symmetric_lists(t, r.data()) : build_gather_lists(t, r.data());
    ns += std::chrono::duration<double, std::nano>(clk::now() - t0).count();
    found += double(nl.index.size());
    benchmark::DoNotOptimize(nl.index.data());
  }
  const double it = double(st.iterations());
  st.counters["ns_per_particle"] = ns / it / double(kN);
  st.counters["ns_per_neighbour"] = ns / found;
  st.counters["neighbours"] = found / it / double(kN);
}

}  // namespace

BENCHMARK(BM_MortonBuild)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Lists<false>)
    ->Name("BM_Gather")
    ->ArgsProduct({{32, 58}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Lists<true>)
    ->Name("BM_Symmetric")
    ->ArgsProduct({{32, 58}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
