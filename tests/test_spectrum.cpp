// Velocity power spectrum (paper Sect. 4.1, eqs. 25-27): SPH gridding, FFT shells, Helmholtz split,
// Parseval normalisation, and the Gaussian random field generator.
#include <gtest/gtest.h>

#include "support/lattice.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <numbers>

#include "analysis/grid.hpp"
#include "analysis/random_fields.hpp"
#include "analysis/spectrum.hpp"
#include "io/snapshot.hpp"

using namespace isph;
using namespace isph::analysis;

namespace {

constexpr double kPi = std::numbers::pi;

// n^3 lattice particles on the nodes i/n of the unit periodic box, rho = 1, h = eta (m/rho)^(1/3)
// with N_nn = 32 = 4 pi (2 eta)^3 / 3 (eq. 2).
Particles lattice(int n) {
  const double eta = std::cbrt(3.0 * 32 / (4 * kPi)) / 2.0;  // h for N_nn = 32, eq. (2)
  return testsupport::unit_lattice(n, true, eta / n);
}

GridParams unit_grid(int ng) {
  GridParams gp;
  gp.centre = {0.5, 0.5, 0.5};
  gp.side = 1.0;
  gp.n = ng;
  return gp;
}

// Least-squares slope of log E vs log k over lo <= k_r <= hi.
double fit_slope(const Spectrum& s, const std::vector<double>& E, int lo, int hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (std::size_t b = 0; b < s.k_r.size(); ++b) {
    if (s.k_r[b] < lo || s.k_r[b] > hi) continue;
    const double x = std::log(double(s.k_r[b])), y = std::log(E[b]);
    sx += x; sy += y; sxx += x * x; sxy += x * y; ++m;
  }
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

}  // namespace

TEST(Spectrum, SingleModeOnGridLandsInItsShell) {
  const int n = 32;
  const double A = 0.7;
  Grid g(n, 3, 1.0, {0, 0, 0});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vec3 x = g.cell_centre(i, j, k);
        g.at(1, i, j, k) = A * std::cos(2 * kPi * 3 * x.x);  // transverse: solenoidal, k_r = 3
        g.at(0, i, j, k) = A * std::sin(2 * kPi * 5 * x.x);  // longitudinal: compressive, k_r = 5
      }
  const Spectrum s = power_spectrum(g);
  ASSERT_EQ(s.k_r.size(), std::size_t(n / 2));
  for (std::size_t b = 0; b < s.k_r.size(); ++b) {
    const int kr = s.k_r[b];
    const double k = 2 * kPi * kr;
    // Each wave carries <|u|^2> = A^2/2 in its shell: n_modes P = A^2/2, E = 2 pi k^2 P / (2 pi)^3.
    const double expect = (kr == 3 || kr == 5) ? 0.5 * A * A : 0.0;
    EXPECT_NEAR(s.P[b] * s.n_modes[b], expect, 1e-12) << kr;
    EXPECT_NEAR(s.E[b], 2 * kPi * k * k * s.P[b] / std::pow(2 * kPi, 3), 1e-12);
  }
  EXPECT_NEAR(s.Psi[2], 0.0, 1e-12);  // shell 3: shear
  EXPECT_NEAR(s.Psi[4], 1.0, 1e-12);  // shell 5: compressive
  EXPECT_NEAR(s.mean_u2, A * A, 1e-12);
}

TEST(Spectrum, SingleModeThroughParticles) {
  const int n = 64, kr0 = 4;
  const double A = 1.3;
  Particles p = lattice(n);
  for (std::size_t j = 0; j < p.n_gas(); ++j) p.vy[j] = A * std::cos(2 * kPi * kr0 * p.x[j]);
  const Spectrum s = power_spectrum(grid_velocity(p, VelocityWeight::Unit, unit_grid(64)));
  const double power = s.P[kr0 - 1] * s.n_modes[kr0 - 1];
  const double win = kernel_window(kernels::KernelKind::M4, 2 * kPi * kr0 * p.gas.h[0]);
  std::printf("single mode k_r=%d: shell power %.6f, expected (A^2/2) W~^2 = %.6f, fraction %.6f\n",
              kr0, power, 0.5 * A * A * win * win, power / s.mean_u2);
  EXPECT_NEAR(power / (0.5 * A * A * win * win), 1.0, 0.01);
  EXPECT_GT(power / s.mean_u2, 0.999);
  EXPECT_LT(s.Psi[kr0 - 1], 1e-6);
}

