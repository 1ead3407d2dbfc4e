// Background, power spectrum and mass functions against independent computations: an ODE
// solution of the growth equation, closed forms, direct quadrature, and published normalisations.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_odeiv2.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "core/config.hpp"
#include "core/error.hpp"
#include "cosmology/background.hpp"
#include "cosmology/config.hpp"
#include "cosmology/power_spectrum.hpp"

using namespace isph;
using namespace isph::cosmology;

namespace {

double quad(const std::function<double(double)>& f, double lo, double hi) {
  gsl_integration_workspace* w = gsl_integration_workspace_alloc(5000);
  gsl_function F;
  F.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
  F.params = const_cast<std::function<double(double)>*>(&f);
  double r = 0, e = 0;
  gsl_integration_qags(&F, lo, hi, 0, 1e-12, 5000, w, &r, &e);
  gsl_integration_workspace_free(w);
  return r;
}

// Growth equation in a: D'' + (3/a + dlnE/da) D' - 3/2 Omega_m / (a^5 E^2) D = 0.
struct GrowthOde {
  double om, ol;
};
int growth_rhs(double a, const double y[], double dydt[], void* par) {
  const auto* g = static_cast<const GrowthOde*>(par);
  const double E2 = g->om / (a * a * a) + g->ol;
  const double dlnE_da = -1.5 * g->om / (a * a * a * a) / E2;
  dydt[0] = y[1];
  dydt[1] = -(3 / a + dlnE_da) * y[1] + 1.5 * g->om / (a * a * a * a * a * E2) * y[0];
  return GSL_SUCCESS;
}

}  // namespace

TEST(Background, GrowthMatchesOdeSolution) {
  Parameters p;
  Background bg(p, 0.1);
  GrowthOde g{p.omega_m, p.omega_lambda};
  gsl_odeiv2_system sys{growth_rhs, nullptr, 2, &g};
  gsl_odeiv2_driver* d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-6, 1e-13, 1e-13);
  double a = 1e-4, y[2] = {1e-4, 1.0};  // growing mode of the matter era, D = a
  std::vector<std::pair<double, double>> pts;
  for (double at : {0.02, 0.1, 0.3, 0.5, 0.8, 1.0, 1.5}) {
    ASSERT_EQ(gsl_odeiv2_driver_apply(d, &a, at, y), GSL_SUCCESS);
    pts.push_back({at, y[0]});
  }
  gsl_odeiv2_driver_free(d);
  const double norm = pts[5].second;  // D(1)
  double maxrel = 0;
  for (auto [at, D] : pts) {
    EXPECT_NEAR(bg.growth(at), D / norm, 1e-6 * D / norm) << "a = " << at;
    maxrel = std::max(maxrel, std::abs(bg.growth(at) / (D / norm) - 1));
  }
  std::printf("  max |D_Heath / D_ODE - 1| = %.2e; D(1/50) = %.7f\n", maxrel, bg.growth(0.02));
  EXPECT_NEAR(bg.growth(1.0), 1.0, 1e-14);
}

TEST(Background, GrowthRateCloseToOmegaM055) {
  Background bg(Parameters{}, 0.1);
  double maxrel = 0;
  for (double a : {0.02, 0.1, 0.5, 0.8, 1.0}) {  // (the fit degrades to 6% at a = 2, Omega_m(a) = 0.05)
    const double approx = std::pow(bg.omega_m_of(a), 0.55);
    maxrel = std::max(maxrel, std::abs(bg.growth_rate(a) / approx - 1));
    EXPECT_NEAR(bg.growth_rate(a), approx, 0.01 * approx) << "a = " << a;
  }
  std::printf("  max |f / Omega_m(a)^0.55 - 1| (a <= 1) = %.2e, f(1) = %.6f\n", maxrel, bg.growth_rate(1.0));
  // Exact derivative of ln D by central differences.
  for (double a : {0.05, 0.6}) {
    const double e = 1e-4;
    const double f_fd = (std::log(bg.growth(a * (1 + e))) - std::log(bg.growth(a * (1 - e)))) /
                        (std::log(1 + e) - std::log(1 - e));
    EXPECT_NEAR(bg.growth_rate(a), f_fd, 1e-7);
  }
}

