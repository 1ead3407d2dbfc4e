#pragma once
// Planar shock tubes of Mach M run with the engine, and the shock finder (Appendix A) applied
// to the result: shared by test_shocks (Mach 1.5, 3) and validate_shocks (Mach 10).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>

#include "analysis/shocks.hpp"
#include "core/initial_conditions.hpp"
#include "hydro/params.hpp"
#include "ics/arrangement.hpp"
#include "ics/problems.hpp"
#include "integrate/simulation.hpp"
#include "support/engine_runs.hpp"

using namespace isph;

namespace {

constexpr double kGamma = 5.0 / 3.0;
constexpr int kRes = 48;   // particles per unit length (pre-shock) along x
constexpr int kCross = 8;  // 8 x 8 cross-section

integrate::RunOptions quiet() {
  integrate::RunOptions o;
  o.quiet = true;
  return o;
}

struct RH {
  double r, p2, u2, vs;  // compression, post-shock pressure and velocity, shock speed
};
// Rankine-Hugoniot jump for a shock of Mach M into rho = 1, P = 1 at rest.
RH rankine_hugoniot(double M) {
  const double g = kGamma, c1 = std::sqrt(g);
  RH s;
  s.r = (g + 1) * M * M / ((g - 1) * M * M + 2);
  s.p2 = (2 * g * M * M - (g - 1)) / (g + 1);
  s.vs = M * c1;
  s.u2 = s.vs * (1 - 1 / s.r);
  return s;
}

// Periodic tube x in [0, 2), cross-section 8 d x 8 d, d = 1/48. Pre-shock gas (lattice spacing d)
// on [0.5, 1.5); post-shock gas on [1.5, 2.5) mod 2 (near-isotropic glass of density r, about
// equal-mass particles; the pre-shock gas is a glass too), moving +u2 on [0, 0.5) and -u2 on [1.5, 2): two shocks
// run into the gas at rest from x = 0.5 (rightwards) and x = 1.5 (leftwards); the diverging
// post-shock streams at x = 0 open a rarefaction that stays far behind the shocks until t_end.
InitialConditions shock_tube(const RH& s) {
  const double d = 1.0 / kRes;
  // Post-shock gas with near-isotropic spacing: nc2 x nc2 per cross-section (dc ~ d / r^(1/3)),
  // spacing d2 ~ dc along x. (A lattice compressed along x only leaves N_nn = 32
  // neighbours within ~1.3 d transversally: the SPH density then overshoots r by 27% at Mach 3
  // and 80% at Mach 10, and the post-shock entropy starts 15-32% low.)
  const int nc2 = static_cast<int>(std::lround(kCross * std::cbrt(s.r)));
  const double dc = kCross * d / nc2;
  const int n2 = static_cast<int>(std::lround(s.r * dc * dc / (d * d * d)));  // ~ equal masses
  const double d2 = 1.0 / n2;
  const std::size_t n = std::size_t(kCross) * kCross * kRes + std::size_t(nc2) * nc2 * n2;
  InitialConditions ic;
  Particles& P = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = n;
  P.resize(counts);
  P.box.length = {2.0, kCross * d, kCross * d};
  P.box.periodic = {true, true, true};
  ic.internal_energy.resize(n);
  const double m = d * d * d;
  const double m2 = s.r * dc * dc * d2;  // post-shock density exactly r
  const double eta = ics::smoothing_eta(32);
  std::size_t k = 0;
  auto add = [&](double x, double y, double z, double mass, double rho, double pr, double vx) {
    P.x[k] = P.box.wrap(x, 0);
    P.y[k] = y;
    P.z[k] = z;
    P.vx[k] = vx;
    P.mass[k] = mass;
    P.id[k] = k + 1;
    P.gas.h[k] = eta * std::cbrt(mass / rho);
    P.gas.rho[k] = rho;
    P.gas.pressure[k] = pr;
    ic.internal_energy[k] = pr / ((kGamma - 1) * rho);
    ++k;
  };
  // Both states on glasses (a lattice ends in layers that ring behind the front and trigger weak
  // detections); each glass is periodic in its own block, so only the x = 0.5 and 1.5 interfaces
  // join different glasses.
  const ics::GlassParams gpar;
  const ics::Points pre = ics::make_block(ics::Arrangement::Glass, {std::size_t(kRes), kCross, kCross},
                                          {d, d, d}, gpar, 101);
  const ics::Points post = ics::make_block(ics::Arrangement::Glass,
                                           {std::size_t(n2), std::size_t(nc2), std::size_t(nc2)},
                                           {d2, dc, dc}, gpar, 202);
  for (std::size_t i = 0; i < pre.size(); ++i) add(0.5 + pre.x[i], pre.y[i], pre.z[i], m, 1.0, 1.0, 0.0);
  for (std::size_t i = 0; i < post.size(); ++i) {
    const double x = 1.5 + post.x[i];  // [1.5, 2.5)
    // The streams diverge at x = 2 = 0: a smooth velocity profile (width 0.05) there opens a
    // resolved rarefaction instead of a particle gap.
    add(x, post.y[i], post.z[i], m2, s.r, s.p2, s.u2 * std::tanh((x - 2.0) / 0.05));
  }
  ic.has_smoothing_length = true;
  ic.description = "planar shock tube";
  return ic;
}

std::vector<std::string> extra_overrides() {
  std::vector<std::string> o;
  if (const char* e = std::getenv("ISPH_TEST_SET")) o.push_back(e);
  return o;
}

Config tube_config(const std::string& name, double t_end) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", t_end);
  return testsupport::run_config("[run]\nt_end = " + std::string(buf) +
                                     "\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n",
                                 name, extra_overrides());
}

