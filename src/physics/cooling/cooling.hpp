#pragma once
// Radiative cooling of one gas particle: the source term Q_R = -Gamma_c(rho, T, Z) / rho of the
// entropy / energy equation (eq. 21, paper Sect. 2.4), from the Sutherland & Dopita (1993) CIE
// tables (cooling_function.hpp). No UV background: none is shipped, so there is no photo-heating
// and no photo-ionisation (the ionisation is collisional, the tables' own).
//
// Conventions (the same as the analysis' cooling rate, analysis/derived_fields.hpp):
//   n_H = X rho / m_p,  n_e = x_e(T) n_H,  n_t = y_t n_H (ions + neutral atoms),
//   x_e = (1 + (1 - X) / (2 X)) f_e(T)  (f_e: the primordial table's n_e / n_e(fully ionised)),
//   y_t = 1 + (1 - X) / (4 X),
//   Gamma_c = n_e n_t Lambda_norm(T, Z)  [erg cm^-3 s^-1],  du/dt = -Gamma_c / rho,
//   mu(T) = 4 / (1 + 3 X + 4 X x_e(T))   (GADGET's mu from the electron abundance; metals are not
//           counted as particles), T = (gamma - 1) mu(T) m_p u / k_B solved self-consistently
//           (mu_neutral = 4 / (1 + 3 X) at 10^4 K and below, mu_ionised = 4 / (3 + 5 X) above
//           10^5.2 K where the table is fully ionised).
// Everything in code units (UnitSystem): rho the PHYSICAL density, u the physical specific energy,
// rates per unit physical time (comoving runs pass a^-3 rho_c and convert their time variable).
// The temperature floor: no radiative cooling at or below T_floor (default 10^4 K, the tables'
// lower end). Radiative cooling therefore never takes u below u_floor(); the external rate du_ext
// (hydro work, adiabatic expansion) is applied as given and may, if negative, take u below it;
// the module never adds energy to lift a particle to the floor (so `radiated` is >= 0 always).
#include <string>

#include <vector>

#include "core/config.hpp"
#include "core/units.hpp"
#include "physics/cooling/cooling_function.hpp"

namespace isph::physics {

struct CoolingParams {  // [cooling] section
  bool enabled = false;
  std::string tables;               // "" -> $ISPH_COOLING_DIR (cooling_tables_dir)
  double temperature_floor = 1e4;   // K
  double hydrogen_fraction = 0.76;  // X
  double solar_metallicity = 0.02;  // Z_sun of [Fe/H] = log10(Z / Z_sun)
  double metallicity = 0;           // initial gas Z where the ICs have no Metallicity dataset
  // Step control of Cooling::integrate: largest relative change of u per sub-step.
  double max_relative_change = 0.05;
  // The same for steps longer than 10 cooling times of the initial state: the gas then ends on
  // the slow stretch just above the floor, whose u hardly depends on when it got there.
  double long_step_relative_change = 0.25;
  // Cooling gas whose whole path to the floor takes at most half the step goes there directly
  // (Cooling::integrate); false: every step is sub-cycled (the reference the tests compare with).
  bool floor_shortcut = true;
  static CoolingParams from_config(const Config& cfg);
};

class Cooling {
 public:
  // Reads the tables (cooling_tables_dir(par.tables)); throws isph::Error / InputError naming the
  // directory or file. gamma: the adiabatic index of the gas.
  Cooling(const CoolingParams& par, const UnitSystem& units, double gamma);

  // T in K of code u (self-consistent mu(T), see above). u <= 0 gives 0.
  double temperature(double u) const;
  // n_e / n_H at the temperature of code u.
  double electron_abundance(double u) const;
  // Mean molecular weight at code u.
  double mean_molecular_weight(double u) const;
  // Code u of temperature T (K): the inverse of temperature().
  double u_from_temperature(double T) const;
  // Code u at the floor temperature.
  double u_floor() const { return u_floor_; }
  // du/dt = -Gamma_c / rho in code units (rho physical, code units); 0 at or below the floor.
  // Throws isph::Error for Z < 0 or NaN.
  double du_dt(double rho, double u, double Z) const;
  // u / |du_dt| in code time; +infinity at or below the floor.
  double cooling_time(double rho, double u, double Z) const;
  // temperature, electron_abundance and cooling_time of one state (equal to the separate calls).
  struct State {
    double T, x_e, t_cool;
  };
  State state(double rho, double u, double Z) const;

  struct Step {
    double u;         // after dt
    double radiated;  // energy per unit mass radiated over dt (code units), u0 + du_ext dt - u, >= 0
    int substeps;
  };
  // u after dt at fixed rho and Z with a constant external (hydro) rate du_ext: the solution of
  // du/dt = du_ext - Gamma_c / rho. Stable and accurate for dt from << t_cool to >> t_cool
  // (cooling.cpp: sub-cycled trapezoidal rule, backward Euler where it would overshoot); monotone,
  // never below the floor by cooling, never past an equilibrium of heating and cooling.
  // Throws isph::Error on rho <= 0, non-finite u, dt < 0 or bad Z.
  Step integrate(double rho, double u, double Z, double du_ext, double dt) const;

  const CoolingFunction& function() const { return table_; }
  const CoolingParams& params() const { return par_; }
  // The code-unit factor K of du/dt = -K rho x_e(T) Lambda_norm(T, Z) (Lambda_norm in cgs).
  double rate_factor() const { return rate_factor_; }

 private:
  // -du/dt (code units) at code u; 0 at or below the floor.
  double cooling_rate(double rho, double u, const MetalWeights& mw) const;
  // Time (code units) to cool from u0 to the floor with du/dt = du_ext - C(u), C > du_ext all the
  // way (trapezoidal rule in u on nodes spaced by 10% of u); +infinity if an equilibrium lies on
  // the path or once the sum exceeds limit.
  double time_to_floor(double rho, double u0, const MetalWeights& mw, double du_ext, double limit) const;
  double x_e(double T) const;  // n_e / n_H
  // log10 T(u) and, with want_T (else T may be 0), T(u) of one solve (temperature()'s); u > 0.
  struct TLog {
    double T, lt;
  };
  TLog solve_temperature(double u, bool want_T) const;

  CoolingParams par_;
  CoolingFunction table_;
  double gamma_;
  double u_to_theta_;     // code u -> (gamma - 1) m_p u / k_B (K), so that T / mu(T) = theta
  double rate_factor_;    // see rate_factor()
  double xe_full_, yt_;   // 1 + (1 - X) / (2 X), 1 + (1 - X) / (4 X)
  double mu_ionised_;
  double t_full_;         // lowest table T from which f_e = 1 (fully ionised)
  double u_floor_;
  std::vector<double> theta_knot_;  // T / mu(T) at the primordial table's knots (ascending)
  std::vector<double> log_theta_knot_;  // their log10
};

}  // namespace isph::physics
