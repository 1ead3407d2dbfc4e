#pragma once
// 63-bit Morton keys (21 bits per dimension) for the octree.
#include <cstddef>
#include <cstdint>

#include "core/box.hpp"

namespace isph::tree::morton {

inline constexpr int kBits = 21;                      // bits per dimension
inline constexpr uint32_t kCells = 1u << kBits;       // cells per dimension at the finest level

// Spreads the low 21 bits of v so that bit b moves to bit 3b.
constexpr uint64_t spread3(uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}
constexpr uint64_t encode(uint32_t ix, uint32_t iy, uint32_t iz) {
  return spread3(ix) | (spread3(iy) << 1) | (spread3(iz) << 2);
}

// Maps positions to integer cells: periodic dims are normalised on [0, L), open dims on the
// points' bounding box; one common scale for all dims so that the cells are cubes.
struct Frame {
  double origin[3] = {0, 0, 0};
  double scale = 0;  // cells per unit length

  static Frame make(const double* x, const double* y, const double* z, std::size_t n,
                    const Box& box);
  uint32_t cell(double v, int k) const {
    const double c = (v - origin[k]) * scale;
    if (!(c >= 0)) return 0;  // also catches NaN
    if (c >= double(kCells - 1)) return kCells - 1;
    return uint32_t(c);
  }
  uint64_t key(double px, double py, double pz) const {
    return encode(cell(px, 0), cell(py, 1), cell(pz, 2));
  }
};

}  // namespace isph::tree::morton