TEST(Spectrum, ParsevalAndHelmholtzIdentity) {
  RandomFieldParams rp;
  rp.n = 64;
  rp.k_min = 1;
  rp.k_max = 32;
  rp.rms = 2.0;
  rp.seed = 7;
  const VelocityField f = make_gaussian_velocity_field(rp);
  SpectrumParams sp;
  sp.sigma_v = 1.5;
  const Spectrum s = power_spectrum(to_grid(f), sp);
  const double L = 1.0, dk = 2 * kPi / L;
  double exact = 0, plain = 0;
  for (std::size_t b = 0; b < s.k_r.size(); ++b) {
    const double kr = s.k_r[b];
    exact += s.E[b] * dk * s.n_modes[b] / (4 * kPi * kr * kr);
    plain += s.E[b] * dk;
    EXPECT_NEAR(s.E_s[b] + s.E_c[b], s.E[b], 1e-12 * s.E[b]);
  }
  // sum E dk (n_modes / 4 pi k_r^2) = <|u|^2> / (2 L sigma_v^2); the field is band limited to
  // k_r <= 32 so all its power is in the shells.
  const double target = rp.rms * rp.rms / (2 * L * sp.sigma_v * sp.sigma_v);
  EXPECT_NEAR(s.mean_u2, rp.rms * rp.rms, 1e-10);
  EXPECT_NEAR(s.mean_u2_shells, rp.rms * rp.rms, 1e-10);
  EXPECT_NEAR(exact / target, 1.0, 1e-10);
  std::printf("Parseval: exact-count sum %.6f, plain sum E dk %.6f, <u^2>/(2 L sigma^2) %.6f\n",
              exact, plain, target);
  // Plain sum with n_modes ~ 4 pi k_r^2: good to a few per cent when no power sits at k_r < 4.
  rp.k_min = 4;
  const Spectrum s4 = power_spectrum(to_grid(make_gaussian_velocity_field(rp)), sp);
  double plain4 = 0;
  for (double e : s4.E) plain4 += e * dk;
  std::printf("Parseval (k_r >= 4): plain sum E dk / target = %.4f\n", plain4 / target);
  EXPECT_NEAR(plain4 / target, 1.0, 0.03);
}

class SpectrumSlope : public ::testing::TestWithParam<std::tuple<double, int>> {};

// a = 5/3 and 3, 64^3 lattice particles, gridded onto N_g = 64 and 128.
TEST_P(SpectrumSlope, RecoversInputSpectrum) {
  const auto [a, ng] = GetParam();
  const int n = 64;
  RandomFieldParams rp;
  rp.n = n;
  rp.slope = a;
  rp.k_min = 1;
  rp.k_max = 32;
  rp.seed = 11;
  const VelocityField f = make_gaussian_velocity_field(rp);
  Particles p = lattice(n);
  assign_gas_velocities(f, p);  // particles sit on the nodes: exact samples
  const Spectrum in = power_spectrum(to_grid(f));
  const Spectrum s = power_spectrum(grid_velocity(p, VelocityWeight::Unit, unit_grid(ng)));
  const double h = p.gas.h[0];
  std::vector<double> ratio, deconv;
  double worst = 0;
  for (int kr = 1; kr <= n / 2; ++kr) {
    const double w = kernel_window(kernels::KernelKind::M4, 2 * kPi * kr * h);
    deconv.push_back(s.E[kr - 1] / (w * w));
    ratio.push_back(s.E[kr - 1] / in.E[kr - 1]);
    if (kr >= 2 && kr <= 20) worst = std::max(worst, std::abs(deconv.back() / in.E[kr - 1] - 1));
  }
  // Raw slope: the kernel window W~(kh)^2 (kh = 2 pi k_r eta / 64 ~ 0.097 k_r) steepens the SPH
  // spectrum by -2(kh)^2/3 locally, i.e. by > 0.1 beyond k_r ~ 4; the raw fit uses k_r in [2, 5].
  const double raw = fit_slope(s, s.E, 2, 5);
  // Window-corrected: over the full decade k_r in [2, 20].
  const double dec = fit_slope(s, deconv, 2, 20);
  const double ref = fit_slope(in, in.E, 2, 20);
  std::printf("a=%.3f N_g=%d: input-grid slope %.4f, raw SPH slope [2,5] %.4f, window-corrected "
              "slope [2,20] %.4f, max |E/(W^2 E_in) - 1| on [2,20] %.4f, E/E_in at k_r=2,5,10,20: "
              "%.3f %.3f %.3f %.3f\n", a, ng, ref, raw, dec, worst, ratio[1], ratio[4], ratio[9],
              ratio[19]);
  EXPECT_NEAR(raw, -a, 0.1);
  EXPECT_NEAR(dec, -a, 0.1);
  EXPECT_LT(worst, 0.10);
  for (int kr = 2; kr <= 4; ++kr) EXPECT_NEAR(ratio[kr - 1], 1.0, 0.10) << kr;  // amplitude, raw
}

