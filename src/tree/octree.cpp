// Octree over Morton-ordered points: build, refit, radius and symmetric queries, CSR lists.
#include "tree/octree.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/error.hpp"
#include "tree/morton.hpp"

namespace isph::tree {

namespace morton {

Frame Frame::make(const double* x, const double* y, const double* z, std::size_t n,
                  const Box& box) {
  Frame f;
  const double* c[3] = {x, y, z};
  double ext[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    if (box.periodic[k]) {
      f.origin[k] = 0;
      ext[k] = box.length[k];
      continue;
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    const double* v = c[k];
#pragma omp parallel for reduction(min : lo) reduction(max : hi) if (n > 65536)
    for (std::size_t i = 0; i < n; ++i) {
      lo = std::min(lo, v[i]);
      hi = std::max(hi, v[i]);
    }
    if (n == 0 || !(lo <= hi)) lo = hi = 0;
    f.origin[k] = lo;
    ext[k] = hi - lo;
  }
  const double e = std::max({ext[0], ext[1], ext[2]});
  f.scale = (e > 0 && std::isfinite(e)) ? double(kCells) / e : 0.0;
  return f;
}

}  // namespace morton

namespace {

std::vector<uint64_t> compute_keys(const double* x, const double* y, const double* z,
                                   std::size_t n, const Box& box) {
  const morton::Frame f = morton::Frame::make(x, y, z, n, box);
  std::vector<uint64_t> key(n);
#pragma omp parallel for schedule(static) if (n > 16384)
  for (std::size_t i = 0; i < n; ++i) key[i] = f.key(x[i], y[i], z[i]);
  return key;
}

// Sorts (key, index) pairs; parallel: sorted chunks merged pairwise. Deterministic because
// (key, index) pairs are all distinct, so the sorted sequence is unique.
void sort_pairs(std::vector<std::pair<uint64_t, uint32_t>>& kv) {
  const std::size_t n = kv.size();
  const int nt = omp_get_max_threads();
  if (nt <= 1 || n < 65536) {
    std::sort(kv.begin(), kv.end());
    return;
  }
  int nc = 1;
  while (nc < nt) nc *= 2;
  std::vector<std::size_t> b(nc + 1);
  for (int c = 0; c <= nc; ++c) b[c] = n * std::size_t(c) / std::size_t(nc);
#pragma omp parallel for schedule(dynamic, 1)
  for (int c = 0; c < nc; ++c) std::sort(kv.begin() + b[c], kv.begin() + b[c + 1]);
  for (int w = 1; w < nc; w *= 2) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int c = 0; c < nc; c += 2 * w)
      std::inplace_merge(kv.begin() + b[c], kv.begin() + b[c + w], kv.begin() + b[c + 2 * w]);
  }
}

}  // namespace

std::vector<uint32_t> morton_order(const double* x, const double* y, const double* z,
                                   std::size_t n, const Box& box) {
  if (n > std::size_t(std::numeric_limits<uint32_t>::max()))
    throw Error("morton_order: too many points (" + std::to_string(n) + ")");
  const std::vector<uint64_t> key = compute_keys(x, y, z, n, box);
  std::vector<std::pair<uint64_t, uint32_t>> kv(n);
#pragma omp parallel for schedule(static) if (n > 16384)
  for (std::size_t i = 0; i < n; ++i) kv[i] = {key[i], uint32_t(i)};
  sort_pairs(kv);
  std::vector<uint32_t> perm(n);
#pragma omp parallel for schedule(static) if (n > 16384)
  for (std::size_t i = 0; i < n; ++i) perm[i] = kv[i].second;
  return perm;
}

// ---------------------------------------------------------------------------------------------

