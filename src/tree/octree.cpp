// Octree over Morton-ordered points: build, refit, radius and symmetric queries, CSR lists.
#include "tree/octree.hpp"

#include <omp.h>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>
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
  lazy_ = false;
  lazy_fns_ = {};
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
  built_extent_ = leaf_extent_;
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
  // The quality measure (leaf_growth): the summed edge lengths of the leaf boxes; a leaf wider
  // than half a periodic length holds a point that wrapped to the far side of the box.
  double ext = 0;
  bool wrapped = false;
#pragma omp parallel for schedule(static) if (nn > 4096) reduction(+ : ext) reduction(|| : wrapped)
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
    ext += (hx - lx) + (hy - ly) + (hz - lz);
    wrapped = wrapped || hx - lx > hl_[0] || hy - ly > hl_[1] || hz - lz > hl_[2];
  }
  leaf_extent_ = wrapped ? std::numeric_limits<double>::infinity() : ext;
  internal_from_children(true, false);
}

void Octree::internal_from_children(bool boxes, bool radii) {
  // Children have larger indices than their parent: a reverse sweep is bottom-up.
  Node* nd = nodes_.data();
  for (int64_t a = int64_t(nodes_.size()) - 1; a >= 0; --a) {
    Node& q = nd[a];
    if (q.child < 0) continue;
    const Node* ch = nd + q.child;
    if (boxes) {
      Vec3 lo = ch[0].lo, hi = ch[0].hi;
      for (int32_t c = 1; c < q.n_children; ++c)
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], ch[c].lo[k]);
          hi[k] = std::max(hi[k], ch[c].hi[k]);
        }
      q.lo = lo;
      q.hi = hi;
    }
    if (radii) {
      double m = ch[0].r_max;
      for (int32_t c = 1; c < q.n_children; ++c) m = std::max(m, ch[c].r_max);
      q.r_max = m;
    }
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
  internal_from_children(false, true);
}

void Octree::refit() {
  // A tree that drifts on demand holds points at different ticks: its bounds come from
  // begin_tick, and a refit over the stale points would understate them.
  if (lazy_) throw Error("Octree::refit: the tree drifts on demand (begin_tick; rebuild to refit)");
  copy_to_tree_order();
  if (!nodes_.empty()) refit_bounds();
  if (r_ != nullptr) refit_radii();
}

void Octree::set_radii(const double* r) {
  if (lazy_) throw Error("Octree::set_radii: the tree drifts on demand (update_radii for changed points)");
  r_ = r;
  refit_radii();
}

// ---------------------------------------------------------------------------------------------
// Drift on demand (octree.hpp, enable_lazy).

void Octree::enable_lazy(LazyDrift fns, int64_t tick, double clock) {
  if (!fns.drift || !fns.motion) throw Error("Octree::enable_lazy: both the drift and the motion functions are needed");
  if (r_ == nullptr) throw Error("Octree::enable_lazy: call set_radii() first");
  lazy_fns_ = std::move(fns);
  tick_ = tick;
  clock_ = clock;
  const std::size_t nn = nodes_.size();
  ref_lo_.resize(nn);
  ref_hi_.resize(nn);
  ref_r_.resize(nn);
  ref_clock_.assign(nn, clock);
  motion_.assign(nn, LeafMotion{});
  leaf_tick_.reset(new std::atomic<int64_t>[nn]);
  points_.resize(n_);
  leaf_of_slot_.resize(n_);
  for (std::size_t a = 0; a < nn; ++a) {
    const Node& q = nodes_[a];
    ref_lo_[a] = q.lo;
    ref_hi_[a] = q.hi;
    ref_r_[a] = q.r_max;
    // Every point is at `tick`: the next begin_tick takes every leaf's reference from them.
    leaf_tick_[a].store(tick, std::memory_order_relaxed);
    if (q.child >= 0) continue;
    for (uint32_t k = q.first; k < q.first + q.count; ++k) leaf_of_slot_[k] = int32_t(a);
  }
  for (std::size_t k = 0; k < n_; ++k) points_[k] = identity_ ? uint32_t(k) : idx_[k];
  slot_of_.clear();
  if (!identity_) {
    slot_of_.resize(n_);
    for (std::size_t k = 0; k < n_; ++k) slot_of_[idx_[k]] = uint32_t(k);
  }
  lazy_ = true;
}

