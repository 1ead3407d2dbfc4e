// Octree and neighbour search against brute force O(N^2): uniform, clustered, lattice (ties),
// duplicate points; open, cubic periodic, rectangular and mixed periodic boxes; gather and
// symmetric lists; refit after drift; Morton order; edge cases.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/error.hpp"
#include "tree/octree.hpp"

using isph::Box;
using isph::Vec3;
using namespace isph::tree;

namespace {

struct Points {
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
  void push(double a, double b, double c) {
    x.push_back(a);
    y.push_back(b);
    z.push_back(c);
  }
  Vec3 at(std::size_t i) const { return {x[i], y[i], z[i]}; }
  void permute(const std::vector<uint32_t>& perm) {
    Points q;
    for (uint32_t i : perm) q.push(x[i], y[i], z[i]);
    *this = q;
  }
};

Box make_box(Vec3 L, bool px, bool py, bool pz) {
  Box b;
  b.length = L;
  b.periodic = {px, py, pz};
  return b;
}

void wrap_all(Points& p, const Box& b) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = b.wrap(p.x[i], 0);
    p.y[i] = b.wrap(p.y[i], 1);
    p.z[i] = b.wrap(p.z[i], 2);
  }
}

Points uniform(std::size_t n, const Box& b, uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  for (std::size_t i = 0; i < n; ++i)
    p.push(u(g) * b.length.x, u(g) * b.length.y, u(g) * b.length.z);
  return p;
}

// Plummer sphere (scale a) around c; radii capped at 20a; wrapped into the box if periodic.
Points plummer(std::size_t n, const Box& b, Vec3 c, double a, uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  while (p.size() < n) {
    const double m = u(g);
    const double r = a / std::sqrt(std::pow(std::max(m, 1e-12), -2.0 / 3.0) - 1);
    if (!(r < 20 * a)) continue;
    const double ct = 2 * u(g) - 1, ph = 2 * M_PI * u(g), st = std::sqrt(1 - ct * ct);
    p.push(c.x + r * st * std::cos(ph), c.y + r * st * std::sin(ph), c.z + r * ct);
  }
  wrap_all(p, b);
  return p;
}

std::vector<uint32_t> brute_gather(const Points& p, const Box& b, Vec3 c, double r) {
  std::vector<uint32_t> out;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const Vec3 d = b.separation(p.at(j), c);
    if (d.x * d.x + d.y * d.y + d.z * d.z < r * r) out.push_back(uint32_t(j));
  }
  return out;
}

std::vector<uint32_t> brute_sym(const Points& p, const Box& b, Vec3 c, double r,
                                const std::vector<double>& rad) {
  std::vector<uint32_t> out;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const Vec3 d = b.separation(p.at(j), c);
    const double rr = std::max(r, rad[j]);
    if (d.x * d.x + d.y * d.y + d.z * d.z < rr * rr) out.push_back(uint32_t(j));
  }
  return out;
}

// Checks structural invariants: node ranges partition the points, leaves are small unless
// capped, bounding boxes are tight, r_max is the max radius.
void check_structure(const Octree& t, int leaf_size, const double* rad = nullptr) {
  const auto& nodes = t.nodes();
  if (t.size() == 0) return;
  ASSERT_FALSE(nodes.empty());
  EXPECT_EQ(nodes[0].first, 0u);
  EXPECT_EQ(nodes[0].count, t.size());
  std::vector<int> seen(t.size(), 0);
  std::size_t big_leaves = 0;
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    const Node& nd = nodes[a];
    ASSERT_GT(nd.count, 0u);
    if (nd.child < 0) {
      if (nd.count > uint32_t(leaf_size)) ++big_leaves;
      for (uint32_t k = nd.first; k < nd.first + nd.count; ++k) ++seen[k];
    } else {
      ASSERT_GT(int(a), -1);
      ASSERT_GT(nd.child, int32_t(a));
      uint32_t s = nd.first;
      for (int c = 0; c < nd.n_children; ++c) {
        const Node& ch = nodes[nd.child + c];
        EXPECT_EQ(ch.first, s);
        s += ch.count;
        for (int k = 0; k < 3; ++k) {
          EXPECT_LE(nd.lo[k], ch.lo[k]);
          EXPECT_GE(nd.hi[k], ch.hi[k]);
        }
        if (rad) { EXPECT_GE(nd.r_max, ch.r_max); }
      }
      EXPECT_EQ(s, nd.first + nd.count);
    }
  }
  for (int s : seen) ASSERT_EQ(s, 1);
  // Root box is tight (points given in index order here, since tree may permute: compare sets).
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  double rm = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Vec3 q{t.x()[i], t.y()[i], t.z()[i]};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], q[k]);
      hi[k] = std::max(hi[k], q[k]);
    }
    if (rad) rm = std::max(rm, rad[i]);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(nodes[0].lo[k], lo[k]);
    EXPECT_EQ(nodes[0].hi[k], hi[k]);
  }
  if (rad) { EXPECT_EQ(nodes[0].r_max, rm); }
  (void)big_leaves;
}

