// Cost and accuracy of tree gravity (src/gravity) on a zoom run's own particles and active sets:
// the particles of an ISPH snapshot (all types, their Softening), |a_old| from the snapshot's
// Acceleration (what the run's relative criterion reads), and as targets the particles of the
// smallest time steps (TimeBin >= max bin - k: the active sets of the steps where those bins end,
// which are most steps of a zoom run). For each opening criterion and target grouping: CPU us
// per target and the median / 99th-percentile relative error of the acceleration against direct
// summation (same softened kernel, gravity::direct_summation) on a sample of the targets, relative
// to the gravitational acceleration and to the peculiar acceleration that an open comoving run
// integrates (g + Omega_m H0^2 (x - x_com) / 2).
// G, Omega_m and whether the run was comoving come from the snapshot (its ISPH group and Header).
// Usage: bench_gravity_zoom SNAPSHOT [threads = 2] [sample = 400] [focus|scan|all]
//   "focus" (default): the example's settings before and after session 17 and their neighbours,
//   best of 5 timings; "all": the same, and every particle a target as a third set; "scan":
//   geometric theta 0.5-0.7, relative alpha 0.0025-0.02 with theta_accept 0.5-0.7, groups 32/32
//   and 64/512 and more, best of 3.
// Example (session 17, docs/BENCHMARKS.md): the 74^3 zoom's snapshot_003 (a = 0.367).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "gravity/gravity.hpp"
#include "gravity/tree_gravity.hpp"
#include "io/snapshot.hpp"

using namespace isph;
using namespace isph::gravity;

