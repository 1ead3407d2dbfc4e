#include "support/gravity_runs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace isph::testsupport {

std::vector<double> lagrangian_radii(const Particles& p, const std::vector<double>& fractions) {
  const std::size_t n = p.size();
  double M = 0;
  Vec3 c{};
  for (std::size_t i = 0; i < n; ++i) {
    M += p.mass[i];
    c += p.pos(i) * p.mass[i];
  }
  c *= 1.0 / M;
  std::vector<std::pair<double, double>> rm(n);
  for (std::size_t i = 0; i < n; ++i) rm[i] = {norm(p.pos(i) - c), p.mass[i]};
  std::sort(rm.begin(), rm.end());
  std::vector<double> out;
  for (double f : fractions) {
    double acc = 0;
    double r = rm.back().first;
    for (const auto& [ri, mi] : rm) {
      acc += mi;
      if (acc >= f * M) {
        r = ri;
        break;
      }
    }
    out.push_back(r);
  }
  return out;
}

std::vector<EnergyCsvRow> read_energy_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::vector<EnergyCsvRow> rows;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || !(std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-')) continue;
    EnergyCsvRow r{};
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf", &r.time, &r.kinetic, &r.thermal, &r.potential, &r.total) == 5)
      rows.push_back(r);
  }
  return rows;
}

}  // namespace isph::testsupport
