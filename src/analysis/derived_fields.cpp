#include "analysis/derived_fields.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>

#include "core/error.hpp"
#include "eos/eos.hpp"
#include "hydro/hydro.hpp"
#include "hydro/pass.hpp"
#include "kernels/sph_kernels.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {
namespace {

constexpr double kKeV = 1.602176634e-9;  // erg

void require_physical(const Dataset& d, const std::string& what) {
  if (d.dimensionless)
    throw Error(d.path + ": " + what + " needs physical units, but the dataset is in dimensionless (G = 1) units; "
                                      "it is not meaningful there");
}

void check_finite(const Dataset& d, const std::vector<double>& v, const std::string& field) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw Error(d.path + ": PartType0/" + d.file_name_of(field) + ": gas particle " + std::to_string(i) + " (ID " +
                  std::to_string(d.particles.id[i]) + ") has the non-finite value " + std::to_string(v[i]));
}

void require_u(const Dataset& d, const std::string& purpose) {
  require_physical(d, purpose);
  d.require(!d.internal_energy.empty() || d.n_gas() == 0, "InternalEnergy", purpose);
  check_finite(d, d.internal_energy, "InternalEnergy");
}

void require_rho(const Dataset& d, const std::string& purpose) {
  require_physical(d, purpose);
  d.require(d.has_density, "Density", purpose, "analysis::ensure_density computes it from positions and masses");
  check_finite(d, d.particles.gas.rho, "Density");
}

double rho_to_cgs() { return cgs::Msun / std::pow(cgs::kpc, 3); }

}  // namespace

bool ensure_density(Dataset& d, const hydro::HydroParams& hp) {
  Particles& p = d.particles;
  const std::size_t ng = p.n_gas();
  if (ng == 0 || (d.has_density && d.has_h)) return false;
  if (!d.has_h) std::fill(p.gas.h.begin(), p.gas.h.end(), 0.0);  // guess from the mean density
  check_finite(d, p.gas.h, "SmoothingLength");
  tree::Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), ng, p.box);
  std::vector<uint32_t> all(ng);
  std::iota(all.begin(), all.end(), 0u);
  hydro::HydroStats st;
  p.gas.ensure_density_fields();
  for (std::size_t i = 0; i < ng; ++i)
    if (!(p.gas.entropy_pred[i] > 0)) p.gas.entropy_pred[i] = 1.0;  // only sets P, c (unused here)
  hydro::compute_density(p, t, all, hp, st);
  d.has_density = d.has_h = true;
  if (!d.internal_energy.empty())
    for (std::size_t i = 0; i < ng; ++i) {
      p.gas.entropy[i] = eos::IdealGas{d.gamma}.entropy_from_u(d.internal_energy[i], p.gas.rho[i]);
      p.gas.entropy_pred[i] = p.gas.entropy[i];
    }
  return true;
}

VelocityGradients compute_velocity_gradients(Dataset& d, const hydro::HydroParams& hp_in) {
  Particles& p = d.particles;
  const std::size_t ng = p.n_gas();
  d.require(d.has_h, "SmoothingLength", "velocity gradients", "analysis::ensure_density computes it");
  d.require(d.has_density, "Density", "velocity gradients", "analysis::ensure_density computes it");
  check_finite(d, p.gas.h, "SmoothingLength");
  check_finite(d, p.gas.rho, "Density");
  for (std::size_t i = 0; i < ng; ++i)
    if (!std::isfinite(p.vx[i]) || !std::isfinite(p.vy[i]) || !std::isfinite(p.vz[i]))
      throw Error(d.path + ": PartType0/Velocities: gas particle " + std::to_string(i) + " has a non-finite value");
  hydro::HydroParams hp = hp_in;
  hp.gradients = hydro::GradientScheme::Integral;
  VelocityGradients out;
  if (ng == 0) return out;
  tree::Octree t;
  hydro::HydroStats st;
  hydro::gas_pass_to_gradients(p, t, hp, st, /*density=*/false);
  out.div_v = p.gas.div_v;
  out.curl_x = p.gas.curl_x;
  out.curl_y = p.gas.curl_y;
  out.curl_z = p.gas.curl_z;
  out.isph_fallbacks = st.isph_fallbacks;
  return out;
}

std::vector<double> temperature(const Dataset& d, const GasModel& g) {
  require_u(d, "temperature");
  if (!d.temperature_file.empty()) {
    check_finite(d, d.temperature_file, "Temperature");
    return d.temperature_file;
  }
  std::vector<double> T(d.n_gas());
  const double T_over_mu = eos::IdealGas{d.gamma}.temperature(cgs::km_s * cgs::km_s, 1.0);  // per unit u, mu = 1
  if (!d.electron_abundance.empty()) {
    check_finite(d, d.electron_abundance, "ElectronAbundance");
    for (std::size_t i = 0; i < T.size(); ++i)
      T[i] = T_over_mu * 4.0 / (1.0 + 3.0 * g.X + 4.0 * g.X * d.electron_abundance[i]) * d.internal_energy[i];
    return T;
  }
  // SWIFT's cooling-free temperature (cooling/none/cooling.h): ionised above T_ion, neutral below,
  // T_ion in the transition.
  const double mu_i = g.mu_ionised(), mu_n = g.mu_neutral(), Tt = g.T_ionisation;
  for (std::size_t i = 0; i < T.size(); ++i) {
    const double tm = T_over_mu * d.internal_energy[i];
    T[i] = tm > (Tt + 1) / mu_i ? tm * mu_i : tm < (Tt - 1) / mu_n ? tm * mu_n : Tt;
  }
  return T;
}
std::vector<double> temperature(const Dataset& d) { return temperature(d, d.gas); }