namespace {
double cpu_now() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}
struct Setting {
  const char* name;
  TreeParams par;
};
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_gravity_zoom SNAPSHOT [threads = 2] [sample = 400] [focus|scan|all]\n");
    return 2;
  }
  const std::string path = argv[1];
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::size_t nsample = argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 400;
  const std::string mode = argc > 4 ? argv[4] : "focus";
  if (mode != "focus" && mode != "scan" && mode != "all") {
    std::fprintf(stderr, "bench_gravity_zoom: unknown mode '%s' (focus, scan or all)\n", mode.c_str());
    return 2;
  }
  const bool scan = mode == "scan", all_targets = mode == "all";
  const int reps = scan ? 3 : 5;
  omp_set_num_threads(threads);
  SnapshotMeta meta;
  const Particles P = read_snapshot(path, &meta);
  const std::size_t n = P.size();
  int bmax = 0;
  for (std::size_t i = 0; i < n; ++i) bmax = std::max<int>(bmax, P.time_bin[i]);
  std::vector<double> aold(n);
  for (std::size_t i = 0; i < n; ++i) aold[i] = std::sqrt(P.ax[i] * P.ax[i] + P.ay[i] * P.ay[i] + P.az[i] * P.az[i]);
  tree::Octree t;
  t.build(P.x.data(), P.y.data(), P.z.data(), n, P.box, GravityParams{}.leaf_size);
  TreeGravity tg;
  tg.set_sources(t, P.mass.data(), P.softening.data());
  std::printf("# bench_gravity_zoom %s: N = %zu, a = %.4f, threads %d, largest time bin %d\n", path.c_str(), n,
              meta.time, threads, bmax);

  TreeParams base;
  base.G = meta.units.G;
  // The vacuum term of open comoving runs, Omega_m H0^2 / 2 as in integrate/force_assembly.cpp,
  // with H0 = 0.1 in the GADGET units comoving runs use (integrate/simulation.cpp); 0 otherwise.
  const bool open_comoving = meta.comoving && !P.box.any_periodic();
  if (open_comoving && meta.units.name != "gadget") {
    std::fprintf(stderr, "bench_gravity_zoom: a comoving snapshot in '%s' units (H0 is known in GADGET units only)\n",
                 meta.units.name.c_str());
    return 2;
  }
  const double vac = open_comoving ? 0.5 * meta.omega0 * 0.1 * 0.1 : 0.0;
  Vec3 com{0, 0, 0};
  {
    double m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      m += P.mass[i];
      com = com + P.mass[i] * Vec3{P.x[i], P.y[i], P.z[i]};
    }
    com = (1.0 / m) * com;
  }
  std::vector<Setting> settings;
  auto add = [&](const char* name, Opening op, double alpha, double theta, double accept, uint32_t gt, uint32_t gp,
                 bool single = true) {
    Setting s{name, base};
    s.par.single_precision = single;
    s.par.opening = op;
    s.par.alpha = alpha;
    s.par.theta = theta;
    s.par.theta_accept = accept;
    s.par.group_targets = gt;
    s.par.group_points = gp;
    settings.push_back(s);
  };
  // The zoom example's setting until session 17 first, then the scan (groups: targets / points).
  add("relative+0.5", Opening::Relative, 0.005, 0.5, 0.5, 32, 32, false);
  if (!scan) {
    add("geometric 0.7", Opening::Geometric, 0, 0.7, 0, 64, 512);
    add("relative+0.5", Opening::Relative, 0.01, 0.5, 0.5, 64, 512, false);  // the examples, sessions 17-18
    add("relative+0.5", Opening::Relative, 0.01, 0.5, 0.5, 64, 512);  // the same in single precision
    add("relative+0.7", Opening::Relative, 0.005, 0.5, 0.7, 64, 512);
    add("relative+0.7", Opening::Relative, 0.01, 0.5, 0.7, 64, 512);
    add("relative+0.7", Opening::Relative, 0.01, 0.5, 0.7, 32, 32);
  }
  for (uint32_t g : {32u, 64u}) {
    if (!scan) break;
    const uint32_t gp = g == 32 ? 32 : 512;
    add("geometric 0.5", Opening::Geometric, 0, 0.5, 0, g, gp);
    add("geometric 0.6", Opening::Geometric, 0, 0.6, 0, g, gp);
    add("geometric 0.7", Opening::Geometric, 0, 0.7, 0, g, gp);
    for (double alpha : {0.0025, 0.005, 0.01, 0.02}) add("relative+0.5", Opening::Relative, alpha, 0.5, 0.5, g, gp);
    for (double alpha : {0.005, 0.01, 0.02}) add("relative+0.6", Opening::Relative, alpha, 0.5, 0.6, g, gp);
    for (double alpha : {0.005, 0.01}) add("relative+0.7", Opening::Relative, alpha, 0.5, 0.7, g, gp);
  }
  if (scan) for (uint32_t gp : {128u, 256u, 1024u}) add("relative+0.5", Opening::Relative, 0.01, 0.5, 0.5, 64, gp);
  if (scan) for (uint32_t gp : {256u, 1024u}) add("relative+0.5", Opening::Relative, 0.01, 0.5, 0.5, 128, gp);

  for (int k : {1, 3, 99}) {
    if (k == 99 && !all_targets) continue;
    std::vector<uint32_t> targets;
    for (std::size_t i = 0; i < n; ++i)
      if (P.time_bin[i] >= bmax - k) targets.push_back(static_cast<uint32_t>(i));
    const std::size_t nt = targets.size();
    std::vector<std::size_t> sample;  // positions in targets
    for (std::size_t q = 0; q < nt; q += std::max<std::size_t>(1, nt / nsample)) sample.push_back(q);
    std::vector<uint32_t> sample_pts;
    for (std::size_t q : sample) sample_pts.push_back(targets[q]);
    std::vector<Vec3> ref(sample.size());
    std::vector<double> pref(sample.size());
    direct_summation(P.x.data(), P.y.data(), P.z.data(), P.mass.data(), P.softening.data(), n, P.box, sample_pts,
                     base, ref.data(), pref.data());
    // A comoving vacuum-boundary zoom integrates the peculiar acceleration g + Omega_m H0^2 (x -
    // x_com) / 2 (integrate/force_assembly.cpp), which at high z is a small remainder of g: the
    // tree's error relative to it is what the run feels.
    std::vector<Vec3> pec(sample.size());
    for (std::size_t q = 0; q < sample.size(); ++q) {
      const uint32_t i = sample_pts[q];
      pec[q] = ref[q] + vac * Vec3{P.x[i] - com.x, P.y[i] - com.y, P.z[i] - com.z};
    }
    if (k == 99)
      std::printf("\n## targets: every particle (%zu), errors on %zu of them\n", nt, sample.size());
    else
      std::printf("\n## targets: TimeBin >= %d (%zu particles), errors on %zu of them\n", bmax - k, nt, sample.size());
    std::printf("%-14s %-7s %-6s %-6s %-4s %-10s %-12s %-10s %-10s %-10s %-10s\n", "opening", "alpha", "accept", "group", "fp",
                "cpu us/tgt", "terms/tgt", "median", "99%", "pec. med", "pec. 99%");
    std::vector<Vec3> a(nt);
    std::vector<double> phi(nt);
    for (const Setting& s : settings) {
      double best = 1e300;
      uint64_t terms = 0;
      for (int rep = 0; rep < reps; ++rep) {
        const double c0 = cpu_now();
        terms = tg.evaluate(targets, aold.data(), s.par, a.data(), phi.data());
        best = std::min(best, cpu_now() - c0);
      }
      std::vector<double> e, ep;
      for (std::size_t q = 0; q < sample.size(); ++q) {
        e.push_back(norm(ref[q] - a[sample[q]]) / norm(ref[q]));
        ep.push_back(norm(ref[q] - a[sample[q]]) / norm(pec[q]));
      }
      char grp[32];
      std::snprintf(grp, sizeof grp, "%u/%u", s.par.group_targets, s.par.group_points);
      std::printf("%-14s %-7.4g %-6.2g %-6s %-4s %-10.2f %-12.0f %-10.2e %-10.2e %-10.2e %-10.2e\n", s.name, s.par.alpha,
                  s.par.opening == Opening::Relative ? s.par.theta_accept : s.par.theta, grp,
                  s.par.single_precision && !P.box.any_periodic() ? "32" : "64", 1e6 * best / nt,
                  double(terms) / nt, quantile(e, 0.5), quantile(e, 0.99), quantile(ep, 0.5), quantile(ep, 0.99));
    }
  }
  return 0;
}
