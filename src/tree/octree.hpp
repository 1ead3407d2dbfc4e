#pragma once
// Octree over particles ordered along a Morton (Z-order) space-filling curve.
// One tree serves the hydro neighbour searches (gather and symmetric), the analysis (SPH
// interpolation, filters, structure-function pair searches) and, later, gravity (nodes carry
// mass moments there). The tree does not own positions: it keeps pointers to SoA coordinate
// arrays that must stay alive and unchanged until the next build()/refit().
//
// Indices returned by queries are point indices 0..n-1 of the arrays passed to build().
// Periodic dimensions use the minimum image; open dimensions have no wrap.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/vec3.hpp"

namespace isph::tree {

// Permutation that sorts points along the Morton curve of the box (periodic dims) or of their
// bounding box (open dims): new slot k holds old point perm[k]. Deterministic (ties by index).
std::vector<uint32_t> morton_order(const double* x, const double* y, const double* z,
                                   std::size_t n, const Box& box);

struct ListBuilder;  // implementation detail of the neighbour-list builders (octree.cpp)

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
  // Points in periodic dimensions must lie in [0, L). Default leaf size 32 (was 12): on a lattice
  // whose spacing is not a power-of-two fraction of the box (48^3, 96^3) the octant cells hold 27
  // points, which 12 split into leaves of 1-8; the SPH searches then cost 1.5x more per particle
  // than at 64^3 (docs/BENCHMARKS.md, session 7). Neighbour sets do not depend on it.
  void build(const double* x, const double* y, const double* z, std::size_t n, const Box& box,
             int leaf_size = 32);
  // Recomputes bounding boxes (and r_max) bottom-up for moved points, keeping the topology.
  void refit();
  // How much the leaves have grown through refits since the build: their summed box edges over
  // those at the build (1 just after a build; +inf once a point wrapped across a periodic face,
  // which makes its leaf span the box). Searches cost more as it grows; a rebuild resets it.
  double leaf_growth() const {
    if (built_extent_ > 0) return leaf_extent_ / built_extent_;
    return leaf_extent_ > 0 ? std::numeric_limits<double>::infinity() : 1.0;  // leaves were points
  }
  // Per-point search radii (e.g. zeta*h_j), stored as pointer, for symmetric queries; refits r_max.
  void set_radii(const double* r);

  // Drift on demand (the simulation's individual time steps; docs/DESIGN.md). With a few per
  // cent of the gas active per step, drifting every point and refitting every node each step is
  // the O(N) work that SWIFT and GADGET-4 avoid. A lazy tree keeps each leaf's box and largest
  // radius as of the tick its points were last brought up to date, with bounds on their motion
  // since (speed per axis, growth rate of the radius, per unit of the drift clock D = int dt / a^2),
  // and widens every node's bounds by them at each tick (O(nodes), no point is touched). A search
  // that reaches a leaf first brings its points to the tick (`drift`: once per leaf and tick,
  // whichever thread gets there first, the others wait). The sets found are those of the drifted
  // positions and radii: the widened bounds only prune less.
  struct LeafMotion {
    Vec3 speed{0, 0, 0};  // max |dx_k / dD| of the points until their next drift
    double growth = 0;    // max d ln r / dD (>= 0)
  };
  struct LazyDrift {
    // Brings these points (and the radii array given to set_radii) to the current tick; points
    // already there are left alone. Called inside parallel regions: must not throw.
    std::function<void(std::span<const uint32_t>)> drift;
    std::function<LeafMotion(std::span<const uint32_t>)> motion;
  };
  // After build() and set_radii(), every point at `tick` (drift clock `clock`). build() ends it.
  void enable_lazy(LazyDrift fns, int64_t tick, double clock);
  bool lazy() const { return lazy_; }
  // A new tick: the leaves brought up to date at the last tick get their reference box, radius
  // and motion bounds from their points; every node's bounds are widened for the time since
  // its reference. leaf_growth() then measures the widened leaves (the caller rebuilds when they
  // have grown too much).
  void begin_tick(int64_t tick, double clock);
  // The radii of these points changed (the active particles' h): the copies in tree order and
  // their leaves' r_max follow (r_max only grows until the next reference; lazy trees), else
  // as set_radii(radii pointer).
  void update_radii(std::span<const uint32_t> points);
  // Brings leaf node `node` to the current tick (lazy trees; a no-op once done).
  void ensure_leaf(int32_t node) const;

  // All points j with |x_j - p| < radius. Appends to out (does not clear).
  void query_radius(const Vec3& p, double radius, std::vector<uint32_t>& out) const;
  // All points j with |x_j - p| < max(radius, r_j) (needs set_radii). Appends to out.
  void query_symmetric(const Vec3& p, double radius, std::vector<uint32_t>& out) const;

