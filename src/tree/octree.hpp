#pragma once
// Octree over particles ordered along a Morton (Z-order) space-filling curve.
// One tree serves the hydro neighbour searches (gather and symmetric), the analysis (SPH
// interpolation, filters, structure-function pair searches) and, later, gravity (nodes carry
// mass moments there). The tree does not own positions: it keeps pointers to SoA coordinate
// arrays that must stay alive and unchanged until the next build()/refit().
//
// Indices returned by queries are point indices 0..n-1 of the arrays passed to build().
// Periodic dimensions use the minimum image; open dimensions have no wrap.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/vec3.hpp"

namespace isph::tree {

// Permutation that sorts points along the Morton curve of the box (periodic dims) or of their
// bounding box (open dims): new slot k holds old point perm[k]. Deterministic (ties by index).
std::vector<uint32_t> morton_order(const double* x, const double* y, const double* z,
                                   std::size_t n, const Box& box);

struct Node {
  Vec3 lo, hi;             // tight bounding box of the node's points
  uint32_t first = 0;      // first point index (points of a node are contiguous)
  uint32_t count = 0;      // number of points
  int32_t child = -1;      // index of first child node; children are contiguous; -1 for a leaf
  int32_t n_children = 0;  // number of (non-empty) children
  double r_max = 0;        // largest per-point search radius below this node (set_radii)
};

class Octree {
 public:
  // Builds over n points. For best locality the points should already be in morton_order.
  // Points in periodic dimensions must lie in [0, L).
  void build(const double* x, const double* y, const double* z, std::size_t n, const Box& box,
             int leaf_size = 12);
  // Recomputes bounding boxes (and r_max) bottom-up for moved points, keeping the topology.
  void refit();
  // Per-point search radii (e.g. zeta*h_j), stored as pointer, for symmetric queries; refits r_max.
  void set_radii(const double* r);

  // All points j with |x_j - p| < radius. Appends to out (does not clear).
  void query_radius(const Vec3& p, double radius, std::vector<uint32_t>& out) const;
  // All points j with |x_j - p| < max(radius, r_j) (needs set_radii). Appends to out.
  void query_symmetric(const Vec3& p, double radius, std::vector<uint32_t>& out) const;

  std::size_t size() const { return n_; }
  const Box& box() const { return box_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  const double* x() const { return x_; }
  const double* y() const { return y_; }
  const double* z() const { return z_; }

 private:
  const double *x_ = nullptr, *y_ = nullptr, *z_ = nullptr, *r_ = nullptr;
  std::size_t n_ = 0;
  Box box_;
  int leaf_size_ = 12;
  std::vector<Node> nodes_;
};

// Compressed neighbour lists (CSR): the neighbours of point i are
// index[offset[i] .. offset[i+1]).
struct NeighbourList {
  std::vector<uint64_t> offset;
  std::vector<uint32_t> index;
  std::span<const uint32_t> of(std::size_t i) const {
    return {index.data() + offset[i], index.data() + offset[i + 1]};
  }
  std::size_t size() const { return offset.empty() ? 0 : offset.size() - 1; }
};

// Gather lists: list k holds the points j with |x_j - x_i| < radius[i], i = targets[k]
// (targets empty: all points, k = i). OpenMP parallel; each list sorted by index, so the result
// is deterministic whatever the thread count. The point itself is included.
NeighbourList build_gather_lists(const Octree& tree, const double* radius,
                                 std::span<const uint32_t> targets = {});
// Symmetric lists: j is a neighbour of i if |x_ij| < max(radius_i, radius_j); needs
// tree.set_radii(radius) first. Same layout and ordering guarantees as build_gather_lists.
NeighbourList build_symmetric_lists(const Octree& tree, const double* radius,
                                    std::span<const uint32_t> targets = {});

}  // namespace isph::tree