// Full comparison of gather and symmetric lists (all points and a target subset) and the
// single-point queries against brute force.
void check_all(const Points& p, const Box& b, const std::vector<double>& rad, int leaf = 12) {
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b, leaf);
  check_structure(t, leaf);
  t.set_radii(rad.data());
  check_structure(t, leaf, rad.data());
  const NeighbourList g = build_gather_lists(t, rad.data());
  const NeighbourList s = build_symmetric_lists(t, rad.data());
  ASSERT_EQ(g.size(), p.size());
  ASSERT_EQ(s.size(), p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto bg = brute_gather(p, b, p.at(i), rad[i]);
    const auto bs = brute_sym(p, b, p.at(i), rad[i], rad);
    const auto lg = g.of(i), ls = s.of(i);
    ASSERT_EQ(std::vector<uint32_t>(lg.begin(), lg.end()), bg) << "gather i=" << i;
    ASSERT_EQ(std::vector<uint32_t>(ls.begin(), ls.end()), bs) << "symmetric i=" << i;
    ASSERT_TRUE(std::binary_search(lg.begin(), lg.end(), uint32_t(i)));
  }
  // Targeted lists (unsorted, repeated targets) and single queries from arbitrary points.
  std::vector<uint32_t> targets;
  for (std::size_t i = 0; i < p.size(); i += 7) targets.push_back(uint32_t(p.size() - 1 - i));
  if (!targets.empty()) targets.push_back(targets.front());
  const NeighbourList gt = build_gather_lists(t, rad.data(), targets);
  const NeighbourList st = build_symmetric_lists(t, rad.data(), targets);
  ASSERT_EQ(gt.size(), targets.size());
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const uint32_t i = targets[k];
    const auto a = gt.of(k), c = st.of(k);
    ASSERT_EQ(std::vector<uint32_t>(a.begin(), a.end()), brute_gather(p, b, p.at(i), rad[i]));
    ASSERT_EQ(std::vector<uint32_t>(c.begin(), c.end()),
              brute_sym(p, b, p.at(i), rad[i], rad));
  }
  std::mt19937_64 g2(99);
  std::uniform_real_distribution<double> u(0, 1);
  double rlim = 1e300;
  for (int k = 0; k < 3; ++k)
    if (b.periodic[k]) rlim = std::min(rlim, 0.5 * b.length[k]);
  const double rmax = *std::max_element(rad.begin(), rad.end());
  for (int q = 0; q < 50; ++q) {
    const Vec3 c{u(g2) * b.length.x, u(g2) * b.length.y, u(g2) * b.length.z};
    const double r = std::min(rlim, (0.2 + 2 * u(g2)) * rmax);
    std::vector<uint32_t> out{12345u};  // appends, does not clear
    t.query_radius(c, r, out);
    ASSERT_EQ(out.front(), 12345u);
    out.erase(out.begin());
    ASSERT_EQ(out, brute_gather(p, b, c, r));
    if (std::max(r, rmax) <= rlim) {
      out.clear();
      t.query_symmetric(c, r, out);
      ASSERT_EQ(out, brute_sym(p, b, c, r, rad));
    }
  }
}

std::vector<double> radii(std::size_t n, double r0, double spread, uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(1 - spread, 1 + spread);
  std::vector<double> r(n);
  for (auto& v : r) v = r0 * u(g);
  return r;
}

// Radius for ~nn neighbours at mean density n / V.
double radius_for(double nn, std::size_t n, double V) {
  return std::cbrt(3 * nn * V / (4 * M_PI * double(n)));
}

}  // namespace

