// External static potentials: g = -grad Phi (finite differences), the enclosed masses against
// their closed forms, and the NFW normalisation M(<r200) = M200.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "external/potentials.hpp"

using namespace isph;
using namespace isph::external;

namespace {
Potential make(PotentialKind k) {
  Potential p;
  p.kind = k;
  p.G = 1.3;
  p.mass = 2.5;
  p.scale = 0.7;
  p.concentration = 6;
  p.softening = 0.05;
  p.center = {0.1, -0.2, 0.3};
  return p;
}
}  // namespace

TEST(Potentials, AccelerationIsMinusGradientOfPhi) {
  for (auto k : {PotentialKind::PointMass, PotentialKind::Plummer, PotentialKind::NFW, PotentialKind::Hernquist}) {
    const Potential p = make(k);
    for (const Vec3 x : {Vec3{1.0, 0.5, -0.3}, Vec3{0.2, -0.1, 0.35}, Vec3{5.0, 3.0, 2.0}}) {
      const double e = 1e-6;
      Vec3 fd;
      for (int c = 0; c < 3; ++c) {
        Vec3 a = x, b = x;
        a[c] += e;
        b[c] -= e;
        fd[c] = -(p.phi(a) - p.phi(b)) / (2 * e);
      }
      const Vec3 g = p.acceleration(x);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(g[c], fd[c], 1e-6 * (1 + norm(fd))) << int(k);
    }
  }
}

TEST(Potentials, EnclosedMasses) {
  const Potential h = make(PotentialKind::Hernquist);
  EXPECT_NEAR(h.enclosed_mass(0.7), 2.5 / 4, 1e-12);  // M r^2 / (r + a)^2 at r = a
  const Potential pl = make(PotentialKind::Plummer);
  EXPECT_NEAR(pl.enclosed_mass(0.7), 2.5 / std::pow(2.0, 1.5), 1e-12);
  const Potential n = make(PotentialKind::NFW);
  EXPECT_NEAR(n.enclosed_mass(n.concentration * n.scale), n.mass, 1e-12);  // M(<r200) = M200
  // NFW density from dM/dr matches rho_s / (x (1+x)^2).
  const double r = 0.9, e = 1e-6, x = r / n.scale;
  const double rho = (n.enclosed_mass(r + e) - n.enclosed_mass(r - e)) / (2 * e) / (4 * std::numbers::pi * r * r);
  EXPECT_NEAR(rho, n.nfw_rho_s() / (x * (1 + x) * (1 + x)), 1e-6 * rho);
  EXPECT_FALSE(make(PotentialKind::None).active());
  EXPECT_TRUE(std::isinf(make(PotentialKind::None).timestep({1, 1, 1})));
}

TEST(Potentials, TimestepIsAFractionOfTheDynamicalTime) {
  Potential p = make(PotentialKind::PointMass);
  p.softening = 0;
  const double r = 2.0;
  EXPECT_NEAR(p.timestep({p.center.x + r, p.center.y, p.center.z}),
              p.timestep_eta * std::sqrt(r * r * r / (p.G * p.mass)), 1e-12);
}
