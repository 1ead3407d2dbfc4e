#pragma once
// Brute-force O(N^2) neighbour search for tests: same semantics and CSR layout as
// tree::build_gather_lists / build_symmetric_lists / Octree::query_radius (minimum image in
// periodic dimensions, strict '<', the point itself included, each list sorted by index).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/vec3.hpp"
#include "tree/octree.hpp"

namespace isph::test {

// Appends all j with |x_j - p| < radius.
void brute_query(const double* x, const double* y, const double* z, std::size_t n, const Box& box,
                 const Vec3& p, double radius, std::vector<uint32_t>& out);

// List k: j with |x_j - x_i| < radius[i], i = targets[k] (targets empty: all points).
tree::NeighbourList brute_gather_lists(const double* x, const double* y, const double* z,
                                       std::size_t n, const Box& box, const double* radius,
                                       std::span<const uint32_t> targets = {});
// List k: j with |x_j - x_i| < max(radius[i], radius[j]).
tree::NeighbourList brute_symmetric_lists(const double* x, const double* y, const double* z,
                                          std::size_t n, const Box& box, const double* radius,
                                          std::span<const uint32_t> targets = {});

}  // namespace isph::test
