// Self-gravity (src/gravity) against independent references: spline kernel consistency (force =
// -dPhi/dr, continuity), the truncated-kernel derivatives against finite differences, the
// Sect. 3 softening rule, tree vs direct summation (Plummer sample and a uniform cube; forces
// and potentials; both opening criteria), momentum balance, thread-count independence, TreePM
// vs Ewald summation in a periodic cube (random and clustered), and Ewald against its own
// limits (a lattice feels no force).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"
#include "gravity/ewald.hpp"
#include "gravity/gravity.hpp"
#include "gravity/kernels.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity.hpp"
#include "ics/arrangement.hpp"
#include "ics/problems.hpp"

using namespace isph;
using namespace isph::gravity;

namespace {

struct Set {
  std::vector<double> x, y, z, m, eps;
  Box box;
  std::size_t size() const { return x.size(); }
};

Set plummer_set(std::size_t n, double eps, uint64_t seed = 7) {
  InitialConditions ic = ics::plummer_sphere(n, seed);
  Set s;
  const Particles& P = ic.particles;
  s.x = P.x;
  s.y = P.y;
  s.z = P.z;
  s.m = P.mass;
  s.eps.assign(n, eps);
  s.box = P.box;
  return s;
}

Set uniform_set(std::size_t n, double L, bool periodic, double eps, uint64_t seed = 3) {
  ics::Points p = ics::random_points({L, L, L}, n, seed);
  Set s;
  s.x = p.x;
  s.y = p.y;
  s.z = p.z;
  s.m.assign(n, 1.0 / n);
  s.eps.assign(n, eps);
  s.box.length = {L, L, L};
  s.box.periodic = {periodic, periodic, periodic};
  return s;
}

std::vector<uint32_t> every(std::size_t n, std::size_t stride) {
  std::vector<uint32_t> t;
  for (std::size_t i = 0; i < n; i += stride) t.push_back(static_cast<uint32_t>(i));
  return t;
}

struct Errors {
  double median = 0, p99 = 0, pot_median = 0, pot_p99 = 0;
};

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

// Relative force errors; potential errors relative to |Phi_ref| (open boxes) or, with
// pot_scale_rms (periodic, where Phi crosses zero), to the rms of Phi_ref.
Errors compare(const std::vector<Vec3>& a, const std::vector<double>& pa, const std::vector<Vec3>& ref,
               const std::vector<double>& pref, bool pot_scale_rms = false) {
  std::vector<double> e(a.size()), ep(a.size());
  double rms = 0;
  for (double v : pref) rms += v * v;
  rms = std::sqrt(rms / pref.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    e[k] = norm(a[k] - ref[k]) / norm(ref[k]);
    ep[k] = std::abs(pa[k] - pref[k]) / (pot_scale_rms ? rms : std::abs(pref[k]));
  }
  return {quantile(e, 0.5), quantile(e, 0.99), quantile(ep, 0.5), quantile(ep, 0.99)};
}

// Tree forces at the targets (relative criterion: a_old from a first geometric pass, as in a run).
Errors tree_errors(const Set& s, const std::vector<uint32_t>& targets, TreeParams par,
                   uint64_t* interactions = nullptr, double aold_scale = 1.0) {
  tree::Octree t;
  t.build(s.x.data(), s.y.data(), s.z.data(), s.size(), s.box, 8);
  TreeGravity tg;
  tg.set_sources(t, s.m.data(), s.eps.data());
  std::vector<double> aold(s.size(), 0.0);
  if (par.opening == Opening::Relative) {
    TreeParams g = par;
    g.opening = Opening::Geometric;
    std::vector<Vec3> a(targets.size());
    std::vector<double> p(targets.size());
    tg.evaluate(targets, nullptr, g, a.data(), p.data());
    for (std::size_t k = 0; k < targets.size(); ++k) aold[targets[k]] = aold_scale * norm(a[k]);
  }
  std::vector<Vec3> a(targets.size()), ref(targets.size());
  std::vector<double> p(targets.size()), pref(targets.size());
  const uint64_t ni = tg.evaluate(targets, aold.data(), par, a.data(), p.data());
  if (interactions) *interactions = ni;
  direct_summation(s.x.data(), s.y.data(), s.z.data(), s.m.data(), s.eps.data(), s.size(), s.box,
                   targets, par, ref.data(), pref.data());
  return compare(a, p, ref, pref);
}

}  // namespace

