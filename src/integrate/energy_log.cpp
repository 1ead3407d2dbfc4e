#include "integrate/energy_log.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/error.hpp"

namespace isph::integrate {

namespace {
const char* kHeader =
    "time,kinetic,thermal,potential,total,momentum_x,momentum_y,momentum_z,"
    "angular_momentum_x,angular_momentum_y,angular_momentum_z,radiated,feedback,thermal_to_stars,conserved\n";
}

void EnergyLog::open(const std::string& path, bool restart, double t_restart) {
  std::vector<std::string> keep;
  if (restart) {
    std::ifstream in(path);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (first) { first = false; continue; }
      if (line.empty()) continue;
      if (std::strtod(line.c_str(), nullptr) <= t_restart) keep.push_back(line);
    }
  }
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw Error("cannot write " + path);
  std::fputs(kHeader, f_);
  for (const auto& l : keep) std::fprintf(f_, "%s\n", l.c_str());
  std::fflush(f_);
}

void EnergyLog::write(const EnergyRow& r) {
  if (!f_) return;
  std::fprintf(f_, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
               r.time, r.kinetic, r.thermal, r.potential, r.total(), r.momentum.x, r.momentum.y,
               r.momentum.z, r.angular_momentum.x, r.angular_momentum.y, r.angular_momentum.z, r.radiated,
               r.feedback, r.thermal_to_stars, r.conserved());
  std::fflush(f_);
}

EnergyLog::~EnergyLog() {
  if (f_) std::fclose(f_);
}

}  // namespace isph::integrate
