// Central entropy S0, cool-core flag and the stellar / cold-gas fractions within r500 (Sect. 5.1;
// definitions in core_summary.hpp).
#include "analysis/core_summary.hpp"

#include <cmath>
#include <limits>

#include "analysis/derived_fields.hpp"
#include "analysis/profiles.hpp"
#include "core/error.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

std::vector<uint8_t> hot_gas_flags(const Dataset& d, const std::vector<double>& T, double cold_temperature) {
  const std::size_t n = d.n_gas();
  if (T.size() != n) throw Error(d.path + ": hot_gas_flags: one temperature per gas particle expected");
  const bool sfr = d.star_formation_rate.size() == n;
  std::vector<uint8_t> hot(n);
  for (std::size_t i = 0; i < n; ++i) hot[i] = T[i] >= cold_temperature && !(sfr && d.star_formation_rate[i] > 0);
  return hot;
}

CoreSummary core_summary(const Dataset& d, const ClusterFrame& fr, const CoreSummaryParams& par) {
  if (!(par.cold_temperature > 0) || !(par.s0_radius_r500 > 0) || !(par.cool_core_s0 > 0))
    throw Error("core summary: cold temperature, S0 radius and the cool-core threshold must be positive");
  const Particles& p = d.particles;
  const std::size_t ng = p.n_gas();
  CoreSummary s;
  s.thermal = !d.dimensionless && !d.internal_energy.empty() && ng > 0;
  const bool have_r500 = std::isfinite(fr.r500) && fr.r500 > 0;
  std::vector<double> T;
  std::vector<uint8_t> hot;
  if (s.thermal) {
    T = temperature(d);
    hot = hot_gas_flags(d, T, par.cold_temperature);
  }
  // Masses within r500 by direct sums.
  if (have_r500) {
    const double r2 = fr.r500 * fr.r500;
    auto inside = [&](std::size_t i) {
      const Vec3 x = p.box.separation(p.pos(i), fr.centre);
      return dot(x, x) < r2;
    };
    for (std::size_t i = 0; i < ng; ++i)
      if (inside(i)) {
        s.m_gas_500 += p.mass[i];
        ++s.n_gas_500;
        if (s.thermal && !hot[i]) {
          s.m_cold_500 += p.mass[i];
          ++s.n_cold_500;
        }
      }
    const std::size_t o4 = p.offset(4);
    for (std::size_t k = 0; k < p.n_star(); ++k)
      if (inside(o4 + k)) {
        s.m_star_500 += p.mass[o4 + k];
        ++s.n_star_500;
      }
  }
  const bool m500_ok = have_r500 && std::isfinite(fr.m500) && fr.m500 > 0;
  s.f_star_500 = m500_ok ? s.m_star_500 / fr.m500 : kNaN;
  s.f_gas_500 = m500_ok ? s.m_gas_500 / fr.m500 : kNaN;
  s.f_cold_500 = s.thermal && s.m_gas_500 > 0 ? s.m_cold_500 / s.m_gas_500 : kNaN;
  if (!s.thermal) {
    s.m_cold_500 = kNaN;
    s.note = d.dimensionless ? "dimensionless units: no temperature, S0 and the cold gas unknown"
                             : "no InternalEnergy: S0 and the cold gas unknown";
  }
  s.r_s0 = have_r500 ? par.s0_radius_r500 * fr.r500 : kNaN;
  s.S0 = s.T_s0 = s.n_e_s0 = kNaN;
  if (!have_r500) {
    if (s.note.empty()) s.note = "r500 not found: no S0 and no masses within r500";
    s.f_cold_500 = kNaN;
    return s;
  }
  if (!s.thermal) return s;
  d.require(d.has_density, "Density", "the central entropy S0", "analysis::ensure_density computes it");
  const auto ne = electron_density(d);
  tree::Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), ng, p.box);
  const double r[1] = {s.r_s0};
  const ShellEntropy K = hot_gas_entropy(p, t, fr.centre, r, T, ne, hot, par.kernel, par.n_mu, par.n_phi);
  s.S0 = K.K[0];
  s.T_s0 = K.T[0];
  s.n_e_s0 = K.n_e[0];
  s.n_s0_points = K.n_points[0];
  if (std::isfinite(s.S0)) s.cool_core = s.S0 < par.cool_core_s0 ? 1 : 0;
  else s.note = "no hot gas particle reaches r = " + std::to_string(s.r_s0) + " (S0 unknown)";
  return s;
}

}  // namespace isph::analysis