TEST(GravityKernel, SplineForceIsMinusPotentialDerivativeAndContinuous) {
  const double h = 1.0;
  for (double r = 0.02; r < 1.5; r += 0.01) {
    const double dr = 1e-6;
    const double dphi = (spline_softened(r + dr, h).phi - spline_softened(r - dr, h).phi) / (2 * dr);
    // a = -dPhi/dr  <=>  f r = dphi/dr.
    EXPECT_NEAR(spline_softened(r, h).f * r, dphi, 1e-6) << r;
  }
  for (double u : {0.5, 1.0}) {
    const auto a = spline_softened(u - 1e-9, h), b = spline_softened(u + 1e-9, h);
    EXPECT_NEAR(a.f, b.f, 1e-6);
    EXPECT_NEAR(a.phi, b.phi, 1e-8);
  }
  // Plummer-equivalent: Phi(0) = -G m / eps with h = 2.8 eps.
  EXPECT_NEAR(spline_softened(0.0, 2.8).phi, -1.0, 1e-9);
}

TEST(GravityKernel, TruncatedKernelDerivativesMatchFiniteDifferences) {
  const double rs = 0.3;
  for (double r : {0.05, 0.2, 0.5, 1.0, 1.7}) {
    const double dr = 1e-5 * r;
    auto g = [&](double q) { return detail::truncated(q, rs); };
    const auto c = g(r), p = g(r + dr), m = g(r - dr);
    EXPECT_NEAR(c.g1, (p.g - m.g) / (2 * dr) / r, 1e-6 * std::abs(c.g1) + 1e-12) << r;
    EXPECT_NEAR(c.g2, (p.g1 - m.g1) / (2 * dr) / r, 1e-6 * std::abs(c.g2) + 1e-12) << r;
    EXPECT_NEAR(c.g3, (p.g2 - m.g2) / (2 * dr) / r, 1e-5 * std::abs(c.g3) + 1e-12) << r;
    // Large r_s: Newtonian.
    const auto n = detail::newtonian(r), t = detail::truncated(r, 1e6);
    EXPECT_NEAR(t.g3 / n.g3, 1.0, 1e-5);
  }
}

TEST(GravitySoftening, SectionThreeRuleInGadgetUnits) {
  // m = 6.2e8 Msun is 0.062 h 1e10 Msun/h; eps = 15 kpc = 15 h kpc/h.
  for (double h : {0.7, 1.0}) {
    const UnitSystem u = UnitSystem::gadget(h);
    EXPECT_NEAR(mass_scaled_softening(0.062 * h, u), 15.0 * h, 1e-9);
    EXPECT_NEAR(mass_scaled_softening(8 * 0.062 * h, u), 30.0 * h, 1e-9);
  }
  EXPECT_THROW(mass_scaled_softening(1.0, UnitSystem::dimensionless()), Error);
}

TEST(TreeGravity, PlummerMatchesDirectSummation) {
  const Set s = plummer_set(20000, 0.01);
  const auto targets = every(s.size(), 10);
  TreeParams par;  // defaults: relative, alpha = 0.005, quadrupole
  uint64_t ni = 0;
  const Errors e = tree_errors(s, targets, par, &ni);
  RecordProperty("median", std::to_string(e.median));
  std::printf("plummer relative alpha=0.005: force median %.2e p99 %.2e, potential median %.2e p99 %.2e, "
              "%.0f interactions/particle\n", e.median, e.p99, e.pot_median, e.pot_p99,
              double(ni) / targets.size());
  EXPECT_LT(e.median, 2e-3);
  EXPECT_LT(e.p99, 1e-2);
  EXPECT_LT(e.pot_p99, 1e-3);
  TreeParams geo;
  geo.opening = Opening::Geometric;
  const Errors g = tree_errors(s, targets, geo);
  std::printf("plummer geometric theta=0.7: force median %.2e p99 %.2e\n", g.median, g.p99);
  EXPECT_LT(g.median, 3e-3);
  EXPECT_LT(g.p99, 3e-2);
  // A smaller opening angle must be more accurate (the test can fail), and so must quadrupoles.
  geo.theta = 0.35;
  const Errors g2 = tree_errors(s, targets, geo);
  EXPECT_LT(g2.median, 0.5 * g.median);
  TreeParams mono;
  mono.opening = Opening::Geometric;
  mono.quadrupole = false;
  EXPECT_GT(tree_errors(s, targets, mono).median, 1.5 * g.median);
}

