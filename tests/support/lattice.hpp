#pragma once
// A gas-only n^3 cubic lattice in the unit box with rho = 1, total mass 1 and a given h (tests of
// the analysis that need no density solve).
#include "core/particles.hpp"

namespace isph::testsupport {

Particles unit_lattice(int n, bool periodic, double h);

}  // namespace isph::testsupport
