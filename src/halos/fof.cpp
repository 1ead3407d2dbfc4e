#include "halos/fof.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "tree/octree.hpp"

namespace isph::halos {
namespace {

// Lock-free union-find: a root's parent is itself; links always go from the larger root to the
// smaller one (a CAS that fails when the root changed meanwhile is retried), so no cycle can form.
struct UnionFind {
  std::vector<std::atomic<uint32_t>> parent;
  explicit UnionFind(std::size_t n) : parent(n) {
#pragma omp parallel for schedule(static) if (n > 65536)
    for (std::size_t i = 0; i < n; ++i) parent[i].store(uint32_t(i), std::memory_order_relaxed);
  }
  uint32_t find(uint32_t x) {
    for (;;) {
      uint32_t p = parent[x].load(std::memory_order_relaxed);
      if (p == x) return x;
      const uint32_t g = parent[p].load(std::memory_order_relaxed);
      // Path halving by a plain store: g is an ancestor of x (every parent has a smaller index
      // than its child, and roots only ever gain parents), so whatever another thread stored in
      // parent[x] meanwhile, pointing x at g keeps the forest valid; x is no root, so the CAS
      // of unite (which only changes roots) is unaffected.
      if (g != p) parent[x].store(g, std::memory_order_relaxed);
      x = g;
    }
  }
  void unite(uint32_t a, uint32_t b) {
    for (;;) {
      a = find(a);
      b = find(b);
      if (a == b) return;
      if (a > b) std::swap(a, b);  // a < b: b joins a
      uint32_t expected = b;
      if (parent[b].compare_exchange_strong(expected, a, std::memory_order_acq_rel)) return;
    }
  }
};

// Minimum-image geometry of a point against a node's bounding box.
struct NodeGeometry {
  double L[3], half[3];
  bool per[3];
  explicit NodeGeometry(const Box& b) {
    for (int k = 0; k < 3; ++k) {
      per[k] = b.periodic[k];
      L[k] = b.length[k];
      half[k] = 0.5 * b.length[k];
    }
  }
  // Squared distance from p to the nearest point of the box (minimum image).
  double min_dist2(const tree::Node& nd, const Vec3& p) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double a = nd.lo[k] - p[k], b = p[k] - nd.hi[k];
      double d = std::max(a, b);
      if (per[k]) d = std::min(d, L[k] + std::min(a, b));
      d = std::max(d, 0.0);
      s += d * d;
    }
    return s;
  }
  // Squared distance from p to the farthest point of the box when every point of the box has the
  // same periodic image relative to p (the box's separations lie in [-L/2, L/2]); +inf otherwise.
  double max_dist2(const tree::Node& nd, const Vec3& p) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      double a = nd.lo[k] - p[k], b = nd.hi[k] - p[k];
      if (per[k]) {
        const double shift = L[k] * std::round(0.5 * (a + b) / L[k]);
        a -= shift;
        b -= shift;
        if (a < -half[k] || b > half[k]) return std::numeric_limits<double>::infinity();
      }
      const double m = std::max(std::abs(a), std::abs(b));
      s += m * m;
    }
    return s;
  }
};

}  // namespace