TEST(TreeGravity, RelativeWithGeometricAcceptanceCostsNoMoreThanEither) {
  // gravity.theta_accept: a node is opened only when both the relative and the geometric
  // criterion open it, so the walk costs no more than either alone, and its error stays near
  // the worse of the two. On a Plummer sphere whose targets carry a tiny |a_old| (as a
  // vacuum-boundary zoom's peculiar accelerations at high z), the relative walk alone opens
  // nearly everything.
  const Set s = plummer_set(20000, 0.01);
  const auto targets = every(s.size(), 10);
  for (double scale : {1.0, 1e-3}) {
    TreeParams rel, geo, both;
    geo.opening = Opening::Geometric;
    geo.theta = 0.6;
    both.theta_accept = 0.6;
    uint64_t n_rel = 0, n_geo = 0, n_both = 0;
    const Errors er = tree_errors(s, targets, rel, &n_rel, scale);
    const Errors eg = tree_errors(s, targets, geo, &n_geo, scale);
    const Errors eb = tree_errors(s, targets, both, &n_both, scale);
    std::printf("|a_old| x %g: interactions/particle relative %.0f, theta 0.6 %.0f, both %.0f; p99 %.2e %.2e %.2e\n",
                scale, double(n_rel) / targets.size(), double(n_geo) / targets.size(),
                double(n_both) / targets.size(), er.p99, eg.p99, eb.p99);
    EXPECT_LE(n_both, std::min(n_rel, n_geo));
    // Not a bound node by node (the union of two accepted sets): measured 1.07x the worse of the
    // two (|a_old| x 1) with the target groups of session 17.
    EXPECT_LE(eb.p99, 1.1 * std::max(er.p99, eg.p99));
    if (scale < 1) {
      EXPECT_LT(n_both, 0.5 * n_rel);  // the case the option is for
    }
  }
}

// Geometric-opening accelerations and potentials at the targets with the terms in single and in
// double precision (the same tree, the same walk: the interaction counts must agree).
struct BothPrecisions {
  std::vector<Vec3> a_s, a_d;
  std::vector<double> p_s, p_d;
};
BothPrecisions both_precisions(const Set& s, const std::vector<uint32_t>& targets) {
  tree::Octree t;
  t.build(s.x.data(), s.y.data(), s.z.data(), s.size(), s.box, 8);
  TreeGravity tg;
  tg.set_sources(t, s.m.data(), s.eps.data());
  TreeParams sp, dp;
  sp.opening = dp.opening = Opening::Geometric;
  dp.single_precision = false;
  BothPrecisions r{std::vector<Vec3>(targets.size()), std::vector<Vec3>(targets.size()),
                   std::vector<double>(targets.size()), std::vector<double>(targets.size())};
  EXPECT_EQ(tg.evaluate(targets, nullptr, sp, r.a_s.data(), r.p_s.data()),
            tg.evaluate(targets, nullptr, dp, r.a_d.data(), r.p_d.data()));
  return r;
}

