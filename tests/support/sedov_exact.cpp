// Sedov-Taylor self-similar solution (see sedov_exact.hpp).
#include "support/sedov_exact.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace isph::exact {

namespace {

constexpr double kAlpha = 0.4;  // R ~ t^(2/5)
constexpr double kN = 3;        // spherical

// y = (f, ln g, ln h, energy integral, mass integral); x = ln lambda.
using Y = std::array<double, 5>;

Y rhs(double x, const Y& y, double gamma) {
  const double lam = std::exp(x);
  const double f = y[0], g = std::exp(y[1]), h = std::exp(y[2]);
  const double a = kAlpha;
  const double w = f - lam, c2 = gamma * h / g;
  const double fp = (-(a - 1) * f * w / a + (h / g) * (2 * (a - 1) / a + gamma * (kN - 1) * f / lam)) /
                    (w * w - c2);
  const double glog = -(fp + (kN - 1) * f / lam) / w;
  const double hlog = -2 * (a - 1) / (a * w) + gamma * glog;
  const double l3 = lam * lam * lam;
  return {lam * fp, lam * glog, lam * hlog, (0.5 * g * f * f + h / (gamma - 1)) * l3, g * l3};
}

}  // namespace

SedovSolution::SedovSolution(double gamma, double energy, double rho0, int steps)
    : gamma_(gamma), energy_(energy), rho0_(rho0) {
  if (!(gamma > 1) || !(energy > 0) || !(rho0 > 0) || steps < 100)
    throw std::invalid_argument("SedovSolution: need gamma > 1, E > 0, rho0 > 0");
  const double x_end = std::log(1e-6);
  const double dx = x_end / steps;
  Y y = {2 / (gamma + 1), std::log((gamma + 1) / (gamma - 1)), std::log(2 / (gamma + 1)), 0, 0};
  auto store = [&](double x) {
    lambda_.push_back(std::exp(x));
    f_.push_back(y[0]);
    g_.push_back(std::exp(y[1]));
    h_.push_back(std::exp(y[2]));
  };
  double x = 0;
  store(x);
  for (int s = 0; s < steps; ++s) {
    auto add = [](const Y& a, const Y& b, double c) {
      Y r;
      for (int k = 0; k < 5; ++k) r[k] = a[k] + c * b[k];
      return r;
    };
    const Y k1 = rhs(x, y, gamma);
    const Y k2 = rhs(x + 0.5 * dx, add(y, k1, 0.5 * dx), gamma);
    const Y k3 = rhs(x + 0.5 * dx, add(y, k2, 0.5 * dx), gamma);
    const Y k4 = rhs(x + dx, add(y, k3, dx), gamma);
    for (int k = 0; k < 5; ++k) y[k] += dx / 6 * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
    x += dx;
    store(x);
  }
  // Integrated from lambda = 1 down: the integrals came out negative (dx < 0).
  const double I = -y[3];
  mass_integral_ = -y[4];
  xi0_ = std::pow(1.0 / (4 * std::numbers::pi * kAlpha * kAlpha * I), 0.2);
}

double SedovSolution::shock_radius(double t) const {
  return xi0_ * std::pow(energy_ * t * t / rho0_, 0.2);
}
double SedovSolution::shock_speed(double t) const { return kAlpha * shock_radius(t) / t; }

double SedovSolution::interp(const std::vector<double>& y, double lambda) const {
  if (lambda >= 1) return y.front();
  if (lambda <= lambda_.back()) return y.back();
  // lambda_ is log-uniform, descending.
  const double pos = std::log(lambda) / std::log(lambda_.back()) * (lambda_.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(pos), lambda_.size() - 2);
  const double t = (lambda - lambda_[i]) / (lambda_[i + 1] - lambda_[i]);
  return y[i] + t * (y[i + 1] - y[i]);
}

SedovState SedovSolution::at(double r, double t) const {
  const double R = shock_radius(t);
  if (r > R) return {rho0_, 0, 0};
  const double D = shock_speed(t), lam = r / R;
  return {rho0_ * g(lam), D * f(lam), rho0_ * D * D * h(lam)};
}

}  // namespace isph::exact
