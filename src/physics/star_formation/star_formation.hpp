#pragma once
// Star formation recipe of one gas particle (paper Sect. 2.4, which defers to Valdarnini 2006 and
// Piffaretti & Valdarnini 2008; those follow Katz, Weinberg & Hernquist 1996, "KWH"):
//   - eligibility (KWH Sect. 2.4): convergent flow (div v < 0, physical), physical hydrogen
//     density above n_H,th, overdensity rho / rho_b,mean above a threshold in comoving runs, and
//     cooling gas: t_cool < t_dyn, or colder than T_max = 3e4 K (KWH, as in TREESPH's descendant
//     Gasoline: gas near the 1e4 K floor has t_cool -> infinity but is the gas that forms stars);
//   - rate: dm_*/dt = c_* m_gas / t_dyn, t_dyn = 1 / sqrt(4 pi G rho) (KWH eq. 3 with t_g = t_dyn,
//     since t_cool < t_dyn on eligible gas);
//   - stochastic realisation (Springel & Hernquist 2003, eq. 39): in a step dt a particle spawns a
//     star of mass m_* with probability p = (m_gas / m_*) [1 - exp(-c_* dt / t_dyn)], so that the
//     EXPECTED mass formed in the step is m_gas [1 - exp(-c_* dt / t_dyn)], the exact integral of
//     the rate over the step; N_g generations of m_gas,initial / N_g each, the last one converting
//     the rest of the particle.
//   - random numbers: a counter-based hash of (seed, particle id, integer time tick, stream), the
//     same for any thread count, storage order and after a restart.
// Pure functions of one particle; the integrator owns the particles and the spawning.
#include <cstdint>
#include <string>

#include "core/config.hpp"

namespace isph::physics {

// The [star_formation] keys of the run schema (inline, so that core/parameters.cpp adds them
// without linking this module).
inline void add_star_formation_keys(Schema& s) {
  auto add = [&](std::string key, ParamType t, ParamValue v, std::string help, std::optional<double> lo = {},
                 std::optional<double> hi = {}, bool lo_excl = false) {
    s.add(param_spec("star_formation." + key, t, std::move(v), std::move(help), lo, hi, lo_excl));
  };
  using T = ParamType;
  add("enabled", T::Bool, false, "spawn star particles (PartType4) from cold dense convergent gas (KWH 1996)");
  add("efficiency", T::Float, 0.1, "c_* of dm_*/dt = c_* m_gas / t_dyn (KWH 1996)", 0.0, 1.0, true);
  add("density_threshold", T::Float, 0.1, "physical hydrogen number density n_H above which gas may form stars [cm^-3] (KWH 1996)",
      0.0, {}, false);
  add("overdensity_threshold", T::Float, 55.7,
      "comoving runs only: rho_gas / (mean baryon density) above which gas may form stars (KWH 1996: 55.7)", 0.0, {}, false);
  add("tcool_criterion", T::Bool, true,
      "require cooling gas: t_cool < t_dyn, or T below temperature_max (KWH 1996); false: no thermal criterion");
  add("temperature_max", T::Float, 3e4,
      "gas colder than this [K] counts as cooling even where t_cool >= t_dyn (KWH / TREESPH: 3e4 K; gas at the "
      "1e4 K floor of CIE tables barely cools); 0: only t_cool < t_dyn", 0.0, {}, false);
  add("generations", T::Int, int64_t{2},
      "N_g: a gas particle spawns stars of m_gas,initial / N_g; the last one converts the rest", 1.0, 64.0);
  add("seed", T::Int, int64_t{20061}, "seed of the star formation random numbers", 0.0, {}, false);
}

struct StarFormationParams {
  bool enabled = false;
  double efficiency = 0.1;               // c_*
  double density_threshold = 0.1;        // n_H [cm^-3], physical
  double overdensity_threshold = 55.7;   // rho / rho_b,mean (comoving runs)
  bool tcool_criterion = true;           // t_cool < t_dyn or T < temperature_max
  double temperature_max = 3e4;          // K, 0: t_cool < t_dyn only
  int generations = 2;                   // N_g
  uint64_t seed = 20061;
  double hydrogen_fraction = 0.76;       // X of n_H = X rho / m_p (eos::kHydrogenFraction)

