// Tree gravity: node moments and the per-target walk (see tree_gravity.hpp).
#include "gravity/tree_gravity.hpp"

#include <algorithm>
#include <type_traits>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"
#include "gravity/kernels.hpp"
#include "gravity/softening.hpp"

namespace isph::gravity {

namespace {

struct Wrap {
  double wl[3] = {0, 0, 0}, hl[3], gl[3];
  explicit Wrap(const Box& box) {
    const double inf = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      wl[k] = box.periodic[k] ? box.length[k] : 0.0;
      hl[k] = box.periodic[k] ? 0.5 * box.length[k] : inf;
      gl[k] = box.periodic[k] ? box.length[k] : inf;
    }
  }
  // Minimum image of a separation d along a dimension with half length `half` and length `len`
  // (half = inf where open); branch-free, for the vector loops too.
  static double min_image(double d, double half, double len) {
    d = d > half ? d - len : d;
    return d < -half ? d + len : d;
  }
  double sep(double d, int k) const { return min_image(d, hl[k], wl[k]); }
  // Minimum-image separation of the intervals [lo, hi] and [a, b] along dimension k (0 where
  // they overlap): the distance a point of one can be from the other at least.
  double gap(double lo, double hi, double a, double b, int k) const {
    const double d1 = a - hi, d2 = lo - b;  // > 0 when [a, b] lies above / below [lo, hi]
    return std::max(std::min(std::max(d1, d2), gl[k] + std::min(d1, d2)), 0.0);
  }
  // Squared minimum-image distance from p to the box [lo, hi].
  double box_dist2(const Vec3& lo, const Vec3& hi, const Vec3& p) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = gap(lo[k], hi[k], p[k], p[k], k);
      s += d * d;
    }
    return s;
  }
};

// Pair term of the direct-summation reference (softened, truncated exactly with r_s > 0): adds
// to a, ph. d = x_source - x_target.
inline void pair_term(const Vec3& d, double r2, double m, double h, double rs, double G, Vec3& a,
                      double& ph) {
  const double r = std::sqrt(r2);
  const SplineFactors sf = spline_softened(r, h);
  double ff = 1, fp = 1;
  if (rs > 0) detail::truncation_factors(r, rs, ff, fp);
  const double s = G * m * sf.f * ff;
  a.x += s * d.x;
  a.y += s * d.y;
  a.z += s * d.z;
  ph += G * m * sf.phi * fp;
}

}  // namespace