INSTANTIATE_TEST_SUITE_P(Slopes, SpectrumSlope,
                         ::testing::Combine(::testing::Values(5.0 / 3.0, 3.0),
                                            ::testing::Values(64, 128)));

class SpectrumPsi : public ::testing::TestWithParam<Projection> {};

TEST_P(SpectrumPsi, CompressiveRatio) {
  const Projection proj = GetParam();
  const int n = 64;
  RandomFieldParams rp;
  rp.n = n;
  rp.k_min = 1;
  rp.k_max = 32;
  rp.projection = proj;
  rp.seed = 3;
  Particles p = lattice(n);
  assign_gas_velocities(make_gaussian_velocity_field(rp), p);
  const Spectrum s = power_spectrum(grid_velocity(p, VelocityWeight::SqrtRho, unit_grid(128)));
  double ec = 0, et = 0, psi_min = 1, psi_max = 0;
  for (int kr = 1; kr <= 20; ++kr) {
    ec += s.E_c[kr - 1];
    et += s.E_c[kr - 1] + s.E_s[kr - 1];
    psi_min = std::min(psi_min, s.Psi[kr - 1]);
    psi_max = std::max(psi_max, s.Psi[kr - 1]);
  }
  const double psi = ec / et;
  std::printf("projection %d: Psi(k_r<=20) = %.5f, per-shell range [%.5f, %.5f]\n", int(proj), psi,
              psi_min, psi_max);
  if (proj == Projection::Solenoidal) {
    EXPECT_LT(psi, 0.02);
    EXPECT_LT(psi_max, 0.02);
  } else if (proj == Projection::Compressive) {
    EXPECT_GT(psi, 0.98);
    EXPECT_GT(psi_min, 0.98);
  } else {
    EXPECT_NEAR(psi, 1.0 / 3.0, 0.05);
  }
}

INSTANTIATE_TEST_SUITE_P(Projections, SpectrumPsi,
                         ::testing::Values(Projection::Solenoidal, Projection::Compressive,
                                           Projection::None));

TEST(Grid, NormalisedReproducesConstantsAndStandardConservesVolume) {
  Particles p = lattice(32);
  std::vector<double> one(p.n_gas(), 1.0);
  GridParams gp = unit_grid(48);
  const Grid gn = grid_scalar(p, one, gp);
  for (double v : gn.data) EXPECT_NEAR(v, 1.0, 1e-12);
  gp.interp = GridInterp::Standard;
  const Grid gs = grid_scalar(p, one, gp);
  double sum = 0;
  for (double v : gs.data) sum += v;
  EXPECT_NEAR(sum / gs.cells(), 1.0, 0.01);  // sum_j (m/rho) W ~ 1 on a lattice
  // Thread-count independence (atomic-free slabs): bitwise equal results.
  gp.n_threads = 1;
  const Grid g1 = grid_scalar(p, p.x, gp);
  gp.n_threads = 3;
  const Grid g3 = grid_scalar(p, p.x, gp);
  EXPECT_EQ(g1.data, g3.data);
}

