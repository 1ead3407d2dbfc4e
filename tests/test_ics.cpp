// Built-in test problems (src/ics): counts, masses, densities by region, pressure profiles,
// box and periodicity, IDs, determinism, glass quality, and that every example file validates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>

#include "core/config.hpp"
#include "core/error.hpp"
#include "ics/arrangement.hpp"
#include "ics/cluster.hpp"
#include "ics/cosmological.hpp"
#include "ics/zoom.hpp"
#include "ics/problems.hpp"

using namespace isph;
using namespace isph::ics;

namespace {

Config config(const std::string& problem, std::vector<std::string> ov = {}) {
  const std::string text = "[run]\nt_end = 0.1\n[ics]\nproblem = \"" + problem +
                           "\"\n[output]\ndir = \"out/t\"\n";
  return Config::load_string(text, "t.toml", run_schema(), ov);
}

double total_mass(const Particles& p) {
  double m = 0;
  for (double v : p.mass) m += v;
  return m;
}

// Invariants every problem satisfies.
void check_common(const InitialConditions& ic, double gamma = 5.0 / 3.0) {
  const Particles& p = ic.particles;
  const std::size_t n = p.size();
  ASSERT_GT(n, 0u);
  EXPECT_EQ(p.n_gas(), n);
  EXPECT_EQ(ic.internal_energy.size(), n);
  EXPECT_TRUE(ic.has_smoothing_length);
  std::set<uint64_t> ids(p.id.begin(), p.id.end());
  EXPECT_EQ(ids.size(), n) << "IDs not unique";
  const double eta = smoothing_eta(32);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 r = p.pos(i);
    for (int k = 0; k < 3; ++k)
      if (p.box.periodic[k]) {
        ASSERT_GE(r[k], 0.0);
        ASSERT_LT(r[k], p.box.length[k]);
      }
    ASSERT_GT(p.mass[i], 0);
    ASSERT_GT(ic.internal_energy[i], 0);
    ASSERT_NEAR(p.gas.h[i], eta * std::cbrt(p.mass[i] / p.gas.rho[i]), 1e-12 * p.gas.h[i]);
    ASSERT_NEAR(ic.internal_energy[i], p.gas.pressure[i] / ((gamma - 1) * p.gas.rho[i]),
                1e-12 * ic.internal_energy[i]);
  }
}

std::size_t count_in(const Particles& p, double x0, double x1, int k = 0) {
  std::size_t c = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = p.pos(i)[k];
    if (v >= x0 && v < x1) ++c;
  }
  return c;
}

}  // namespace

TEST(Ics, Eta32) {
  const double eta = smoothing_eta(32);
  EXPECT_NEAR(4 * std::numbers::pi * std::pow(2 * eta, 3) / 3, 32.0, 1e-10);
}

TEST(Ics, SodLatticeCountsAndStates) {
  const int res = 32;
  for (const char* arr : {"lattice", "glass"}) {
    SCOPED_TRACE(arr);
    const auto ic = make_problem(config("sod", {"ics.resolution=32", std::string("ics.arrangement=") + arr,
                                                "ics.glass_iterations=20"}));
    check_common(ic);
    const Particles& p = ic.particles;
    const double d = 1.0 / res, Ly = 16 * d;
    EXPECT_DOUBLE_EQ(p.box.length.x, 2.0);
    EXPECT_NEAR(p.box.length.y, Ly, 1e-15);
    EXPECT_TRUE(p.box.periodic[0] && p.box.periodic[1] && p.box.periodic[2]);
    EXPECT_EQ(p.size(), 32u * 16 * 16 + 16u * 8 * 8);
    EXPECT_NEAR(total_mass(p), (1.0 + 0.125) * Ly * Ly, 1e-12);
    // Equal masses: the 8x density contrast is made by the spacing alone.
    const auto [mn, mx] = std::minmax_element(p.mass.begin(), p.mass.end());
    EXPECT_DOUBLE_EQ(*mn, *mx);
    // Count-based densities (well inside each state) and pressures.
    const double vol = 0.25 * Ly * Ly;
    const double m = p.mass[0];
    EXPECT_NEAR(count_in(p, 0.1, 0.35) * m / vol, 1.0, 0.03);
    EXPECT_NEAR(count_in(p, 0.8, 1.05) * m / vol, 0.125, 0.125 * 0.03);
    EXPECT_NEAR(count_in(p, 1.6, 1.85) * m / vol, 1.0, 0.03);
    if (std::string(arr) == "lattice") {
      EXPECT_EQ(count_in(p, 0.0, 0.5) + count_in(p, 1.5, 2.0), 32u * 16 * 16);
      EXPECT_EQ(count_in(p, 0.5, 1.5), 16u * 8 * 8);
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      const bool left = p.x[i] < 0.5 || p.x[i] >= 1.5;
      ASSERT_DOUBLE_EQ(p.gas.pressure[i], left ? 1.0 : 0.1);
      ASSERT_DOUBLE_EQ(p.gas.rho[i], left ? 1.0 : 0.125);
      ASSERT_EQ(p.vx[i], 0.0);
    }
  }
  EXPECT_THROW(make_problem(config("sod", {"ics.resolution=33"})), ConfigError);
  EXPECT_THROW(make_problem(config("sod", {"ics.box_size=3.0"})), ConfigError);
}