struct MachStats {
  double median = 0;       // all detections near the fronts
  double median_edge = 0;  // detections whose upstream state (A4) is the unshocked gas
  std::size_t n_front = 0, n_edge = 0, n_elsewhere = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// Detected particles (M_i > 0) within 0.1 of either front, and particles flagged as shocked
// (M_i > M_thr = 1.2) elsewhere (post-shock start-up ringing gives weak M_i < M_thr detections).
// The SPH front is spread over ~5 h; a particle inside it sees partly shocked gas on both sides
// of its kernel and its (A4) states straddle only part of the jump, so its M_i is low (about 2
// instead of 3 in the middle of a Mach 3 front). The front's Mach number is measured at its
// leading edge: detections whose upstream state has rho_u < 1.1 rho_1 (rho_1 = 1 here), i.e.
// whose upstream half-kernel lies in the unshocked gas and whose states span the whole jump.
MachStats mach_at_fronts(const Particles& p, const analysis::ShockResult& R, double x_front_r,
                         double x_front_l) {
  MachStats st;
  std::vector<double> m, edge;
  for (std::size_t i = 0; i < p.n_gas(); ++i) {
    if (!(R.mask.mach[i] > 0)) continue;
    const double x = p.x[i];
    if (std::abs(x - x_front_r) < 0.1 || std::abs(x - x_front_l) < 0.1) {
      m.push_back(R.mask.mach[i]);
      ++st.n_front;
      if (R.rho_u[i] < 1.1) {
        edge.push_back(R.mask.mach[i]);
        ++st.n_edge;
      }
    } else if (R.mask.shocked(i)) {  // spurious: above M_thr away from the fronts
      ++st.n_elsewhere;
    }
  }
  st.median = median(m);
  st.median_edge = median(edge);
  int hist[40] = {0};
  for (std::size_t i = 0; i < p.n_gas(); ++i)
    if (R.mask.mach[i] > 0) ++hist[std::min(39, int(p.x[i] / 0.05))];
  std::printf("  detections per 0.05 in x:");
  for (int b = 0; b < 40; ++b) std::printf(" %d", hist[b]);
  std::printf("\n");
  return st;
}

struct ShockRun {
  MachStats stats;
  analysis::ShockResult result;
  Particles particles;
};

// One engine run per name (cached: tests of one executable share a run).
const ShockRun& run_shock(double M, const std::string& name) {
  static std::map<std::string, ShockRun> cache;
  if (auto it = cache.find(name); it != cache.end()) return it->second;
  const RH s = rankine_hugoniot(M);
  const double t_end = 0.3 / s.vs;  // each front has moved 0.3 (fronts 0.4 apart)
  integrate::Simulation sim(tube_config(name, t_end), quiet(), shock_tube(s));
  sim.run();
  ShockRun out;
  out.particles = sim.particles();
  tree::Octree tree;
  analysis::prepare_shock_fields(out.particles, tree, hydro::HydroParams{});
  out.result = analysis::find_shocks(out.particles, tree, analysis::ShockParams{});
  out.stats = mach_at_fronts(out.particles, out.result, 0.5 + s.vs * t_end, 1.5 - s.vs * t_end);
  if (const char* dump = std::getenv("ISPH_SHOCK_DUMP")) {  // per-particle finder state, for diagnosis
    std::FILE* f = std::fopen((std::string(dump) + "_" + name + ".csv").c_str(), "w");
    std::fprintf(f, "x,rho,P,c,vx,h,balsara,flag,mach_raw,mach,rho_u,rho_d,p_u,p_d,c_u,v_u,v_d,v_sh\n");
    const auto& P = out.particles;
    const auto& R = out.result;
    for (std::size_t i = 0; i < P.n_gas(); ++i)
      std::fprintf(f, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g,%d,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g\n",
                   P.x[i], P.gas.rho[i], P.gas.pressure[i], P.gas.sound_speed[i], P.vx[i], P.gas.h[i],
                   P.gas.balsara[i], int(R.flag[i]), R.mach_raw[i], R.mask.mach[i], R.rho_u[i], R.rho_d[i],
                   R.p_u[i], R.p_d[i], R.c_u[i], R.v_u[i], R.v_d[i], R.v_sh[i]);
    std::fclose(f);
  }
  std::printf("[shock M=%.1f] t=%.4f detected at fronts %zu (median M %.3f), at the leading edges %zu "
              "(median M %.3f), elsewhere %zu, shocked(M>1.2) %zu\n",
              M, t_end, out.stats.n_front, out.stats.median, out.stats.n_edge, out.stats.median_edge,
              out.stats.n_elsewhere,
              std::size_t(std::count_if(out.result.mask.mach.begin(), out.result.mask.mach.end(),
                                        [](double x) { return x > 1.2; })));
  return cache.emplace(name, std::move(out)).first->second;
}

void expect_mach(double M, const std::string& name) {
  const ShockRun& r = run_shock(M, name);
  EXPECT_GT(r.stats.n_edge, std::size_t(kCross * kCross));  // at least a cross-section's worth
  EXPECT_NEAR(r.stats.median_edge, M, 0.15 * M);
  // Post-shock start-up ringing behind the front yields some spurious M > M_thr detections
  // (reported; bounded well below the front's count).
  EXPECT_LT(r.stats.n_elsewhere, r.stats.n_front);
}

}  // namespace