void TreeGravity::set_sources(const tree::Octree& tree, const double* mass, const double* softening) {
  tree_ = &tree;
  mass_ = mass;
  eps_ = softening;
  const auto& nodes = tree.nodes();
  const std::size_t n = tree.size();
  slot_mass_.resize(n);
  slot_eps_.resize(n);
  slot_of_.resize(n);
#pragma omp parallel for schedule(static) if (n > 16384)
  for (std::size_t s = 0; s < n; ++s) {
    const uint32_t i = tree.point_of(static_cast<uint32_t>(s));
    slot_mass_[s] = mass[i];
    slot_eps_[s] = softening[i];
    slot_of_[i] = static_cast<uint32_t>(s);
  }
  mom_.resize(nodes.size());  // every field of every node is written below (no fill: 120 B per node per step)
  const double *X = tree.slot_x(), *Y = tree.slot_y(), *Z = tree.slot_z();
  // Leaves from their points (independent, parallel); then internal nodes bottom-up: children
  // always have larger indices than their parent, so a reverse sweep sees children first.
  const int64_t nn = static_cast<int64_t>(nodes.size());
#pragma omp parallel for schedule(dynamic, 256)
  for (int64_t k = 0; k < nn; ++k) {
    const tree::Node& nd = nodes[k];
    NodeMoments& m = mom_[k];
    m.len = std::max({nd.hi.x - nd.lo.x, nd.hi.y - nd.lo.y, nd.hi.z - nd.lo.z});
    m.centre = 0.5 * (nd.lo + nd.hi);
    for (double& v : m.s) v = 0;
    if (nd.child >= 0) continue;
    double M = 0, cx = 0, cy = 0, cz = 0, em = 0;
    const uint32_t e = nd.first + nd.count;
    for (uint32_t s = nd.first; s < e; ++s) {
      const double w = slot_mass_[s];
      M += w;
      cx += w * X[s];
      cy += w * Y[s];
      cz += w * Z[s];
      em = std::max(em, slot_eps_[s]);
    }
    m.mass = M;
    m.eps_max = em;
    m.com = M > 0 ? Vec3{cx / M, cy / M, cz / M} : m.centre;
    for (uint32_t s = nd.first; s < e; ++s) {
      const double w = slot_mass_[s];
      const double dx = X[s] - m.com.x, dy = Y[s] - m.com.y, dz = Z[s] - m.com.z;
      m.s[0] += w * dx * dx;
      m.s[1] += w * dx * dy;
      m.s[2] += w * dx * dz;
      m.s[3] += w * dy * dy;
      m.s[4] += w * dy * dz;
      m.s[5] += w * dz * dz;
    }
  }
  for (int64_t k = nn - 1; k >= 0; --k) {
    const tree::Node& nd = nodes[k];
    if (nd.child < 0) continue;
    NodeMoments& m = mom_[k];
    double M = 0, cx = 0, cy = 0, cz = 0, em = 0;
    for (int32_t c = nd.child; c < nd.child + nd.n_children; ++c) {
      const NodeMoments& q = mom_[c];
      M += q.mass;
      cx += q.mass * q.com.x;
      cy += q.mass * q.com.y;
      cz += q.mass * q.com.z;
      em = std::max(em, q.eps_max);
    }
    m.mass = M;
    m.eps_max = em;
    m.com = M > 0 ? Vec3{cx / M, cy / M, cz / M} : m.centre;
    // Parallel-axis theorem: S = sum_c [S_c + M_c (com_c - com)(com_c - com)^T].
    for (int32_t c = nd.child; c < nd.child + nd.n_children; ++c) {
      const NodeMoments& q = mom_[c];
      const Vec3 d = q.com - m.com;
      m.s[0] += q.s[0] + q.mass * d.x * d.x;
      m.s[1] += q.s[1] + q.mass * d.x * d.y;
      m.s[2] += q.s[2] + q.mass * d.x * d.z;
      m.s[3] += q.s[3] + q.mass * d.y * d.y;
      m.s[4] += q.s[4] + q.mass * d.y * d.z;
      m.s[5] += q.s[5] + q.mass * d.z * d.z;
    }
  }
}

