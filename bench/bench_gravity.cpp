// Cost and accuracy of self-gravity (src/gravity): microseconds per particle per force
// evaluation (all particles targets) and the force error against the exact answer on a sample
// of targets, for
//  - tree on a Plummer sphere (G = M = a = 1, eps = 0.01): relative criterion for several alpha
//    (a_old from a first geometric pass, as in a run) and geometric for several theta; error
//    against direct summation on 1000 targets;
//  - TreePM on uniform random points in a periodic unit cube (pm_grid = N^(1/3) rounded down to
//    a power of two, and twice that; asmth = 1.25 and 2, rcut = 4.5); error against Ewald
//    summation on 100 targets.
// Usage: bench_gravity [N = 100000] [threads = 2] [cost|all] [leaf size = gravity's default]
//   "cost": only alpha = 0.005, theta = 0.7 and TreePM (pm_grid as above, asmth 1.25), no error
//   references (for N = 10^6, where Ewald on 100 targets would take minutes).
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
}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 100000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const bool cost_only = argc > 3 && std::string(argv[3]) == "cost";
  const int leaf = argc > 4 ? std::atoi(argv[4]) : GravityParams{}.leaf_size;  // tree leaf size
  omp_set_num_threads(threads);
  std::printf("# bench_gravity N = %zu, threads = %d, leaf size %d, groups of <= 32 targets\n", n, threads, leaf);

  // ---- tree, Plummer sphere ----
  InitialConditions ic = ics::plummer_sphere(n, 42);
  Particles& P = ic.particles;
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
  for (double alpha : {0.02, 0.01, 0.005, 0.0025, 0.001}) {
    if (cost_only && alpha != 0.005) continue;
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
  ics::Points u = ics::random_points({1, 1, 1}, n, 7);
  std::vector<double> m(n, 1.0 / n), e2(n, 1e-6);  // ~unsoftened, like the Ewald reference
  int pm = 8;  // largest power of two <= N^(1/3)
  while (pm * 2 <= std::cbrt(double(n)) + 1e-9) pm *= 2;
  std::vector<uint32_t> s2;
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, n / (cost_only ? 2 : 100)))
    s2.push_back(static_cast<uint32_t>(i));
  std::vector<Vec3> ref2(s2.size());
  std::vector<double> pref2(s2.size());
  ewald_summation(u.x.data(), u.y.data(), u.z.data(), m.data(), n, 1.0, 1.0, s2, ref2.data(), pref2.data());
  Box box;
  box.periodic = {true, true, true};
  for (int grid : {pm, 2 * pm})
    for (double asmth : {1.25, 2.0}) {
    GravityParams gp;
    gp.leaf_size = leaf;
    gp.pm_grid = grid;
    gp.asmth = asmth;
    if (gp.rcut * asmth / grid >= 0.5) continue;
    if (cost_only && (grid != pm || asmth != 1.25)) continue;
    Solver solver(gp, 1.0, box);
    solver.compute(u.x.data(), u.y.data(), u.z.data(), m.data(), e2.data(), n, all, nullptr, a.data(), phi.data());
    for (std::size_t i = 0; i < n; ++i) aold[i] = norm(a[i]);
    t0 = Clock::now();
    const double c0 = cpu_now();
    solver.compute(u.x.data(), u.y.data(), u.z.data(), m.data(), e2.data(), n, all, aold.data(), a.data(), phi.data());
    const double dt = seconds(t0), dc = cpu_now() - c0;
    const auto [med, p99] = errors(a, s2, ref2);
    std::printf("TreePM pm_grid %d^3 asmth %.2f (alpha 0.005): %.3f us/particle (cpu %.3f), %.0f tree terms/particle, "
                "median err %.2e, 99%% err %.2e\n",
                grid, asmth, 1e6 * dt / n, 1e6 * dc / n, double(solver.stats().interactions) / n, med, p99);
  }
  return 0;
}
