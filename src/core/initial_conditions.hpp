#pragma once
// What an ICs source (a file reader or a built-in test problem) hands to the simulation: the
// particles, plus the specific internal energy u of each gas particle, which becomes the entropy
// A = (gamma - 1) u / rho^(gamma - 1) once the first density is known (eq. 1).
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace isph {

struct InitialConditions {
  Particles particles;
  std::vector<double> internal_energy;  // per gas particle
  bool has_smoothing_length = false;    // gas.h holds a usable first guess
  bool has_density = false;             // gas.rho holds the source's density (exact for test problems)
  bool has_metallicity = false;         // gas.metallicity came from the source (else 0: the caller fills it)
  std::string description;              // e.g. "sod (lattice, 64 per unit length)" or the file path
};

}  // namespace isph
