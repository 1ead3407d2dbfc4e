// Cosmological ICs: make_box_ics at 64^3 (the example parent boxes), DM only and gas + DM,
// Zel'dovich and 2LPT, and the effective-grid displacement synthesis lpt_displacements at 128^3
// and 256^3 (the zoom's cost is dominated by it). Threads from OMP_NUM_THREADS (fills only; the
// FFTs are single-threaded so that the result does not depend on the thread count).
#include <benchmark/benchmark.h>

#include "ics/cosmological.hpp"

using namespace isph;
using namespace isph::ics;

static void BM_BoxIcs(benchmark::State& st) {
  BoxParams p;
  p.box = 200;
  p.n = int(st.range(0));
  p.lpt = int(st.range(1));
  p.gas = st.range(2) != 0;
  for (auto _ : st) benchmark::DoNotOptimize(make_box_ics(p).rms_displacement);
  st.counters["particles"] = double(p.n) * p.n * p.n * (p.gas ? 2 : 1);
}
BENCHMARK(BM_BoxIcs)->Args({64, 1, 0})->Args({64, 1, 1})->Args({64, 2, 1})->Unit(benchmark::kMillisecond);

static void BM_LptDisplacements(benchmark::State& st) {
  const cosmology::PowerSpectrum ps{cosmology::Parameters{}};
  LptSpec s;
  s.box = 200;
  s.n = int(st.range(0));
  s.lpt = int(st.range(1));
  LptPoints pts;
  for (int i = 0; i < 32; ++i)
    for (int j = 0; j < 32; ++j)
      for (int k = 0; k < 32; ++k) pts.index.push_back({i, j, k});
  for (auto _ : st) benchmark::DoNotOptimize(lpt_displacements(ps, s, {pts})[0].psi1.size());
}
BENCHMARK(BM_LptDisplacements)->Args({128, 1})->Args({128, 2})->Args({256, 1})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