void Octree::bring_up_to_date(int32_t node) const {
  std::atomic<int64_t>& st = leaf_tick_[std::size_t(node)];
  int64_t seen = st.load(std::memory_order_acquire);
  if (seen != kBusy && seen != tick_ && st.compare_exchange_strong(seen, kBusy, std::memory_order_acq_rel)) {
    const Node& q = nodes_[std::size_t(node)];
    lazy_fns_.drift(std::span<const uint32_t>(points_.data() + q.first, q.count));
    if (!identity_) {  // the tree-order copies of the drifted points
      auto& self = const_cast<Octree&>(*this);
      for (uint32_t k = q.first; k < q.first + q.count; ++k) {
        const uint32_t i = idx_[k];
        self.cx_[k] = x_[i];
        self.cy_[k] = y_[i];
        self.cz_[k] = z_[i];
        self.cr_[k] = r_[i];
      }
    }
    st.store(tick_, std::memory_order_release);
    return;
  }
  while (st.load(std::memory_order_acquire) != tick_) {
#if defined(__AVX2__)
    _mm_pause();
#endif
  }
}

void Octree::reference_leaf(int32_t node) {
  // The points of the leaf are at the last tick (or later: the active ones, drifted by the
  // caller before this tick's searches), the velocities those they drift with from there.
  const Node& q = nodes_[std::size_t(node)];
  Vec3 lo{px_[q.first], py_[q.first], pz_[q.first]}, hi = lo;
  double r = pr_[q.first];
  for (uint32_t k = q.first + 1; k < q.first + q.count; ++k) {
    lo = {std::min(lo.x, px_[k]), std::min(lo.y, py_[k]), std::min(lo.z, pz_[k])};
    hi = {std::max(hi.x, px_[k]), std::max(hi.y, py_[k]), std::max(hi.z, pz_[k])};
    r = std::max(r, pr_[k]);
  }
  const std::size_t a = std::size_t(node);
  ref_lo_[a] = lo;
  ref_hi_[a] = hi;
  ref_r_[a] = r;
  ref_clock_[a] = clock_;
  motion_[a] = lazy_fns_.motion(std::span<const uint32_t>(points_.data() + q.first, q.count));
}

void Octree::begin_tick(int64_t tick, double clock) {
  if (!lazy_) throw Error("Octree::begin_tick: the tree is not lazy (enable_lazy)");
  const int64_t nn = int64_t(nodes_.size());
  // Rounding: a point's position is a sum of drift increments, the clock a difference of
  // integrals (comoving: of a cumulative table whose differences over one step keep ~1e-9 of
  // their value); the widening gets a relative and an absolute margin far above both.
  double scale = 0;
  if (nn > 0)
    for (int k = 0; k < 3; ++k) scale = std::max({scale, std::abs(nodes_[0].lo[k]), std::abs(nodes_[0].hi[k])});
  const double pad = 1e-12 * std::max(scale, 1e-300);
  double ext = 0;
  bool wrapped = false;
  Node* nd = nodes_.data();
#pragma omp parallel for schedule(static) if (nn > 4096) reduction(+ : ext) reduction(|| : wrapped)
  for (int64_t a = 0; a < nn; ++a) {
    Node& q = nd[a];
    if (q.child >= 0) continue;
    if (leaf_tick_[std::size_t(a)].load(std::memory_order_relaxed) == tick_) reference_leaf(int32_t(a));
    const double dD = std::max(0.0, clock - ref_clock_[std::size_t(a)]) * (1 + 1e-6);
    const LeafMotion& mo = motion_[std::size_t(a)];
    const Vec3 &lo = ref_lo_[std::size_t(a)], &hi = ref_hi_[std::size_t(a)];
    for (int k = 0; k < 3; ++k) {
      const double w = mo.speed[k] * dD + pad;
      q.lo[k] = lo[k] - w;
      q.hi[k] = hi[k] + w;
      ext += q.hi[k] - q.lo[k];
      wrapped = wrapped || hi[k] - lo[k] > hl_[k];  // a point wrapped across a periodic face
    }
    q.r_max = std::min(ref_r_[std::size_t(a)] * std::exp(mo.growth * dD) * (1 + 1e-12), max_radius_);
  }
  leaf_extent_ = wrapped ? std::numeric_limits<double>::infinity() : ext;
  tick_ = tick;
  clock_ = clock;
  internal_from_children(true, true);
}

