#pragma once
// Tree gravity (Barnes & Hut 1986) on the engine's octree (tree::Octree): per-node multipoles
// (mass, centre of mass, second moments, largest softening) in arrays indexed like
// tree.nodes(), monopole + quadrupole, two opening criteria:
//  - geometric (Barnes & Hut): open if l > theta r (used when no previous acceleration exists);
//  - relative (GADGET-2, Springel 2005, eq. 18): accept if G M / r^2 (l / r)^2 <= alpha |a_old|;
//    optionally also accept what the geometric test l < theta_accept r accepts, which bounds the
//    cost by that geometric walk's where |a_old| is tiny (the peculiar accelerations of a
//    vacuum-boundary zoom at high z) and leaves the relative criterion in charge where forces are
//    strong (the cluster at late times);
// and, whatever the criterion, a node is opened when the target lies inside the node's box
// enlarged by 0.6 l about its centre (GADGET-2's guard against large nodes with a distant centre
// of mass), and when r < 2.8 max(eps_target, eps_max of the node) (inside the softening the
// multipole expansion of the softened kernel would be wrong). Particle-particle terms use the
// spline-softened kernel with pair softening max(eps_i, eps_j) (softening.hpp).
//
// Periodic boxes (TreePM short range, Springel 2005, eqs. 19-21): with r_s > 0 every term is
// multiplied by the short-range truncation, potential erfc(r / 2 r_s) / r, force factor
// erfc(r / 2 r_s) + r / (r_s sqrt(pi)) exp(-r^2 / 4 r_s^2); nodes farther than r_cut (box
// distance, minimum image) are skipped. The quadrupole term uses the exact second-order Taylor
// expansion of the truncated kernel, which is why the nodes keep the full second-moment tensor
// S = sum m s s^T (the traceless quadrupole is Q = 3 S - tr(S) I; for the Newtonian kernel only
// Q enters).
//
// The walk is per group of targets (Barnes 1990's grouping, as in Bonsai and PKDGRAV): targets
// are sorted into tree-slot order and cut into groups below nodes of at most 64 targets and 512
// points (TreeParams::group_targets / group_points); one walk
// per group applies the criteria above to the group's bounding box (the distance from a node to
// the box, never larger than to any of its targets; the relative criterion with the group's
// smallest |a_old|), so every node a group accepts is one each of its targets would accept on
// its own, and the resulting lists of nodes and particles are evaluated for each target in
// vectorised loops. Groups depend only on the tree and the target set, and each group's result
// on nothing else: the same numbers whatever the thread count. Accelerations are -grad Phi with
// the G given in TreeParams (comoving runs pass G and scale the result themselves).
#include <cstdint>
#include <span>
#include <vector>

#include "core/vec3.hpp"
#include "gravity/kernels.hpp"
#include "tree/octree.hpp"

namespace isph::gravity {

enum class Opening { Geometric, Relative };

struct TreeParams {
  Opening opening = Opening::Relative;
  double alpha = 0.005;    // relative criterion tolerance
  double theta = 0.7;      // geometric opening angle
  double theta_accept = 0; // relative: also accept nodes with l < theta_accept r (0: off)
  bool quadrupole = true;  // include the second-order terms of accepted nodes
  // The interaction lists of a target group evaluated in single precision (8 lanes of AVX2, not
  // 4), with coordinates relative to the group's centre, as SWIFT evaluates gravity: float
  // rounding adds ~1e-6 relative to each acceleration, far below the opening criterion's 1e-3
  // to 1e-2. Open boxes without TreePM only (elsewhere the double path is taken).
  bool single_precision = true;
  double G = 1;
  // TreePM short range: r_s > 0 enables the erfc truncation and the cutoff r_cut.
  double r_split = 0;
  double r_cut = 0;
  // Target groups: the walk descends from the root into a node while it holds more than
  // group_targets targets or more than group_points points (of all sources). Until session 17
  // groups were nodes of <= 32 points: with the sparse active sets of individual time steps
  // (a zoom's few % of the particles) that made ~5 targets per walk. At equal opening criterion,
  // 64 / 512 costs 0.85-0.92x per target there at a quarter to three quarters of the
  // 99th-percentile error, and 0.93x with every particle a target (bench_gravity_zoom, bench_gravity;
  // docs/BENCHMARKS.md "Session 17").
  uint32_t group_targets = 64;
  uint32_t group_points = 512;
};

struct NodeMoments {
  double mass = 0;
  Vec3 com{};
  double s[6] = {0, 0, 0, 0, 0, 0};  // second moments about com: xx, xy, xz, yy, yz, zz
  double eps_max = 0;                // largest softening below the node
  double len = 0;                    // largest side of the node's (tight) bounding box
  Vec3 centre{};                     // centre of the bounding box
};

class TreeGravity {
 public:
  // Computes the node moments bottom-up for the masses and softenings (indexed by point, like
  // the arrays the tree was built over). The tree and the arrays must outlive evaluate().
  void set_sources(const tree::Octree& tree, const double* mass, const double* softening);

  // Acceleration and potential at the given target points (point indices of the tree), from
  // all sources except the target itself. a_old (per point, may be null): |a| of the previous
  // step for the relative criterion; where it is null or 0 the geometric criterion is used.
  // acc[k], pot[k] belong to targets[k] (overwritten). Returns the number of interactions
  // (node + particle terms), a measure of cost.
  uint64_t evaluate(std::span<const uint32_t> targets, const double* a_old, const TreeParams& par,
                    Vec3* acc, double* pot) const;

  const std::vector<NodeMoments>& moments() const { return mom_; }

 private:
  const tree::Octree* tree_ = nullptr;
  const double* mass_ = nullptr;
  const double* eps_ = nullptr;
  std::vector<NodeMoments> mom_;
  std::vector<double> slot_mass_, slot_eps_;  // masses and softenings in tree-slot order
  std::vector<uint32_t> slot_of_;             // point -> tree slot
  mutable detail::TruncationTable table_;      // TreePM truncation (built before the parallel walk)
};

// Reference: direct O(N T) summation with the same softened kernel (open boundaries, or the
// minimum image plus truncation when par.r_split > 0). For tests.
void direct_summation(const double* x, const double* y, const double* z, const double* mass,
                      const double* softening, std::size_t n, const Box& box,
                      std::span<const uint32_t> targets, const TreeParams& par, Vec3* acc,
                      double* pot);

}  // namespace isph::gravity