std::vector<std::vector<uint32_t>> fof_groups(const double* x, const double* y, const double* z,
                                              std::size_t n, const Box& box, double linking_length,
                                              std::size_t min_members) {
  if (!(linking_length > 0)) throw Error("friends of friends: the linking length must be > 0");
  std::vector<std::vector<uint32_t>> out;
  if (n == 0) return out;
  // Morton order (locality of the tree walks); coordinates wrapped into [0, L) where periodic.
  std::vector<double> px(n), py(n), pz(n);
#pragma omp parallel for schedule(static) if (n > 65536)
  for (std::size_t i = 0; i < n; ++i) {
    px[i] = box.wrap(x[i], 0);
    py[i] = box.wrap(y[i], 1);
    pz[i] = box.wrap(z[i], 2);
  }
  const std::vector<uint32_t> perm = tree::morton_order(px.data(), py.data(), pz.data(), n, box);
  {
    std::vector<double> a(n), b(n), c(n);
    for (std::size_t k = 0; k < n; ++k) {
      a[k] = px[perm[k]];
      b[k] = py[perm[k]];
      c[k] = pz[perm[k]];
    }
    px.swap(a);
    py.swap(b);
    pz.swap(c);
  }
  tree::Octree tree;
  tree.build(px.data(), py.data(), pz.data(), n, box);
  if (!(linking_length < tree.max_radius()))
    throw Error("friends of friends: the linking length " + std::to_string(linking_length) +
                " is not below half the periodic box (" + std::to_string(tree.max_radius()) + ")");
  UnionFind uf(n);
  const double l2 = linking_length * linking_length;
  if (tree.identity_order()) {
    // Tree walk with two shortcuts for dense regions (exact, not approximations):
    // (1) a node whose bounding-box diagonal is below l links all its points to each other: they
    //     are united once, up front ("compact" nodes, the largest such nodes only);
    // (2) a compact node lying entirely within l of point i then needs one union (i with the
    //     node's first point) instead of a visit of each point.
    // Otherwise a pair (i, j) is united from the walk of i when j > i (seen from both ends).
    const auto& nodes = tree.nodes();
    const NodeGeometry geo(box);
    std::vector<uint8_t> compact(nodes.size(), 0);
    {
      std::vector<int32_t> stack{0};
      while (!stack.empty()) {
        const tree::Node& nd = nodes[std::size_t(stack.back())];
        const int32_t id = stack.back();
        stack.pop_back();
        const Vec3 diag = nd.hi - nd.lo;
        if (dot(diag, diag) < l2) {
          compact[std::size_t(id)] = 1;
          for (uint32_t k = nd.first + 1; k < nd.first + nd.count; ++k) uf.unite(nd.first, k);
        } else if (nd.child >= 0) {
          for (int32_t c = 0; c < nd.n_children; ++c) stack.push_back(nd.child + c);
        }
      }
    }
#pragma omp parallel for schedule(dynamic, 256)
    for (std::size_t i = 0; i < n; ++i) {
      const uint32_t ii = uint32_t(i);
      const Vec3 p{px[i], py[i], pz[i]};
      int32_t stack[512];
      int sp = 0;
      stack[sp++] = 0;
      while (sp > 0) {
        const int32_t id = stack[--sp];
        const tree::Node& nd = nodes[std::size_t(id)];
        if (geo.min_dist2(nd, p) >= l2) continue;
        if (compact[std::size_t(id)] && geo.max_dist2(nd, p) < l2) {
          uf.unite(ii, nd.first);
          continue;
        }
        if (nd.child < 0) {
          for (uint32_t j = std::max(nd.first, ii + 1); j < nd.first + nd.count; ++j) {
            const Vec3 d = box.separation(Vec3{px[j], py[j], pz[j]}, p);
            if (dot(d, d) < l2) uf.unite(ii, j);
          }
        } else {
          for (int32_t c = nd.n_children - 1; c >= 0; --c) stack[sp++] = nd.child + c;
        }
      }
    }
  } else {
    // (Not reached: the points are in Morton order, so the tree's order is the identity.)
#pragma omp parallel for schedule(dynamic, 256)
    for (std::size_t i = 0; i < n; ++i) {
      const uint32_t ii = uint32_t(i);
      tree.for_each_in_radius(Vec3{px[i], py[i], pz[i]}, linking_length, [&](uint32_t j, const Vec3&, double) {
        if (j > ii) uf.unite(ii, j);
      });
    }
  }
  // Roots -> groups (members as caller indices).
  std::vector<uint32_t> root(n), size(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    root[k] = uf.find(uint32_t(k));
    ++size[root[k]];
  }
  std::vector<int64_t> slot(n, -1);
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t r = root[k];
    if (size[r] < std::max<std::size_t>(min_members, 1)) continue;
    if (slot[r] < 0) {
      slot[r] = int64_t(out.size());
      out.emplace_back();
      out.back().reserve(size[r]);
    }
    out[std::size_t(slot[r])].push_back(perm[k]);
  }
  for (auto& g : out) std::sort(g.begin(), g.end());
  // Descending size, ties by the lowest member index.
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return out;
}

void FofOptions::validate() const {
  if (!(b > 0 && b < 1)) throw InputError("halos", "b", "the linking parameter must lie in (0, 1), got " + std::to_string(b));
  if (min_members < 2)
    throw InputError("halos", "min-members", "must be >= 2, got " + std::to_string(min_members));
  if (mean_separation && !(*mean_separation > 0))
    throw InputError("halos", "mean-separation", "must be > 0, got " + std::to_string(*mean_separation));
}