void Octree::update_radii(std::span<const uint32_t> points) {
  if (r_ == nullptr) throw Error("Octree::update_radii: call set_radii() first");
  if (!lazy_) {
    refit_radii();
    return;
  }
  Node* nd = nodes_.data();
  for (uint32_t i : points) {
    if (i >= n_) throw Error("Octree::update_radii: point index out of range");
    const uint32_t s = identity_ ? i : slot_of_[i];
    if (!identity_) cr_[s] = r_[i];
    Node& leaf = nd[leaf_of_slot_[s]];
    leaf.r_max = std::max(leaf.r_max, r_[i]);
  }
  internal_from_children(false, true);  // the internal nodes' r_max from the leaves
}

namespace {
[[noreturn]] void radius_error(const char* where, double r, double rmax) {
  throw Error(std::string(where) + ": search radius " + std::to_string(r) +
              " exceeds half the smallest periodic box length (" + std::to_string(rmax) +
              "); the minimum image would be ambiguous");
}
}  // namespace

namespace {
// Sorts a list found in tree order into index order. The simulation restores the Morton order
// of the particles at synchronisation points (integrate/propagator.cpp), so the tree order stays
// close to the index order and an insertion sort is nearly linear (with std::sort the list
// building cost 1.08-1.14x as much on a zoom's gas in the order of a stale snapshot, measured
// with timers in the builder; docs/BENCHMARKS.md, session 18). Points far from that
// order (a foreign snapshot's) exhaust the insertion sort's budget of moves and go to std::sort.
void sort_near_sorted(uint32_t* o, std::size_t c) {
  std::size_t budget = 4 * c + 64;
  for (std::size_t a = 1; a < c; ++a) {
    const uint32_t v = o[a];
    std::size_t b = a;
    for (; b > 0 && o[b - 1] > v; --b) o[b] = o[b - 1];
    o[b] = v;
    if (a - b > budget) {
      std::sort(o, o + c);
      return;
    }
    budget -= a - b;
  }
}
}  // namespace

void Octree::query_radius(const Vec3& p, double radius, std::vector<uint32_t>& out) const {
  if (!(radius <= max_radius_)) radius_error("Octree::query_radius", radius, max_radius_);
  const std::size_t s = out.size();
  for_each_in_radius(p, radius, [&](uint32_t j, const Vec3&, double) { out.push_back(j); });
  if (!identity_) sort_near_sorted(out.data() + s, out.size() - s);
}

void Octree::query_symmetric(const Vec3& p, double radius, std::vector<uint32_t>& out) const {
  if (n_ == 0) return;
  if (pr_ == nullptr) throw Error("Octree::query_symmetric: set_radii() was not called");
  const double rr = std::max(radius, nodes_[0].r_max);
  if (!(rr <= max_radius_)) radius_error("Octree::query_symmetric", rr, max_radius_);
  const std::size_t s = out.size();
  for_each_symmetric(p, radius, [&](uint32_t j, const Vec3&, double) { out.push_back(j); });
  if (!identity_) sort_near_sorted(out.data() + s, out.size() - s);
}

// ---------------------------------------------------------------------------------------------

namespace {

// Growable output buffer without value-initialisation (candidates are written then compacted).
struct Buf {
  uint32_t* p = nullptr;
  std::size_t n = 0, cap = 0;
  Buf() = default;
  Buf(const Buf&) = delete;
  Buf& operator=(const Buf&) = delete;
  Buf(Buf&& o) noexcept : p(o.p), n(o.n), cap(o.cap) { o.p = nullptr, o.n = o.cap = 0; }
  Buf& operator=(Buf&&) = delete;
  ~Buf() { std::free(p); }
  void reserve_extra(std::size_t e) {
    if (n + e <= cap) return;
    cap = std::max(2 * cap, n + e);
    void* q = std::realloc(p, cap * sizeof(uint32_t));
    if (!q) throw std::bad_alloc();
    p = static_cast<uint32_t*>(q);
  }
};

}  // namespace