void Octree::build(const double* x, const double* y, const double* z, std::size_t n,
                   const Box& box, int leaf_size) {
  if (n > std::size_t(std::numeric_limits<uint32_t>::max()))
    throw Error("Octree::build: too many points (" + std::to_string(n) + ")");
  x_ = x;
  y_ = y;
  z_ = z;
  r_ = nullptr;
  pr_ = nullptr;
  n_ = n;
  box_ = box;
  leaf_size_ = std::max(1, leaf_size);
  nodes_.clear();
  idx_.clear();
  cx_.clear();
  cy_.clear();
  cz_.clear();
  cr_.clear();
  identity_ = true;
  max_radius_ = std::numeric_limits<double>::infinity();
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const bool per = box.periodic[k];
    if (per && !(box.length[k] > 0))
      throw Error("Octree::build: periodic dimension " + std::to_string(k) +
                  " needs a positive length");
    wl_[k] = per ? box.length[k] : 0.0;
    hl_[k] = per ? 0.5 * box.length[k] : inf;
    gl_[k] = per ? box.length[k] : inf;
    if (per) max_radius_ = std::min(max_radius_, 0.5 * box.length[k]);
  }
  px_ = x;
  py_ = y;
  pz_ = z;
  if (n == 0) return;

  std::vector<uint64_t> key = compute_keys(x, y, z, n, box);
  if (!std::is_sorted(key.begin(), key.end())) {
    std::vector<std::pair<uint64_t, uint32_t>> kv(n);
#pragma omp parallel for schedule(static) if (n > 16384)
    for (std::size_t i = 0; i < n; ++i) kv[i] = {key[i], uint32_t(i)};
    sort_pairs(kv);
    idx_.resize(n);
#pragma omp parallel for schedule(static) if (n > 16384)
    for (std::size_t i = 0; i < n; ++i) {
      key[i] = kv[i].first;
      idx_[i] = kv[i].second;
    }
    identity_ = false;
  }
  copy_to_tree_order();

  // Top-down split by the next 3 key bits; a level where all points share one octant is skipped
  // (no single-child chains). Points with identical keys below level 21 form one big leaf.
  nodes_.reserve(2 * (n / std::size_t(leaf_size_)) + 16);
  nodes_.push_back(Node{});
  nodes_[0].first = 0;
  nodes_[0].count = uint32_t(n);
  const uint64_t* kp = key.data();
  struct Item {
    int32_t node;
    int level;
  };
  std::vector<Item> work;
  work.push_back({0, 0});
  while (!work.empty()) {
    Item it = work.back();
    work.pop_back();
    const uint32_t first = nodes_[it.node].first, count = nodes_[it.node].count;
    int level = it.level;
    uint32_t bnd[9];
    int nonempty = 0;
    while (count > uint32_t(leaf_size_) && level < morton::kBits) {
      const int shift = 3 * (morton::kBits - 1 - level);
      const uint64_t* b = kp + first;
      const uint64_t* e = kp + first + count;
      bnd[0] = first;
      nonempty = 0;
      for (int o = 0; o < 8; ++o) {
        const uint64_t* q = (o == 7) ? e : std::partition_point(b, e, [&](uint64_t k) {
          return int((k >> shift) & 7u) <= o;
        });
        bnd[o + 1] = uint32_t(q - kp);
        if (bnd[o + 1] > bnd[o]) ++nonempty;
        b = q;
      }
      if (nonempty > 1) break;
      ++level;
    }
    if (count <= uint32_t(leaf_size_) || level >= morton::kBits) continue;  // leaf
    const int32_t c0 = int32_t(nodes_.size());
    nodes_[it.node].child = c0;
    nodes_[it.node].n_children = nonempty;
    int32_t c = c0;
    for (int o = 0; o < 8; ++o) {
      if (bnd[o + 1] == bnd[o]) continue;
      Node ch;
      ch.first = bnd[o];
      ch.count = bnd[o + 1] - bnd[o];
      nodes_.push_back(ch);
      ++c;
    }
    // Push in reverse so that the tree is built depth-first in key order (cache friendly).
    for (int32_t j = c - 1; j >= c0; --j) work.push_back({j, level + 1});
  }
  refit_bounds();
}

void Octree::copy_to_tree_order() {
  if (identity_) {
    px_ = x_;
    py_ = y_;
    pz_ = z_;
    return;
  }
  cx_.resize(n_);
  cy_.resize(n_);
  cz_.resize(n_);
#pragma omp parallel for schedule(static) if (n_ > 16384)
  for (std::size_t k = 0; k < n_; ++k) {
    const uint32_t i = idx_[k];
    cx_[k] = x_[i];
    cy_[k] = y_[i];
    cz_[k] = z_[i];
  }
  px_ = cx_.data();
  py_ = cy_.data();
  pz_ = cz_.data();
}

