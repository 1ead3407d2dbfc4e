#pragma once
// Per-gas-particle fields derived from snapshot data alone (physical-unit Datasets for the
// thermodynamic ones). Conventions:
//   T   the file's gas temperature where it has one (SWIFT Temperatures, GADGET Temperature);
//         else T = (gamma - 1) mu m_p u / k_B (u in (km/s)^2) with mu from the ionisation state:
//         the file's ElectronAbundance x_e = n_e / n_H where present, mu = 4 / (1 + 3 X + 4 X x_e)
//         (GADGET's convention); otherwise as SWIFT's cooling-free temperature: fully ionised
//         mu = 4 / (3 + 5 X) = 0.588 above the ionisation temperature T_ion (1e4 K), neutral
//         mu = 4 / (1 + 3 X) = 1.2195 below, and T = T_ion for the u in between (GasModel of the
//         Dataset: X and T_ion from the file, dataset.hpp).
//   n_e = rho / m_p (X + (1 - X) / 2) (fully ionised H + He; 0.88 rho / m_p for X = 0.76),
//   n_t = rho / m_p (X + (1 - X) / 4) (ion density), in cm^-3.
//   S   = k_B T / n_e^(2/3) in keV cm^2 (the paper's entropy, Sect. 4.1 before eq. 39).
//   Gamma_c = n_e n_t Lambda_norm(T, Z), n_e scaled by the table's ionisation fraction at T
//         (physics/cooling/cooling_function.hpp), erg cm^-3 s^-1; t_cool = (3/2) (n_e + n_t) k_B T / Gamma_c in s (+inf
//         where Gamma_c = 0). Z_i = the Dataset's per-particle metallicity where the file has one, else
//         GasModel::default_metallicity (0, primordial, unless --metallicity).
//   div v, curl v: hydro::compute_gradients (GradientScheme::Integral, the simulation's ISPH
//         estimator) on symmetric lists within zeta h; gradients of the PECULIAR velocity (the
//         Hubble flow 3 H(z) is not added), in km/s/kpc.
// A missing field gives isph::Error naming the field and what would supply it; NaN/inf inputs
// give isph::Error naming the field and the particle.
#include <vector>

#include "physics/cooling/cooling_function.hpp"
#include "analysis/dataset.hpp"
#include "hydro/params.hpp"

namespace isph::analysis {

// Density (and h) where absent: hydro::compute_density on the gas (octree over the gas,
// HydroParams hp: kernel, N_nn). Runs when !has_density or !has_h (then both are replaced by the
// SPH solution). Returns true if it computed anything.
bool ensure_density(Dataset& d, const hydro::HydroParams& hp = {});

struct VelocityGradients {
  std::vector<double> div_v, curl_x, curl_y, curl_z;
  std::size_t isph_fallbacks = 0;
};
// Needs gas.h and gas.rho (ensure_density supplies them). Also fills particles.gas.div_v/curl_*.
VelocityGradients compute_velocity_gradients(Dataset& d, const hydro::HydroParams& hp = {});

std::vector<double> temperature(const Dataset& d, const GasModel& g);
std::vector<double> temperature(const Dataset& d);  // with d.gas        // K
std::vector<double> electron_density(const Dataset& d, const GasModel& g);
std::vector<double> electron_density(const Dataset& d);  // with d.gas   // cm^-3
std::vector<double> entropy_keV_cm2(const Dataset& d, const GasModel& g);
std::vector<double> entropy_keV_cm2(const Dataset& d);  // with d.gas    // keV cm^2
// k_B T / n_e^(2/3) in keV cm^2 for T in K and n_e in cm^-3.
double entropy_keV_cm2(double T, double n_e);

// Eq. (39): S_Delta = 3070 keV cm^2 (M_Delta / 10^15 h^-1 Msun)^(2/3) (Delta f_b^2)^(-1/3)
// E(z)^(-2/3) h^(-4/3), f_b = Omega_b / Omega_m (mu = 0.59, mu_e = 1.14). m_delta in Msun (no h).
double s_delta_keV_cm2(double m_delta_msun, double delta, double h, double f_b, double e_z);
// The same self-similar entropy from first principles: k T_Delta / n_e,Delta^(2/3) with
// k T_Delta = mu m_p G M / (2 R_Delta), n_e,Delta = Delta f_b rho_c(z) / (mu_e m_p).
double s_delta_first_principles(double m_delta_msun, double delta, double h, double f_b, double e_z,
                                double mu = 0.59, double mu_e = 1.14);
// Eq. (39) for a Dataset (its h, E(z), f_b = Omega_b / Omega_m; f_b override when > 0).
double s500_keV_cm2(const Dataset& d, double m500_msun, double f_b = 0);

std::vector<double> cooling_rate(const Dataset& d, const physics::CoolingFunction& c, const GasModel& g);
std::vector<double> cooling_rate(const Dataset& d, const physics::CoolingFunction& c);  // with d.gas  // erg cm^-3 s^-1
std::vector<double> cooling_time(const Dataset& d, const physics::CoolingFunction& c, const GasModel& g);
std::vector<double> cooling_time(const Dataset& d, const physics::CoolingFunction& c);  // with d.gas  // s

}  // namespace isph::analysis