namespace {

// A group of targets (consecutive in tree-slot order, below one node of at most
// TreeParams::group_targets targets and group_points points): one walk with the opening criteria
// applied to the whole group, then the interaction lists it produced evaluated for each target
// (vector loops over the lists).

struct Group {
  uint32_t begin, end;  // range in the slot-sorted target order
};

// The walk's result for one group: the accepted nodes and the opened leaves.
struct Walk {
  std::vector<int32_t> acc_nodes, open_leaves;
};

// The per-thread interaction lists of one group: accepted nodes (monopole + second moments)
// and the points of opened leaves. T = double: absolute coordinates (periodic boxes take the
// minimum image per term); T = float (TreeParams::single_precision, open boxes): coordinates
// relative to `ref`, the group's centre, taken in double before the rounding, so that the float
// differences keep ~1e-7 of each separation.
template <class T>
struct Lists {
  std::vector<T> nx, ny, nz, nm, s0, s1, s2, s3, s4, s5;
  std::vector<T> px, py, pz, pm, pe;
  std::vector<uint32_t> pid;
  // Copies the accepted nodes' moments and the opened leaves' points into the SoA lists.
  void pack(const Walk& wk, const std::vector<NodeMoments>& mom, const std::vector<tree::Node>& nodes,
            const double* X, const double* Y, const double* Z, const double* mass, const double* eps,
            const Vec3& ref) {
    const std::size_t nn = wk.acc_nodes.size();
    for (auto* v : {&nx, &ny, &nz, &nm, &s0, &s1, &s2, &s3, &s4, &s5}) v->resize(nn);
    for (std::size_t c = 0; c < nn; ++c) {
      const NodeMoments& m = mom[static_cast<std::size_t>(wk.acc_nodes[c])];
      nx[c] = T(m.com.x - ref.x);
      ny[c] = T(m.com.y - ref.y);
      nz[c] = T(m.com.z - ref.z);
      nm[c] = T(m.mass);
      s0[c] = T(m.s[0]);
      s1[c] = T(m.s[1]);
      s2[c] = T(m.s[2]);
      s3[c] = T(m.s[3]);
      s4[c] = T(m.s[4]);
      s5[c] = T(m.s[5]);
    }
    std::size_t np = 0;
    for (const int32_t l : wk.open_leaves) np += nodes[static_cast<std::size_t>(l)].count;
    for (auto* v : {&px, &py, &pz, &pm, &pe}) v->resize(np);
    pid.resize(np);
    std::size_t q = 0;
    for (const int32_t l : wk.open_leaves) {
      const tree::Node& nd = nodes[static_cast<std::size_t>(l)];
      for (uint32_t s = nd.first; s < nd.first + nd.count; ++s, ++q) {
        px[q] = T(X[s] - ref.x);
        py[q] = T(Y[s] - ref.y);
        pz[q] = T(Z[s] - ref.z);
        pm[q] = T(mass[s]);
        pe[q] = T(eps[s]);
        pid[q] = s;
      }
    }
  }
};

// One target against a group's lists (G = 1): the accepted nodes' monopole + quadrupole terms
// (d = x_target - com) and the spline-softened particle terms (pair softening max(eps_i,
// eps_j); the target itself and, TreePM, pairs beyond r_cut masked). Branch-free vector loops;
// SR (TreePM short range, double only) multiplies every term by the erfc truncation. The sums
// run in T (per vector lane) and are returned in double.
template <class T, bool SR>
void eval_target(const Lists<T>& L, const Wrap& w, const detail::TruncationTable& tab, double rs, double rcut2_d,
                 bool quad, T xi, T yi, T zi, T eps_i, uint32_t self, Vec3& acc, double& pot) {
  static_assert(!SR || std::is_same_v<T, double>, "the TreePM short range is evaluated in double");
  constexpr bool wrap = std::is_same_v<T, double>;  // the float lists are relative (open boxes)
  const std::size_t nn = L.nm.size(), np = L.pm.size();
  const T *NX = L.nx.data(), *NY = L.ny.data(), *NZ = L.nz.data(), *NM = L.nm.data();
  const T *S0 = L.s0.data(), *S1 = L.s1.data(), *S2 = L.s2.data(), *S3 = L.s3.data(), *S4 = L.s4.data(),
          *S5 = L.s5.data();
  const T *PX = L.px.data(), *PY = L.py.data(), *PZ = L.pz.data(), *PM = L.pm.data(), *PE = L.pe.data();
  const uint32_t* PID = L.pid.data();
  const double wx = w.wl[0], wy = w.wl[1], wz = w.wl[2], hx = w.hl[0], hy = w.hl[1], hz = w.hl[2];
  const double inv_rs = SR ? 1.0 / rs : 0.0;
  const T q2 = quad ? T(1) : T(0), rcut2 = T(rcut2_d), half = T(0.5), support = T(kSplineSupport);
  const double *Et = tab.E.data(), *et = tab.e.data(), idx = tab.inv_dx;
  T ax = 0, ay = 0, az = 0, ph = 0;
#pragma omp simd reduction(+ : ax, ay, az, ph)
  for (std::size_t c = 0; c < nn; ++c) {
    T dx = xi - NX[c], dy = yi - NY[c], dz = zi - NZ[c];
    if constexpr (wrap) {
      dx = Wrap::min_image(dx, hx, wx);
      dy = Wrap::min_image(dy, hy, wy);
      dz = Wrap::min_image(dz, hz, wz);
    }
    const T r = std::sqrt(dx * dx + dy * dy + dz * dz);
    // Initialised from one expression: a struct declared first and assigned in the branches
    // kept GCC 12 from vectorising the float instance (scalar code, 1.7x the double's time).
    const detail::RadialT<T> g = [&] {
      if constexpr (SR) {
        double E, e;
        detail::truncation_lookup(Et, et, idx, r * inv_rs, E, e);
        return detail::truncated_from(r, rs, E, e);
      } else {
        return detail::newtonian(r);
      }
    }();
    const T M = NM[c];
    const T sdx = S0[c] * dx + S1[c] * dy + S2[c] * dz;
    const T sdy = S1[c] * dx + S3[c] * dy + S4[c] * dz;
    const T sdz = S2[c] * dx + S4[c] * dy + S5[c] * dz;
    const T dsd = dx * sdx + dy * sdy + dz * sdz;
    const T tr = S0[c] + S3[c] + S5[c];
    const T c1 = q2 * half * (tr * g.g2 + g.g3 * dsd), c2 = q2 * g.g2;
    ax += M * g.g1 * dx + c1 * dx + c2 * sdx;
    ay += M * g.g1 * dy + c1 * dy + c2 * sdy;
    az += M * g.g1 * dz + c1 * dz + c2 * sdz;
    ph -= M * g.g + q2 * half * (tr * g.g1 + dsd * g.g2);
  }
  T bx = 0, by = 0, bz = 0, bp = 0;
#pragma omp simd reduction(+ : bx, by, bz, bp)
  for (std::size_t c = 0; c < np; ++c) {
    T dx = PX[c] - xi, dy = PY[c] - yi, dz = PZ[c] - zi;
    if constexpr (wrap) {
      dx = Wrap::min_image(dx, hx, wx);
      dy = Wrap::min_image(dy, hy, wy);
      dz = Wrap::min_image(dz, hz, wz);
    }
    const T r2 = dx * dx + dy * dy + dz * dz;
    const T r = std::sqrt(r2);
    const SplineFactorsT<T> sf = spline_softened(r, support * std::max(eps_i, PE[c]));
    T ff = 1, fp = 1;
    if constexpr (SR) {
      double E, e;
      detail::truncation_lookup(Et, et, idx, r * inv_rs, E, e);
      fp = E;
      ff = E + r * inv_rs * (1.0 / std::sqrt(std::numbers::pi)) * e;
    }
    const T mm = (PID[c] != self && r2 <= rcut2) ? PM[c] : T(0);
    const T sc = mm * sf.f * ff;
    bx += sc * dx;
    by += sc * dy;
    bz += sc * dz;
    bp += mm * sf.phi * fp;
  }
  acc = {double(ax) + double(bx), double(ay) + double(by), double(az) + double(bz)};
  pot = double(ph) + double(bp);
}

}  // namespace

