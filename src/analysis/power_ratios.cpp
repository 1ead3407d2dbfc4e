// Power ratios (Buote & Tsai 1995; Sect. 3); see power_ratios.hpp.
#include "analysis/power_ratios.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "analysis/dataset.hpp"
#include "analysis/derived_fields.hpp"

namespace isph::analysis {

double ProjectedMoments::Pi(int m) const {
  if (!(P[0] > 0)) return std::numeric_limits<double>::quiet_NaN();
  return std::log10(P[m] / P[0]);  // -inf for an exactly symmetric configuration
}

namespace {
void check_inputs(std::span<const double> X, std::span<const double> Y, std::span<const double> w,
                  double R_ap, double log_length_unit) {
  if (X.size() != Y.size() || X.size() != w.size())
    throw std::invalid_argument("projected_moments: X, Y, w sizes differ");
  if (!(R_ap > 0) || !(log_length_unit > 0))
    throw std::invalid_argument("projected_moments: R_ap and log_length_unit must be > 0");
}
}  // namespace

ProjectedMoments projected_moments(std::span<const double> X, std::span<const double> Y,
                                   std::span<const double> w, double R_ap, double log_length_unit,
                                   double X0, double Y0) {
  check_inputs(X, Y, w, R_ap, log_length_unit);
  ProjectedMoments M;
  M.X0 = X0;
  M.Y0 = Y0;
  const double R2 = R_ap * R_ap;
  for (std::size_t j = 0; j < X.size(); ++j) {
    const double x = X[j] - X0, y = Y[j] - Y0;
    if (x * x + y * y > R2) continue;
    ++M.n_in;
    M.a[0] += w[j];
    // R^m e^{i m phi} = (x + iy)^m by repeated complex multiplication (BT95 eqs. 3-4).
    double re = 1, im = 0;
    for (int m = 1; m <= 4; ++m) {
      const double nr = re * x - im * y, ni = re * y + im * x;
      re = nr;
      im = ni;
      M.a[m] += w[j] * re;
      M.b[m] += w[j] * im;
    }
  }
  const double l = M.a[0] * std::log(R_ap / log_length_unit);
  M.P[0] = l * l;  // P_0 = [a_0 ln(R_ap)]^2 (BT95 eq. 2)
  for (int m = 1; m <= 4; ++m)
    M.P[m] = (M.a[m] * M.a[m] + M.b[m] * M.b[m]) / (2.0 * m * m * std::pow(R_ap, 2 * m));
  return M;
}

ProjectedMoments projected_moments_centroid(std::span<const double> X, std::span<const double> Y,
                                            std::span<const double> w, double R_ap, double log_length_unit,
                                            double X0, double Y0, double tol, int max_iterations) {
  check_inputs(X, Y, w, R_ap, log_length_unit);
  if (max_iterations < 1) throw std::invalid_argument("projected_moments_centroid: max_iterations must be >= 1");
  // The centroid of the aperture moves the origin by (a_1, b_1) / a_0 (the first moments about
  // the current origin); iterate until the shift is below tol R_ap, i.e. P_1 = 0.
  ProjectedMoments M = projected_moments(X, Y, w, R_ap, log_length_unit, X0, Y0);
  int it = 0;
  bool conv = false;
  while (it < max_iterations) {
    if (!(M.a[0] > 0)) break;  // empty aperture: nothing to centre on
    const double sx = M.a[1] / M.a[0], sy = M.b[1] / M.a[0];
    ++it;
    if (std::hypot(sx, sy) <= tol * R_ap) {
      conv = true;
      break;
    }
    M = projected_moments(X, Y, w, R_ap, log_length_unit, M.X0 + sx, M.Y0 + sy);
  }
  M.centroid_iterations = it;
  M.centroid_converged = conv;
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
    if (!std::isfinite(w[j]) || w[j] < 0)
      throw std::invalid_argument("power_ratios: emission weight of gas particle " + std::to_string(j) +
                                  " is negative or not finite");
  }
  auto moments = [&](const std::vector<double>& X, const std::vector<double>& Y) {
    return prm.centroid ? projected_moments_centroid(X, Y, w, prm.R_ap, prm.log_length_unit, 0, 0,
                                                     prm.centroid_tol, prm.centroid_max_iterations)
                        : projected_moments(X, Y, w, prm.R_ap, prm.log_length_unit);
  };
  PowerRatios R;
  R.los[0] = moments(dy, dz);  // along x: (y, z)
  R.los[1] = moments(dz, dx);  // along y: (z, x)
  R.los[2] = moments(dx, dy);  // along z: (x, y)
  for (int m = 0; m <= 4; ++m) {
    double s = 0;
    for (const auto& L : R.los) s += L.P[m] * L.P[m];
    R.P_bar[m] = std::sqrt(s / 3.0);  // rms plane average over the three lines of sight
  }
  R.Pi3_bar = R.P_bar[0] > 0 ? std::log10(R.P_bar[3] / R.P_bar[0]) : std::numeric_limits<double>::quiet_NaN();
  return R;
}

std::vector<double> xray_emission(const Dataset& d, const physics::CoolingFunction& cf) {
  std::vector<double> L = cooling_rate(d, cf);  // Gamma_c = n_e n_t Lambda(T, Z), erg cm^-3 s^-1
  const auto& P = d.particles;
  for (std::size_t j = 0; j < L.size(); ++j) L[j] *= P.mass[j] / P.gas.rho[j];  // x V_j
  return L;
}

}  // namespace isph::analysis
