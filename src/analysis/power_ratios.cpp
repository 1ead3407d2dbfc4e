// Power ratios (Buote & Tsai 1995; Sect. 3); see power_ratios.hpp.
#include "analysis/power_ratios.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace isph::analysis {

double ProjectedMoments::Pi(int m) const {
  if (!(P[0] > 0)) return std::numeric_limits<double>::quiet_NaN();
  return std::log10(P[m] / P[0]);  // -inf for an exactly symmetric configuration
}

ProjectedMoments projected_moments(std::span<const double> X, std::span<const double> Y,
                                   std::span<const double> w, double R_ap, double log_length_unit) {
  if (X.size() != Y.size() || X.size() != w.size())
    throw std::invalid_argument("projected_moments: X, Y, w sizes differ");
  if (!(R_ap > 0) || !(log_length_unit > 0)) throw std::invalid_argument("projected_moments: R_ap must be > 0");
  ProjectedMoments M;
  const double R2 = R_ap * R_ap;
  for (std::size_t j = 0; j < X.size(); ++j) {
    const double r2 = X[j] * X[j] + Y[j] * Y[j];
    if (r2 > R2) continue;
    ++M.n_in;
    M.a[0] += w[j];
    // R^m e^{i m phi} = (X + iY)^m by repeated complex multiplication.
    double re = 1, im = 0;
    for (int m = 1; m <= 4; ++m) {
      const double nr = re * X[j] - im * Y[j], ni = re * Y[j] + im * X[j];
      re = nr;
      im = ni;
      M.a[m] += w[j] * re;
      M.b[m] += w[j] * im;
    }
  }
  const double l = M.a[0] * std::log(R_ap / log_length_unit);
  M.P[0] = l * l;  // P_0 = [a_0 ln(R_ap)]^2
  for (int m = 1; m <= 4; ++m)
    M.P[m] = (M.a[m] * M.a[m] + M.b[m] * M.b[m]) / (2.0 * m * m * std::pow(R_ap, 2 * m));
  return M;
}

PowerRatios power_ratios(const Particles& p, const PowerRatioParams& prm) {
  const std::size_t n = p.n_gas();
  std::vector<double> w(n), dx(n), dy(n), dz(n);
  if (prm.weight == EmissionWeight::Custom && prm.custom_weights.size() != n)
    throw std::invalid_argument("power_ratios: custom_weights must have one value per gas particle");
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = p.box.separation(p.pos(j), prm.centre);
    dx[j] = d.x; dy[j] = d.y; dz[j] = d.z;
    switch (prm.weight) {
      case EmissionWeight::Bremsstrahlung: {
        const double T = p.gas.pressure[j] / p.gas.rho[j];  // T ~ P / rho
        w[j] = p.mass[j] * p.gas.rho[j] * std::sqrt(std::max(T, 0.0));  // m rho T^(1/2)
        break;
      }
      case EmissionWeight::Mass: w[j] = p.mass[j]; break;
      case EmissionWeight::Custom: w[j] = prm.custom_weights[j]; break;
    }
  }
  PowerRatios R;
  R.los[0] = projected_moments(dy, dz, w, prm.R_ap, prm.log_length_unit);  // along x: (y, z)
  R.los[1] = projected_moments(dz, dx, w, prm.R_ap, prm.log_length_unit);  // along y: (z, x)
  R.los[2] = projected_moments(dx, dy, w, prm.R_ap, prm.log_length_unit);  // along z: (x, y)
  for (int m = 0; m <= 4; ++m) {
    double s = 0;
    for (const auto& L : R.los) s += L.P[m] * L.P[m];
    R.P_bar[m] = std::sqrt(s / 3.0);  // rms plane average over the three lines of sight
  }
  R.Pi3_bar = R.P_bar[0] > 0 ? std::log10(R.P_bar[3] / R.P_bar[0]) : std::numeric_limits<double>::quiet_NaN();
  return R;
}

}  // namespace isph::analysis