uint64_t TreeGravity::evaluate(std::span<const uint32_t> targets, const double* a_old,
                               const TreeParams& par, Vec3* acc, double* pot) const {
  if (tree_ == nullptr) throw Error("TreeGravity::evaluate: set_sources() was not called");
  const auto& nodes = tree_->nodes();
  const Box& box = tree_->box();
  const Wrap w(box);
  const double *X = tree_->slot_x(), *Y = tree_->slot_y(), *Z = tree_->slot_z();
  const double *px = tree_->x(), *py = tree_->y(), *pz = tree_->z();
  const double rs = par.r_split, G = par.G;
  const bool short_range = rs > 0;
  const double rcut2 = short_range ? par.r_cut * par.r_cut : std::numeric_limits<double>::infinity();
  // With the minimum image, nodes larger than a quarter of the box are always opened.
  double len_open = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k)
    if (box.periodic[k]) len_open = std::min(len_open, 0.25 * box.length[k]);
  const double theta2 = par.theta * par.theta, accept2 = par.theta_accept * par.theta_accept;
  if (short_range) table_.build(2.0 * par.r_cut / rs + 1.0);
  const detail::TruncationTable& tab = table_;
  const bool quad = par.quadrupole;
  const std::size_t nt = targets.size();
  if (nodes.empty()) {
    for (std::size_t k = 0; k < nt; ++k) {
      acc[k] = {};
      pot[k] = 0;
    }
    return 0;
  }
  // Targets in tree-slot order, cut into groups below nodes of at most group_targets targets and
  // group_points points (spatially compact by construction).
  std::vector<uint32_t> order(nt);
  for (std::size_t k = 0; k < nt; ++k) order[k] = static_cast<uint32_t>(k);
  std::vector<uint32_t> tslot(nt);
  for (std::size_t k = 0; k < nt; ++k) tslot[k] = slot_of_[targets[k]];
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return tslot[a] < tslot[b]; });
  std::vector<uint32_t> sorted_slot(nt);
  for (std::size_t k = 0; k < nt; ++k) sorted_slot[k] = tslot[order[k]];
  std::vector<Group> groups;
  {
    struct Item { int32_t node; uint32_t b, e; };
    std::vector<Item> st{{0, 0, static_cast<uint32_t>(nt)}};
    while (!st.empty()) {
      const Item it = st.back();
      st.pop_back();
      if (it.b == it.e) continue;
      const tree::Node& nd = nodes[it.node];
      if (nd.child < 0 || (nd.count <= par.group_points && it.e - it.b <= par.group_targets)) {
        groups.push_back({it.b, it.e});
        continue;
      }
      uint32_t b = it.b;
      for (int32_t c = nd.child; c < nd.child + nd.n_children; ++c) {
        const uint32_t last = nodes[c].first + nodes[c].count;
        const uint32_t e = static_cast<uint32_t>(
            std::lower_bound(sorted_slot.begin() + b, sorted_slot.begin() + it.e, last) - sorted_slot.begin());
        st.push_back({c, b, e});
        b = e;
      }
    }
  }
  const int64_t ngroups = static_cast<int64_t>(groups.size());
  uint64_t interactions = 0;
  // Single precision: open boxes without TreePM (TreeParams::single_precision).
  const bool single = par.single_precision && !short_range && !box.any_periodic();