std::vector<double> electron_density(const Dataset& d, const GasModel& g) {
  require_rho(d, "electron density");
  std::vector<double> n(d.n_gas());
  const double f = rho_to_cgs() / cgs::m_p * (g.X + (1 - g.X) / 2);
  for (std::size_t i = 0; i < n.size(); ++i) n[i] = f * d.particles.gas.rho[i];
  return n;
}
std::vector<double> electron_density(const Dataset& d) { return electron_density(d, d.gas); }

double entropy_keV_cm2(double T, double n_e) { return cgs::k_B * T / kKeV / std::pow(n_e, 2.0 / 3.0); }

std::vector<double> entropy_keV_cm2(const Dataset& d, const GasModel& g) {
  const auto T = temperature(d, g);
  const auto ne = electron_density(d, g);
  std::vector<double> s(T.size());
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = entropy_keV_cm2(T[i], ne[i]);
  return s;
}
std::vector<double> entropy_keV_cm2(const Dataset& d) { return entropy_keV_cm2(d, d.gas); }

double s_delta_keV_cm2(double m, double delta, double h, double f_b, double e_z) {
  return 3070.0 * std::pow(m * h / 1e15, 2.0 / 3.0) * std::pow(delta * f_b * f_b, -1.0 / 3.0) *
         std::pow(e_z, -2.0 / 3.0) * std::pow(h, -4.0 / 3.0);
}

double s_delta_first_principles(double m, double delta, double h, double f_b, double e_z, double mu, double mu_e) {
  const double H = 100 * h * e_z * cgs::km_s / cgs::Mpc;  // s^-1
  const double rhoc = 3 * H * H / (8 * std::numbers::pi * cgs::G);
  const double M = m * cgs::Msun;
  const double R = std::cbrt(3 * M / (4 * std::numbers::pi * delta * rhoc));
  const double kT = mu * cgs::m_p * cgs::G * M / (2 * R);
  const double ne = delta * f_b * rhoc / (mu_e * cgs::m_p);
  return kT / kKeV / std::pow(ne, 2.0 / 3.0);
}

double s500_keV_cm2(const Dataset& d, double m500, double f_b) {
  require_physical(d, "S500");
  if (!(f_b > 0)) {
    if (!(d.omega_b > 0 && d.omega_m > 0))
      throw Error(d.path + ": S500 (eq. 39) needs f_b = Omega_b / Omega_m, and the snapshot gives Omega_b = " +
                  std::to_string(d.omega_b) + ", Omega_m = " + std::to_string(d.omega_m) + "; pass f_b explicitly");
    f_b = d.omega_b / d.omega_m;
  }
  if (!d.has_hubble) throw Error(d.path + ": S500 (eq. 39) needs h, which the snapshot does not give");
  return s_delta_keV_cm2(m500, 500, d.hubble, f_b, hubble_e(d));
}

std::vector<double> cooling_rate(const Dataset& d, const physics::CoolingFunction& c, const GasModel& g) {
  const auto T = temperature(d, g);
  require_rho(d, "the cooling rate");
  const bool metals = !d.metallicity.empty();
  if (metals) check_finite(d, d.metallicity, "Metallicity");
  const double rc = rho_to_cgs() / cgs::m_p;
  std::vector<double> G(T.size());
  for (std::size_t i = 0; i < G.size(); ++i) {
    const double rho = d.particles.gas.rho[i] * rc;
    const double ne = rho * (g.X + (1 - g.X) / 2) * c.electron_fraction(T[i]);
    const double nt = rho * (g.X + (1 - g.X) / 4);
    G[i] = ne * nt * c.lambda_norm(T[i], metals ? d.metallicity[i] : g.default_metallicity);
  }
  return G;
}
std::vector<double> cooling_rate(const Dataset& d, const physics::CoolingFunction& c) { return cooling_rate(d, c, d.gas); }

std::vector<double> cooling_time(const Dataset& d, const physics::CoolingFunction& c, const GasModel& g) {
  const auto G = cooling_rate(d, c, g);
  const auto T = temperature(d, g);
  const double rc = rho_to_cgs() / cgs::m_p;
  std::vector<double> t(G.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double rho = d.particles.gas.rho[i] * rc;
    const double n = rho * (g.X + (1 - g.X) / 2) * c.electron_fraction(T[i]) + rho * (g.X + (1 - g.X) / 4);
    t[i] = G[i] > 0 ? 1.5 * n * cgs::k_B * T[i] / G[i] : std::numeric_limits<double>::infinity();
  }
  return t;
}
std::vector<double> cooling_time(const Dataset& d, const physics::CoolingFunction& c) { return cooling_time(d, c, d.gas); }

}  // namespace isph::analysis