FofResult find_fof_groups(const analysis::Dataset& d, const FofOptions& o) {
  o.validate();
  const Particles& p = d.particles;
  // Linked particle indices (dataset storage order).
  std::vector<uint32_t> linked;
  for (int t = 0; t < kNumTypes; ++t) {
    if (t == int(PartType::Boundary)) continue;  // the zoom shell never links
    if (o.link == LinkTypes::DarkMatter && t != int(PartType::DarkMatter)) continue;
    const std::size_t off = p.offset(t);
    for (std::size_t i = 0; i < p.count_of(t); ++i) linked.push_back(uint32_t(off + i));
  }
  if (linked.empty())
    throw InputError(d.path, o.link == LinkTypes::DarkMatter ? "PartType1" : "particles",
                     o.link == LinkTypes::DarkMatter
                         ? "no dark-matter particles to link (PartType1 is empty); use --link all to link every type"
                         : "no particles to link (only boundary particles, PartType2, which never link)");
  FofResult r;
  r.n_linked = linked.size();
  const Box& box = p.box;
  const bool periodic3 = box.periodic[0] && box.periodic[1] && box.periodic[2];
  if (o.mean_separation) {
    r.mean_separation = *o.mean_separation;
    r.separation_source = "given";
  } else if (periodic3 && p.count_of(int(PartType::Boundary)) == 0) {
    // d = (V / N)^(1/3) over the periodic box.
    r.mean_separation = std::cbrt(box.length.x * box.length.y * box.length.z / double(linked.size()));
    r.separation_source = "(V / N)^(1/3), periodic box";
  } else if (o.link == LinkTypes::DarkMatter && d.cosmological && d.has_hubble && !d.dimensionless &&
             d.omega_m > 0) {
    // High-resolution separation from the lightest DM mass: d = (m_min / rho_dm)^(1/3).
    double m_min = std::numeric_limits<double>::infinity();
    for (uint32_t i : linked) m_min = std::min(m_min, p.mass[i]);
    analysis::Dataset z0;  // rho_c today
    z0.units = d.units;
    z0.hubble = d.hubble;
    z0.has_hubble = true;
    z0.omega_m = d.omega_m;
    z0.omega_lambda = d.omega_lambda;
    z0.path = d.path;
    const double omega_dm = d.n_gas() > 0 && d.omega_b > 0 ? d.omega_m - d.omega_b : d.omega_m;
    const double rho_dm = omega_dm * analysis::critical_density(z0) * std::pow(1 + d.redshift, 3);
    if (!(m_min > 0) || !(rho_dm > 0))
      throw InputError(d.path, "PartType1/Masses", "cannot derive the mean separation (lightest mass " +
                                                        std::to_string(m_min) + "); give --mean-separation");
    r.mean_separation = std::cbrt(m_min / rho_dm);
    r.separation_source = "(m_min / (Omega_dm rho_c0 (1+z)^3))^(1/3), lightest DM particles";
  } else {
    throw InputError(d.path, "mean separation",
                     std::string("cannot be derived: ") +
                         (periodic3 ? "the box holds boundary particles (PartType2, a zoom)" : "open boundaries") +
                         (o.link == LinkTypes::All ? " and all types are linked"
                                                   : " and the dataset is not cosmological with known h, Omega_m") +
                         "; give the mean interparticle separation of the high-resolution particles explicitly "
                         "(--mean-separation, physical kpc)");
  }
  r.linking_length = o.b * r.mean_separation;
  std::vector<double> x(linked.size()), y(linked.size()), z(linked.size());
  for (std::size_t k = 0; k < linked.size(); ++k) {
    x[k] = p.x[linked[k]];
    y[k] = p.y[linked[k]];
    z[k] = p.z[linked[k]];
  }
  r.groups = fof_groups(x.data(), y.data(), z.data(), linked.size(), box, r.linking_length, o.min_members);
  // Linked slots -> dataset indices (monotonic, so members stay ascending and the order holds).
  for (auto& g : r.groups)
    for (uint32_t& i : g) i = linked[i];
  return r;
}

}  // namespace isph::halos