// TreeParams::single_precision (the default): the float terms, taken relative to each target
// group's centre, add only float rounding (~1e-6 of each acceleration) to the tree's error, also
// where the coordinates are large against the system (a zoom's cluster sits ~1e5 kpc/h from the
// origin) and with a softening 1e-4 of the extent. Periodic boxes take the double path.
TEST(TreeGravity, SinglePrecisionAddsOnlyRounding) {
  for (double offset : {0.0, 1e5}) {
    Set s = plummer_set(20000, 1e-3, 21);
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.x[i] += offset;
      s.y[i] -= 0.5 * offset;
      s.z[i] += 0.25 * offset;
    }
    const auto targets = every(s.size(), 7);
    const BothPrecisions r = both_precisions(s, targets);
    TreeParams dp;
    dp.single_precision = false;
    std::vector<Vec3> ref(targets.size());
    std::vector<double> pref(targets.size());
    direct_summation(s.x.data(), s.y.data(), s.z.data(), s.m.data(), s.eps.data(), s.size(), s.box, targets, dp,
                     ref.data(), pref.data());
    std::vector<double> dev, dpot;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      dev.push_back(norm(r.a_s[k] - r.a_d[k]) / norm(r.a_d[k]));
      dpot.push_back(std::abs(r.p_s[k] - r.p_d[k]) / std::abs(r.p_d[k]));
    }
    const Errors es = compare(r.a_s, r.p_s, ref, pref), ed = compare(r.a_d, r.p_d, ref, pref);
    std::printf("offset %g: single - double: force p99 %.2e max %.2e, potential max %.2e; tree error p99 %.3e "
                "(single) %.3e (double)\n", offset, quantile(dev, 0.99), quantile(dev, 1.0), quantile(dpot, 1.0),
                es.p99, ed.p99);
    EXPECT_LT(quantile(dev, 0.99), 1e-5);
    EXPECT_LT(quantile(dev, 1.0), 1e-4);
    EXPECT_LT(quantile(dpot, 1.0), 1e-5);
    EXPECT_NEAR(es.p99, ed.p99, 0.01 * ed.p99);
    EXPECT_NEAR(es.median, ed.median, 0.01 * ed.median);
  }
  // Periodic: the double path whatever the flag (bit for bit).
  const Set u = uniform_set(4000, 1.0, true, 0.002);
  const BothPrecisions r = both_precisions(u, every(u.size(), 5));
  for (std::size_t k = 0; k < r.a_s.size(); ++k) {
    ASSERT_EQ(r.a_s[k].x, r.a_d[k].x);
    ASSERT_EQ(r.p_s[k], r.p_d[k]);
  }
}

TEST(TreeGravity, UniformCubeMatchesDirectSummation) {
  const Set s = uniform_set(20000, 1.0, false, 0.002);
  const auto targets = every(s.size(), 10);
  const Errors e = tree_errors(s, targets, TreeParams{});
  std::printf("uniform relative alpha=0.005: force median %.2e p99 %.2e, potential median %.2e\n",
              e.median, e.p99, e.pot_median);
  EXPECT_LT(e.median, 2e-3);
  EXPECT_LT(e.p99, 2e-2);
  EXPECT_LT(e.pot_p99, 1e-3);
}

TEST(TreeGravity, MomentumBalanceAndThreadIndependence) {
  const Set s = plummer_set(8000, 0.01, 11);
  tree::Octree t;
  t.build(s.x.data(), s.y.data(), s.z.data(), s.size(), s.box, 8);
  TreeGravity tg;
  tg.set_sources(t, s.m.data(), s.eps.data());
  const auto all = every(s.size(), 1);
  std::vector<Vec3> a(s.size()), b(s.size());
  std::vector<double> p(s.size()), q(s.size());
  TreeParams par;
  par.opening = Opening::Geometric;
  const int nt = omp_get_max_threads();
  omp_set_num_threads(1);
  tg.evaluate(all, nullptr, par, a.data(), p.data());
  omp_set_num_threads(std::max(2, nt));
  tg.evaluate(all, nullptr, par, b.data(), q.data());
  omp_set_num_threads(nt);
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_EQ(a[i].x, b[i].x);
    ASSERT_EQ(p[i], q[i]);
  }
  Vec3 ptot{};
  double amag = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    ptot += a[i] * s.m[i];
    amag += s.m[i] * norm(a[i]);
  }
  std::printf("|sum m a| / sum m |a| = %.2e\n", norm(ptot) / amag);
  EXPECT_LT(norm(ptot) / amag, 1e-3);
  EXPECT_GT(norm(ptot) / amag, 0.0);  // tree forces are not exactly antisymmetric
}