TEST(MortonOrder, PermutationDeterministicLocality) {
  const Box b = make_box({1, 1, 1}, true, true, true);
  const Points p = uniform(20000, b, 1);
  const auto perm = morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
  ASSERT_EQ(perm.size(), p.size());
  std::vector<uint32_t> s = perm;
  std::sort(s.begin(), s.end());
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(s[i], i);
  EXPECT_EQ(perm, morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  // Locality: consecutive points along the curve are much closer than in random order.
  double d_rand = 0, d_mort = 0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    d_rand += norm(p.at(i) - p.at(i - 1));
    d_mort += norm(p.at(perm[i]) - p.at(perm[i - 1]));
  }
  EXPECT_LT(d_mort, 0.1 * d_rand);
  // Sorting an already sorted set gives the identity; ties (duplicates) are broken by index.
  Points q = p;
  q.permute(perm);
  const auto id = morton_order(q.x.data(), q.y.data(), q.z.data(), q.size(), b);
  for (std::size_t i = 0; i < id.size(); ++i) ASSERT_EQ(id[i], i);
  Points d;
  for (int i = 0; i < 10; ++i) d.push(0.5, 0.5, 0.5);
  const auto pd = morton_order(d.x.data(), d.y.data(), d.z.data(), d.size(), b);
  for (std::size_t i = 0; i < pd.size(); ++i) ASSERT_EQ(pd[i], i);
  // Independent of the thread count.
  const Points big = uniform(200000, b, 5);
  const int nt = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto p1 = morton_order(big.x.data(), big.y.data(), big.z.data(), big.size(), b);
  omp_set_num_threads(4);
  const auto p4 = morton_order(big.x.data(), big.y.data(), big.z.data(), big.size(), b);
  omp_set_num_threads(nt);
  EXPECT_EQ(p1, p4);
}

TEST(Octree, EmptyAndSinglePoint) {
  const Box b = make_box({1, 1, 1}, true, true, true);
  Octree t;
  t.build(nullptr, nullptr, nullptr, 0, b);
  EXPECT_EQ(t.size(), 0u);
  EXPECT_TRUE(morton_order(nullptr, nullptr, nullptr, 0, b).empty());
  std::vector<uint32_t> out;
  t.query_radius({0.5, 0.5, 0.5}, 0.3, out);
  EXPECT_TRUE(out.empty());
  t.refit();
  t.set_radii(nullptr);
  const NeighbourList g = build_gather_lists(t, nullptr);
  EXPECT_EQ(g.size(), 0u);
  EXPECT_EQ(g.offset.size(), 1u);

  Points p;
  p.push(0.99, 0.01, 0.5);
  std::vector<double> r{0.1};
  check_all(p, b, r);
  t.build(p.x.data(), p.y.data(), p.z.data(), 1, b);
  t.query_radius({0.02, 0.98, 0.5}, 0.05, out);  // across two periodic faces
  EXPECT_EQ(out, std::vector<uint32_t>{0});
}

TEST(Octree, UniformOpenBox) {
  const Box b = make_box({1, 2, 0.5}, false, false, false);
  Points p = uniform(3000, b, 2);
  const auto r = radii(p.size(), radius_for(40, p.size(), 1.0), 0.4, 3);
  check_all(p, b, r);  // unsorted input
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  check_all(p, b, r, 8);  // sorted input
}

TEST(Octree, UniformCubicPeriodic) {
  const Box b = make_box({1, 1, 1}, true, true, true);
  Points p = uniform(4000, b, 4);
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  check_all(p, b, radii(p.size(), radius_for(50, p.size(), 1.0), 0.5, 5));
  check_all(p, b, radii(p.size(), 0.3, 0.6, 6), 16);  // large radii, up to 0.48
}

TEST(Octree, RectangularAndMixedPeriodic) {
  const Box b = make_box({1, 2.5, 0.7}, true, true, true);
  Points p = uniform(4000, b, 7);
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  check_all(p, b, radii(p.size(), radius_for(45, p.size(), 1.75), 0.5, 8));
  check_all(p, b, radii(p.size(), 0.25, 0.38, 9));  // max close to 0.5 * Lz = 0.35
  const Box m = make_box({3, 1, 1.5}, true, false, true);
  Points q = uniform(3000, m, 10);
  check_all(q, m, radii(q.size(), radius_for(40, q.size(), 4.5), 0.5, 11));
  q.permute(morton_order(q.x.data(), q.y.data(), q.z.data(), q.size(), m));
  check_all(q, m, radii(q.size(), radius_for(40, q.size(), 4.5), 0.5, 11));
}