#pragma omp parallel reduction(+ : interactions)
  {
    Walk wk;
    Lists<double> L;
    Lists<float> LF;
    std::vector<int32_t> stack;
    stack.reserve(512);
#pragma omp for schedule(dynamic, 4)
    for (int64_t gi = 0; gi < ngroups; ++gi) {
      const Group grp = groups[static_cast<std::size_t>(gi)];
      // The group's box, largest softening and opening tolerances: a node accepted for the
      // box is accepted for each of its targets by that target's own criterion (distances to
      // the box are never larger than to the target; relative: the smallest |a_old|).
      Vec3 glo{1e300, 1e300, 1e300}, ghi{-1e300, -1e300, -1e300};
      double eps_g = 0, amin = std::numeric_limits<double>::infinity();
      bool any_geo = false;
      for (uint32_t q = grp.begin; q < grp.end; ++q) {
        const uint32_t i = targets[order[q]];
        const Vec3 p{px[i], py[i], pz[i]};
        for (int k = 0; k < 3; ++k) {
          glo[k] = std::min(glo[k], p[k]);
          ghi[k] = std::max(ghi[k], p[k]);
        }
        eps_g = std::max(eps_g, eps_[i]);
        const double ao = a_old ? a_old[i] : 0.0;
        if (par.opening == Opening::Relative && ao > 0)
          amin = std::min(amin, ao);
        else
          any_geo = true;
      }
      const bool any_rel = amin < std::numeric_limits<double>::infinity();
      const double rel = any_rel ? par.alpha * amin / G : 0.0;  // accept if M l^2 <= rel r^4
      wk.acc_nodes.clear();
      wk.open_leaves.clear();
      stack.clear();
      stack.push_back(0);
      while (!stack.empty()) {
        const int32_t n = stack.back();
        stack.pop_back();
        const tree::Node& nd = nodes[n];
        const NodeMoments& m = mom_[n];
        if (!(m.mass != 0)) continue;
        if (short_range) {
          double g2 = 0;
          for (int k = 0; k < 3; ++k) {
            const double g = w.gap(glo[k], ghi[k], nd.lo[k], nd.hi[k], k);
            g2 += g * g;
          }
          if (g2 > rcut2) continue;
        }
        const double r2 = w.box_dist2(glo, ghi, m.com);  // com to the nearest point of the group box
        const double hmax = kSplineSupport * std::max(eps_g, m.eps_max);
        bool open = r2 <= hmax * hmax || m.len > len_open;
        if (!open) {
          const double l2 = m.len * m.len;
          open = (any_rel && m.mass * l2 > rel * r2 * r2 && l2 >= accept2 * r2) || (any_geo && l2 > theta2 * r2);
        }
        if (!open) {
          // GADGET-2's guard: open when a target can lie within 0.6 l of the node's centre.
          const double lim = 0.6 * m.len;
          bool inside = true;
          for (int k = 0; k < 3 && inside; ++k)
            inside = w.gap(glo[k], ghi[k], m.centre[k], m.centre[k], k) < lim;
          open = inside;
        }
        if (!open) {
          wk.acc_nodes.push_back(n);
          continue;
        }
        if (nd.child >= 0) {
          for (int32_t c = nd.n_children - 1; c >= 0; --c) stack.push_back(nd.child + c);
          continue;
        }
        wk.open_leaves.push_back(n);
      }
      // The lists in the group's precision (single: relative to its centre), then each target.
      auto eval_group = [&](auto& LL, const Vec3& ref) {
        using T = std::remove_reference_t<decltype(LL.nm[0])>;
        LL.pack(wk, mom_, nodes, X, Y, Z, slot_mass_.data(), slot_eps_.data(), ref);
        for (uint32_t q = grp.begin; q < grp.end; ++q) {
          const uint32_t k = order[q];
          const uint32_t i = targets[k];
          const T xi = T(px[i] - ref.x), yi = T(py[i] - ref.y), zi = T(pz[i] - ref.z), ei = T(eps_[i]);
          Vec3 a;
          double ph;
          if constexpr (std::is_same_v<T, double>) {
            if (short_range)
              eval_target<double, true>(LL, w, tab, rs, rcut2, quad, xi, yi, zi, ei, tslot[k], a, ph);
            else
              eval_target<double, false>(LL, w, tab, rs, rcut2, quad, xi, yi, zi, ei, tslot[k], a, ph);
          } else {
            eval_target<T, false>(LL, w, tab, rs, rcut2, quad, xi, yi, zi, ei, tslot[k], a, ph);
          }
          acc[k] = G * a;
          pot[k] = G * ph;
          interactions += LL.nm.size() + LL.pm.size();
        }
      };
      if (single)
        eval_group(LF, 0.5 * (glo + ghi));
      else
        eval_group(L, Vec3{0, 0, 0});  // absolute coordinates: x - 0 is x exactly
    }
  }
  return interactions;
}

void direct_summation(const double* x, const double* y, const double* z, const double* mass,
                      const double* softening, std::size_t n, const Box& box,
                      std::span<const uint32_t> targets, const TreeParams& par, Vec3* acc,
                      double* pot) {
  const Wrap w(box);
  const double rs = par.r_split;
  const double rcut2 = rs > 0 ? par.r_cut * par.r_cut : std::numeric_limits<double>::infinity();
  const int64_t nt = static_cast<int64_t>(targets.size());
#pragma omp parallel for schedule(dynamic, 16)
  for (int64_t k = 0; k < nt; ++k) {
    const uint32_t i = targets[k];
    Vec3 a{};
    double ph = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const Vec3 d{w.sep(x[j] - x[i], 0), w.sep(y[j] - y[i], 1), w.sep(z[j] - z[i], 2)};
      const double r2 = d.x * d.x + d.y * d.y + d.z * d.z;
      if (r2 > rcut2) continue;
      pair_term(d, r2, mass[j], kSplineSupport * std::max(softening[i], softening[j]), rs, par.G, a, ph);
    }
    acc[k] = a;
    pot[k] = ph;
  }
}

}  // namespace isph::gravity
