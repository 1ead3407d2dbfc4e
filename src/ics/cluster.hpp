#pragma once
// Idealised galaxy cluster: gas in hydrostatic equilibrium in a static NFW potential (the
// potential of `potential.type = "nfw"`, external/potentials.hpp), with an optional laminar
// solid-body rotation and a stirring velocity field supplied by the caller (isph ics cluster uses
// a Gaussian random field of known spectrum, analysis/random_fields.hpp).
//
// Model (code units; G, H0 and rho_crit in those units):
//   r200 = (3 M200 / (4 pi 200 rho_c))^(1/3), rho_c = 3 H0^2 / (8 pi G), r_s = r200 / c,
//   M(<r) = M200 mu(r / r_s) / mu(c), mu(x) = ln(1 + x) - x / (1 + x) (the NFW potential's mass;
//   the gas feels only the external potential, no self-gravity).
//   Gas density: a cored NFW shape, rho_g(r) = A / ([(r + r_core) / r_s] (1 + r / r_s)^2), for
//   r <= r_max, A such that M_g(<r200) = f_gas M200.
//   Pressure: dP/dr = -rho_g G M(<r) / r^2 integrated inward from r_max, with the boundary pressure
//   of an isothermal continuation, P(r_max) = rho_g G M(<r_max) / (r_max |dln rho_g / dln r|).
//   u(r) = P / ((gamma - 1) rho_g).
//   sigma200 = sqrt(G M200 / r200).
// Particles: N equal masses M_g(<r_max) / N in concentric shells whose thickness is the local
// spacing (m / rho_g)^(1/3); each shell holds the integer number of particles of its gas mass,
// placed on a randomly rotated Fibonacci sphere at the shell's mass-median radius (the radial
// mass profile is exact to one particle per shell and the local arrangement nearly isotropic:
// no Poisson noise, no stretched lattice). h from eq. (2) with the analytic
// density. Velocities: v = Omega z_hat x (x - centre), Omega = rotation sigma200 / r200 (the
// rotation speed at r200 in units of sigma200), plus stir(x) rescaled so that its mass-weighted
// rms over the gas within r200 is turbulence_rms * sigma200.
#include <cstdint>
#include <functional>
#include <vector>

#include "core/config.hpp"
#include "core/initial_conditions.hpp"
#include "core/vec3.hpp"

namespace isph::ics {

struct ClusterParams {
  double G = 1, H0 = 1;          // code units
  double m200 = 1;               // M200 of the NFW potential
  double concentration = 5;
  double f_gas = 0.15;           // M_g(<r200) / M200
  std::size_t n_gas = 30000;
  double r_max_r200 = 2.0;       // gas truncation radius / r200
  double r_core_r200 = 0.02;     // gas core radius / r200
  double gamma = 5.0 / 3.0;
  double rotation = 0.0;         // solid-body rotation speed at r200 / sigma200
  double turbulence_rms = 0.0;   // stirring rms within r200 / sigma200
  int neighbours = 32;           // N_nn for the first h
  uint64_t seed = 42;
  Vec3 centre{0, 0, 0};
};

struct ClusterModel {
  ClusterParams par;
  double rho_crit = 0, r200 = 0, r500 = 0, r_s = 0, sigma200 = 0, r_max = 0, r_core = 0;
  double rho_norm = 0;           // A
  double m_gas = 0;              // M_g(<r_max)
  std::vector<double> r, rho, m_g, P;  // log table, r[0] = 1e-5 r200 ... r_max
  double total_mass(double r) const;   // NFW M(<r)
  double gas_density(double r) const;
  double gas_mass(double r) const;     // M_g(<r) (interpolated)
  double pressure(double r) const;     // interpolated in log r
  double internal_energy(double r) const;
  double radius_of_gas_mass(double m) const;  // inverse of gas_mass
};

ClusterModel make_cluster_model(const ClusterParams& par);

// stir(x) (may be empty): raw stirring velocity at x (code units), rescaled as described above.
InitialConditions make_cluster_ics(const ClusterModel& model,
                                   const std::function<Vec3(const Vec3&)>& stir = {});

// `isph ics cluster` parameter file ([cluster], [turbulence] and [output] tables; every key
// validated, physical inputs in GADGET units: Msun/h, kpc/h, km/s).
const Schema& cluster_ics_schema();
// ClusterParams from such a Config in the gadget unit system (G, H0 = 0.1 km/s per kpc/h).
ClusterParams cluster_params_from_config(const Config& cfg);

}  // namespace isph::ics