TEST(Ewald, LatticeFeelsNoForceAndPairIsAntisymmetric) {
  // A cubic lattice in its periodic box: zero force on every point by symmetry.
  const double L = 1;
  ics::Points lat = ics::cubic_lattice({4, 4, 4}, {0.25, 0.25, 0.25});
  std::vector<double> m(lat.size(), 1.0 / lat.size());
  const auto tg = every(lat.size(), 7);
  std::vector<Vec3> a(tg.size());
  std::vector<double> p(tg.size());
  ewald_summation(lat.x.data(), lat.y.data(), lat.z.data(), m.data(), lat.size(), L, 1.0, tg, a.data(), p.data());
  for (const Vec3& v : a) EXPECT_LT(norm(v), 1e-10);
  // Two particles: equal and opposite, and close to Newtonian at small separation.
  std::vector<double> x{0.5, 0.51}, y{0.5, 0.5}, z{0.5, 0.5}, mm{1.0, 1.0};
  std::vector<uint32_t> both{0, 1};
  std::vector<Vec3> f(2);
  std::vector<double> pp(2);
  ewald_summation(x.data(), y.data(), z.data(), mm.data(), 2, L, 1.0, both, f.data(), pp.data());
  EXPECT_NEAR(f[0].x, -f[1].x, 1e-9 * std::abs(f[0].x));
  EXPECT_NEAR(f[0].x, 1.0 / (0.01 * 0.01), 1e-3 * 1e4);
}

namespace {
Errors treepm_errors(const Set& s, const std::vector<uint32_t>& targets, int pm_grid,
                     double asmth = 1.25, double rcut = 4.5, double alpha = 0.005) {
  GravityParams gp;
  gp.pm_grid = pm_grid;
  gp.asmth = asmth;
  gp.rcut = rcut;
  gp.tree.alpha = alpha;
  Solver solver(gp, 1.0, s.box);
  std::vector<Vec3> a(targets.size()), ref(targets.size());
  std::vector<double> p(targets.size()), pref(targets.size());
  solver.compute(s.x.data(), s.y.data(), s.z.data(), s.m.data(), s.eps.data(), s.size(), targets,
                 nullptr, a.data(), p.data());
  // Second pass with the relative criterion, as in a run.
  std::vector<double> aold(s.size(), 0.0);
  for (std::size_t k = 0; k < targets.size(); ++k) aold[targets[k]] = norm(a[k]);
  solver.compute(s.x.data(), s.y.data(), s.z.data(), s.m.data(), s.eps.data(), s.size(), targets,
                 aold.data(), a.data(), p.data());
  ewald_summation(s.x.data(), s.y.data(), s.z.data(), s.m.data(), s.size(), s.box.length.x, 1.0,
                  targets, ref.data(), pref.data());
  return compare(a, p, ref, pref, true);
}
}  // namespace

TEST(TreePM, RandomPeriodicCubeMatchesEwald) {
  Set s = uniform_set(4000, 1.0, true, 1e-4);
  const auto targets = every(s.size(), 8);
  const Errors e = treepm_errors(s, targets, 32);
  std::printf("TreePM random (N=4000, pm 32^3): force median %.2e p99 %.2e, potential median %.2e p99 %.2e\n",
              e.median, e.p99, e.pot_median, e.pot_p99);
  EXPECT_LT(e.median, 1e-2);
  EXPECT_LT(e.p99, 5e-2);
  EXPECT_LT(e.pot_p99, 3e-2);
}

TEST(TreePM, ClusteredPeriodicCubeMatchesEwald) {
  // Half the mass in a Plummer clump of scale 0.05 at the centre, half uniform.
  Set s = uniform_set(2000, 1.0, true, 1e-4, 5);
  const Set c = plummer_set(2000, 1e-4, 9);
  const double cx = c.box.length.x * 0.5;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double dx = (c.x[i] - cx) * 0.05, dy = (c.y[i] - cx) * 0.05, dz = (c.z[i] - cx) * 0.05;
    if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) >= 0.5) continue;
    s.x.push_back(0.5 + dx);
    s.y.push_back(0.5 + dy);
    s.z.push_back(0.5 + dz);
    s.m.push_back(1.0 / 2000);
    s.eps.push_back(1e-4);
  }
  const auto targets = every(s.size(), 8);
  const Errors e = treepm_errors(s, targets, 32);
  std::printf("TreePM clustered (N=%zu, pm 32^3): force median %.2e p99 %.2e, potential median %.2e\n",
              s.size(), e.median, e.p99, e.pot_median);
  EXPECT_LT(e.median, 5e-3);
  EXPECT_LT(e.p99, 3e-2);
  EXPECT_LT(e.pot_p99, 3e-2);
}

