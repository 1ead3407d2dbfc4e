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

// Largest differences of two runs of the same particles that should agree to rounding (the
// particles matched by id: a Morton reorder may break ties differently once positions differ
// in the last bits). Positions by the minimum image; v relative to the largest |v| of b;
// entropy and h of the gas relative to b's.
struct StateDifference {
  double dx = 0, dv = 0, v_max = 0, entropy = 0, h = 0;
};
StateDifference difference_by_id(const Particles& a, const Particles& b);

}  // namespace isph::testsupport