TEST(Ics, SedovEnergy) {
  for (const char* arr : {"lattice", "glass"}) {
    SCOPED_TRACE(arr);
    const auto ic = make_problem(config("sedov", {"ics.resolution=16", std::string("ics.arrangement=") + arr,
                                                  "ics.sedov.energy=2.5", "ics.sedov.p0=1e-5"}));
    check_common(ic);
    const Particles& p = ic.particles;
    EXPECT_EQ(p.size(), 16u * 16 * 16);
    EXPECT_NEAR(total_mass(p), 1.0, 1e-12);
    const double g = 5.0 / 3.0, u0 = 1e-5 / ((g - 1) * 1.0);
    double e = 0, cx = 0, cy = 0, cz = 0;
    std::size_t hot = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double de = p.mass[i] * (ic.internal_energy[i] - u0);
      e += de;
      cx += de * p.x[i];
      cy += de * p.y[i];
      cz += de * p.z[i];
      if (ic.internal_energy[i] > 2 * u0) ++hot;
    }
    EXPECT_NEAR(e, 2.5, 1e-10);
    EXPECT_NEAR(cx / e, 0.5, 0.05);
    EXPECT_NEAR(cy / e, 0.5, 0.05);
    EXPECT_NEAR(cz / e, 0.5, 0.05);
    EXPECT_GE(hot, 16u);
    EXPECT_LE(hot, 64u);
    if (std::string(arr) == "lattice") {
      EXPECT_EQ(hot, 32u);  // 8 at distance sqrt(3)/2 d and 24 at sqrt(11)/2 d: all within 2h
      EXPECT_NEAR(cx / e, 0.5, 1e-12);
    }
  }
  // box_size override.
  const auto ic = make_problem(config("sedov", {"ics.resolution=8", "ics.box_size=[2.0, 1.0, 1.0]"}));
  EXPECT_EQ(ic.particles.size(), 16u * 8 * 8);
  EXPECT_NEAR(total_mass(ic.particles), 2.0, 1e-12);
}

TEST(Ics, GreshoBalance) {
  // dP/dr = rho v_phi^2 / r, rho = 1, away from the kinks at r = 0.2, 0.4.
  for (double r = 0.01; r < 0.6; r += 0.01) {
    if (std::abs(r - 0.2) < 0.002 || std::abs(r - 0.4) < 0.002) continue;
    const double e = 1e-6;
    const double dp = (gresho::pressure(r + e) - gresho::pressure(r - e)) / (2 * e);
    const double v = gresho::v_phi(r);
    EXPECT_NEAR(dp, v * v / r, 1e-6) << "r = " << r;
  }
  EXPECT_NEAR(gresho::pressure(0.2 - 1e-12), gresho::pressure(0.2 + 1e-12), 1e-9);
  EXPECT_NEAR(gresho::pressure(0.4 - 1e-12), gresho::pressure(0.4 + 1e-12), 1e-9);
  const auto ic = make_problem(config("gresho", {"ics.resolution=32"}));
  check_common(ic);
  const Particles& p = ic.particles;
  EXPECT_EQ(p.size(), 32u * 32 * 8);
  EXPECT_NEAR(total_mass(p), p.box.length.z, 1e-12);
  EXPECT_NEAR(p.box.length.z, 8.0 / 32, 1e-15);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double dx = p.x[i] - 0.5, dy = p.y[i] - 0.5, r = std::hypot(dx, dy);
    ASSERT_NEAR(p.gas.pressure[i], gresho::pressure(r), 1e-12);
    ASSERT_NEAR(std::hypot(p.vx[i], p.vy[i]), gresho::v_phi(r), 1e-12);
    ASSERT_NEAR(p.vx[i] * dx + p.vy[i] * dy, 0.0, 1e-12);  // purely azimuthal
    ASSERT_EQ(p.vz[i], 0.0);
  }
}

