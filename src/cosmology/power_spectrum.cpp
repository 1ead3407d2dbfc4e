// Eisenstein & Hu (1998) transfer function, sigma_8-normalised linear P(k), top-hat sigma(M), and
// the Sheth & Tormen (1999) and Tinker et al. (2008) mass functions (see the header for units).
#include "cosmology/power_spectrum.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_spline.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "core/units.hpp"

namespace isph::cosmology {

namespace {

double integrate_qag(const std::function<double(double)>& f, double lo, double hi, double epsabs) {
  gsl_set_error_handler_off();
  struct Ws {
    gsl_integration_workspace* w = gsl_integration_workspace_alloc(2000);
    ~Ws() { gsl_integration_workspace_free(w); }
  } ws;
  gsl_function F;
  F.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
  F.params = const_cast<std::function<double(double)>*>(&f);
  double r = 0, e = 0;
  const int st = gsl_integration_qag(&F, lo, hi, epsabs, 1e-11, 2000, GSL_INTEG_GAUSS61, ws.w, &r, &e);
  if (st != 0 && std::abs(e) > std::max(1e-8 * std::abs(r), 100 * epsabs))
    throw Error(std::string("power spectrum: GSL integration failed: ") + gsl_strerror(st));
  return r;
}

// Top-hat window W(x) = 3 (sin x - x cos x) / x^3 and dW/dx.
double tophat(double x) {
  if (x < 1e-3) return 1 - x * x / 10;
  return 3 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
}
double tophat_deriv(double x) {
  if (x < 1e-3) return -x / 5;
  return 3 * ((x * x - 3) * std::sin(x) + 3 * x * std::cos(x)) / (x * x * x * x);
}

}  // namespace

double rho_crit0_msun_mpc() {
  const double H0 = 1e7 / cgs::Mpc;  // 100 km/s/Mpc in 1/s
  const double rho = 3 * H0 * H0 / (8 * std::numbers::pi * cgs::G);  // g/cm^3 for h = 1
  return rho * cgs::Mpc * cgs::Mpc * cgs::Mpc / cgs::Msun;
}

PowerSpectrum::PowerSpectrum(const Parameters& p, Transfer kind) : p_(p), kind_(kind) {
  p_.validate();
  if (!(p_.omega_b > 0)) throw Error("power spectrum: the Eisenstein & Hu transfer function needs omega_b > 0");
  const double h = p_.hubble;
  omhh_ = p_.omega_m * h * h;
  obhh_ = p_.omega_b * h * h;
  fb_ = p_.omega_b / p_.omega_m;
  theta_ = p_.t_cmb / 2.7;
  const double t4 = std::pow(theta_, 4);
  z_eq_ = 2.50e4 * omhh_ / t4;                                   // eq. 2 (1 + z_eq)
  k_eq_ = 7.46e-2 * omhh_ / (theta_ * theta_);                   // eq. 3, Mpc^-1
  const double b1 = 0.313 * std::pow(omhh_, -0.419) * (1 + 0.607 * std::pow(omhh_, 0.674));
  const double b2 = 0.238 * std::pow(omhh_, 0.223);
  z_d_ = 1291 * std::pow(omhh_, 0.251) / (1 + 0.659 * std::pow(omhh_, 0.828)) * (1 + b1 * std::pow(obhh_, b2));  // eq. 4
  R_d_ = 31.5 * obhh_ / t4 * (1000 / (1 + z_d_));                // eq. 5
  R_eq_ = 31.5 * obhh_ / t4 * (1000 / z_eq_);
  s_ = 2 / (3 * k_eq_) * std::sqrt(6 / R_eq_) *
       std::log((std::sqrt(1 + R_d_) + std::sqrt(R_d_ + R_eq_)) / (1 + std::sqrt(R_eq_)));  // eq. 6
  k_silk_ = 1.6 * std::pow(obhh_, 0.52) * std::pow(omhh_, 0.73) * (1 + std::pow(10.4 * omhh_, -0.95));  // eq. 7
  const double a1 = std::pow(46.9 * omhh_, 0.670) * (1 + std::pow(32.1 * omhh_, -0.532));
  const double a2 = std::pow(12.0 * omhh_, 0.424) * (1 + std::pow(45.0 * omhh_, -0.582));
  alpha_c_ = std::pow(a1, -fb_) * std::pow(a2, -fb_ * fb_ * fb_);  // eq. 11
  const double bb1 = 0.944 / (1 + std::pow(458 * omhh_, -0.708));
  const double bb2 = std::pow(0.395 * omhh_, -0.0266);
  beta_c_ = 1 / (1 + bb1 * (std::pow(1 - fb_, bb2) - 1));  // eq. 12
  const double y = z_eq_ / (1 + z_d_);
  const double G = y * (-6 * std::sqrt(1 + y) + (2 + 3 * y) * std::log((std::sqrt(1 + y) + 1) / (std::sqrt(1 + y) - 1)));  // eq. 15
  alpha_b_ = 2.07 * k_eq_ * s_ * std::pow(1 + R_d_, -0.75) * G;  // eq. 14
  beta_b_ = 0.5 + fb_ + (3 - 2 * fb_) * std::sqrt(std::pow(17.2 * omhh_, 2) + 1);  // eq. 24
  beta_node_ = 8.41 * std::pow(omhh_, 0.435);  // eq. 23
  s_fit_ = 44.5 * std::log(9.83 / omhh_) / std::sqrt(1 + 10 * std::pow(obhh_, 0.75));  // eq. 26
  alpha_gamma_ = 1 - 0.328 * std::log(431 * omhh_) * fb_ + 0.38 * std::log(22.3 * omhh_) * fb_ * fb_;  // eq. 31
  amp_ = 1;
  amp_ = p_.sigma8 * p_.sigma8 / sigma2_unnormalised(8.0, false);
}

double PowerSpectrum::transfer(double k) const {
  if (!(k >= 0) || !std::isfinite(k)) throw Error("power spectrum: k = " + std::to_string(k) + " must be >= 0");
  if (k == 0) return 1.0;
  const double kk = k * p_.hubble;  // Mpc^-1
  const double e = std::numbers::e;
  if (kind_ == Transfer::EisensteinHuNoWiggle) {
    // eqs. 28-31: Gamma_eff with the sound-horizon suppression, q = k[h/Mpc] Theta^2 / Gamma_eff.
    const double gamma_eff = p_.omega_m * p_.hubble *
                             (alpha_gamma_ + (1 - alpha_gamma_) / (1 + std::pow(0.43 * kk * s_fit_, 4)));
    const double q = k * theta_ * theta_ / gamma_eff;
    const double L0 = std::log(2 * e + 1.8 * q), C0 = 14.2 + 731 / (1 + 62.5 * q);
    return L0 / (L0 + C0 * q * q);
  }
  const double q = kk / (13.41 * k_eq_);  // eq. 10
  const double ks = kk * s_;
  // CDM, eqs. 17-20: T0~(k, alpha_c, beta_c) interpolated by f = 1 / (1 + (ks/5.4)^4).
  auto T0t = [&](double alpha, double beta) {
    const double L = std::log(e + 1.8 * beta * q);
    const double C = 14.2 / alpha + 386 / (1 + 69.9 * std::pow(q, 1.08));
    return L / (L + C * q * q);
  };
  const double f = 1 / (1 + std::pow(ks / 5.4, 4));
  const double Tc = f * T0t(1, beta_c_) + (1 - f) * T0t(alpha_c_, beta_c_);
  // Baryons, eqs. 21-22 with s~ (eq. 22) and the Silk damping.
  const double s_t = s_ / std::cbrt(1 + std::pow(beta_node_ / ks, 3));
  const double x = kk * s_t;
  const double Tb = (T0t(1, 1) / (1 + std::pow(ks / 5.2, 2)) +
                     alpha_b_ / (1 + std::pow(beta_b_ / ks, 3)) * std::exp(-std::pow(kk / k_silk_, 1.4))) *
                    std::sin(x) / x;
  return fb_ * Tb + (1 - fb_) * Tc;  // eq. 16
}

double PowerSpectrum::operator()(double k) const {
  if (k == 0) return 0.0;
  const double t = transfer(k);
  return amp_ * std::pow(k, p_.n_s) * t * t;
}

// sigma^2(R) = 1/(2 pi^2) ∫ k^3 P W^2(kR) dln k, or its derivative d sigma^2 / dln R.
double PowerSpectrum::sigma2_unnormalised(double R, bool derivative) const {
  if (!(R > 0) || !std::isfinite(R)) throw Error("power spectrum: radius R = " + std::to_string(R) + " must be positive");
  auto g = [&](double lnk) {
    const double k = std::exp(lnk), x = k * R, w = tophat(x);
    const double P = (*this)(k);
    return k * k * k * P * (derivative ? 2 * w * tophat_deriv(x) * x : w * w) / (2 * std::numbers::pi * std::numbers::pi);
  };
  // Pieces a decade of kR wide from kR = 1e-6 up to 1e4 (the tail is < 1e-12 of the total).
  // The derivative integrand changes sign: its pieces get an absolute tolerance relative to the
  // (positive) sigma^2.
  const double epsabs = derivative ? 1e-12 * sigma2_unnormalised(R, false) : 0.0;
  double s = 0;
  for (double lo = std::log(1e-6 / R); lo < std::log(1e4 / R) - 1e-9; lo += std::log(10.0))
    s += integrate_qag(g, lo, lo + std::log(10.0), epsabs);
  return s;
}

double PowerSpectrum::sigma_R(double R) const { return std::sqrt(sigma2_unnormalised(R, false)); }

double PowerSpectrum::dlnsigma_dlnM(double M) const {
  const double R = radius_of_mass(M);
  return sigma2_unnormalised(R, true) / (6 * sigma2_unnormalised(R, false));  // (1/3) dln sigma / dln R
}

double PowerSpectrum::rho_mean() const { return p_.omega_m * rho_crit0_msun_mpc(); }

double PowerSpectrum::radius_of_mass(double M) const {
  if (!(M > 0) || !std::isfinite(M)) throw Error("power spectrum: mass M = " + std::to_string(M) + " must be positive");
  return std::cbrt(3 * M / (4 * std::numbers::pi * rho_mean()));
}

// Sheth & Tormen (1999), eq. 6 of Sheth, Mo & Tormen (2001) form.
double sheth_tormen_f_nu(double nu) {
  constexpr double A = 0.3222, a = 0.707, p = 0.3;
  if (!(nu > 0)) return 0.0;
  const double anu2 = a * nu * nu;
  return A * std::sqrt(2 * a / std::numbers::pi) * (1 + std::pow(anu2, -p)) * std::exp(-0.5 * anu2);
}
double sheth_tormen_f_sigma(double sigma) {
  const double nu = kDeltaC / sigma;
  return nu * sheth_tormen_f_nu(nu);
}

// Tinker et al. (2008) Table 2; spline in log10 Delta (their recommendation) and eqs. 5-8.
TinkerParams tinker_params(double delta_mean, double z) {
  static constexpr std::array<double, 9> D{200, 300, 400, 600, 800, 1200, 1600, 2400, 3200};
  static constexpr std::array<double, 9> A{0.186, 0.200, 0.212, 0.218, 0.248, 0.255, 0.260, 0.260, 0.260};
  static constexpr std::array<double, 9> a{1.47, 1.52, 1.56, 1.61, 1.87, 2.13, 2.30, 2.53, 2.66};
  static constexpr std::array<double, 9> b{2.57, 2.25, 2.05, 1.87, 1.59, 1.51, 1.46, 1.44, 1.41};
  static constexpr std::array<double, 9> c{1.19, 1.27, 1.34, 1.45, 1.58, 1.80, 1.97, 2.24, 2.44};
  if (!(delta_mean >= 200 * (1 - 1e-12) && delta_mean <= 3200 * (1 + 1e-12)))
    throw Error("Tinker et al. (2008) mass function: Delta_mean = " + std::to_string(delta_mean) +
                " is outside the calibrated range [200, 3200]");
  if (!(z >= 0)) throw Error("Tinker et al. (2008) mass function: redshift " + std::to_string(z) + " must be >= 0");
  std::array<double, 9> x{};
  for (int i = 0; i < 9; ++i) x[i] = std::log10(D[i]);
  const double lx = std::clamp(std::log10(delta_mean), x.front(), x.back());
  auto interp = [&](const std::array<double, 9>& y) {
    gsl_interp* it = gsl_interp_alloc(gsl_interp_cspline, 9);
    gsl_interp_accel* acc = gsl_interp_accel_alloc();
    gsl_interp_init(it, x.data(), y.data(), 9);
    const double v = gsl_interp_eval(it, x.data(), y.data(), lx, acc);
    gsl_interp_accel_free(acc);
    gsl_interp_free(it);
    return v;
  };
  TinkerParams t{interp(A), interp(a), interp(b), interp(c)};
  const double alpha = std::pow(10.0, -std::pow(0.75 / std::log10(delta_mean / 75), 1.2));  // eq. 8
  t.A *= std::pow(1 + z, -0.14);   // eq. 5
  t.a *= std::pow(1 + z, -0.06);   // eq. 6
  t.b *= std::pow(1 + z, -alpha);  // eq. 7
  return t;
}

double tinker_f_sigma(double sigma, const TinkerParams& t) {
  return t.A * (std::pow(sigma / t.b, -t.a) + 1) * std::exp(-t.c / (sigma * sigma));  // eq. 3
}

double delta_mean_from_critical(double delta_crit, const Background& bg, double a) {
  return delta_crit / bg.omega_m_of(a);
}

double dn_dlnM(const PowerSpectrum& ps, const Background& bg, double M, double a, MassFunction mf,
               double delta_mean) {
  const double sigma = bg.growth(a) * ps.sigma_M(M);
  const double f = mf == MassFunction::ShethTormen ? sheth_tormen_f_sigma(sigma)
                                                   : tinker_f_sigma(sigma, tinker_params(delta_mean, 1 / a - 1));
  return ps.rho_mean() / M * f * std::abs(ps.dlnsigma_dlnM(M));
}

}  // namespace isph::cosmology
