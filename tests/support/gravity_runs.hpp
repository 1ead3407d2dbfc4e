#pragma once
// Helpers for the self-gravity runs (test_gravity_engine, validate_gravity): Lagrangian radii
// and the rows of a run's energy.csv.
#include <array>
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace isph::testsupport {

// Radii about the centre of mass enclosing the given mass fractions.
std::vector<double> lagrangian_radii(const Particles& p, const std::vector<double>& fractions);

struct EnergyCsvRow {
  double time, kinetic, thermal, potential, total;
};
std::vector<EnergyCsvRow> read_energy_csv(const std::string& path);

}  // namespace isph::testsupport