TEST(Background, CosmicTimeClosedForm) {
  Parameters p;
  const double H0 = 0.1;
  Background bg(p, H0);
  auto closed = [&](double a) {
    return 2 / (3 * H0 * std::sqrt(p.omega_lambda)) *
           std::asinh(std::sqrt(p.omega_lambda / p.omega_m) * std::pow(a, 1.5));
  };
  for (double a : {0.02, 0.5, 1.0}) EXPECT_NEAR(bg.time_of(a), closed(a), 1e-10 * closed(a));
  std::printf("  t(a=1) = %.12g (closed form %.12g), rel diff %.1e\n", bg.time_of(1.0), closed(1.0), bg.time_of(1.0) / closed(1.0) - 1);
  // E, Omega_m(a), rho_c
  EXPECT_NEAR(bg.E(0.5), std::sqrt(0.3 * 8 + 0.7), 1e-14);
  EXPECT_NEAR(bg.omega_m_of(1.0), 0.3, 1e-14);
  EXPECT_NEAR(bg.rho_crit(1.0, 43007.1), 3 * 0.01 / (8 * std::numbers::pi * 43007.1), 1e-20);
}

TEST(Background, DtIntegralMatchesDirectQuadrature) {
  Parameters p;
  Background bg(p, 0.1, {1.0, 2.0});
  double worst = 0;
  for (double pw : {1.0, 2.0, 3.0, 0.5}) {
    for (auto [a0, a1] : std::vector<std::pair<double, double>>{{0.02, 0.021}, {0.02, 1.0}, {0.3, 0.3001}, {0.9, 0.5}}) {
      const double ref = quad([&](double a) { return 1 / (std::pow(a, 1 + pw) * bg.H(a)); }, a0, a1);
      EXPECT_NEAR(bg.dt_integral(a0, a1, pw), ref, 1e-10 * std::abs(ref)) << "p = " << pw << " a0 = " << a0 << " a1 = " << a1;
      worst = std::max(worst, std::abs(bg.dt_integral(a0, a1, pw) / ref - 1));
    }
  }
  std::printf("  dt_integral vs direct quadrature: max rel diff %.2e\n", worst);
  // p = 0 outside the table: plain cosmic time.
  EXPECT_NEAR(bg.dt_integral(0.1, 1.0, 0.0), bg.time_of(1.0) - bg.time_of(0.1), 1e-10 * bg.time_of(1.0));
}

TEST(Background, ValidateErrors) {
  auto expect_throw = [](Parameters p, const char* word) {
    try {
      p.validate();
      FAIL() << "no error for " << word;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  Parameters p;
  p.omega_lambda = 0.6;
  expect_throw(p, "flat");
  p = {};
  p.omega_b = 0.5;
  expect_throw(p, "omega_b");
  p = {};
  p.omega_m = -0.3;
  p.omega_lambda = 1.3;
  expect_throw(p, "omega_m");
  p = {};
  p.hubble = 0;
  expect_throw(p, "hubble");
  p = {};
  p.sigma8 = -1;
  expect_throw(p, "sigma8");
  EXPECT_THROW(Background(Parameters{}, -1.0), Error);
  EXPECT_THROW(Background(Parameters{}, 0.1).E(0.0), Error);
}

TEST(CosmologyConfig, KeysAndCrossChecks) {
  Schema s;
  add_cosmology_keys(s);
  auto cfg = Config::load_string("[cosmology]\nomega_m = 0.25\nomega_lambda = 0.75\n", "t.toml", s);
  const Parameters p = parameters_from_config(cfg);
  EXPECT_EQ(p.omega_m, 0.25);
  EXPECT_EQ(p.sigma8, 0.9);  // paper default
  auto bad = Config::load_string("[cosmology]\nomega_m = 0.25\n", "t.toml", s);
  try {
    parameters_from_config(bad);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key, "cosmology.omega_lambda");
  }
  EXPECT_THROW(parameters_from_config(Config::load_string("[cosmology]\nomega_b = 0.4\n", "t.toml", s)), ConfigError);
}

TEST(PowerSpectrum, Sigma8RecoveredByIndependentQuadrature) {
  for (Transfer t : {Transfer::EisensteinHu, Transfer::EisensteinHuNoWiggle}) {
    PowerSpectrum ps(Parameters{}, t);
    // Composite Simpson in ln k, 1e-6 < kR < 1e4, 2e5 intervals.
    const double R = 8, lo = std::log(1e-6 / R), hi = std::log(1e4 / R);
    const int n = 200000;
    const double dx = (hi - lo) / n;
    double s = 0;
    for (int i = 0; i <= n; ++i) {
      const double k = std::exp(lo + i * dx), x = k * R;
      const double W = 3 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
      const double f = k * k * k * ps(k) * W * W / (2 * std::numbers::pi * std::numbers::pi);
      s += f * (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2));
    }
    s *= dx / 3;
    EXPECT_NEAR(std::sqrt(s), 0.9, 0.9e-6);
    std::printf("  sigma_8 by Simpson: %.9f (%s)\n", std::sqrt(s), t == Transfer::EisensteinHu ? "BAO" : "no-wiggle");
    EXPECT_NEAR(ps.sigma_R(8.0), 0.9, 1e-9);
  }
}

