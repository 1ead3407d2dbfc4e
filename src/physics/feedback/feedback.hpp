#pragma once
// Supernova feedback recipes of one star particle (paper Sect. 2.4 -> Valdarnini 2006, Piffaretti
// & Valdarnini 2008; where those are silent, Springel & Hernquist 2003 "SH03" and the GADGET-2/3
// cluster codes, docs/DESIGN.md "src/physics: star formation and feedback"):
//   - IMF: a power law phi(m) = A m^-s (Salpeter 1955: s = 2.35) on [m_lo, m_hi] (0.1-100 Msun),
//     normalised to one solar mass formed, int m phi dm = 1; every moment in closed form.
//   - SNII: every star above 8 Msun explodes at once when its star particle forms (instantaneous
//     recycling, SH03 Sect. 2), with 1e51 erg each; mass return fraction R = 0.1 and metal yield
//     y = 0.02 (SH03 Sect. 2 and 5: the massive-star mass fraction beta = 0.1 of a Salpeter IMF and
//     y = 0.02): a star particle of mass M_* and metallicity Z returns R M_* of gas carrying
//     Z R M_* + y (1 - R) M_* of metals.
//   - SNIa: delay-time distribution Psi(t) = A_Ia / t for t >= t_min = 40 Myr, normalised to
//     N_Ia / M_* = 1.3e-3 per Msun formed over [t_min, t_H = 13.7 Gyr] (Maoz & Mannucci 2012);
//     1e51 erg and 1.37 Msun of ejecta, all metals, per SNIa (Iwamoto et al. 1999, W7).
//   - distribution to the gas neighbours: kernel weights w_j = m_j W(r_j, h) / sum_k m_k W(r_k, h)
//     with the run's SPH kernel (nearest neighbour when every W is 0).
#include <cstdint>
#include <span>
#include <string>

#include "core/config.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::physics {

// The [feedback] keys of the run schema (inline: core/parameters.cpp adds them without linking
// this module).
inline void add_feedback_keys(Schema& s) {
  auto add = [&](std::string key, ParamType t, ParamValue v, std::string help, std::optional<double> lo = {},
                 std::optional<double> hi = {}, bool lo_excl = false) {
    s.add(param_spec("feedback." + key, t, std::move(v), std::move(help), lo, hi, lo_excl));
  };
  using T = ParamType;
  add("enabled", T::Bool, false, "supernova energy, mass and metal return of star particles");
  add("snii_energy_erg", T::Float, 1e51, "energy of one type II supernova [erg]", 0.0, {}, true);
  add("snii_efficiency", T::Float, 1.0, "fraction of the SNII energy given to the gas as thermal energy", 0.0, 1.0);
  add("imf_slope", T::Float, 2.35, "s of the IMF dN/dm ~ m^-s (Salpeter 1955: 2.35)", 0.5, 4.0);
  add("imf_mass_min", T::Float, 0.1, "lower mass bound of the IMF [Msun]", 0.0, {}, true);
  add("imf_mass_max", T::Float, 100.0, "upper mass bound of the IMF [Msun]", 0.0, {}, true);
  add("snii_mass_min", T::Float, 8.0, "least initial mass of a star ending as a type II supernova [Msun]", 0.0, {}, true);
  add("snii_return_fraction", T::Float, 0.1,
      "R: mass fraction of a star particle returned to the gas at once by SNII (SH03 beta = 0.1)", 0.0, 1.0);
  add("snii_metal_yield", T::Float, 0.02, "y: metal mass made per unit mass locked in long-lived stars (SH03: 0.02)", 0.0, 1.0);
  add("snia", T::Bool, true, "type Ia supernovae from the t^-1 delay-time distribution");
  add("snia_number_per_msun", T::Float, 1.3e-3,
      "N_Ia / M_*: SNIa per Msun formed over [snia_delay_min_gyr, snia_hubble_time_gyr] (Maoz & Mannucci 2012)", 0.0, 1.0);
  add("snia_delay_min_gyr", T::Float, 0.04, "least SNIa delay t_min [Gyr]", 0.0, {}, true);
  add("snia_hubble_time_gyr", T::Float, 13.7, "upper end of the interval that normalises the DTD [Gyr]", 0.0, {}, true);
  add("snia_energy_erg", T::Float, 1e51, "energy of one type Ia supernova [erg]", 0.0, {});
  add("snia_ejecta_msun", T::Float, 1.37, "ejecta of one SNIa, all metals [Msun] (W7, Iwamoto et al. 1999)", 0.0, {});
}

