#pragma once
// Bit-for-bit comparison of two particle states (restart, thread-count and snapshot round-trip
// tests), driven by the particle field registry (core/particle_fields.hpp).
#include <string>

#include "core/particles.hpp"

namespace isph::testsupport {

// Bit-for-bit comparison of two particle states (restart and thread-count tests): every field of
// the registry that snapshots store (core/particle_fields.hpp: common, gas and star fields) and the
// counts per type. Empty when equal, else the first difference ("Coordinates[12].0: 0.5 !=
// 0.5000001", "star Metallicity[3]: ..."). all_fields: the derived scratch fields too.
std::string first_difference(const Particles& a, const Particles& b, bool all_fields = false);

}  // namespace isph::testsupport
