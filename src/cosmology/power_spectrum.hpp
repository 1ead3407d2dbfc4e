#pragma once
// Linear matter power spectrum and halo mass functions (paper Sect. 3: scale-invariant spectrum,
// n_s = 1, normalised to sigma_8 = 0.9; the parent boxes' initial conditions use it).
//
// Units: k in h/Mpc, P(k) in (Mpc/h)^3, R in Mpc/h, M in Msun/h, n in (h/Mpc)^3. Conventions:
// delta(x) = ∫ d^3k/(2 pi)^3 delta_k e^{ikx}, <delta_k delta*_k'> = (2 pi)^3 P(k) delta_D(k - k'),
// sigma^2(R) = 1/(2 pi^2) ∫ k^2 P(k) W^2(kR) dk, W(x) = 3 (sin x - x cos x) / x^3 (top hat).
//
// Transfer function: Eisenstein & Hu (1998, ApJ 496, 605), the full fit with baryon acoustic
// oscillations (their eqs. 2-24; CDM + baryons, density weighted), or their no-wiggle form
// (eqs. 26-31). P(k) = A k^n_s T^2(k), A such that sigma(8 Mpc/h) = sigma_8 at z = 0;
// P(k, a) = D(a)^2 P(k) with D from Background (D(1) = 1).
//
// Mass functions, dn/dlnM = (rho_m / M) f(sigma) |dln sigma / dln M|, sigma = D(a) sigma(M):
//   Sheth & Tormen (1999): f = A sqrt(2a/pi) [1 + (a nu^2)^-p] nu exp(-a nu^2 / 2), nu = delta_c /
//   sigma, A = 0.3222, a = 0.707, p = 0.3, delta_c = 1.686.
//   Tinker et al. (2008, ApJ 688, 709) eq. 3: f = A [(sigma/b)^-a + 1] exp(-c / sigma^2), their
//   Table 2 parameters interpolated (cubic spline in log10 Delta_mean, 200 <= Delta_mean <= 3200)
//   and their redshift scaling, eqs. 5-8. Delta is w.r.t. the MEAN matter density: a mass
//   M_Delta,crit corresponds to Delta_mean = Delta_crit / Omega_m(z) (delta_mean_from_critical).
#include <vector>

#include "cosmology/background.hpp"

namespace isph::cosmology {

enum class Transfer { EisensteinHu, EisensteinHuNoWiggle };

// Critical density today for h = 1, 3 (100 km/s/Mpc)^2 / (8 pi G), in (Msun/h) / (Mpc/h)^3.
double rho_crit0_msun_mpc();

class PowerSpectrum {
 public:
  PowerSpectrum(const Parameters& p, Transfer kind = Transfer::EisensteinHu);

  const Parameters& params() const { return p_; }
  Transfer kind() const { return kind_; }
  double transfer(double k) const;                 // T(k), T -> 1 as k -> 0
  double operator()(double k) const;               // P(k) at z = 0
  double linear(double k, double growth) const { return growth * growth * (*this)(k); }
  double amplitude() const { return amp_; }        // A
  double sigma_R(double R) const;                  // top-hat sigma at z = 0
  double sigma_M(double M) const { return sigma_R(radius_of_mass(M)); }
  double dlnsigma_dlnM(double M) const;            // analytic in the integrand (no differencing)
  double rho_mean() const;                         // comoving Omega_m rho_c0, (Msun/h)/(Mpc/h)^3
  double radius_of_mass(double M) const;           // (3 M / (4 pi rho_m))^(1/3)
  // Sound horizon at the drag epoch in Mpc (no h): EH98 eq. 6 and their fit, eq. 26.
  double sound_horizon() const { return s_; }
  double sound_horizon_fit() const { return s_fit_; }

 private:
  double sigma2_unnormalised(double R, bool derivative) const;
  Parameters p_;
  Transfer kind_;
  double amp_ = 1;
  // EH98 scalars (Mpc units, as in the paper).
  double omhh_, obhh_, fb_, theta_, k_eq_, z_eq_, z_d_, R_d_, R_eq_, s_, s_fit_, k_silk_;
  double alpha_c_, beta_c_, alpha_b_, beta_b_, beta_node_, alpha_gamma_;
};

inline constexpr double kDeltaC = 1.686;  // linear collapse threshold (spherical collapse, EdS)

// Sheth & Tormen (1999): f(nu) per unit nu (∫_0^inf f dnu = 1 with A = 0.3222) and the
// multiplicity f(sigma) = nu f(nu).
double sheth_tormen_f_nu(double nu);
double sheth_tormen_f_sigma(double sigma);

struct TinkerParams {
  double A, a, b, c;
};
// Table 2 interpolated at delta_mean (throws outside [200, 3200]), evolved to redshift z (eqs. 5-8).
TinkerParams tinker_params(double delta_mean, double z);
double tinker_f_sigma(double sigma, const TinkerParams& t);
// Delta with respect to the mean density for Delta_crit w.r.t. the critical density at a.
double delta_mean_from_critical(double delta_crit, const Background& bg, double a);

enum class MassFunction { ShethTormen, Tinker08 };
// dn/dlnM in (h/Mpc)^3 at scale factor a. delta_mean is used by Tinker08 only.
double dn_dlnM(const PowerSpectrum& ps, const Background& bg, double M, double a, MassFunction mf,
               double delta_mean = 200.0);

}  // namespace isph::cosmology