struct ListBuffers {
  std::vector<Buf> part;
};
void ListBuffersDeleter::operator()(ListBuffers* b) const { delete b; }

namespace {

// Leaves within reach of a group, with their boxes in SoA form (padded to a multiple of 4 with
// empty boxes) for a vectorised per-target test.
struct Range {
  std::vector<int32_t> leaf, sel;  // candidate leaves; those selected for one target
  std::vector<double> b[7];  // lo x,y,z, hi x,y,z, r_max
  void clear() {
    leaf.clear();
    for (auto& v : b) v.clear();
  }
  void push(const Node& nd, int32_t id) {
    leaf.push_back(id);
    for (int k = 0; k < 3; ++k) {
      b[k].push_back(nd.lo[k]);
      b[3 + k].push_back(nd.hi[k]);
    }
    b[6].push_back(nd.r_max);
  }
  void pad() {
    const double inf = std::numeric_limits<double>::infinity();
    while (b[0].size() % 4) {
      for (int k = 0; k < 3; ++k) {
        b[k].push_back(inf);
        b[3 + k].push_back(-inf);
      }
      b[6].push_back(0);
    }
  }
};

// For each 4-bit mask, the byte shuffle that packs the selected 32-bit lanes to the front.
struct CompactLut {
  alignas(16) uint8_t b[16][16];
  constexpr CompactLut() : b{} {
    for (int m = 0; m < 16; ++m) {
      int o = 0;
      for (int l = 0; l < 4; ++l)
        if (m & (1 << l)) {
          for (int q = 0; q < 4; ++q) b[m][4 * o + q] = uint8_t(4 * l + q);
          ++o;
        }
      for (; o < 4; ++o)
        for (int q = 0; q < 4; ++q) b[m][4 * o + q] = 0x80;  // zero
    }
  }
};
constexpr CompactLut kCompact{};

}  // namespace

// Lists are built per group of kGroup consecutive targets: one tree walk collects the leaves
// within reach of the group's bounding box (pruned with the group's largest radius, or the
// node's r_max for symmetric lists), then each target scans those candidates branch-free.
// Groups whose targets are not spatially coherent (box wider than 4 radii) are halved until
// they are (down to single targets). Both paths visit the leaves in tree order, so lists are sorted when the tree
// order is the identity (else they are sorted explicitly).
struct ListBuilder {
  static constexpr std::size_t kGroup = 16;
  static constexpr std::size_t kChunk = 512;

  // Validates every target and radius before a parallel region (no exceptions inside it).
  template <bool Sym>
  static void validate(const Octree& t, const double* radius, std::span<const uint32_t> targets,
                       std::size_t m) {
    const std::size_t n = t.size();
    const bool all = targets.empty();
    const char* where = Sym ? "build_symmetric_lists" : "build_gather_lists";
    const double lim = t.max_radius_;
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
    if (bad_radius || (Sym && !(t.nodes_[0].r_max <= lim))) {
      double r = Sym ? t.nodes_[0].r_max : 0;
      for (std::size_t k = 0; k < m; ++k) r = std::max(r, radius[all ? k : targets[k]]);
      radius_error(where, r, lim);
    }

  }

