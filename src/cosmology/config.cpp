#include "cosmology/config.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace isph::cosmology {

void add_cosmology_keys(Schema& s) {
  auto f = [&](const char* key, double def, double lo, double hi, bool excl, const char* help) {
    ParamSpec p;
    p.key = std::string("cosmology.") + key;
    p.type = ParamType::Float;
    p.default_value = def;
    p.min = lo;
    p.max = hi;
    p.min_exclusive = excl;
    p.help = help;
    s.add(std::move(p));
  };
  const Parameters d;
  f("omega_m", d.omega_m, 0.0, 1.0, true, "total matter density today Omega_m (DM + baryons; flat: + omega_lambda = 1)");
  f("omega_lambda", d.omega_lambda, 0.0, 1.0, false, "cosmological constant density today Omega_Lambda");
  f("omega_b", d.omega_b, 0.0, 1.0, false, "baryon density today Omega_b (<= omega_m)");
  f("hubble", d.hubble, 0.0, 10.0, true, "h = H0 / (100 km/s/Mpc)");
  f("sigma8", d.sigma8, 0.0, 10.0, true, "rms linear density contrast in 8 Mpc/h top-hat spheres at z = 0");
  f("n_s", d.n_s, 0.0, 3.0, false, "primordial spectral index");
  f("t_cmb", d.t_cmb, 0.0, 100.0, true, "CMB temperature [K] (Eisenstein & Hu transfer function)");
}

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