TEST(Grid, SmallSmoothingLengthsStillContribute) {
  // Particles with h << cell: the floor h_eff = max(h, Delta) keeps every particle in the grid.
  Particles p = lattice(8);
  for (auto& h : p.gas.h) h = 1e-4;
  std::vector<double> f(p.n_gas(), 2.5);
  const Grid g = grid_scalar(p, f, unit_grid(16));
  EXPECT_EQ(g.n_empty, 0u);
  for (double v : g.data) EXPECT_NEAR(v, 2.5, 1e-12);
  GridParams gp = unit_grid(16);
  gp.h_floor_cells = 0;  // plain SPH at points: most cells see no particle
  EXPECT_GT(grid_scalar(p, f, gp).n_empty, 0u);
}

// Writes a perturbed periodic lattice snapshot (non-uniform density) and the ISPH gridded density
// (normalised and standard forms) for tests/yt_grid_compare.py, which compares them with yt's SPH
// deposit ds.arbitrary_grid(...)[('gas', 'density')].
// yt (GADGET convention) reads SmoothingLength as the kernel SUPPORT radius and uses the cubic
// spline 8/(pi H^3) f(r/H), which is M4 with h = H/2; ISPH's h has support zeta*h = 2h, and
// snapshots store SmoothingLength = 2h for that reason.
TEST(YtGridFixture, WriteSnapshotAndGrid) {
  const int n = 24, ng = 32;
  const double L = 1000;
  Particles p;
  const std::size_t N = std::size_t(n) * n * n;
  p.resize({N, 0, 0, 0, 0, 0});
  p.box.length = {L, L, L};
  p.box.periodic = {true, true, true};
  p.time = 1.0;
  const double eta = std::cbrt(3.0 * 32 / (4 * kPi)) / 2.0, m = 0.01;
  const double ax = 0.05, ay = 0.03;  // Zel'dovich-like displacements, 2 pi a < 1
  std::size_t q = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++q) {
        const double qx = (i + 0.5) / n, qy = (j + 0.5) / n, qz = (k + 0.5) / n;
        p.x[q] = L * (qx + ax * std::sin(2 * kPi * qx));
        p.y[q] = L * (qy + ay * std::sin(2 * kPi * qy));
        p.z[q] = L * qz;
        const double jac = (1 + 2 * kPi * ax * std::cos(2 * kPi * qx)) *
                           (1 + 2 * kPi * ay * std::cos(2 * kPi * qy));
        p.mass[q] = m;
        p.gas.rho[q] = m * N / (L * L * L) / jac;  // continuity: rho = rho0 / det(dx/dq)
        p.gas.h[q] = eta * std::cbrt(m / p.gas.rho[q]);
        p.gas.entropy[q] = 100.0 * std::pow(p.gas.rho[q], -2.0 / 3.0);
        p.id[q] = q + 1;
        p.softening[q] = 1;
      }
  p.gas.entropy_pred = p.gas.entropy;

  GridParams gp;
  gp.centre = {L / 2, L / 2, L / 2};
  gp.side = L;
  gp.n = ng;
  gp.h_floor_cells = 0;  // yt applies no floor while the support 2h exceeds a cell (true here)
  double hmin = 1e300;
  for (double h : p.gas.h) hmin = std::min(hmin, h);
  ASSERT_GT(2 * hmin, L / ng);
  const Grid dn = grid_density(p, gp);
  gp.interp = GridInterp::Standard;
  const Grid ds = grid_density(p, gp);
  ASSERT_EQ(dn.n_empty, 0u);
  const std::string base = std::string(ISPH_BINARY_DIR) + "/yt_grid_";
  for (auto [g, name] : {std::pair{&dn, "normalised"}, std::pair{&ds, "standard"}}) {
    std::FILE* fp = std::fopen((base + name + ".f64").c_str(), "wb");
    ASSERT_NE(fp, nullptr);
    ASSERT_EQ(std::fwrite(g->data.data(), sizeof(double), g->cells(), fp), g->cells());
    std::fclose(fp);
  }

  // write_snapshot stores SmoothingLength = zeta h, the support radius that yt expects.
  Particles out = p;
  SnapshotMeta meta;
  meta.time = 1.0;
  meta.omega0 = 0.3;
  meta.omega_lambda = 0.7;
  meta.hubble_param = 0.7;
  meta.units = UnitSystem::gadget(0.7);
  meta.comoving = true;
  meta.used_parameters = "[units]\nsystem = \"gadget\"\n";
  write_snapshot(base + "snapshot.hdf5", out, meta);
}
