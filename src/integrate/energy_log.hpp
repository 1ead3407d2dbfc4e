#pragma once
// output.dir/energy.csv: time, kinetic, thermal, potential, total energy, momentum and angular
// momentum (about the origin), one row per diagnostic time. On restart the rows after the
// restart time are dropped so the file continues seamlessly.
#include <cstdio>
#include <string>

#include "core/vec3.hpp"

namespace isph::integrate {

struct EnergyRow {
  double time = 0, kinetic = 0, thermal = 0, potential = 0;
  Vec3 momentum{}, angular_momentum{};
  double total() const { return kinetic + thermal + potential; }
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
