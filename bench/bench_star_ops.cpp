// Star-formation operations of Particles (issue 10) on N particles (half gas, 1000 stars):
//   BM_SpawnStar/N          one spawn_star per iteration (the gas particle's state copied, new ID,
//                           the star appended; array growth by N/16 amortised over the spawns)
//   BM_ConvertBatch200/N    convert_gas_to_stars of 200 spread-out gas particles per iteration
//                           (hole filling, the per-type cascade, one rotation of the star arrays)
// items_per_second = particles changed per CPU second. The cost per particle changed does not
// grow like N (only through the cache misses of the random accesses and, for conversions, the
// rotation of the n_star star values per call).
#include <benchmark/benchmark.h>

#include <vector>

#include "core/particles.hpp"

using namespace isph;

namespace {

Particles make(std::size_t n) {
  Particles p;
  p.resize({n / 2, n / 2 - 1000, 0, 0, 1000, 0});
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.id[i] = i + 1;
    p.mass[i] = 1;
  }
  return p;
}

void BM_SpawnStar(benchmark::State& st) {
  Particles p = make(static_cast<std::size_t>(st.range(0)));
  std::size_t k = 0;
  for (auto _ : st) benchmark::DoNotOptimize(p.spawn_star((k++ * 7919) % p.n_gas(), 1e-9, 0.5));
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_SpawnStar)->Arg(10000)->Arg(1000000)->Unit(benchmark::kMicrosecond);

void BM_ConvertBatch200(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  Particles p = make(n);
  std::vector<std::size_t> idx(200);
  const std::vector<double> tf(200, 0.5);
  for (auto _ : st) {
    if (p.n_gas() < 400) {
      st.PauseTiming();
      p = make(n);
      st.ResumeTiming();
    }
    for (std::size_t j = 0; j < idx.size(); ++j) idx[j] = j * (p.n_gas() / idx.size());
    benchmark::DoNotOptimize(p.convert_gas_to_stars(idx, tf));
  }
  st.SetItemsProcessed(st.iterations() * 200);
}
BENCHMARK(BM_ConvertBatch200)->Arg(10000)->Arg(1000000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
