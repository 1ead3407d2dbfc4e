#include "support/lattice.hpp"

namespace isph::testsupport {

Particles unit_lattice(int n, bool periodic, double h) {
  Particles p;
  const std::size_t N = std::size_t(n) * n * n;
  p.resize({N, 0, 0, 0, 0, 0});
  p.box.length = {1, 1, 1};
  p.box.periodic = {periodic, periodic, periodic};
  std::size_t q = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++q) {
        p.x[q] = double(i) / n;
        p.y[q] = double(j) / n;
        p.z[q] = double(k) / n;
        p.mass[q] = 1.0 / double(N);
        p.gas.rho[q] = 1.0;
        p.gas.h[q] = h;
      }
  return p;
}

}  // namespace isph::testsupport
