#pragma once
// The simulation domain: an axis-aligned box [0, L) per dimension, each dimension periodic or open.
#include <array>
#include <cmath>

#include "core/vec3.hpp"

namespace isph {

struct Box {
  Vec3 length{1, 1, 1};                 // side lengths L_x, L_y, L_z (periodic dims wrap on [0, L))
  std::array<bool, 3> periodic{false, false, false};

  bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }

  // Minimum-image separation r_a - r_b.
  Vec3 separation(const Vec3& a, const Vec3& b) const {
    Vec3 d = a - b;
    for (int k = 0; k < 3; ++k)
      if (periodic[k]) d[k] = nearest(d[k], length[k]);
    return d;
  }
  static double nearest(double dx, double L) {
    if (dx > 0.5 * L) return dx - L;
    if (dx < -0.5 * L) return dx + L;
    return dx;
  }
  // Wraps a coordinate back into [0, L) along periodic dimensions.
  double wrap(double x, int k) const {
    if (!periodic[k]) return x;
    const double L = length[k];
    if (x >= L) x -= L * std::floor(x / L);
    else if (x < 0) x -= L * std::floor(x / L);
    if (x >= L) x = 0;  // guard against rounding to exactly L
    return x;
  }
};

}  // namespace isph
