#include "physics/star_formation/star_formation.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "core/error.hpp"
#include "core/units.hpp"
#include "eos/eos.hpp"

namespace isph::physics {

StarFormationParams StarFormationParams::from_config(const Config& cfg) {
  StarFormationParams p;
  p.enabled = cfg.get_bool("star_formation.enabled");
  p.efficiency = cfg.get_float("star_formation.efficiency");
  p.density_threshold = cfg.get_float("star_formation.density_threshold");
  p.overdensity_threshold = cfg.get_float("star_formation.overdensity_threshold");
  p.tcool_criterion = cfg.get_bool("star_formation.tcool_criterion");
  p.temperature_max = cfg.get_float("star_formation.temperature_max");
  p.generations = static_cast<int>(cfg.get_int("star_formation.generations"));
  p.seed = static_cast<uint64_t>(cfg.get_int("star_formation.seed"));
  p.hydrogen_fraction = eos::kHydrogenFraction;
  // The schema checks each range; this is the case a range cannot express.
  if (p.enabled && p.density_threshold <= 0 && !p.tcool_criterion && p.overdensity_threshold <= 0)
    cfg.fail("star_formation.density_threshold",
             "with no density threshold, no overdensity threshold and no thermal criterion every convergent "
             "gas particle would form stars; set at least one");
  return p;
}

double dynamical_time_s(double rho_cgs) {
  if (!(rho_cgs > 0)) throw std::invalid_argument("dynamical_time_s: density must be > 0");
  return 1.0 / std::sqrt(4.0 * std::numbers::pi * cgs::G * rho_cgs);
}

double hydrogen_number_density(double rho_cgs, double X) { return X * rho_cgs / cgs::m_p; }

double mean_baryon_density_cgs(double omega_b, double hubble, double a) {
  const double H0 = 100.0 * hubble * cgs::km_s / cgs::Mpc;  // s^-1
  const double rho_crit0 = 3.0 * H0 * H0 / (8.0 * std::numbers::pi * cgs::G);
  return omega_b * rho_crit0 / (a * a * a);
}

StarFormationCriteria star_formation_criteria(const StarFormationGas& g, const StarFormationParams& p) {
  StarFormationCriteria c;
  if (!(g.density_cgs > 0)) return c;  // no gas, no stars (all false)
  c.t_dyn_s = dynamical_time_s(g.density_cgs);
  c.convergent = g.div_v < 0;
  c.dense = hydrogen_number_density(g.density_cgs, p.hydrogen_fraction) > p.density_threshold;
  if (g.comoving) {
    if (!(g.mean_baryon_density_cgs > 0))
      throw std::invalid_argument("star_formation_criteria: comoving run without a mean baryon density");
    c.overdense = g.density_cgs > p.overdensity_threshold * g.mean_baryon_density_cgs;
  } else {
    c.overdense = true;  // KWH: the overdensity criterion only guards against forming stars in
                         // the dense unvirialised IGM at high redshift
  }
  c.fast_cooling = g.t_cool_s < c.t_dyn_s;
  c.cold = p.temperature_max > 0 && g.temperature_K < p.temperature_max;
  c.cooling = !p.tcool_criterion || c.fast_cooling || c.cold;
  return c;
}

namespace {
// splitmix64 output function (Steele, Lea & Flood 2014): a bijective 64-bit mix with full avalanche.
inline uint64_t splitmix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

double counter_uniform(uint64_t seed, uint64_t particle_id, uint64_t tick, uint64_t stream) {
  // Each word enters through its own mixing round, so that swapping two words changes the result.
  uint64_t h = splitmix64(seed ^ 0x5374617246726d31ULL);
  h = splitmix64(h ^ particle_id);
  h = splitmix64(h ^ tick);
  h = splitmix64(h ^ stream);
  return static_cast<double>(h >> 11) * 0x1.0p-53;  // 53 random bits: [0, 1)
}

SpawnDecision star_formation_decision(double m_gas, double m_gas_initial, double dt, double t_dyn,
                                      const StarFormationParams& p, double u) {
  if (!(m_gas > 0) || !(m_gas_initial > 0) || !(dt >= 0) || !(t_dyn > 0) || !(p.generations >= 1))
    throw std::invalid_argument("star_formation_decision: needs m_gas > 0, m_gas_initial > 0, dt >= 0, t_dyn > 0, N_g >= 1");
  SpawnDecision d;
  const double m_nominal = m_gas_initial / p.generations;
  d.whole_conversion = m_gas < 1.5 * m_nominal;
  d.star_mass = d.whole_conversion ? m_gas : m_nominal;
  // Expected mass of the step: the exact integral of dm_*/dt = -dm_gas/dt = c_* m_gas / t_dyn.
  d.expected_mass = -m_gas * std::expm1(-p.efficiency * dt / t_dyn);
  d.probability = d.expected_mass / d.star_mass;  // SH03 eq. (39)
  d.clipped = d.probability > 1;
  d.spawn = u < d.probability;
  return d;
}

double star_formation_max_dt(double m_gas, double m_gas_initial, double t_dyn, const StarFormationParams& p) {
  if (!(m_gas > 0) || !(m_gas_initial > 0) || !(t_dyn > 0))
    throw std::invalid_argument("star_formation_max_dt: needs m_gas > 0, m_gas_initial > 0, t_dyn > 0");
  const double m_nominal = m_gas_initial / p.generations;
  if (m_gas < 1.5 * m_nominal) return std::numeric_limits<double>::infinity();
  return -(t_dyn / p.efficiency) * std::log1p(-m_nominal / m_gas);
}

}  // namespace isph::physics