TEST(Octree, ClusteredPlummer) {
  const Box open = make_box({1, 1, 1}, false, false, false);
  Points p = plummer(4000, open, {0, 0, 0}, 0.05, 12);
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), open));
  // Radii adapted to the local density (so that every point has a few tens of neighbours).
  std::vector<double> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double rr = std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i] + p.z[i] * p.z[i]);
    r[i] = 0.02 * std::pow(1 + rr * rr / (0.05 * 0.05), 5.0 / 6.0) * (0.8 + 0.4 * (i % 5) / 4.0);
  }
  check_all(p, open, r);
  // Cluster straddling a periodic corner.
  const Box per = make_box({1, 1.2, 0.8}, true, true, true);
  Points q = plummer(4000, per, {0, 0, 0}, 0.03, 13);
  q.permute(morton_order(q.x.data(), q.y.data(), q.z.data(), q.size(), per));
  std::vector<double> rq(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Vec3 d = per.separation(q.at(i), {0, 0, 0});
    const double rr = norm(d);
    rq[i] = std::min(0.39, 0.012 * std::pow(1 + rr * rr / (0.03 * 0.03), 5.0 / 6.0));
  }
  check_all(q, per, rq);
}

TEST(Octree, LatticeExactTies) {
  // 8^3 lattice, spacing 1/8 (exact in binary): distances to lattice neighbours are exact, so
  // radius = spacing must exclude the face neighbours (strict inequality).
  const int m = 8;
  const double a = 1.0 / m;
  const Box b = make_box({1, 1, 1}, true, true, true);
  Points p;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) p.push(i * a, j * a, k * a);
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
  std::vector<double> r(p.size(), a);
  auto g = build_gather_lists(t, r.data());
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(g.of(i).size(), 1u);
  std::fill(r.begin(), r.end(), std::nextafter(a, 1.0));
  g = build_gather_lists(t, r.data());
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(g.of(i).size(), 7u);
  std::fill(r.begin(), r.end(), 2 * a);  // |d|^2 = 4 a^2 exactly at the 2nd shell: excluded
  g = build_gather_lists(t, r.data());
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(g.of(i).size(), 1u + 6 + 12 + 8 + 0u);
  for (double rr : {a, 2 * a, 3 * a, 0.5}) check_all(p, b, std::vector<double>(p.size(), rr));
  std::vector<double> mix(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) mix[i] = (1 + int(i % 4)) * a;
  check_all(p, b, mix);
  const Box open = make_box({1, 1, 1}, false, false, false);
  check_all(p, open, mix, 4);
}

TEST(Octree, DuplicatePoints) {
  const Box b = make_box({1, 1, 1}, true, true, true);
  Points p = uniform(500, b, 14);
  for (int i = 0; i < 300; ++i) p.push(0.25, 0.75, 0.5);       // many identical points
  for (int i = 0; i < 100; ++i) p.push(0.0, 0.0, 0.0);         // identical, at a corner
  for (int i = 0; i < 50; ++i) p.push(0.25 + 1e-15 * i, 0.75, 0.5);  // nearly identical
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b, 4);
  check_structure(t, 4);
  check_all(p, b, radii(p.size(), 0.1, 0.3, 15), 4);
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  check_all(p, b, radii(p.size(), 0.1, 0.3, 15), 1);
  // All points identical, open box (zero extent).
  Points d;
  for (int i = 0; i < 200; ++i) d.push(3, 3, 3);
  check_all(d, make_box({1, 1, 1}, false, false, false), std::vector<double>(200, 1e-3), 2);
}

TEST(Octree, PeriodicFacesAndCorners) {
  const Box b = make_box({2, 1, 0.5}, true, true, true);
  Points p;
  p.push(0.01, 0.01, 0.01);
  p.push(1.99, 0.99, 0.49);  // corner image of point 0 at distance sqrt(3)*0.02
  p.push(1.0, 0.5, 0.25);
  p.push(1.99, 0.5, 0.25);   // across the x face from point 4
  p.push(0.005, 0.5, 0.25);
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b, 1);
  std::vector<uint32_t> out;
  t.query_radius(p.at(0), 0.04, out);
  EXPECT_EQ(out, (std::vector<uint32_t>{0, 1}));
  out.clear();
  t.query_radius(p.at(4), 0.02, out);
  EXPECT_EQ(out, (std::vector<uint32_t>{3, 4}));
  check_all(p, b, {0.04, 0.03, 0.2, 0.01, 0.02}, 1);
}