TEST(Ics, KelvinHelmholtzProfiles) {
  EXPECT_NEAR(kelvin_helmholtz::density(0.0), 1.0, 1e-4);
  EXPECT_NEAR(kelvin_helmholtz::density(0.5), 2.0, 1e-4);
  EXPECT_NEAR(kelvin_helmholtz::density(0.25), 1.5, 1e-12);
  EXPECT_NEAR(kelvin_helmholtz::velocity_x(0.0), 0.5, 1e-4);
  EXPECT_NEAR(kelvin_helmholtz::velocity_x(0.5), -0.5, 1e-4);
  // Continuity at the quarter points.
  EXPECT_NEAR(kelvin_helmholtz::density(0.25 - 1e-12), kelvin_helmholtz::density(0.25 + 1e-12), 1e-9);
  EXPECT_NEAR(kelvin_helmholtz::density(0.75 - 1e-12), kelvin_helmholtz::density(0.75 + 1e-12), 1e-9);
  const auto ic = make_problem(config("kelvin_helmholtz", {"ics.resolution=32", "ics.kelvin_helmholtz.amplitude=0.02"}));
  check_common(ic);
  const Particles& p = ic.particles;
  EXPECT_EQ(p.size(), 32u * 32 * 8);
  const double Lz = p.box.length.z;
  EXPECT_NEAR(total_mass(p), 1.5 * Lz, 0.01 * Lz);  // int rho dy = 1.5
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_NEAR(p.gas.rho[i], kelvin_helmholtz::density(p.y[i]), 1e-12);
    ASSERT_NEAR(p.vx[i], kelvin_helmholtz::velocity_x(p.y[i]), 1e-12);
    ASSERT_NEAR(p.vy[i], 0.02 * std::sin(4 * std::numbers::pi * p.x[i]), 1e-12);
    ASSERT_DOUBLE_EQ(p.gas.pressure[i], 2.5);
  }
  // Density by region from the masses: the dense strip carries twice the mass per volume.
  // (mass per particle volume d^3, so that window edges between lattice rows do not matter).
  double m_in = 0, m_out = 0;
  std::size_t n_in = 0, n_out = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.y[i] > 0.35 && p.y[i] < 0.65) { m_in += p.mass[i]; ++n_in; }
    if (p.y[i] < 0.15 || p.y[i] > 0.85) { m_out += p.mass[i]; ++n_out; }
  }
  const double dv = std::pow(1.0 / 32, 3);
  EXPECT_NEAR(m_in / (n_in * dv), 2.0, 0.02);
  EXPECT_NEAR(m_out / (n_out * dv), 1.0, 0.01);
}

TEST(Ics, SquareLayoutAndDensities) {
  const auto lay = square::layout(4.0, 64);
  EXPECT_DOUBLE_EQ(lay.number_density_ratio, 4.0);  // exact: (8/5)^2 (25/16)
  EXPECT_EQ(lay.inner_mass_factor, 1.0);
  const double ai = double(lay.n_inner_half) / lay.n_outer_half, bi = double(lay.nz_inner) / lay.nz_outer;
  EXPECT_LT(std::abs(std::log(ai / bi)), 0.03);  // nearly isotropic inner spacing
  const auto ic = make_problem(config("square", {"ics.resolution=40"}));
  check_common(ic);
  const Particles& p = ic.particles;
  const auto L = square::layout(4.0, 40);
  const std::size_t no = 2 * L.n_outer_half, ni = L.n_inner_half;
  EXPECT_EQ(p.size(), (no * no - no * no / 4) * L.nz_outer + ni * ni * L.nz_inner);
  const double Lz = p.box.length.z;
  EXPECT_NEAR(total_mass(p), (0.75 + 0.25 * 4) * Lz, 1e-12);
  const auto [mn, mx] = std::minmax_element(p.mass.begin(), p.mass.end());
  EXPECT_DOUBLE_EQ(*mn, *mx);
  // Count-based densities in the square and in a corner (windows on lattice planes).
  std::size_t c_in = 0, c_out = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] > 0.25 && p.x[i] < 0.75 && p.y[i] > 0.25 && p.y[i] < 0.75) ++c_in;
    if (p.x[i] < 0.25 && p.y[i] < 0.25) ++c_out;
    const bool in = p.x[i] > 0.25 && p.x[i] < 0.75 && p.y[i] > 0.25 && p.y[i] < 0.75;
    ASSERT_DOUBLE_EQ(p.gas.rho[i], in ? 4.0 : 1.0);
    ASSERT_DOUBLE_EQ(p.gas.pressure[i], 2.5);
  }
  EXPECT_NEAR(c_in * p.mass[0] / (0.25 * Lz), 4.0, 1e-12);
  EXPECT_NEAR(c_out * p.mass[0] / (0.0625 * Lz), 1.0, 1e-12);
  // SPH densities (lattice) well inside each region.
  Points pts;
  for (std::size_t i = 0; i < p.size(); ++i) pts.push(p.x[i], p.y[i], p.z[i]);
  const auto rho = sph_density(pts, p.mass, p.box);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] > 0.4 && p.x[i] < 0.6 && p.y[i] > 0.4 && p.y[i] < 0.6) {
      ASSERT_NEAR(rho[i], 4.0, 0.04);
    }
    if (p.x[i] < 0.1 && p.y[i] < 0.1) {
      ASSERT_NEAR(rho[i], 1.0, 0.01);
    }
  }
  // A contrast without an exact integer layout: masses absorb the remainder.
  const auto l3 = square::layout(3.0, 32);
  EXPECT_NEAR(l3.number_density_ratio * l3.inner_mass_factor, 3.0, 1e-12);
  EXPECT_NEAR(l3.inner_mass_factor, 1.0, 0.05);
}

