// Shock finder of Appendix A on a Mach 10 planar shock run with the engine (support/shock_tube.hpp):
// the leading-edge median Mach number within 15% (about 100 s on 2 cores, hence `make validate`).
#include <gtest/gtest.h>

#include "support/shock_tube.hpp"

TEST(ValidateShockFinder, Mach10) { expect_mach(10.0, "shock_m10"); }