void Octree::refit_bounds() {
  const int64_t nn = int64_t(nodes_.size());
  Node* nd = nodes_.data();
#pragma omp parallel for schedule(static) if (nn > 4096)
  for (int64_t a = 0; a < nn; ++a) {
    Node& q = nd[a];
    if (q.child >= 0) continue;
    double lx = px_[q.first], hx = lx, ly = py_[q.first], hy = ly, lz = pz_[q.first], hz = lz;
    for (uint32_t k = q.first + 1; k < q.first + q.count; ++k) {
      lx = std::min(lx, px_[k]);
      hx = std::max(hx, px_[k]);
      ly = std::min(ly, py_[k]);
      hy = std::max(hy, py_[k]);
      lz = std::min(lz, pz_[k]);
      hz = std::max(hz, pz_[k]);
    }
    q.lo = {lx, ly, lz};
    q.hi = {hx, hy, hz};
  }
  // Children have larger indices than their parent: a reverse sweep is bottom-up.
  for (int64_t a = nn - 1; a >= 0; --a) {
    Node& q = nd[a];
    if (q.child < 0) continue;
    Vec3 lo = nd[q.child].lo, hi = nd[q.child].hi;
    for (int32_t c = 1; c < q.n_children; ++c) {
      const Node& ch = nd[q.child + c];
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], ch.lo[k]);
        hi[k] = std::max(hi[k], ch.hi[k]);
      }
    }
    q.lo = lo;
    q.hi = hi;
  }
}

void Octree::refit_radii() {
  if (r_ == nullptr) {
    pr_ = nullptr;
    for (Node& q : nodes_) q.r_max = 0;
    return;
  }
  if (identity_) {
    pr_ = r_;
  } else {
    cr_.resize(n_);
#pragma omp parallel for schedule(static) if (n_ > 16384)
    for (std::size_t k = 0; k < n_; ++k) cr_[k] = r_[idx_[k]];
    pr_ = cr_.data();
  }
  const int64_t nn = int64_t(nodes_.size());
  Node* nd = nodes_.data();
#pragma omp parallel for schedule(static) if (nn > 4096)
  for (int64_t a = 0; a < nn; ++a) {
    Node& q = nd[a];
    if (q.child >= 0) continue;
    double m = pr_[q.first];
    for (uint32_t k = q.first + 1; k < q.first + q.count; ++k) m = std::max(m, pr_[k]);
    q.r_max = m;
  }
  for (int64_t a = nn - 1; a >= 0; --a) {
    Node& q = nd[a];
    if (q.child < 0) continue;
    double m = nd[q.child].r_max;
    for (int32_t c = 1; c < q.n_children; ++c) m = std::max(m, nd[q.child + c].r_max);
    q.r_max = m;
  }
}

void Octree::refit() {
  copy_to_tree_order();
  if (!nodes_.empty()) refit_bounds();
  if (r_ != nullptr) refit_radii();
}

void Octree::set_radii(const double* r) {
  r_ = r;
  refit_radii();
}

namespace {
[[noreturn]] void radius_error(const char* where, double r, double rmax) {
  throw Error(std::string(where) + ": search radius " + std::to_string(r) +
              " exceeds half the smallest periodic box length (" + std::to_string(rmax) +
              "); the minimum image would be ambiguous");
}
}  // namespace

void Octree::query_radius(const Vec3& p, double radius, std::vector<uint32_t>& out) const {
  if (!(radius <= max_radius_)) radius_error("Octree::query_radius", radius, max_radius_);
  const std::size_t s = out.size();
  for_each_in_radius(p, radius, [&](uint32_t j, const Vec3&, double) { out.push_back(j); });
  if (!identity_) std::sort(out.begin() + std::ptrdiff_t(s), out.end());
}