TEST(Ics, NohSphere) {
  const int res = 16;
  const auto ic = make_problem(config("noh", {"ics.resolution=16"}));
  check_common(ic);
  const Particles& p = ic.particles;
  EXPECT_FALSE(p.box.any_periodic());
  const double expect = 4.0 / 3.0 * std::numbers::pi * res * res * res;
  EXPECT_NEAR(double(p.size()), expect, 0.02 * expect);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 r = p.pos(i) - Vec3{1, 1, 1};
    const double rr = norm(r);
    ASSERT_LT(rr, 1.0);
    ASSERT_NEAR(norm(p.vel(i)), 1.0, 1e-12);
    ASSERT_NEAR(dot(p.vel(i), r), -rr, 1e-12);
    ASSERT_DOUBLE_EQ(p.gas.rho[i], 1.0);
    ASSERT_DOUBLE_EQ(p.gas.pressure[i], 1e-6);
    ASSERT_DOUBLE_EQ(p.mass[i], 1.0 / (res * res * res));
  }
}

TEST(Ics, UniformAndOverrides) {
  auto ic = make_problem(config("uniform", {"ics.resolution=10"}));
  check_common(ic);
  EXPECT_EQ(ic.particles.size(), 1000u);
  EXPECT_NEAR(total_mass(ic.particles), 1.0, 1e-12);
  EXPECT_TRUE(ic.particles.box.periodic[2]);
  ic = make_problem(config("uniform", {"ics.resolution=10", "ics.periodic=false"}));
  EXPECT_FALSE(ic.particles.box.any_periodic());
}

TEST(Ics, DeterministicForSeed) {
  const std::vector<std::string> base = {"ics.resolution=16", "ics.arrangement=glass", "ics.glass_iterations=10"};
  auto with_seed = [&](const char* s) {
    auto ov = base;
    ov.push_back(s);
    return make_problem(config("uniform", ov));
  };
  const auto a = with_seed("run.seed=7"), b = with_seed("run.seed=7"), c = with_seed("run.seed=8");
  EXPECT_EQ(a.particles.x, b.particles.x);
  EXPECT_EQ(a.particles.y, b.particles.y);
  EXPECT_EQ(a.particles.z, b.particles.z);
  EXPECT_NE(a.particles.x, c.particles.x);
}

