// Cost of the simulation's neighbour search on a run's own gas and active sets: the gas of an
// ISPH snapshot (positions, SmoothingLength), the tree the run builds over it, and as targets the
// gas particles of the smallest time bins (TimeBin >= max bin - k: the active sets of most steps
// of a zoom run), or every gas particle. For each set: CPU us per target of the search one force
// evaluation makes (hydro::candidate_lists: symmetric lists within the density query radius of
// the targets and zeta h of the others) and of the final symmetric lists cut out of them
// (hydro::symmetric_lists_from_candidates), best of 5, with the list lengths; first with the
// particles in the snapshot's order, then in Morton order (what the run restores at its
// synchronisation points: with it the tree order is the index order and consecutive targets are
// neighbours in space).
// Usage: bench_lists_zoom SNAPSHOT [threads = 2]
// Example (session 18, docs/BENCHMARKS.md): the 74^3 zoom's snapshot_003 (a = 0.367).
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "hydro/params.hpp"
#include "hydro/pass.hpp"
#include "io/snapshot.hpp"

using namespace isph;

namespace {
double cpu_now() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_lists_zoom SNAPSHOT [threads = 2]\n");
    return 2;
  }
  const std::string path = argv[1];
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  omp_set_num_threads(threads);
  SnapshotMeta meta;
  Particles P = read_snapshot(path, &meta);
  const std::size_t ng = P.n_gas();
  if (ng == 0) {
    std::fprintf(stderr, "bench_lists_zoom: %s has no gas\n", path.c_str());
    return 2;
  }
  int bmax = 0;
  for (std::size_t i = 0; i < ng; ++i) bmax = std::max<int>(bmax, P.time_bin[i]);
  const hydro::HydroParams hp;
  std::printf("# bench_lists_zoom %s: %zu gas, a = %.4f, threads %d, largest gas time bin %d\n", path.c_str(), ng,
              meta.time, threads, bmax);
  std::vector<double> radii;
  tree::NeighbourList cand, fin;
  for (int order = 0; order < 2; ++order) {
    if (order == 1) {  // what Simulation::reorder does at a synchronisation point
      const auto perm = tree::morton_order(P.x.data(), P.y.data(), P.z.data(), ng, P.box);
      P.permute(0, perm);
    }
    tree::Octree t;
    t.build(P.x.data(), P.y.data(), P.z.data(), ng, P.box);  // as Simulation::update_gas_tree
    std::printf("\n## particles in %s (tree order %s the index order)\n",
                order == 0 ? "the snapshot's order" : "Morton order", t.identity_order() ? "is" : "is not");
    std::printf("%-22s %-10s %-14s %-12s %-14s %-12s\n", "targets", "n", "cand us/tgt", "cand/tgt", "final us/tgt",
                "final/tgt");
    for (int k : {1, 3, 99}) {
      std::vector<uint32_t> targets;
      for (std::size_t i = 0; i < ng; ++i)
        if (k == 99 || P.time_bin[i] >= bmax - k) targets.push_back(static_cast<uint32_t>(i));
      const std::size_t nt = targets.size();
      if (nt == 0) continue;
      double best_c = 1e300, best_f = 1e300;
      for (int rep = 0; rep < 5; ++rep) {
        const double c0 = cpu_now();
        hydro::candidate_lists(t, P, targets, hp, radii, cand);
        const double c1 = cpu_now();
        hydro::symmetric_lists_from_candidates(t, P, targets, hp, radii, cand, true, fin);
        const double c2 = cpu_now();
        best_c = std::min(best_c, c1 - c0);
        best_f = std::min(best_f, c2 - c1);
      }
      char name[64];
      if (k == 99) std::snprintf(name, sizeof name, "every gas particle");
      else std::snprintf(name, sizeof name, "TimeBin >= %d", bmax - k);
      std::printf("%-22s %-10zu %-14.3f %-12.1f %-14.3f %-12.1f\n", name, nt, 1e6 * best_c / nt,
                  double(cand.index.size()) / nt, 1e6 * best_f / nt, double(fin.index.size()) / nt);
    }
  }
  return 0;
}
