#pragma once
// Exact solution of the Riemann problem for the 1D Euler equations of an ideal gas
// (Toro 2009, "Riemann Solvers and Numerical Methods for Fluid Dynamics", ch. 4): the pressure
// function f(p) = f_L(p) + f_R(p) + u_R - u_L, Newton iteration for the star pressure p*, and
// sampling of the rarefaction / shock / contact fan at s = (x - x0) / t.
namespace isph::exact {

struct GasState {
  double rho = 0, u = 0, p = 0;
};

class RiemannSolver {
 public:
  // Throws std::invalid_argument if the data generate vacuum or are not positive.
  RiemannSolver(const GasState& left, const GasState& right, double gamma);

  double p_star() const { return p_star_; }
  double u_star() const { return u_star_; }
  double rho_star_left() const { return rho_star_l_; }   // density left of the contact
  double rho_star_right() const { return rho_star_r_; }  // density right of the contact
  bool left_is_shock() const { return p_star_ > l_.p; }
  bool right_is_shock() const { return p_star_ > r_.p; }
  int iterations() const { return iterations_; }

  // Solution at s = (x - x0) / t.
  GasState sample(double s) const;
  // Convenience: the state at position x, time t > 0, diaphragm at x0.
  GasState at(double x, double t, double x0) const { return sample((x - x0) / t); }

 private:
  void pressure_function(double p, const GasState& k, double c, double& f, double& df) const;

  GasState l_, r_;
  double g_, cl_, cr_;
  double p_star_ = 0, u_star_ = 0, rho_star_l_ = 0, rho_star_r_ = 0;
  int iterations_ = 0;
};

}  // namespace isph::exact