  template <bool Sym>
  static void run(const Octree& t, const double* radius, std::span<const uint32_t> targets,
                  NeighbourList& nl) {
    const std::size_t n = t.size();
    const bool all = targets.empty();
    const std::size_t m = all ? n : targets.size();
    if (m > 0) validate<Sym>(t, radius, targets, m);  // before `nl` is touched: a throw leaves it as it was
    nl.offset.assign(m + 1, 0);
    if (m == 0) {
      nl.index.clear();
      return;
    }

    const std::size_t nchunk = (m + kChunk - 1) / kChunk;
    if (!nl.scratch.p) nl.scratch.p.reset(new ListBuffers);
    std::vector<Buf>& part = nl.scratch.p->part;
    if (part.size() < nchunk) part.resize(nchunk);
    for (std::size_t c = 0; c < nchunk; ++c) part[c].n = 0;
    uint64_t* cnt = nl.offset.data() + 1;
#pragma omp parallel
    {
      Range ranges;
#pragma omp for schedule(dynamic, 1)
      for (std::size_t c = 0; c < nchunk; ++c) {
        const std::size_t k0 = c * kChunk, k1 = std::min(m, k0 + kChunk);
        part[c].reserve_extra((k1 - k0) * 48);
        for (std::size_t g = k0; g < k1; g += kGroup)
          group<Sym>(t, radius, targets, g, std::min(k1, g + kGroup), part[c], ranges, cnt);
      }
    }
    for (std::size_t k = 0; k < m; ++k) nl.offset[k + 1] += nl.offset[k];
    nl.index.resize(nl.offset[m]);  // a reused list keeps its storage: only growth is zero-filled
#pragma omp parallel for schedule(dynamic, 4)
    for (std::size_t c = 0; c < nchunk; ++c)
      std::copy(part[c].p, part[c].p + part[c].n,
                nl.index.begin() + std::ptrdiff_t(nl.offset[c * kChunk]));
    std::size_t kept = 0;
    for (const Buf& b : part) kept += b.cap * sizeof(uint32_t);
    if (kept > NeighbourList::kKeptBufferBytes) nl.scratch.p.reset();
  }

