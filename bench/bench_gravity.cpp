// Cost and accuracy of self-gravity (src/gravity): microseconds per particle per force
// evaluation (all particles targets) and the force error against the exact answer on a sample
// of targets, for
//  - tree on a Plummer sphere (G = M = a = 1, eps = 0.01): relative criterion for several alpha
//    (a_old from a first geometric pass, as in a run) and geometric for several theta; error
//    against direct summation on 1000 targets;
//  - TreePM on uniform random points in a periodic unit cube (pm_grid = N^(1/3) rounded down to
//    a power of two, and twice that; asmth = 1.25 and 2, rcut = 4.5); error against Ewald
//    summation on 100 targets.
// Usage: bench_gravity [N = 100000] [threads = 2] [cost|all|write|read] [leaf size = 0: gravity's
//                      default] [dir = .]
//   "cost": only alpha = 0.005, theta = 0.7 and TreePM (pm_grid as above, asmth 1.25), no error
//   references (for N = 10^6, where Ewald on 100 targets would take minutes).
//   "write": writes the two particle sets, with velocities 0, to <dir>/plummer.hdf5 and
//   <dir>/periodic.hdf5 (io/snapshot.hpp: GADGET-layout HDF5, PartType1, ParticleIDs 1..N, the
//   periodic one with BoxSize 1), which GADGET-4 reads as initial conditions (ICFormat 3), and
//   exits. "read": "all" on the particles of those two files (whatever N they hold) instead of
//   generated ones, with the tree also at alpha = 0.05, TreePM also at alpha = 0.02, 0.01, 0.0025
//   and errors on 300 Ewald targets: the comparison with GADGET-4 on the same particles
//   (docs/BENCHMARKS.md).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "gravity/ewald.hpp"
#include "gravity/gravity.hpp"
#include "gravity/tree_gravity.hpp"
#include "ics/arrangement.hpp"
#include "ics/problems.hpp"
#include "io/snapshot.hpp"

using namespace isph;
using namespace isph::gravity;
using Clock = std::chrono::steady_clock;

namespace {
double seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }
// Process CPU time (all threads): robust against other jobs sharing the cores.
double cpu_now() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}
std::pair<double, double> errors(const std::vector<Vec3>& a, const std::vector<uint32_t>& sample,
                                 const std::vector<Vec3>& ref) {
  std::vector<double> e;
  for (std::size_t k = 0; k < sample.size(); ++k) e.push_back(norm(a[sample[k]] - ref[k]) / norm(ref[k]));
  return {quantile(e, 0.5), quantile(e, 0.99)};
}
// Uniform random points in the periodic unit cube, masses 1/N, softening 1e-6 (~unsoftened,
// like the Ewald reference), IDs 1..N.
Particles periodic_set(std::size_t n) {
  const ics::Points u = ics::random_points({1, 1, 1}, n, 7);
  Particles p;
  std::array<std::size_t, kNumTypes> counts{};
  counts[1] = n;
  p.resize(counts);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = u.x[i];
    p.y[i] = u.y[i];
    p.z[i] = u.z[i];
    p.mass[i] = 1.0 / static_cast<double>(n);
    p.softening[i] = 1e-6;
    p.id[i] = i + 1;
  }
  p.box.periodic = {true, true, true};
  return p;
}
}  // namespace