TEST(PowerSpectrum, TransferLimitsAndWiggles) {
  PowerSpectrum w(Parameters{}, Transfer::EisensteinHu), nw(Parameters{}, Transfer::EisensteinHuNoWiggle);
  EXPECT_NEAR(w.transfer(1e-5), 1.0, 1e-4);
  EXPECT_NEAR(nw.transfer(1e-5), 1.0, 1e-4);
  EXPECT_EQ(w.transfer(0), 1.0);
  // Ratio -> 1 on large and small scales, oscillating around 1 near the BAO scale.
  EXPECT_NEAR(w.transfer(1e-4) / nw.transfer(1e-4), 1.0, 1e-3);
  EXPECT_NEAR(w.transfer(3e-3) / nw.transfer(3e-3), 1.0, 5e-3);
  EXPECT_NEAR(w.transfer(5.0) / nw.transfer(5.0), 1.0, 0.02);
  int sign_changes = 0;
  double maxdev = 0, prev = 0;
  for (double k = 0.03; k <= 0.3; k *= 1.01) {
    const double r = w.transfer(k) / nw.transfer(k) - 1;
    maxdev = std::max(maxdev, std::abs(r));
    if (prev != 0 && r * prev < 0) ++sign_changes;
    prev = r;
  }
  std::printf("  wiggle / no-wiggle: %d sign changes of T/T_nw - 1 in 0.03-0.3 h/Mpc, max |dev| %.4f; "
              "s = %.3f Mpc (eq. 6) vs %.3f Mpc (fit, eq. 26)\n", sign_changes, maxdev, w.sound_horizon(), w.sound_horizon_fit());
  EXPECT_GE(sign_changes, 4);  // at least two full oscillations
  EXPECT_GT(maxdev, 0.01);
  EXPECT_LT(maxdev, 0.15);
  // Sound horizon: eq. 6 vs the fit eq. 26 (EH98 quote ~2%).
  EXPECT_NEAR(w.sound_horizon() / w.sound_horizon_fit(), 1.0, 0.03);
  // P decreasing at large k, P ~ k^n_s T^2.
  EXPECT_NEAR(w(1e-3) / (w.amplitude() * 1e-3 * std::pow(w.transfer(1e-3), 2)), 1.0, 1e-14);
}

TEST(MassFunction, ShethTormenNormalisation) {
  const double I = quad(sheth_tormen_f_nu, 0.0, 50.0);
  EXPECT_NEAR(I, 1.0, 2e-4);  // A = 0.3222 published to 4 digits
  std::printf("  Sheth-Tormen ∫ f(nu) dnu = %.7f\n", I);
  // Exact normalisation constant: A = 1 / (1 + 2^-p Gamma(1/2 - p) / sqrt(pi)).
  const double A = 1 / (1 + std::pow(2.0, -0.3) * std::tgamma(0.2) / std::sqrt(std::numbers::pi));
  EXPECT_NEAR(I * A / 0.3222, 1.0, 1e-9);
}

TEST(MassFunction, DnDlnMIntegralEqualsNuIntegral) {
  PowerSpectrum ps(Parameters{});
  Background bg(Parameters{}, 0.1);
  // Mass fraction in [M1, M2]: ∫ (M / rho_m) dn/dlnM dlnM = ∫_{nu(M1)}^{nu(M2)} f(nu) dnu.
  const double M1 = 1e13, M2 = 1e15, a = 1.0;
  const double lhs = quad([&](double lnM) {
    const double M = std::exp(lnM);
    return M / ps.rho_mean() * dn_dlnM(ps, bg, M, a, MassFunction::ShethTormen);
  }, std::log(M1), std::log(M2));
  const double nu1 = kDeltaC / ps.sigma_M(M1), nu2 = kDeltaC / ps.sigma_M(M2);
  const double rhs = quad(sheth_tormen_f_nu, nu1, nu2);
  EXPECT_NEAR(lhs, rhs, 1e-6 * rhs);
  std::printf("  mass fraction 1e13-1e15 Msun/h: via dn/dlnM %.9f, via f(nu) %.9f\n", lhs, rhs);
  // Redshift: sigma scales with D.
  EXPECT_NEAR(dn_dlnM(ps, bg, 1e14, 0.5, MassFunction::ShethTormen) * 1e14 / ps.rho_mean(),
              sheth_tormen_f_sigma(bg.growth(0.5) * ps.sigma_M(1e14)) * std::abs(ps.dlnsigma_dlnM(1e14)), 1e-12);
  // d ln sigma / d ln M against finite differences.
  const double e = 1e-3;
  const double fd = (std::log(ps.sigma_M(1e14 * (1 + e))) - std::log(ps.sigma_M(1e14 * (1 - e)))) /
                    (std::log(1 + e) - std::log(1 - e));
  EXPECT_NEAR(ps.dlnsigma_dlnM(1e14), fd, 1e-6);
  // rho_crit,0 = 2.775e11 h^2 Msun/Mpc^3.
  EXPECT_NEAR(rho_crit0_msun_mpc(), 2.7754e11, 0.001e11);
}

