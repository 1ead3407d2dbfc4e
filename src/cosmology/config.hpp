#pragma once
// The [cosmology] keys of a parameter file (paper Sect. 3 values as defaults), shared by every
// schema that needs a cosmology (`isph ics box`, later the run schema), and their reading into
// cosmology::Parameters with the cross-key checks of Parameters::validate as ConfigErrors.
#include "core/config.hpp"
#include "cosmology/background.hpp"

namespace isph::cosmology {

// Adds cosmology.omega_m, omega_lambda, omega_b, hubble, sigma8, n_s, t_cmb.
void add_cosmology_keys(Schema& s);
// Reads them; an inconsistent set (not flat, Omega_b > Omega_m) fails on the offending key.
Parameters parameters_from_config(const Config& cfg);

}  // namespace isph::cosmology