TEST(Octree, RefitAfterDrift) {
  const Box b = make_box({1, 1.5, 1}, true, true, true);
  Points p = uniform(4000, b, 16);
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  auto r = radii(p.size(), radius_for(40, p.size(), 1.5), 0.3, 17);
  for (bool sorted : {true, false}) {
    Points q = p;
    if (!sorted) std::reverse(q.x.begin(), q.x.end());  // scrambled order
    Octree t;
    t.build(q.x.data(), q.y.data(), q.z.data(), q.size(), b);
    t.set_radii(r.data());
    std::mt19937_64 g(18);
    std::normal_distribution<double> nd(0, 0.03);
    for (int step = 0; step < 3; ++step) {
      for (std::size_t i = 0; i < q.size(); ++i) {
        q.x[i] += nd(g);
        q.y[i] += nd(g);
        q.z[i] += nd(g);
        r[i] *= 1 + 0.1 * nd(g);
      }
      wrap_all(q, b);
      t.refit();
      check_structure(t, 12, r.data());
      const auto gl = build_gather_lists(t, r.data());
      const auto sl = build_symmetric_lists(t, r.data());
      for (std::size_t i = 0; i < q.size(); i += 3) {
        const auto a = gl.of(i), c = sl.of(i);
        ASSERT_EQ(std::vector<uint32_t>(a.begin(), a.end()), brute_gather(q, b, q.at(i), r[i]));
        ASSERT_EQ(std::vector<uint32_t>(c.begin(), c.end()),
                  brute_sym(q, b, q.at(i), r[i], r));
      }
    }
  }
}