  // Allocation-free visitors (same sets as query_radius / query_symmetric, visited in tree
  // order): fn(uint32_t j, const Vec3& d, double d2) with d = x_j - p (minimum image) and
  // d2 = |d|^2. No radius check here (the caller checks radius <= max_radius()).
  template <class Fn>
  void for_each_in_radius(const Vec3& p, double radius, Fn&& fn) const;
  template <class Fn>
  void for_each_symmetric(const Vec3& p, double radius, Fn&& fn) const;
  // Largest radius allowed by the minimum image (0.5 * smallest periodic length; +inf if open).
  double max_radius() const { return max_radius_; }
  // Tree slot -> point index (identity when the points were given in Morton order).
  bool identity_order() const { return identity_; }
  bool has_radii() const { return pr_ != nullptr; }
  const double* radii() const { return r_; }  // the array given to set_radii

  std::size_t size() const { return n_; }
  const Box& box() const { return box_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  const double* x() const { return x_; }
  const double* y() const { return y_; }
  const double* z() const { return z_; }
  // Coordinates in tree-slot order (node k holds slots nodes()[k].first .. first+count) and the
  // slot -> point index map (gravity walks nodes and slots directly).
  const double* slot_x() const { return px_; }
  const double* slot_y() const { return py_; }
  const double* slot_z() const { return pz_; }
  uint32_t point_of(uint32_t slot) const { return identity_ ? slot : idx_[slot]; }

 private:
  friend struct ListBuilder;
  const double *x_ = nullptr, *y_ = nullptr, *z_ = nullptr, *r_ = nullptr;
  std::size_t n_ = 0;
  Box box_;
  int leaf_size_ = 12;
  std::vector<Node> nodes_;

  // Coordinates and radii in tree order: the caller's arrays when identity_, else copies.
  const double *px_ = nullptr, *py_ = nullptr, *pz_ = nullptr, *pr_ = nullptr;
  std::vector<double> cx_, cy_, cz_, cr_;
  std::vector<uint32_t> idx_;  // tree slot -> point index (empty when identity_)
  bool identity_ = true;
  double wl_[3] = {0, 0, 0};   // periodic length per dim (0 if open)
  double hl_[3] = {0, 0, 0};   // half periodic length (+inf if open)
  double gl_[3] = {0, 0, 0};   // periodic length for node distances (+inf if open)
  double max_radius_ = std::numeric_limits<double>::infinity();
  double leaf_extent_ = 0, built_extent_ = 0;  // summed leaf box edges: now, at the build

  // Drift on demand (enable_lazy): per node (leaves only) the reference box and radius, the
  // motion bounds and the drift clock of the reference; per leaf the tick it was last brought
  // up to date (kBusy while a thread does it).
  bool lazy_ = false;
  LazyDrift lazy_fns_;
  int64_t tick_ = 0;
  double clock_ = 0;
  std::vector<Vec3> ref_lo_, ref_hi_;
  std::vector<double> ref_r_, ref_clock_;
  std::vector<LeafMotion> motion_;
  std::unique_ptr<std::atomic<int64_t>[]> leaf_tick_;
  std::vector<uint32_t> points_;                 // slot -> point (idx_, or the identity)
  std::vector<uint32_t> slot_of_;                // point -> slot (empty when identity_)
  std::vector<int32_t> leaf_of_slot_;            // slot -> its leaf node
  static constexpr int64_t kBusy = std::numeric_limits<int64_t>::min();
  void bring_up_to_date(int32_t node) const;
  void reference_leaf(int32_t node);
  // The internal nodes' boxes and / or r_max from their children's (a bottom-up sweep).
  void internal_from_children(bool boxes, bool radii);

  void copy_to_tree_order();
  void refit_bounds();
  void refit_radii();
  // Squared minimum-image distance from p to the AABB of node nd.
  double node_dist2(const Node& nd, const Vec3& p) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double a = nd.lo[k] - p[k], b = p[k] - nd.hi[k];
      double d = std::min(std::max(a, b), gl_[k] + std::min(a, b));
      d = std::max(d, 0.0);
      s += d * d;
    }
    return s;
  }
  double wrap_sep(double d, int k) const {
    d = d > hl_[k] ? d - wl_[k] : d;
    return d < -hl_[k] ? d + wl_[k] : d;
  }
  template <bool Sym, class Fn>
  void visit(const Vec3& p, double radius, Fn&& fn) const;
};

inline void Octree::ensure_leaf(int32_t node) const {
  if (leaf_tick_[std::size_t(node)].load(std::memory_order_acquire) != tick_) bring_up_to_date(node);
}