int main(int argc, char** argv) {
  const std::size_t n_arg = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 100000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::string mode = argc > 3 ? argv[3] : "all";
  if (mode != "all" && mode != "cost" && mode != "write" && mode != "read") {
    std::fprintf(stderr, "bench_gravity: unknown mode '%s' (cost, all, write or read)\n", mode.c_str());
    return 2;
  }
  const bool cost_only = mode == "cost", from_files = mode == "read";
  const int leaf_arg = argc > 4 ? std::atoi(argv[4]) : 0;
  const int leaf = leaf_arg > 0 ? leaf_arg : GravityParams{}.leaf_size;  // tree leaf size
  const std::string dir = argc > 5 ? argv[5] : ".";
  omp_set_num_threads(threads);

  InitialConditions ic = from_files ? read_initial_conditions(dir + "/plummer.hdf5") : ics::plummer_sphere(n_arg, 42);
  Particles& P = ic.particles;
  Particles U = from_files ? read_initial_conditions(dir + "/periodic.hdf5").particles : periodic_set(n_arg);
  if (mode == "write") {
    for (Particles* q : {&P, &U}) {
      std::fill(q->vx.begin(), q->vx.end(), 0.0);
      std::fill(q->vy.begin(), q->vy.end(), 0.0);
      std::fill(q->vz.begin(), q->vz.end(), 0.0);
    }
    std::fill(P.softening.begin(), P.softening.end(), 0.01);
    write_snapshot(dir + "/plummer.hdf5", P, SnapshotMeta{});
    write_snapshot(dir + "/periodic.hdf5", U, SnapshotMeta{});
    std::printf("wrote %s/plummer.hdf5 and %s/periodic.hdf5 (N = %zu each)\n", dir.c_str(), dir.c_str(), n_arg);
    return 0;
  }
  const std::size_t n = P.size();
  std::printf("# bench_gravity N = %zu, threads = %d, leaf size %d, groups of <= %u targets / %u points%s\n", n, threads, leaf,
              TreeParams{}.group_targets, TreeParams{}.group_points, from_files ? (", particles of " + dir + "/{plummer,periodic}.hdf5").c_str() : "");

  // ---- tree, Plummer sphere ----
  std::vector<double> eps(n, 0.01);
  std::vector<uint32_t> all(n), sample;
  for (std::size_t i = 0; i < n; ++i) all[i] = static_cast<uint32_t>(i);
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, n / (cost_only ? 20 : 1000)))
    sample.push_back(static_cast<uint32_t>(i));
  TreeParams base;
  std::vector<Vec3> ref(sample.size());
  std::vector<double> pref(sample.size());
  direct_summation(P.x.data(), P.y.data(), P.z.data(), P.mass.data(), eps.data(), n, P.box, sample, base,
                   ref.data(), pref.data());
  tree::Octree t;
  auto t0 = Clock::now();
  t.build(P.x.data(), P.y.data(), P.z.data(), n, P.box, leaf);
  TreeGravity tg;
  tg.set_sources(t, P.mass.data(), eps.data());
  const double t_build = seconds(t0);
  std::printf("tree build + moments: %.3f us/particle\n", 1e6 * t_build / n);
  std::vector<Vec3> a(n);
  std::vector<double> phi(n), aold(n);
  {
    TreeParams g;
    g.opening = Opening::Geometric;
    tg.evaluate(all, nullptr, g, a.data(), phi.data());
    for (std::size_t i = 0; i < n; ++i) aold[i] = norm(a[i]);
  }
  std::printf("%-10s %-8s %-12s %-16s %-14s %-12s %-12s\n", "opening", "param", "us/particle", "cpu us/particle",
              "terms/particle", "median err", "99% err");
  for (double alpha : {0.05, 0.02, 0.01, 0.005, 0.0025, 0.001}) {
    if ((cost_only && alpha != 0.005) || (!from_files && alpha == 0.05)) continue;
    TreeParams p;
    p.alpha = alpha;
    t0 = Clock::now();
    double c0 = cpu_now();
    const uint64_t ni = tg.evaluate(all, aold.data(), p, a.data(), phi.data());
    const double dt = seconds(t0), dc = cpu_now() - c0;
    const auto [med, p99] = errors(a, sample, ref);
    std::printf("%-10s %-8.4f %-12.3f %-16.3f %-14.0f %-12.2e %-12.2e\n", "relative", alpha, 1e6 * dt / n, 1e6 * dc / n,
                double(ni) / n, med, p99);
  }
  for (double theta : {1.0, 0.7, 0.5, 0.35}) {
    if (cost_only && theta != 0.7) continue;
    TreeParams p;
    p.opening = Opening::Geometric;
    p.theta = theta;
    t0 = Clock::now();
    double c0 = cpu_now();
    const uint64_t ni = tg.evaluate(all, nullptr, p, a.data(), phi.data());
    const double dt = seconds(t0), dc = cpu_now() - c0;
    const auto [med, p99] = errors(a, sample, ref);
    std::printf("%-10s %-8.2f %-12.3f %-16.3f %-14.0f %-12.2e %-12.2e\n", "geometric", theta, 1e6 * dt / n, 1e6 * dc / n,
                double(ni) / n, med, p99);
  }

  // ---- TreePM, periodic random ----
  const std::size_t n2 = U.size();
  std::vector<double> e2(n2, 1e-6);  // ~unsoftened, like the Ewald reference
  std::vector<uint32_t> all2(n2);
  for (std::size_t i = 0; i < n2; ++i) all2[i] = static_cast<uint32_t>(i);
  a.resize(n2);
  phi.resize(n2);
  aold.resize(n2);
  int pm = 8;  // largest power of two <= N^(1/3)
  while (pm * 2 <= std::cbrt(double(n2)) + 1e-9) pm *= 2;
  std::vector<uint32_t> s2;
  const std::size_t n_ewald = cost_only ? 2 : from_files ? 300 : 100;  // Ewald targets
  for (std::size_t i = 0; i < n2; i += std::max<std::size_t>(1, n2 / n_ewald))
    s2.push_back(static_cast<uint32_t>(i));
  std::vector<Vec3> ref2(s2.size());
  std::vector<double> pref2(s2.size());
  ewald_summation(U.x.data(), U.y.data(), U.z.data(), U.mass.data(), n2, 1.0, 1.0, s2, ref2.data(), pref2.data());
  const std::vector<double> pm_alphas =
      from_files ? std::vector<double>{0.02, 0.01, 0.005, 0.0025} : std::vector<double>{0.005};
  for (int grid : {pm, 2 * pm})
    for (double asmth : {1.25, 2.0}) {
    GravityParams gp;
    gp.leaf_size = leaf;
    gp.pm_grid = grid;
    gp.asmth = asmth;
    if (gp.rcut * asmth / grid >= 0.5) continue;
    if (cost_only && (grid != pm || asmth != 1.25)) continue;
    Solver solver(gp, 1.0, U.box);
    solver.compute(U.x.data(), U.y.data(), U.z.data(), U.mass.data(), e2.data(), n2, all2, nullptr, a.data(),
                   phi.data());
    for (std::size_t i = 0; i < n2; ++i) aold[i] = norm(a[i]);
    for (double alpha : pm_alphas) {
      gp.tree.alpha = alpha;
      Solver s(gp, 1.0, U.box);  // one untimed call first (mesh set-up), as for the a_old pass
      s.compute(U.x.data(), U.y.data(), U.z.data(), U.mass.data(), e2.data(), n2, all2, aold.data(), a.data(),
                phi.data());
      t0 = Clock::now();
      const double c0 = cpu_now();
      s.compute(U.x.data(), U.y.data(), U.z.data(), U.mass.data(), e2.data(), n2, all2, aold.data(), a.data(),
                phi.data());
      const double dt = seconds(t0), dc = cpu_now() - c0;
      const auto [med, p99] = errors(a, s2, ref2);
      std::printf("TreePM pm_grid %d^3 asmth %.2f (alpha %g): %.3f us/particle (cpu %.3f), %.0f tree terms/particle, "
                  "median err %.2e, 99%% err %.2e\n",
                  grid, asmth, alpha, 1e6 * dt / n2, 1e6 * dc / n2, double(s.stats().interactions) / n2, med, p99);
    }
  }
  return 0;
}