void Octree::query_symmetric(const Vec3& p, double radius, std::vector<uint32_t>& out) const {
  if (n_ == 0) return;
  if (pr_ == nullptr) throw Error("Octree::query_symmetric: set_radii() was not called");
  const double rr = std::max(radius, nodes_[0].r_max);
  if (!(rr <= max_radius_)) radius_error("Octree::query_symmetric", rr, max_radius_);
  const std::size_t s = out.size();
  for_each_symmetric(p, radius, [&](uint32_t j, const Vec3&, double) { out.push_back(j); });
  if (!identity_) std::sort(out.begin() + std::ptrdiff_t(s), out.end());
}

// ---------------------------------------------------------------------------------------------

namespace {

template <bool Sym>
NeighbourList build_lists(const Octree& tree, const double* radius,
                          std::span<const uint32_t> targets) {
  const std::size_t n = tree.size();
  const bool all = targets.empty();
  const std::size_t m = all ? n : targets.size();
  NeighbourList nl;
  nl.offset.assign(m + 1, 0);
  if (m == 0) return nl;
  if (Sym && tree.nodes().empty()) return nl;
  // Validate every radius before the parallel region (no exceptions inside it).
  const char* where = Sym ? "build_symmetric_lists" : "build_gather_lists";
  const double lim = tree.max_radius();
  std::size_t bad_target = 0, bad_radius = 0;
#pragma omp parallel for reduction(+ : bad_target, bad_radius) if (m > 16384)
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = all ? k : targets[k];
    if (i >= n) {
      ++bad_target;
      continue;
    }
    if (!(radius[i] <= lim)) ++bad_radius;  // also NaN
  }
  if (bad_target) throw Error(std::string(where) + ": target index out of range");
  if (bad_radius || (Sym && !(tree.nodes()[0].r_max <= lim))) {
    double r = Sym ? tree.nodes()[0].r_max : 0;
    for (std::size_t k = 0; k < m; ++k) r = std::max(r, radius[all ? k : targets[k]]);
    radius_error(where, r, lim);
  }

  const double *x = tree.x(), *y = tree.y(), *z = tree.z();
  const bool sorted = tree.identity_order();
  constexpr std::size_t kChunk = 512;
  const std::size_t nchunk = (m + kChunk - 1) / kChunk;
  std::vector<std::vector<uint32_t>> part(nchunk);
  uint64_t* cnt = nl.offset.data() + 1;
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t c = 0; c < nchunk; ++c) {
    std::vector<uint32_t>& out = part[c];
    const std::size_t k0 = c * kChunk, k1 = std::min(m, k0 + kChunk);
    out.reserve((k1 - k0) * 64);
    for (std::size_t k = k0; k < k1; ++k) {
      const std::size_t i = all ? k : targets[k];
      const Vec3 p{x[i], y[i], z[i]};
      const std::size_t s = out.size();
      auto push = [&](uint32_t j, const Vec3&, double) { out.push_back(j); };
      if constexpr (Sym) tree.for_each_symmetric(p, radius[i], push);
      else tree.for_each_in_radius(p, radius[i], push);
      if (!sorted) std::sort(out.begin() + std::ptrdiff_t(s), out.end());
      cnt[k] = out.size() - s;
    }
  }
  for (std::size_t k = 0; k < m; ++k) nl.offset[k + 1] += nl.offset[k];
  nl.index.resize(nl.offset[m]);
#pragma omp parallel for schedule(dynamic, 4)
  for (std::size_t c = 0; c < nchunk; ++c)
    std::copy(part[c].begin(), part[c].end(), nl.index.begin() + std::ptrdiff_t(nl.offset[c * kChunk]));
  return nl;
}

}  // namespace

NeighbourList build_gather_lists(const Octree& tree, const double* radius,
                                 std::span<const uint32_t> targets) {
  return build_lists<false>(tree, radius, targets);
}

NeighbourList build_symmetric_lists(const Octree& tree, const double* radius,
                                    std::span<const uint32_t> targets) {
  if (tree.size() > 0 && !tree.has_radii())
    throw Error("build_symmetric_lists: call tree.set_radii(radius) first");
  return build_lists<true>(tree, radius, targets);
}

}  // namespace isph::tree