struct FeedbackParams {
  bool enabled = false;
  double snii_energy_erg = 1e51;
  double snii_efficiency = 1.0;
  double imf_slope = 2.35;
  double imf_mass_min = 0.1, imf_mass_max = 100.0;  // Msun
  double snii_mass_min = 8.0;                        // Msun
  double snii_return_fraction = 0.1;                 // R
  double snii_metal_yield = 0.02;                    // y
  bool snia = true;
  double snia_number_per_msun = 1.3e-3;
  double snia_delay_min_gyr = 0.04;
  double snia_hubble_time_gyr = 13.7;
  double snia_energy_erg = 1e51;
  double snia_ejecta_msun = 1.37;

  // Reads [feedback]; throws ConfigError naming the key (also for inconsistent IMF bounds and a
  // return fraction above the IMF's massive-star mass fraction).
  static FeedbackParams from_config(const Config& cfg);
  // The same cross-key checks for parameters set in code; throws std::invalid_argument.
  void validate() const;
};

// IMF moments per solar mass formed: number of stars and their mass fraction with m1 <= m <= m2
// (clipped to the IMF bounds), closed form.
double imf_number_per_msun(const FeedbackParams& p, double m1, double m2);
double imf_mass_fraction(const FeedbackParams& p, double m1, double m2);
// Type II supernovae per solar mass formed: imf_number_per_msun(snii_mass_min, imf_mass_max)
// (Salpeter 0.1-100 Msun: 7.42e-3).
double snii_number_per_msun(const FeedbackParams& p);

// What a star particle gives back to the gas in one event.
struct SupernovaRelease {
  double number = 0;           // supernovae (expected number; not an integer)
  double energy_erg = 0;       // thermal energy given to the gas
  double mass_msun = 0;        // mass moved from the star to the gas
  double metal_mass_msun = 0;  // metal part of that mass
};

// SNII of a star particle of initial mass M_* [Msun] and metallicity Z, all at its formation
// (instantaneous recycling).
SupernovaRelease snii_release(const FeedbackParams& p, double star_mass_msun, double metallicity);

// Expected number of SNIa of a stellar population of initial mass M [Msun] between the ages
// age0 <= age1 [Gyr]: M A_Ia ln(max(age1, t_min) / max(age0, t_min)), A_Ia = N_Ia/M_* / ln(t_H / t_min),
// the exact integral of the DTD (it goes on as 1/t past t_H).
double snia_number(const FeedbackParams& p, double initial_mass_msun, double age0_gyr, double age1_gyr);
SupernovaRelease snia_release(const FeedbackParams& p, double initial_mass_msun, double age0_gyr, double age1_gyr);

// Kernel weights of the gas neighbours j of a star: w_j = m_j W(r_j, h) / sum_k m_k W(r_k, h) with
// the SPH kernel `kind` (so sum_j w_j = 1 and energy, mass and metals are conserved to rounding).
// When every m_k W(r_k, h) is 0 (no neighbour inside the support) the nearest one (the first of
// equal distances) gets everything. masses, r and w have one entry per neighbour; an empty set
// or a mismatch of sizes throws std::invalid_argument.
void feedback_weights(kernels::KernelKind kind, std::span<const double> masses, std::span<const double> r,
                      double h, std::span<double> w);

}  // namespace isph::physics
