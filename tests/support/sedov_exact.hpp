#pragma once
// The Sedov-Taylor point explosion in a uniform medium of density rho0 (spherical, 3D, strong
// shock: ambient pressure neglected). Self-similar solution of Sedov (1959): with
// lambda = r / R(t), R(t) = xi0 (E t^2 / rho0)^(1/5) and shock speed D = (2/5) R / t,
//   v = D f(lambda),  rho = rho0 g(lambda),  P = rho0 D^2 h(lambda),
// where (f, g, h) solve the similarity ODEs of mass, momentum and entropy conservation from
// the strong-shock jump conditions at lambda = 1 inward; xi0 follows from the energy integral
// E = 4 pi rho0 D^2 R^3 int_0^1 (g f^2 / 2 + h / (gamma - 1)) lambda^2 d lambda.
// (Same solution as the analytic form of Kamm & Timmes 2007; here integrated numerically, RK4 in
// ln lambda, to relative accuracy ~1e-8.)
#include <vector>

namespace isph::exact {

struct SedovState {
  double rho = 0, v = 0, p = 0;  // radial velocity v
};

class SedovSolution {
 public:
  SedovSolution(double gamma, double energy, double rho0, int steps = 20000);

  double xi0() const { return xi0_; }
  double shock_radius(double t) const;
  double shock_speed(double t) const;
  // State at radius r and time t > 0 (ambient rho0, v = 0, P = 0 outside the shock).
  SedovState at(double r, double t) const;
  // Dimensionless profiles at lambda = r / R in [0, 1].
  double f(double lambda) const { return interp(f_, lambda); }
  double g(double lambda) const { return interp(g_, lambda); }
  double h(double lambda) const { return interp(h_, lambda); }
  // int_0^1 g lambda^2 d lambda (equals 1/3 by mass conservation; a self-check).
  double mass_integral() const { return mass_integral_; }

 private:
  double interp(const std::vector<double>& y, double lambda) const;

  double gamma_, energy_, rho0_, xi0_ = 0, mass_integral_ = 0;
  std::vector<double> lambda_, f_, g_, h_;  // lambda descending from 1
};

}  // namespace isph::exact