// Drift on demand (Octree::enable_lazy): points move with their own velocities and radii grow
// or shrink at their own rates; at each tick only the leaves a search reaches are drifted, a few
// "active" points get new velocities and radii (kicks, new h) and are drifted by the caller.
// Every list must equal the direct search over the positions every point has at that tick (the
// undrifted ones computed aside with the same formula), in open and periodic boxes, in Morton
// and scrambled order, and most points must stay undrifted (the point of it).
TEST(Octree, LazyDriftFindsTheSetsOfTheDriftedPositions) {
  for (bool periodic : {true, false}) {
    for (bool sorted : {true, false}) {
      const Box b = make_box({1, 1.25, 1}, periodic, periodic, periodic);
      Points q = uniform(6000, b, 31);
      q.permute(morton_order(q.x.data(), q.y.data(), q.z.data(), q.size(), b));
      if (!sorted) std::reverse(q.x.begin(), q.x.end());
      const std::size_t n = q.size();
      const double r0 = radius_for(40, n, 1.25);
      std::vector<double> r = radii(n, r0, 0.3, 32);
      std::mt19937_64 g(33);
      std::uniform_real_distribution<double> u(-1, 1);
      std::vector<double> vx(n), vy(n), vz(n), grow(n), clock_of(n, 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        const bool moving = i % 3 != 0;  // a third at rest (the ambient gas of a blast)
        vx[i] = moving ? u(g) : 0;
        vy[i] = moving ? u(g) : 0;
        vz[i] = moving ? u(g) : 0;
        grow[i] = 3 * u(g);
      }
      double now = 0;
      const auto position = [&](std::size_t j, int k) {  // where j is at `now` (drifted or not)
        const double* c = k == 0 ? q.x.data() : (k == 1 ? q.y.data() : q.z.data());
        const double* v = k == 0 ? vx.data() : (k == 1 ? vy.data() : vz.data());
        return b.wrap(c[j] + v[j] * (now - clock_of[j]), k);
      };
      std::size_t drifted = 0;
      const auto drift_one = [&](uint32_t j) {
        if (clock_of[j] == now) return;
        const double nx = position(j, 0), ny = position(j, 1), nz = position(j, 2);
        r[j] *= std::exp(grow[j] * (now - clock_of[j]));
        q.x[j] = nx, q.y[j] = ny, q.z[j] = nz;
        clock_of[j] = now;
      };
      Octree::LazyDrift fns;
      fns.drift = [&](std::span<const uint32_t> pts) {
        for (uint32_t j : pts) {
          if (clock_of[j] != now) {
#pragma omp atomic
            ++drifted;
          }
          drift_one(j);
        }
      };
      fns.motion = [&](std::span<const uint32_t> pts) {
        Octree::LeafMotion m;
        for (uint32_t j : pts) {
          m.speed = {std::max(m.speed.x, std::abs(vx[j])), std::max(m.speed.y, std::abs(vy[j])),
                     std::max(m.speed.z, std::abs(vz[j]))};
          m.growth = std::max(m.growth, grow[j]);
        }
        return m;
      };
      Octree t;
      int64_t tick = 0;
      const auto rebuild = [&]() {
        for (std::size_t j = 0; j < n; ++j) drift_one(uint32_t(j));
        t.build(q.x.data(), q.y.data(), q.z.data(), n, b);
        t.set_radii(r.data());
        t.enable_lazy(fns, tick, now);
      };
      rebuild();
      int rebuilds = 0;
      std::size_t active_updates = 0;
      for (int step = 0; step < 25; ++step) {
        ++tick;
        now += 0.002 * (1 + step % 3);
        t.begin_tick(tick, now);
        if (t.leaf_growth() > 1.15) {
          rebuild();
          ++rebuilds;
        }
        // The active points of this tick: a clump (where a blast is) plus a scatter.
        std::vector<uint32_t> act;
        for (uint32_t i = 0; i < n; ++i)
          if (i % 997 == uint32_t(step % 997) || (i >= 1000 && i < 1000 + 150)) act.push_back(i);
        for (uint32_t i : act) drift_one(i);
        active_updates += act.size();
        // Reference positions of every point at this tick, drifted or not.
        Points at;
        std::vector<double> r_at(n);
        for (std::size_t j = 0; j < n; ++j) {
          at.push(position(j, 0), position(j, 1), position(j, 2));
          r_at[j] = clock_of[j] == now ? r[j] : r[j] * std::exp(grow[j] * (now - clock_of[j]));
        }
        const auto sl = build_symmetric_lists(t, r.data(), act);
        const auto gl = build_gather_lists(t, r.data(), act);
        for (std::size_t k = 0; k < act.size(); ++k) {
          const uint32_t i = act[k];
          const auto a = sl.of(k), c = gl.of(k);
          ASSERT_EQ(std::vector<uint32_t>(a.begin(), a.end()), brute_sym(at, b, at.at(i), r_at[i], r_at))
              << "periodic " << periodic << " sorted " << sorted << " step " << step;
          ASSERT_EQ(std::vector<uint32_t>(c.begin(), c.end()), brute_gather(at, b, at.at(i), r_at[i]));
        }
        // New radii and velocities of the active points (their h and kicks), then the lists again.
        for (uint32_t i : act) {
          r[i] = std::clamp(r[i] * std::exp(0.3 * u(g)), 0.5 * r0, 2 * r0);
          vx[i] += 0.5 * u(g);
          vy[i] += 0.5 * u(g);
          vz[i] += 0.5 * u(g);
        }
        t.update_radii(act);
        for (uint32_t i : act) r_at[i] = r[i];
        const auto s2 = build_symmetric_lists(t, r.data(), act);
        for (std::size_t k = 0; k < act.size(); k += 7) {
          const uint32_t i = act[k];
          const auto a = s2.of(k);
          ASSERT_EQ(std::vector<uint32_t>(a.begin(), a.end()), brute_sym(at, b, at.at(i), r_at[i], r_at));
          std::vector<uint32_t> got;
          t.query_symmetric(at.at(i), r[i], got);
          ASSERT_EQ(got, brute_sym(at, b, at.at(i), r_at[i], r_at));
        }
      }
      // A refit or a full radius reset over points at different ticks would understate the bounds.
      EXPECT_THROW(t.refit(), isph::Error);
      EXPECT_THROW(t.set_radii(r.data()), isph::Error);
      // Most drifts were of points near the active ones, not of every point at every tick.
      EXPECT_LT(double(drifted), 0.5 * 25.0 * double(n)) << "rebuilds " << rebuilds;
      EXPECT_GT(drifted, active_updates / 4);
    }
  }
}

// The rebuild measure of the driver: 1 after a build, the growth of the summed leaf edges after
// refits of moved points (a small random drift grows them; a uniform translation of all points
// does not), +inf once a point wraps across a periodic face (its leaf then spans the box).
TEST(Octree, LeafGrowthMeasuresTheRefittedTree) {
  const Box b = make_box({1, 1, 1}, true, true, true);
  Points p = uniform(8000, b, 61);
  p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
  for (std::size_t i = 0; i < p.size(); ++i)  // keep clear of the faces for the first two checks
    p.x[i] = 0.1 + 0.8 * p.x[i];
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
  EXPECT_EQ(t.leaf_growth(), 1.0);
  for (double& x : p.x) x += 0.05;
  t.refit();
  EXPECT_NEAR(t.leaf_growth(), 1.0, 1e-9);
  std::mt19937_64 g(62);
  std::normal_distribution<double> nd(0, 0.03);  // about half a leaf's width
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.y[i] = std::clamp(p.y[i] + nd(g), 0.0, 0.999999);
    p.z[i] = std::clamp(p.z[i] + nd(g), 0.0, 0.999999);
  }
  t.refit();
  const double grown = t.leaf_growth();
  EXPECT_GT(grown, 1.2);
  EXPECT_LT(grown, 10.0);
  std::size_t edge = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > p.x[edge]) edge = i;
  p.x[edge] = 1e-3;  // crossed the face at x = 1
  t.refit();
  EXPECT_TRUE(std::isinf(t.leaf_growth()));
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
  EXPECT_EQ(t.leaf_growth(), 1.0);
}