TEST(MassFunction, TinkerTableAndFit) {
  // Nodes of Table 2 reproduced at z = 0.
  TinkerParams t = tinker_params(200, 0);
  EXPECT_NEAR(t.A, 0.186, 1e-12);
  EXPECT_NEAR(t.a, 1.47, 1e-12);
  EXPECT_NEAR(t.b, 2.57, 1e-12);
  EXPECT_NEAR(t.c, 1.19, 1e-12);
  t = tinker_params(800, 0);
  EXPECT_NEAR(t.b, 1.59, 1e-12);
  // Between nodes: the spline stays within the range spanned by the neighbouring nodes (+-2% of
  // the local spread), and A, c follow Tinker's eqs. B1, B4 fits to the table.
  const double nodes[] = {200, 300, 400, 600, 800, 1200, 1600, 2400, 3200};
  for (int i = 0; i + 1 < 9; ++i) {
    const double D = std::sqrt(nodes[i] * nodes[i + 1]);
    const TinkerParams lo = tinker_params(nodes[i], 0), hi = tinker_params(nodes[i + 1], 0), m = tinker_params(D, 0);
    auto within = [&](double v, double x, double y) {
      const double a = std::min(x, y), b = std::max(x, y), pad = 0.25 * (b - a) + 0.005 * b;
      EXPECT_GE(v, a - pad) << D;
      EXPECT_LE(v, b + pad) << D;
    };
    within(m.A, lo.A, hi.A);
    within(m.a, lo.a, hi.a);
    within(m.b, lo.b, hi.b);
    within(m.c, lo.c, hi.c);
    const double y = std::log10(D);
    EXPECT_NEAR(m.A, D < 1600 ? 0.1 * y - 0.05 : 0.26, 0.02) << D;
    EXPECT_NEAR(m.c, 1.2 + std::pow(y - 2.35, 1.6), 0.06) << D;
  }
  // Known case: Delta = 200, sigma = 1, z = 0: 0.186 (2.57^1.47 + 1) e^-1.19.
  EXPECT_NEAR(tinker_f_sigma(1.0, tinker_params(200, 0)), 0.186 * (std::pow(2.57, 1.47) + 1) * std::exp(-1.19), 1e-12);
  // Redshift scaling (eqs. 5-8) at z = 1, Delta = 200.
  t = tinker_params(200, 1.0);
  const double alpha = std::pow(10.0, -std::pow(0.75 / std::log10(200.0 / 75), 1.2));
  EXPECT_NEAR(t.A, 0.186 * std::pow(2.0, -0.14), 1e-12);
  EXPECT_NEAR(t.b, 2.57 * std::pow(2.0, -alpha), 1e-12);
  // M200 w.r.t. critical at z = 0: Delta_mean = 200 / 0.3.
  Background bg(Parameters{}, 0.1);
  EXPECT_NEAR(delta_mean_from_critical(200, bg, 1.0), 200 / 0.3, 1e-9);
  EXPECT_THROW(tinker_params(100, 0), Error);
  // Tinker vs Sheth-Tormen at 1e14 Msun/h (Delta_mean = 200): within ~30% of each other.
  PowerSpectrum ps(Parameters{});
  const double st = dn_dlnM(ps, bg, 1e14, 1.0, MassFunction::ShethTormen);
  const double tk = dn_dlnM(ps, bg, 1e14, 1.0, MassFunction::Tinker08, 200);
  std::printf("  dn/dlnM(1e14 Msun/h, z = 0): ST %.4e, Tinker(200m) %.4e (h/Mpc)^3\n", st, tk);
  EXPECT_NEAR(tk / st, 1.0, 0.3);
}
