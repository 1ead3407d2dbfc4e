#pragma once
// The [cosmology] keys of a parameter file (paper Sect. 3 values as defaults), shared by every
// schema that needs a cosmology (`isph ics box`, later the run schema), and their reading into
// cosmology::Parameters with the cross-key checks of Parameters::validate as ConfigErrors.
#include <string>

#include "core/config.hpp"
#include "cosmology/background.hpp"

namespace isph::cosmology {

// Adds cosmology.omega_m, omega_lambda, omega_b, hubble, sigma8, n_s, t_cmb. Inline (header
// only), so that the run schema in core/parameters.cpp uses it without linking this module.
inline void add_cosmology_keys(Schema& s) {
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

// Reads them; an inconsistent set (not flat, Omega_b > Omega_m) fails on the offending key.
Parameters parameters_from_config(const Config& cfg);

}  // namespace isph::cosmology
