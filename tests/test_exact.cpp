// Exact reference solutions used by the validation runs: the Riemann solver against Toro's
// tables, conservation across the sampled fan, and the Sedov-Taylor constants.
#include <gtest/gtest.h>

#include <cmath>

#include "support/riemann_exact.hpp"
#include "support/sedov_exact.hpp"

using isph::exact::GasState;
using isph::exact::RiemannSolver;
using isph::exact::SedovSolution;

namespace {

struct ToroCase {
  GasState l, r;
  double p_star, u_star, rho_l, rho_r;  // Toro (2009) tables 4.3 and 4.4 (5-6 digits)
};

const ToroCase kToro[] = {
    {{1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, 0.30313, 0.92745, 0.42632, 0.26557},
    {{1.0, -2.0, 0.4}, {1.0, 2.0, 0.4}, 0.00189, 0.0, 0.02185, 0.02185},
    {{1.0, 0.0, 1000.0}, {1.0, 0.0, 0.01}, 460.894, 19.5975, 0.57506, 5.99924},
    {{1.0, 0.0, 0.01}, {1.0, 0.0, 100.0}, 46.0950, -6.19633, 5.99242, 0.57511},
    {{5.99924, 19.5975, 460.894}, {5.99242, -6.19633, 46.0950}, 1691.64, 8.68975, 14.2823, 31.0426},
};

// Integrals of mass, momentum and energy over [-X, X] at time t (diaphragm at 0).
struct Totals { double mass = 0, mom = 0, energy = 0; };
Totals totals(const RiemannSolver& rs, double gamma, double t, double X, int n = 200000) {
  Totals s;
  const double dx = 2 * X / n;
  for (int i = 0; i < n; ++i) {
    const double x = -X + (i + 0.5) * dx;
    const GasState q = rs.at(x, t, 0.0);
    s.mass += q.rho * dx;
    s.mom += q.rho * q.u * dx;
    s.energy += (0.5 * q.rho * q.u * q.u + q.p / (gamma - 1)) * dx;
  }
  return s;
}

}  // namespace

TEST(RiemannExact, ToroTests1to5) {
  for (int k = 0; k < 5; ++k) {
    const auto& c = kToro[k];
    RiemannSolver rs(c.l, c.r, 1.4);
    SCOPED_TRACE("Toro test " + std::to_string(k + 1));
    EXPECT_NEAR(rs.p_star(), c.p_star, 6e-5 * c.p_star + 1e-5);
    EXPECT_NEAR(rs.u_star(), c.u_star, 6e-5 * std::abs(c.u_star) + 1e-5);
    EXPECT_NEAR(rs.rho_star_left(), c.rho_l, 6e-5 * c.rho_l + 5e-6);  // table: 5 decimals
    EXPECT_NEAR(rs.rho_star_right(), c.rho_r, 6e-5 * c.rho_r + 5e-6);
    EXPECT_LT(rs.iterations(), 30);
  }
}

// The sampled solution conserves mass, momentum and energy: the flux difference of the far
// states over time t balances the change of the integrals over a domain holding all waves.
TEST(RiemannExact, SampledFanConserves) {
  for (int k = 0; k < 5; ++k) {
    const auto& c = kToro[k];
    const double g = 1.4, t = 0.01, X = 1.0;
    RiemannSolver rs(c.l, c.r, g);
    SCOPED_TRACE("Toro test " + std::to_string(k + 1));
    const Totals s = totals(rs, g, t, X);
    auto flux = [g](const GasState& q) {
      const double E = 0.5 * q.rho * q.u * q.u + q.p / (g - 1);
      return std::array<double, 3>{q.rho * q.u, q.rho * q.u * q.u + q.p, q.u * (E + q.p)};
    };
    const auto fl = flux(c.l), fr = flux(c.r);
    const double El = 0.5 * c.l.rho * c.l.u * c.l.u + c.l.p / (g - 1);
    const double Er = 0.5 * c.r.rho * c.r.u * c.r.u + c.r.p / (g - 1);
    const double m0 = X * (c.l.rho + c.r.rho), p0 = X * (c.l.rho * c.l.u + c.r.rho * c.r.u);
    const double e0 = X * (El + Er);
    const double tol = 2e-4;
    EXPECT_NEAR(s.mass, m0 + t * (fl[0] - fr[0]), tol * m0);
    EXPECT_NEAR(s.mom, p0 + t * (fl[1] - fr[1]), tol * (std::abs(p0) + std::abs(t * fl[1]) + 1));
    EXPECT_NEAR(s.energy, e0 + t * (fl[2] - fr[2]), tol * e0);
  }
}

TEST(RiemannExact, SodGamma53) {
  const double g = 5.0 / 3.0;
  RiemannSolver rs({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, g);
  // Independent check: f(p*) = 0 with f from its definition, by bisection.
  auto fk = [g](double p, double rho, double pk) {
    const double c = std::sqrt(g * pk / rho);
    if (p > pk) {
      const double A = 2 / ((g + 1) * rho), B = (g - 1) / (g + 1) * pk;
      return (p - pk) * std::sqrt(A / (p + B));
    }
    return 2 * c / (g - 1) * (std::pow(p / pk, (g - 1) / (2 * g)) - 1);
  };
  double lo = 0.1, hi = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (fk(mid, 1.0, 1.0) + fk(mid, 0.125, 0.1) < 0 ? lo : hi) = mid;
  }
  EXPECT_NEAR(rs.p_star(), lo, 1e-12);
  EXPECT_NEAR(rs.p_star(), 0.293, 1e-3);   // published gamma = 5/3 Sod value p* ~ 0.2930
  EXPECT_NEAR(rs.u_star(), 0.8412, 2e-3);  // and u* ~ 0.841
  // Standard structure at t = 0.2, x0 = 0.5: rarefaction left, contact, shock right.
  EXPECT_TRUE(rs.right_is_shock());
  EXPECT_FALSE(rs.left_is_shock());
  const auto far_l = rs.at(0.0, 0.2, 0.5), far_r = rs.at(1.0, 0.2, 0.5);
  EXPECT_DOUBLE_EQ(far_l.rho, 1.0);
  EXPECT_DOUBLE_EQ(far_r.rho, 0.125);
  const auto post = rs.at(0.5 + 0.2 * rs.u_star() * 1.01, 0.2, 0.5);  // just right of the contact
  EXPECT_NEAR(post.rho, rs.rho_star_right(), 1e-12);
  EXPECT_NEAR(post.p, rs.p_star(), 1e-12);
  // Rankine-Hugoniot across the right shock: mass flux continuity in the shock frame.
  const double ratio = rs.p_star() / 0.1, c = std::sqrt(g * 0.1 / 0.125);
  const double S = c * std::sqrt((g + 1) / (2 * g) * ratio + (g - 1) / (2 * g));
  EXPECT_NEAR(0.125 * (0 - S), rs.rho_star_right() * (rs.u_star() - S), 1e-10);
}

TEST(RiemannExact, VacuumRejected) {
  EXPECT_THROW(RiemannSolver({1, -10, 0.4}, {1, 10, 0.4}, 1.4), std::invalid_argument);
}

TEST(SedovExact, Xi0) {
  const SedovSolution s53(5.0 / 3.0, 1.0, 1.0), s14(1.4, 1.0, 1.0);
  EXPECT_NEAR(s53.xi0(), 1.15167, 2e-5);
  EXPECT_NEAR(s14.xi0(), 1.0328, 5e-4);
  // Mass conservation of the profile: int g lambda^2 = 1/3.
  EXPECT_NEAR(s53.mass_integral(), 1.0 / 3.0, 1e-6);
  EXPECT_NEAR(s14.mass_integral(), 1.0 / 3.0, 1e-6);
}

TEST(SedovExact, ProfilesAndScaling) {
  const double g = 5.0 / 3.0, E = 2.0, rho0 = 3.0, t = 0.05;
  const SedovSolution s(g, E, rho0);
  const double R = s.shock_radius(t);
  EXPECT_NEAR(R, s.xi0() * std::pow(E * t * t / rho0, 0.2), 1e-14);
  EXPECT_NEAR(s.shock_speed(t), 0.4 * R / t, 1e-12);
  // Strong-shock jump at the front.
  const auto front = s.at(R * (1 - 1e-9), t);
  const double D = s.shock_speed(t);
  EXPECT_NEAR(front.rho, (g + 1) / (g - 1) * rho0, 1e-6 * rho0);
  EXPECT_NEAR(front.v, 2 / (g + 1) * D, 1e-6 * D);
  EXPECT_NEAR(front.p, 2 / (g + 1) * rho0 * D * D, 1e-6 * rho0 * D * D);
  // Outside: ambient. Inside: density falls monotonically towards the centre.
  EXPECT_DOUBLE_EQ(s.at(1.01 * R, t).rho, rho0);
  double prev = front.rho;
  for (double lam = 0.95; lam > 0.05; lam -= 0.05) {
    const double r = s.at(lam * R, t).rho;
    EXPECT_LT(r, prev);
    prev = r;
  }
  // Pressure at the centre ~ 0.31 of the post-shock pressure for gamma = 5/3 (finite, nonzero).
  const double pc = s.at(1e-4 * R, t).p / front.p;
  EXPECT_GT(pc, 0.25);
  EXPECT_LT(pc, 0.45);
  // Energy in the profile equals E (numerical quadrature of the sampled solution).
  double e = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * R / n;
    const auto q = s.at(r, t);
    e += (0.5 * q.rho * q.v * q.v + q.p / (g - 1)) * 4 * M_PI * r * r * R / n;
  }
  EXPECT_NEAR(e, E, 1e-4 * E);
}