  // Reads [star_formation]; throws ConfigError naming the key.
  static StarFormationParams from_config(const Config& cfg);
};

// t_dyn = 1 / sqrt(4 pi G rho) (KWH 1996 Sect. 2.4), rho in g cm^-3, result in s.
double dynamical_time_s(double rho_cgs);
// Physical hydrogen number density n_H = X rho / m_p [cm^-3] of a density in g cm^-3.
double hydrogen_number_density(double rho_cgs, double X);
// Mean physical baryon density Omega_b rho_crit,0 / a^3 [g cm^-3], rho_crit,0 = 3 H0^2 / (8 pi G),
// H0 = 100 h km/s/Mpc.
double mean_baryon_density_cgs(double omega_b, double hubble, double a);

// The state of one gas particle that the criteria need, in physical cgs.
struct StarFormationGas {
  double density_cgs = 0;             // physical rho [g cm^-3]
  double div_v = 0;                   // physical div v (any unit: only its sign is used)
  double temperature_K = 0;           // for the "cold" alternative to fast cooling
  double t_cool_s = 0;                // cooling time from the cooling module (+inf: not cooling)
  bool comoving = false;              // apply the overdensity criterion
  double mean_baryon_density_cgs = 0; // rho_b,mean at the particle's time (comoving runs)
};

// Each criterion separately (for diagnostics and tests) and their conjunction. `cooling` is the
// thermal criterion: fast_cooling (t_cool < t_dyn) or cold (T < T_max), or true when
// tcool_criterion is off.
struct StarFormationCriteria {
  bool convergent = false, dense = false, overdense = false, fast_cooling = false, cold = false, cooling = false;
  double t_dyn_s = 0;
  bool eligible() const { return convergent && dense && overdense && cooling; }
};
StarFormationCriteria star_formation_criteria(const StarFormationGas& g, const StarFormationParams& p);

// Counter-based uniform random number in [0, 1) of (seed, particle id, time tick, stream):
// splitmix64 finalisers (Steele, Lea & Flood 2014) chained over the four words. No state: the
// same inputs give the same number in any order, thread or run.
double counter_uniform(uint64_t seed, uint64_t particle_id, uint64_t tick, uint64_t stream);

struct SpawnDecision {
  bool spawn = false;            // a star forms this step
  double star_mass = 0;          // its mass (code units of the masses given)
  bool whole_conversion = false; // the gas particle becomes the star (the last generation)
  double probability = 0;        // p of SH03 eq. (39), before clipping to 1
  bool clipped = false;          // p > 1: the step formed less than the integrated law (dt too long,
                                 // see star_formation_max_dt)
  double expected_mass = 0;      // m_gas [1 - exp(-c_* dt / t_dyn)]: the integrated law over the step
};

// Stochastic star formation over one step of an ELIGIBLE particle (SH03 eq. 39). dt and t_dyn in
// the same unit, masses in one unit. The star mass is m_gas,initial / N_g, or the whole particle
// when m_gas < 1.5 m_gas,initial / N_g (one more nominal star would leave less than half a star:
// the last generation converts the rest). `u` is the particle's counter_uniform draw (stream 0
// for this decision; other streams are free for other random choices of the same particle).
SpawnDecision star_formation_decision(double m_gas, double m_gas_initial, double dt, double t_dyn,
                                      const StarFormationParams& p, double u);

// The longest step for which p <= 1, i.e. the expected mass formed is the integrated law exactly:
// dt_max = -(t_dyn / c_*) ln(1 - m_* / m_gas) (infinite for a whole conversion). With N_g = 2 it
// is 6.9 t_dyn for c_* = 0.1; with many generations it is short (N_g = 64: 0.16 t_dyn), and the
// integrator should bound the step of star-forming gas by it.
double star_formation_max_dt(double m_gas, double m_gas_initial, double t_dyn, const StarFormationParams& p);

}  // namespace isph::physics