  template <bool Sym>
  static void group(const Octree& t, const double* radius, std::span<const uint32_t> targets,
                    std::size_t g0, std::size_t g1, Buf& out, Range& ranges,
                    uint64_t* cnt) {
    const bool all = targets.empty();
    const double *x = t.x_, *y = t.y_, *z = t.z_;
    Vec3 glo{x[all ? g0 : targets[g0]], y[all ? g0 : targets[g0]], z[all ? g0 : targets[g0]]};
    Vec3 ghi = glo;
    double rg = 0;
    for (std::size_t k = g0; k < g1; ++k) {
      const std::size_t i = all ? k : targets[k];
      glo = {std::min(glo.x, x[i]), std::min(glo.y, y[i]), std::min(glo.z, z[i])};
      ghi = {std::max(ghi.x, x[i]), std::max(ghi.y, y[i]), std::max(ghi.z, z[i])};
      rg = std::max(rg, radius[i]);
    }
    const double ext = std::max({ghi.x - glo.x, ghi.y - glo.y, ghi.z - glo.z});
    if (!(ext <= 4 * rg) && g1 - g0 > 1) {
      // Incoherent group (e.g. scattered active particles): halve it until the parts are
      // coherent; a single target always is. The lists do not depend on the grouping.
      const std::size_t mid = g0 + (g1 - g0) / 2;
      group<Sym>(t, radius, targets, g0, mid, out, ranges, cnt);
      group<Sym>(t, radius, targets, mid, g1, out, ranges, cnt);
      return;
    }
    // One walk for the group.
    ranges.clear();
    {
      const Node* nodes = t.nodes_.data();
      int32_t stack[512];
      int sp = 0;
      stack[sp++] = 0;
      while (sp > 0) {
        const Node& nd = nodes[stack[--sp]];
        const double R = Sym ? std::max(rg, nd.r_max) : rg;
        double s2 = 0;
        for (int d = 0; d < 3; ++d) {
          const double a = nd.lo[d] - ghi[d], b = glo[d] - nd.hi[d];
          const double e = std::max(std::min(std::max(a, b), t.gl_[d] + std::min(a, b)), 0.0);
          s2 += e * e;
        }
        if (s2 >= R * R) continue;
        if (nd.child < 0) {
          ranges.push(nd, int32_t(&nd - nodes));
        } else {
          for (int32_t ch = nd.n_children - 1; ch >= 0; --ch) stack[sp++] = nd.child + ch;
        }
      }
    }
    ranges.pad();
    std::vector<int32_t>& sel = ranges.sel;
    const double *px = t.px_, *py = t.py_, *pz = t.pz_, *pr = t.pr_;
    const double Lx = t.wl_[0], Ly = t.wl_[1], Lz = t.wl_[2];
    const double hx = t.hl_[0], hy = t.hl_[1], hz = t.hl_[2];
    const uint32_t* idx = t.identity_ ? nullptr : t.idx_.data();
    for (std::size_t k = g0; k < g1; ++k) {
      const std::size_t i = all ? k : targets[k];
      const double qx = x[i], qy = y[i], qz = z[i], ri = radius[i], r2 = ri * ri;
      std::size_t ncand = 0;
      for (int32_t l : ranges.leaf) ncand += t.nodes_[l].count;
      out.reserve_extra(ncand + 4);
      uint32_t* o = out.p + out.n;
      std::size_t c = 0;
      const Vec3 q{qx, qy, qz};
      const uint32_t n = uint32_t(t.n_);
      // Leaves within reach of this target, 4 boxes at a time.
      sel.clear();
      {
        const std::size_t nl4 = ranges.b[0].size();
        std::size_t l = 0;
#if defined(__AVX2__)
        const __m256d zero = _mm256_setzero_pd(), vri = _mm256_set1_pd(ri);
        const __m256d vq[3] = {_mm256_set1_pd(qx), _mm256_set1_pd(qy), _mm256_set1_pd(qz)};
        const __m256d vg[3] = {_mm256_set1_pd(t.gl_[0]), _mm256_set1_pd(t.gl_[1]),
                               _mm256_set1_pd(t.gl_[2])};
        for (; l < nl4; l += 4) {
          __m256d s2 = zero;
          for (int d = 0; d < 3; ++d) {
            const __m256d a = _mm256_sub_pd(_mm256_loadu_pd(ranges.b[d].data() + l), vq[d]);
            const __m256d bb = _mm256_sub_pd(vq[d], _mm256_loadu_pd(ranges.b[3 + d].data() + l));
            __m256d e = _mm256_min_pd(_mm256_max_pd(a, bb), _mm256_add_pd(vg[d], _mm256_min_pd(a, bb)));
            e = _mm256_max_pd(e, zero);
            s2 = _mm256_add_pd(s2, _mm256_mul_pd(e, e));
          }
          __m256d R = vri;
          if constexpr (Sym) R = _mm256_max_pd(vri, _mm256_loadu_pd(ranges.b[6].data() + l));
          int mask = _mm256_movemask_pd(_mm256_cmp_pd(s2, _mm256_mul_pd(R, R), _CMP_LT_OQ));
          while (mask) {
            const int bit = __builtin_ctz(unsigned(mask));
            mask &= mask - 1;
            if (l + std::size_t(bit) < ranges.leaf.size()) sel.push_back(ranges.leaf[l + bit]);
          }
        }
#endif
        for (; l < ranges.leaf.size(); ++l) {
          const Node& nd = t.nodes_[ranges.leaf[l]];
          const double R = Sym ? std::max(ri, nd.r_max) : ri;
          if (t.node_dist2(nd, q) < R * R) sel.push_back(ranges.leaf[l]);
        }
      }
      for (int32_t leaf : sel) {
        if (t.lazy_) t.ensure_leaf(leaf);  // drift on demand: the leaf's points at this tick
        const Node& nd = t.nodes_[leaf];
        const uint32_t e = nd.first + nd.count;
        uint32_t s = nd.first;
#if defined(__AVX2__)
        {
          const __m256d vqx = _mm256_set1_pd(qx), vqy = _mm256_set1_pd(qy),
                        vqz = _mm256_set1_pd(qz);
          const __m256d vhx = _mm256_set1_pd(hx), vhy = _mm256_set1_pd(hy),
                        vhz = _mm256_set1_pd(hz);
          const __m256d vnx = _mm256_set1_pd(-hx), vny = _mm256_set1_pd(-hy),
                        vnz = _mm256_set1_pd(-hz);
          const __m256d vLx = _mm256_set1_pd(Lx), vLy = _mm256_set1_pd(Ly),
                        vLz = _mm256_set1_pd(Lz);
          const __m256d vr = _mm256_set1_pd(ri), vr2 = _mm256_set1_pd(r2);
          const __m128i lanes = _mm_setr_epi32(0, 1, 2, 3);
          for (; s < e && s + 4 <= n; s += 4) {
            __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(px + s), vqx);
            __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(py + s), vqy);
            __m256d dz = _mm256_sub_pd(_mm256_loadu_pd(pz + s), vqz);
            dx = _mm256_sub_pd(dx, _mm256_and_pd(_mm256_cmp_pd(dx, vhx, _CMP_GT_OQ), vLx));
            dx = _mm256_add_pd(dx, _mm256_and_pd(_mm256_cmp_pd(dx, vnx, _CMP_LT_OQ), vLx));
            dy = _mm256_sub_pd(dy, _mm256_and_pd(_mm256_cmp_pd(dy, vhy, _CMP_GT_OQ), vLy));
            dy = _mm256_add_pd(dy, _mm256_and_pd(_mm256_cmp_pd(dy, vny, _CMP_LT_OQ), vLy));
            dz = _mm256_sub_pd(dz, _mm256_and_pd(_mm256_cmp_pd(dz, vhz, _CMP_GT_OQ), vLz));
            dz = _mm256_add_pd(dz, _mm256_and_pd(_mm256_cmp_pd(dz, vnz, _CMP_LT_OQ), vLz));
            const __m256d d2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
            __m256d lim2 = vr2;
            if constexpr (Sym) {
              const __m256d rr = _mm256_max_pd(vr, _mm256_loadu_pd(pr + s));
              lim2 = _mm256_mul_pd(rr, rr);
            }
            int mask = _mm256_movemask_pd(_mm256_cmp_pd(d2, lim2, _CMP_LT_OQ));
            if (e - s < 4) mask &= (1 << (e - s)) - 1;  // lanes past the leaf
            const __m128i iv =
                idx ? _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx + s))
                    : _mm_add_epi32(_mm_set1_epi32(int(s)), lanes);
            const __m128i sh = _mm_load_si128(reinterpret_cast<const __m128i*>(kCompact.b[mask]));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(o + c), _mm_shuffle_epi8(iv, sh));
            c += std::size_t(__builtin_popcount(unsigned(mask)));
          }
        }