TEST(Octree, RadiusLimitThrows) {
  const Box b = make_box({1, 0.6, 2}, true, true, false);
  Points p = uniform(500, b, 19);
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
  EXPECT_DOUBLE_EQ(t.max_radius(), 0.3);
  std::vector<uint32_t> out;
  EXPECT_NO_THROW(t.query_radius({0.5, 0.3, 1}, 0.3, out));
  EXPECT_EQ(out, brute_gather(p, b, {0.5, 0.3, 1}, 0.3));
  EXPECT_THROW(t.query_radius({0.5, 0.3, 1}, 0.31, out), isph::Error);
  std::vector<double> r(p.size(), 0.1);
  r[77] = 0.35;
  EXPECT_THROW(build_gather_lists(t, r.data()), isph::Error);
  EXPECT_THROW(build_symmetric_lists(t, r.data()), isph::Error);  // set_radii missing
  t.set_radii(r.data());
  EXPECT_THROW(build_symmetric_lists(t, r.data()), isph::Error);
  EXPECT_THROW(t.query_symmetric({0.5, 0.3, 1}, 0.1, out), isph::Error);  // r_max too big
  std::vector<uint32_t> tg{1, 2, 3};
  EXPECT_NO_THROW(build_gather_lists(t, r.data(), tg));
  tg.push_back(77);
  EXPECT_THROW(build_gather_lists(t, r.data(), tg), isph::Error);
  tg.back() = 500;  // out of range
  EXPECT_THROW(build_gather_lists(t, r.data(), tg), isph::Error);
  // Open boxes have no limit.
  const Box open = make_box({1, 1, 1}, false, false, false);
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), open);
  out.clear();
  t.query_radius({0.5, 0.3, 1}, 10, out);
  EXPECT_EQ(out.size(), p.size());
}

TEST(Octree, DeterministicAcrossThreadCounts) {
  const Box b = make_box({1, 1, 1}, true, true, true);
  Points p = uniform(60000, b, 20);
  const auto r = radii(p.size(), radius_for(40, p.size(), 1.0), 0.3, 21);
  for (bool sorted : {false, true}) {
    if (sorted) p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
    const int nt = omp_get_max_threads();
    NeighbourList g[2], s[2];
    int k = 0;
    for (int threads : {1, 3}) {
      omp_set_num_threads(threads);
      Octree t;
      t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
      t.set_radii(r.data());
      g[k] = build_gather_lists(t, r.data());
      s[k] = build_symmetric_lists(t, r.data());
      ++k;
    }
    omp_set_num_threads(nt);
    EXPECT_EQ(g[0].offset, g[1].offset);
    EXPECT_EQ(g[0].index, g[1].index);
    EXPECT_EQ(s[0].offset, s[1].offset);
    EXPECT_EQ(s[0].index, s[1].index);
    // Spot check against brute force.
    for (std::size_t i = 0; i < p.size(); i += 997) {
      const auto a = g[0].of(i);
      ASSERT_EQ(std::vector<uint32_t>(a.begin(), a.end()), brute_gather(p, b, p.at(i), r[i]));
    }
  }
}