// Glass quality: rms relative SPH density fluctuation (M4, 32 neighbours) of random points, a
// relaxed glass and a lattice in a periodic cube of 16^3 particles.
TEST(Ics, GlassQuality) {
  const std::size_t n = 16;
  const Vec3 L{1, 1, 1};
  Box box;
  box.periodic = {true, true, true};
  const double m = 1.0 / (n * n * n);
  const Points random = random_points(L, n * n * n, 42);
  GlassParams par;
  par.iterations = 60;
  const Points glass = glass_block({n, n, n}, {1.0 / n, 1.0 / n, 1.0 / n}, par, 42);
  const Points lattice = cubic_lattice({n, n, n}, {1.0 / n, 1.0 / n, 1.0 / n});
  const auto sr = density_stats(random, m, box, 1.0);
  const auto sg = density_stats(glass, m, box, 1.0);
  const auto sl = density_stats(lattice, m, box, 1.0);
  std::printf("rms density fluctuation: random %.4f  glass %.4f  lattice %.2e\n", sr.rms, sg.rms, sl.rms);
  std::printf("max |drho/rho|:          random %.4f  glass %.4f  lattice %.2e\n", sr.max_dev, sg.max_dev, sl.max_dev);
  std::printf("mean rho / rho0:         random %.4f  glass %.4f  lattice %.4f\n", sr.mean, sg.mean, sl.mean);
  EXPECT_LT(sg.rms, 0.2 * sr.rms);
  EXPECT_LT(sg.rms, 0.02);
  EXPECT_LT(sl.rms, 1e-10);
  EXPECT_NEAR(sl.mean, 1.0, 0.02);
  EXPECT_NEAR(sg.mean, 1.0, 0.02);
  // A replicated tile is seamless: the 32^3 glass made of 16^3 tiles is as good as one tile.
  const std::size_t n2 = 32;
  const Points big = glass_block({n2, n2, n2}, {1.0 / n2, 1.0 / n2, 1.0 / n2}, par, 42);
  ASSERT_EQ(big.size(), n2 * n2 * n2);
  const auto sb = density_stats(big, 1.0 / (n2 * n2 * n2), box, 1.0);
  EXPECT_LT(sb.rms, 1.5 * sg.rms + 1e-3);
}

// Every example parameter file validates against the run schema and generates its problem.
TEST(Ics, ExamplesValidate) {
  const std::filesystem::path dir = std::filesystem::path(ISPH_SOURCE_DIR) / "examples";
  std::size_t n = 0;
  std::set<std::string> problems;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    if (e.path().stem().string().ends_with("_ics")) {  // parameters of `isph ics cluster`
      EXPECT_NO_THROW(Config::load_file(e.path().string(), cluster_ics_schema()));
      continue;
    }
    if (e.path().stem().string().starts_with("box_")) {  // `isph ics box`
      EXPECT_NO_THROW(box_params_from_config(Config::load_file(e.path().string(), box_ics_schema())));
      continue;
    }
    if (e.path().stem().string().starts_with("zoom_")) {  // `isph zoom`
      EXPECT_NO_THROW(zoom_params_from_config(Config::load_file(e.path().string(), zoom_schema()), 0));
      continue;
    }
    const Config cfg = Config::load_file(e.path().string(), run_schema(),
                                         {"ics.resolution=8", "ics.glass_iterations=5"});
    if (!cfg.has("ics.problem")) continue;
    problems.insert(cfg.get_string("ics.problem"));
    const auto ic = make_problem(cfg);
    if (ic.particles.n_gas() == 0) {  // collisionless problems (plummer): no gas fields
      ASSERT_GT(ic.particles.size(), 0u);
      for (double m : ic.particles.mass) ASSERT_GT(m, 0);
    } else {
      check_common(ic, cfg.get_float("ics.gamma"));
    }
    ++n;
  }
  for (const char* p : {"sod", "sedov", "gresho", "kelvin_helmholtz", "square", "noh"})
    EXPECT_TRUE(problems.count(p)) << "no example for " << p;
  EXPECT_GE(n, 6u);
}

// The layer-offset lattice keeps the count, stays in its block, and every particle sees the
// same environment (even and odd layers are equivalent by symmetry).
TEST(Ics, OffsetLattice) {
  const std::size_t n = 8;
  const Points p = cubic_lattice({n, n, n}, {1.0 / n, 1.0 / n, 1.0 / n}, true);
  ASSERT_EQ(p.size(), n * n * n);
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_GE(p.x[i], 0.0);
    ASSERT_LT(p.x[i], 1.0);
    ASSERT_GE(p.y[i], 0.0);
    ASSERT_LT(p.y[i], 1.0);
  }
  EXPECT_NEAR(p.x[n * n] - p.x[0], 0.5 / n, 1e-15);  // first particle of layer 1 vs layer 0
  Box box;
  box.periodic = {true, true, true};
  const auto s = density_stats(p, 1.0 / p.size(), box, 1.0);
  EXPECT_LT(s.rms, 1e-10);
  EXPECT_NEAR(s.mean, 1.0, 0.02);
}