#endif
        for (; s < e; ++s) {
          double dx = px[s] - qx, dy = py[s] - qy, dz = pz[s] - qz;
          dx = dx > hx ? dx - Lx : dx;
          dx = dx < -hx ? dx + Lx : dx;
          dy = dy > hy ? dy - Ly : dy;
          dy = dy < -hy ? dy + Ly : dy;
          dz = dz > hz ? dz - Lz : dz;
          dz = dz < -hz ? dz + Lz : dz;
          const double d2 = (dx * dx + dy * dy) + dz * dz;
          double lim2 = r2;
          if constexpr (Sym) {
            const double rr = std::max(ri, pr[s]);
            lim2 = rr * rr;
          }
          o[c] = idx ? idx[s] : s;
          c += d2 < lim2 ? 1 : 0;
        }
      }
      if (idx) sort_near_sorted(o, c);
      out.n += c;
      cnt[k] = c;
    }
  }

  // The symmetric lists within radius cut out of larger candidate lists (restrict_symmetric_lists).
  static void restrict_symmetric(const Octree& t, const NeighbourList& cand, const double* radius,
                                 std::span<const uint32_t> targets, NeighbourList& nl) {
    const std::size_t m = targets.empty() ? t.size() : targets.size();
    if (cand.size() != m) throw Error("restrict_symmetric_lists: one candidate list per target is needed");
    if (&nl == &cand) throw Error("restrict_symmetric_lists: the output must not be the candidate lists");
    nl.offset.assign(m + 1, 0);
    nl.index.resize(cand.index.size());
    const double *x = t.x_, *y = t.y_, *z = t.z_;
    // Each list is cut in place of its candidates' slots, then the lists are packed (order kept:
    // the candidates are sorted by index, so are the results).
    std::vector<uint64_t> cnt(m);
    const std::ptrdiff_t mm = static_cast<std::ptrdiff_t>(m);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::ptrdiff_t kk = 0; kk < mm; ++kk) {
      const std::size_t k = static_cast<std::size_t>(kk), i = targets.empty() ? k : targets[k];
      const double qx = x[i], qy = y[i], qz = z[i], ri = radius[i];
      uint32_t* o = nl.index.data() + cand.offset[k];
      std::size_t c = 0;
      for (uint32_t j : cand.of(k)) {
        // The minimum image and the test of the symmetric search (Octree::visit<true>).
        const double dx = t.wrap_sep(x[j] - qx, 0), dy = t.wrap_sep(y[j] - qy, 1), dz = t.wrap_sep(z[j] - qz, 2);
        const double d2 = (dx * dx + dy * dy) + dz * dz, rr = std::max(ri, radius[j]);
        o[c] = j;
        c += d2 < rr * rr ? 1 : 0;
      }
      cnt[k] = c;
    }
    for (std::size_t k = 0; k < m; ++k) nl.offset[k + 1] = nl.offset[k] + cnt[k];
    for (std::size_t k = 0; k < m; ++k)  // serial: the packed range never passes its source
      std::copy_n(nl.index.begin() + std::ptrdiff_t(cand.offset[k]), cnt[k],
                  nl.index.begin() + std::ptrdiff_t(nl.offset[k]));
    nl.index.resize(nl.offset[m]);
  }

  // Gather sets visited group by group without storing them (for_each_gather_list).
  static void visit_gather(const Octree& t, const double* radius, std::span<const uint32_t> targets,
                           const GatherVisitor& fn) {
    const std::size_t m = targets.empty() ? t.size() : targets.size();
    if (m == 0) return;
    validate<false>(t, radius, targets, m);
    const std::size_t ngroup = (m + kGroup - 1) / kGroup;
    std::vector<uint64_t> cnt(m);
#pragma omp parallel
    {
      Range ranges;
      Buf out;
#pragma omp for schedule(dynamic, 8)
      for (std::size_t g = 0; g < ngroup; ++g) {
        const std::size_t g0 = g * kGroup, g1 = std::min(m, g0 + kGroup);
        out.n = 0;
        group<false>(t, radius, targets, g0, g1, out, ranges, cnt.data());
        std::size_t s = 0;
        for (std::size_t k = g0; k < g1; ++k) {
          fn(k, std::span<const uint32_t>(out.p + s, cnt[k]));
          s += cnt[k];
        }
      }
    }
  }
};