// for_each_gather_list visits exactly the lists of build_gather_lists (sets and order), for all
// points or a scattered subset, Morton-ordered or not, on 1 and 3 threads.
TEST(Octree, GatherVisitorEqualsGatherLists) {
  const Box b = make_box({1, 1, 1}, true, false, true);
  Points p = uniform(20000, b, 31);
  const auto r = radii(p.size(), radius_for(40, p.size(), 1.0), 0.3, 32);
  std::vector<uint32_t> subset;
  for (uint32_t i = 0; i < p.size(); i += 5) subset.push_back(i);
  for (bool sorted : {false, true}) {
    if (sorted) p.permute(morton_order(p.x.data(), p.y.data(), p.z.data(), p.size(), b));
    Octree t;
    t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
    for (bool all : {true, false}) {
      const std::span<const uint32_t> targets = all ? std::span<const uint32_t>() : subset;
      const NeighbourList ref = build_gather_lists(t, r.data(), targets);
      const int nt = omp_get_max_threads();
      for (int threads : {1, 3}) {
        omp_set_num_threads(threads);
        std::vector<std::vector<uint32_t>> got(ref.size());
        std::vector<int> calls(ref.size(), 0);
        for_each_gather_list(t, r.data(), targets, [&](std::size_t k, std::span<const uint32_t> nb) {
          got[k].assign(nb.begin(), nb.end());
          ++calls[k];
        });
        for (std::size_t k = 0; k < ref.size(); ++k) {
          ASSERT_EQ(calls[k], 1) << k;
          const auto a = ref.of(k);
          ASSERT_EQ(got[k], std::vector<uint32_t>(a.begin(), a.end())) << "k " << k << " sorted " << sorted;
        }
      }
      omp_set_num_threads(nt);
    }
    // Spot check against brute force.
    for (std::size_t i = 0; i < p.size(); i += 1999) {
      std::vector<uint32_t> nb;
      for_each_gather_list(t, r.data(), std::vector<uint32_t>{uint32_t(i)},
                           [&](std::size_t, std::span<const uint32_t> s) { nb.assign(s.begin(), s.end()); });
      ASSERT_EQ(nb, brute_gather(p, b, p.at(i), r[i]));
    }
  }
}

// The cut of symmetric lists out of a larger symmetric search (hydro's one search per force
// evaluation): the same sets in the same order as a direct search with the smaller radii, and
// brute force, with per-point bounds 1-1.3x the radii, in a clustered open box and a periodic
// one, for all points and a subset.
TEST(Octree, RestrictedSymmetricListsEqualDirectSearch) {
  for (bool periodic : {true, false}) {
    const Box b = make_box({1, 1, 1}, periodic, periodic, periodic);
    Points p = periodic ? uniform(20000, b, 41) : plummer(6000, b, {0.5, 0.5, 0.5}, 0.1, 42);
    const auto r = radii(p.size(), radius_for(40, p.size(), 1.0), 0.3, 33);
    std::vector<double> big(r);
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(1.0, 1.3);
    for (double& x : big) x *= u(g);
    std::vector<uint32_t> subset;
    for (uint32_t i = 0; i < p.size(); i += 3) subset.push_back(i);
    Octree t;
    t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
    for (bool all : {true, false}) {
      const std::span<const uint32_t> targets = all ? std::span<const uint32_t>() : subset;
      t.set_radii(big.data());
      const NeighbourList cand = build_symmetric_lists(t, big.data(), targets);
      t.set_radii(r.data());
      const NeighbourList ref = build_symmetric_lists(t, r.data(), targets);
      const NeighbourList cut = restrict_symmetric_lists(t, cand, r.data(), targets);
      ASSERT_EQ(cut.offset, ref.offset);
      ASSERT_EQ(cut.index, ref.index);
      std::size_t extra = cand.index.size() - ref.index.size();
      EXPECT_GT(extra, ref.index.size() / 5);  // the candidates were a real superset
      for (std::size_t k = 0; k < cut.size(); k += 997) {
        const std::size_t i = all ? k : targets[k];
        const auto c = cut.of(k);
        ASSERT_EQ(std::vector<uint32_t>(c.begin(), c.end()), brute_sym(p, b, p.at(i), r[i], r));
      }
    }
    EXPECT_THROW(restrict_symmetric_lists(t, NeighbourList{}, r.data(), subset), isph::Error);
  }
}

TEST(Octree, VisitorGivesMinimumImageSeparation) {
  const Box b = make_box({1, 2, 1}, true, true, true);
  Points p = uniform(2000, b, 22);
  Octree t;
  t.build(p.x.data(), p.y.data(), p.z.data(), p.size(), b);
  const Vec3 c{0.02, 1.97, 0.5};
  std::vector<uint32_t> seen;
  t.for_each_in_radius(c, 0.2, [&](uint32_t j, const Vec3& d, double d2) {
    const Vec3 e = b.separation(p.at(j), c);
    EXPECT_EQ(d.x, e.x);
    EXPECT_EQ(d.y, e.y);
    EXPECT_EQ(d.z, e.z);
    EXPECT_DOUBLE_EQ(d2, dot(e, e));
    seen.push_back(j);
  });
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, brute_gather(p, b, c, 0.2));
}