template <bool Sym, class Fn>
void Octree::visit(const Vec3& p, double radius, Fn&& fn) const {
  if (nodes_.empty()) return;
  const double r2 = radius * radius;
  int32_t stack[512];
  int sp = 0;
  stack[sp++] = 0;
  const Node* nodes = nodes_.data();
  while (sp > 0) {
    const Node& nd = nodes[stack[--sp]];
    const double nr = Sym ? std::max(radius, nd.r_max) : radius;
    if (node_dist2(nd, p) >= nr * nr) continue;
    if (nd.child < 0) {
      if (lazy_) ensure_leaf(int32_t(&nd - nodes));
      const uint32_t e = nd.first + nd.count;
      for (uint32_t k = nd.first; k < e; ++k) {
        const Vec3 d{wrap_sep(px_[k] - p.x, 0), wrap_sep(py_[k] - p.y, 1),
                     wrap_sep(pz_[k] - p.z, 2)};
        const double d2 = d.x * d.x + d.y * d.y + d.z * d.z;
        double lim2 = r2;
        if constexpr (Sym) {
          const double rr = std::max(radius, pr_[k]);
          lim2 = rr * rr;
        }
        if (d2 < lim2) fn(identity_ ? k : idx_[k], d, d2);
      }
    } else {
      for (int32_t c = nd.n_children - 1; c >= 0; --c) stack[sp++] = nd.child + c;
    }
  }
}

template <class Fn>
void Octree::for_each_in_radius(const Vec3& p, double radius, Fn&& fn) const {
  visit<false>(p, radius, fn);
}
template <class Fn>
void Octree::for_each_symmetric(const Vec3& p, double radius, Fn&& fn) const {
  visit<true>(p, radius, fn);
}

struct ListBuffers;  // the builders' per-chunk output buffers (octree.cpp)
struct ListBuffersDeleter {
  void operator()(ListBuffers* b) const;
};

// Compressed neighbour lists (CSR): the neighbours of point i are
// index[offset[i] .. offset[i+1]).
struct NeighbourList {
  std::vector<uint64_t> offset;
  std::vector<uint32_t> index;
  // The builders write each chunk of targets into a buffer of its own, then pack them into
  // `index`. A list rebuilt every step keeps those buffers (up to kKeptBufferBytes), so that it
  // does not fault in fresh pages at every build (4% of a full ISPH step, perf). Not part of the
  // list's value: a copy starts without them.
  struct Scratch {
    std::unique_ptr<ListBuffers, ListBuffersDeleter> p;
    Scratch() = default;
    Scratch(const Scratch&) {}
    Scratch& operator=(const Scratch&) { return *this; }
    Scratch(Scratch&&) noexcept = default;
    Scratch& operator=(Scratch&&) noexcept = default;
  } scratch;
  static constexpr std::size_t kKeptBufferBytes = std::size_t(1) << 30;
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
// The same, written into `out` (its previous contents replaced): a caller that builds lists every
// step keeps one NeighbourList per use and so reuses its storage (a fresh list of a few MB per
// step costs its page faults and zero-fill: ~5% of an individual-step Sedov run, perf).
void build_gather_lists(const Octree& tree, const double* radius, std::span<const uint32_t> targets,
                        NeighbourList& out);
void build_symmetric_lists(const Octree& tree, const double* radius, std::span<const uint32_t> targets,
                           NeighbourList& out);

// The gather sets of build_gather_lists without storing them: fn(k, nbrs) is called once for
// every k in [0, targets.size()) (targets empty: every point) with nbrs = the points j with
// |x_j - x_i| < radius[i], i = targets[k], sorted by index (the same set and order as
// build_gather_lists). Runs its own OpenMP loop over groups of nearby targets (one tree walk per
// group); fn is called concurrently from several threads and must only write per-k results.
// The symmetric lists within radius (|x_ij| < max(radius_i, radius_j)) cut out of candidate
// lists that contain them (list k for targets[k]; targets empty: every point), e.g. the lists of
// a symmetric search with radii that bound these from above. Same minimum image and test as the
// tree searches; the order of each list is kept.
NeighbourList restrict_symmetric_lists(const Octree& tree, const NeighbourList& candidates,
                                       const double* radius, std::span<const uint32_t> targets);
void restrict_symmetric_lists(const Octree& tree, const NeighbourList& candidates, const double* radius,
                              std::span<const uint32_t> targets, NeighbourList& out);  // out != candidates

using GatherVisitor = std::function<void(std::size_t k, std::span<const uint32_t> nbrs)>;
void for_each_gather_list(const Octree& tree, const double* radius,
                          std::span<const uint32_t> targets, const GatherVisitor& fn);

}  // namespace isph::tree