void build_gather_lists(const Octree& tree, const double* radius, std::span<const uint32_t> targets,
                        NeighbourList& out) {
  ListBuilder::run<false>(tree, radius, targets, out);
}
NeighbourList build_gather_lists(const Octree& tree, const double* radius,
                                 std::span<const uint32_t> targets) {
  NeighbourList nl;
  build_gather_lists(tree, radius, targets, nl);
  return nl;
}

void build_symmetric_lists(const Octree& tree, const double* radius, std::span<const uint32_t> targets,
                           NeighbourList& out) {
  if (tree.size() > 0 && !tree.has_radii())
    throw Error("build_symmetric_lists: call tree.set_radii(radius) first");
  ListBuilder::run<true>(tree, radius, targets, out);
}
NeighbourList build_symmetric_lists(const Octree& tree, const double* radius,
                                    std::span<const uint32_t> targets) {
  NeighbourList nl;
  build_symmetric_lists(tree, radius, targets, nl);
  return nl;
}

void for_each_gather_list(const Octree& tree, const double* radius,
                          std::span<const uint32_t> targets, const GatherVisitor& fn) {
  ListBuilder::visit_gather(tree, radius, targets, fn);
}

void restrict_symmetric_lists(const Octree& tree, const NeighbourList& cand, const double* radius,
                              std::span<const uint32_t> targets, NeighbourList& out) {
  ListBuilder::restrict_symmetric(tree, cand, radius, targets, out);
}
NeighbourList restrict_symmetric_lists(const Octree& tree, const NeighbourList& cand, const double* radius,
                                       std::span<const uint32_t> targets) {
  NeighbourList nl;
  restrict_symmetric_lists(tree, cand, radius, targets, nl);
  return nl;
}

}  // namespace isph::tree
