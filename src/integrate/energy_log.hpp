#pragma once
// output.dir/energy.csv: time, kinetic, thermal, potential, total energy, momentum and angular
// momentum (about the origin), then the cumulative energy radiated by cooling, given to the gas
// by supernovae and taken from it by star formation (the thermal energy of the gas mass turned
// into stars), and the conserved sum total + radiated + thermal_to_stars - feedback
// (physics/source_terms.hpp; all 0 without radiative physics), one row per diagnostic time. On restart the rows after the
// restart time are dropped so the file continues seamlessly.
#include <cstdio>
#include <string>

#include "core/vec3.hpp"

namespace isph::integrate {

struct EnergyRow {
  double time = 0, kinetic = 0, thermal = 0, potential = 0;
  Vec3 momentum{}, angular_momentum{};
  double radiated = 0, feedback = 0;  // cumulative since the start of the run
  double thermal_to_stars = 0;        // thermal energy of the gas that became stars (cumulative)
  double total() const { return kinetic + thermal + potential; }
  double conserved() const { return total() + radiated + thermal_to_stars - feedback; }
};

class EnergyLog {
 public:
  EnergyLog() = default;
  // Opens path; a fresh run truncates, a restart keeps rows with time <= t_restart.
  void open(const std::string& path, bool restart, double t_restart);
  void write(const EnergyRow& r);
  ~EnergyLog();
  EnergyLog(const EnergyLog&) = delete;
  EnergyLog& operator=(const EnergyLog&) = delete;

 private:
  std::FILE* f_ = nullptr;
};

}  // namespace isph::integrate
