#include "cosmology/config.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace isph::cosmology {

Parameters parameters_from_config(const Config& cfg) {
  Parameters p;
  p.omega_m = cfg.get_float("cosmology.omega_m");
  p.omega_lambda = cfg.get_float("cosmology.omega_lambda");
  p.omega_b = cfg.get_float("cosmology.omega_b");
  p.hubble = cfg.get_float("cosmology.hubble");
  p.sigma8 = cfg.get_float("cosmology.sigma8");
  p.n_s = cfg.get_float("cosmology.n_s");
  p.t_cmb = cfg.get_float("cosmology.t_cmb");
  if (p.omega_b > p.omega_m)
    cfg.fail("cosmology.omega_b", "Omega_b = " + std::to_string(p.omega_b) + " exceeds omega_m = " + std::to_string(p.omega_m));
  if (std::abs(p.omega_m + p.omega_lambda - 1) > 1e-6)
    cfg.fail("cosmology.omega_lambda", "omega_m + omega_lambda = " + std::to_string(p.omega_m + p.omega_lambda) +
                                           "; only flat LCDM is supported (the sum must be 1)");
  p.validate();
  return p;
}

}  // namespace isph::cosmology