TEST(GravitySolver, RejectsInconsistentBoxes) {
  GravityParams gp;
  Box per;
  per.periodic = {true, true, true};
  EXPECT_THROW(Solver(gp, 1.0, per), Error);  // periodic needs pm_grid > 0
  gp.pm_grid = 16;
  Box open;
  EXPECT_THROW(Solver(gp, 1.0, open), Error);  // TreePM needs a periodic cube
  Box rect = per;
  rect.length = {1, 1, 2};
  EXPECT_THROW(Solver(gp, 1.0, rect), Error);
  EXPECT_NO_THROW(Solver(gp, 1.0, per));
}


// The generated Plummer sphere follows M(<r) = r^3 / (1 + r^2)^(3/2) (Kolmogorov-Smirnov
// distance) and is in virial equilibrium (2K / |W| = 1, W from direct summation); the Evrard
// sphere follows M(<r) = r^2.
TEST(GravityICs, PlummerAndEvrardProfiles) {
  const std::size_t n = 4000;
  InitialConditions ic = ics::plummer_sphere(n, 5);
  const Particles& P = ic.particles;
  const double c = P.box.length.x * 0.5;
  std::vector<double> r(n);
  double K = 0;
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = norm(P.pos(i) - Vec3{c, c, c});
    K += 0.5 * P.mass[i] * dot(P.vel(i), P.vel(i));
  }
  std::sort(r.begin(), r.end());
  const double mmax = std::pow(1 + 1 / 400.0, -1.5);
  double ks = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double F = std::pow(r[i], 3) * std::pow(1 + r[i] * r[i], -1.5) / mmax;
    ks = std::max(ks, std::abs(F - (i + 0.5) / n));
  }
  EXPECT_LT(ks, 1.6 / std::sqrt(double(n)));  // ~ 99% KS bound
  std::vector<double> eps(n, 1e-6);
  const auto all = every(n, 1);
  std::vector<Vec3> a(n);
  std::vector<double> phi(n);
  direct_summation(P.x.data(), P.y.data(), P.z.data(), P.mass.data(), eps.data(), n, P.box, all, TreeParams{},
                   a.data(), phi.data());
  double W = 0;
  for (std::size_t i = 0; i < n; ++i) W += 0.5 * P.mass[i] * phi[i];
  std::printf("Plummer ICs: KS %.4f, 2K/|W| = %.4f, E = %.4f (untruncated: %.4f)\n", ks, 2 * K / std::abs(W), K + W,
              -3 * std::numbers::pi / 64);
  EXPECT_NEAR(2 * K / std::abs(W), 1.0, 0.05);

  const std::string toml = "[run]\nt_end = 1\n[ics]\nproblem = \"evrard\"\nresolution = 10\n[output]\ndir = \"x\"\n";
  const Config cfg = Config::load_string(toml, "evrard.toml", run_schema());
  InitialConditions ev = ics::make_problem(cfg);
  const std::size_t ne = ev.particles.size();
  std::vector<double> re(ne);
  for (std::size_t i = 0; i < ne; ++i) re[i] = norm(ev.particles.pos(i) - Vec3{1, 1, 1});
  std::sort(re.begin(), re.end());
  double ks2 = 0;
  for (std::size_t i = 0; i < ne; ++i) ks2 = std::max(ks2, std::abs(re[i] * re[i] - (i + 0.5) / ne));
  EXPECT_LT(ks2, 0.04);  // lattice cut to a sphere: discreteness at the surface
  EXPECT_LT(re.back(), 1.0);
  double eth = 0;
  for (std::size_t i = 0; i < ne; ++i) eth += ev.particles.mass[i] * ev.internal_energy[i];
  EXPECT_NEAR(eth, 0.05, 1e-12);
}

// The TreePM short-range tree alone (tabulated truncation, quadrupoles of the truncated kernel)
// against the exact truncated direct sum with the minimum image.
TEST(TreeGravity, ShortRangeTreeMatchesTruncatedDirectSum) {
  const Set s = uniform_set(8000, 1.0, true, 1e-4, 13);
  const auto targets = every(s.size(), 8);
  TreeParams par;
  par.r_split = 1.25 / 32;
  par.r_cut = 4.5 * par.r_split;
  const Errors e = tree_errors(s, targets, par);
  std::printf("short-range tree (r_s = L/25.6): force median %.2e p99 %.2e, potential median %.2e\n", e.median,
              e.p99, e.pot_median);
  EXPECT_LT(e.median, 2e-3);
  EXPECT_LT(e.p99, 2e-2);
  EXPECT_LT(e.pot_median, 1e-3);
}
