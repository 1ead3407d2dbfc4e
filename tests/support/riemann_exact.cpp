// Exact Riemann solver (Toro 2009, ch. 4.2-4.5).
#include "support/riemann_exact.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace isph::exact {

RiemannSolver::RiemannSolver(const GasState& left, const GasState& right, double gamma)
    : l_(left), r_(right), g_(gamma) {
  if (!(l_.rho > 0 && r_.rho > 0 && l_.p > 0 && r_.p > 0 && g_ > 1))
    throw std::invalid_argument("RiemannSolver: densities, pressures must be > 0 and gamma > 1");
  cl_ = std::sqrt(g_ * l_.p / l_.rho);
  cr_ = std::sqrt(g_ * r_.p / r_.rho);
  const double du = r_.u - l_.u;
  if (2.0 / (g_ - 1) * (cl_ + cr_) <= du)
    throw std::invalid_argument("RiemannSolver: initial data generate vacuum");

  // Initial guess (Toro sect. 4.3.2): PVRS, positive.
  const double ppv = 0.5 * (l_.p + r_.p) - 0.125 * du * (l_.rho + r_.rho) * (cl_ + cr_);
  double p = std::max(1e-8 * std::min(l_.p, r_.p), ppv);
  for (iterations_ = 1; iterations_ <= 100; ++iterations_) {
    double fl, dfl, fr, dfr;
    pressure_function(p, l_, cl_, fl, dfl);
    pressure_function(p, r_, cr_, fr, dfr);
    double pn = p - (fl + fr + du) / (dfl + dfr);
    if (pn < 0) pn = 0.5 * p;  // keep positive
    const double change = 2 * std::abs(pn - p) / (pn + p);
    p = pn;
    if (change < 1e-14) break;
  }
  p_star_ = p;
  double fl, dfl, fr, dfr;
  pressure_function(p, l_, cl_, fl, dfl);
  pressure_function(p, r_, cr_, fr, dfr);
  u_star_ = 0.5 * (l_.u + r_.u) + 0.5 * (fr - fl);

  const double gm = (g_ - 1) / (g_ + 1);
  auto star_density = [&](const GasState& k) {
    const double ratio = p_star_ / k.p;
    if (ratio > 1) return k.rho * (ratio + gm) / (gm * ratio + 1);  // shock (4.50)
    return k.rho * std::pow(ratio, 1 / g_);                          // rarefaction (4.53)
  };
  rho_star_l_ = star_density(l_);
  rho_star_r_ = star_density(r_);
}

// f_K and its derivative (Toro eqs. 4.6-4.7, 4.37).
void RiemannSolver::pressure_function(double p, const GasState& k, double c, double& f,
                                      double& df) const {
  if (p > k.p) {
    const double A = 2 / ((g_ + 1) * k.rho), B = (g_ - 1) / (g_ + 1) * k.p;
    const double q = std::sqrt(A / (p + B));
    f = (p - k.p) * q;
    df = q * (1 - 0.5 * (p - k.p) / (B + p));
  } else {
    const double e = (g_ - 1) / (2 * g_);
    f = 2 * c / (g_ - 1) * (std::pow(p / k.p, e) - 1);
    df = 1 / (k.rho * c) * std::pow(p / k.p, -(g_ + 1) / (2 * g_));
  }
}

// Sampling (Toro sect. 4.5).
GasState RiemannSolver::sample(double s) const {
  const double g = g_, gm1 = g - 1, gp1 = g + 1;
  if (s <= u_star_) {  // left of the contact
    const GasState& k = l_;
    const double c = cl_, ratio = p_star_ / k.p;
    if (ratio > 1) {  // left shock
      const double sl = k.u - c * std::sqrt(gp1 / (2 * g) * ratio + gm1 / (2 * g));
      if (s <= sl) return k;
      return {rho_star_l_, u_star_, p_star_};
    }
    const double shl = k.u - c;                                     // head
    const double c_star = c * std::pow(ratio, gm1 / (2 * g));
    const double stl = u_star_ - c_star;                            // tail
    if (s <= shl) return k;
    if (s >= stl) return {rho_star_l_, u_star_, p_star_};
    const double f = 2 / gp1 + gm1 / (gp1 * c) * (k.u - s);        // inside the fan (4.56)
    return {k.rho * std::pow(f, 2 / gm1), 2 / gp1 * (c + gm1 / 2 * k.u + s),
            k.p * std::pow(f, 2 * g / gm1)};
  }
  const GasState& k = r_;
  const double c = cr_, ratio = p_star_ / k.p;
  if (ratio > 1) {  // right shock
    const double sr = k.u + c * std::sqrt(gp1 / (2 * g) * ratio + gm1 / (2 * g));
    if (s >= sr) return k;
    return {rho_star_r_, u_star_, p_star_};
  }
  const double shr = k.u + c;
  const double c_star = c * std::pow(ratio, gm1 / (2 * g));
  const double str = u_star_ + c_star;
  if (s >= shr) return k;
  if (s <= str) return {rho_star_r_, u_star_, p_star_};
  const double f = 2 / gp1 - gm1 / (gp1 * c) * (k.u - s);          // (4.63)
  return {k.rho * std::pow(f, 2 / gm1), 2 / gp1 * (-c + gm1 / 2 * k.u + s),
          k.p * std::pow(f, 2 * g / gm1)};
}

}  // namespace isph::exact
