// Tree gravity: node moments and the per-target walk (see tree_gravity.hpp).
#include "gravity/tree_gravity.hpp"

#include <algorithm>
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
  double sep(double d, int k) const {
    d = d > hl[k] ? d - wl[k] : d;
    return d < -hl[k] ? d + wl[k] : d;
  }
  // Squared minimum-image distance from p to the box [lo, hi].
  double box_dist2(const Vec3& lo, const Vec3& hi, const Vec3& p) const {
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double a = lo[k] - p[k], b = p[k] - hi[k];
      double d = std::min(std::max(a, b), gl[k] + std::min(a, b));
      d = std::max(d, 0.0);
      s += d * d;
    }
    return s;
  }
};

// Pair term (softened, optionally truncated): adds to a, ph. d = x_source - x_target. With a
// table the truncation is interpolated (tree walk), without it evaluated exactly (reference).
inline void pair_term(const Vec3& d, double r2, double m, double h, double rs, double G, Vec3& a,
                      double& ph, const detail::TruncationTable* table = nullptr) {
  const double r = std::sqrt(r2);
  const SplineFactors sf = spline_softened(r, h);
  double ff = 1, fp = 1;
  if (rs > 0) {
    if (table) {
      double E, e;
      table->lookup(r / rs, E, e);
      fp = E;
      ff = E + r / (rs * std::sqrt(std::numbers::pi)) * e;
    } else {
      detail::truncation_factors(r, rs, ff, fp);
    }
  }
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
#pragma omp parallel for schedule(static) if (n > 16384)
  for (std::size_t s = 0; s < n; ++s) {
    const uint32_t i = tree.point_of(static_cast<uint32_t>(s));
    slot_mass_[s] = mass[i];
    slot_eps_[s] = softening[i];
  }
  mom_.assign(nodes.size(), NodeMoments{});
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
  const double theta2 = par.theta * par.theta;
  if (short_range) table_.build(2.0 * par.r_cut / rs + 1.0);
  const detail::TruncationTable& tab = table_;
  const double inv_rs = short_range ? 1.0 / rs : 0.0;
  const int64_t nt = static_cast<int64_t>(targets.size());
  uint64_t interactions = 0;
  if (nodes.empty()) {
    for (int64_t k = 0; k < nt; ++k) {
      acc[k] = {};
      pot[k] = 0;
    }
    return 0;
  }
#pragma omp parallel for schedule(dynamic, 32) reduction(+ : interactions)
  for (int64_t k = 0; k < nt; ++k) {
    const uint32_t i = targets[k];
    const Vec3 p{px[i], py[i], pz[i]};
    const double eps_i = eps_[i];
    const double aold = a_old ? a_old[i] : 0.0;
    const bool relative = par.opening == Opening::Relative && aold > 0;
    const double rel = relative ? par.alpha * aold / G : 0.0;  // accept if M l^2 <= rel r^4
    Vec3 a{};
    double ph = 0;
    uint64_t inter = 0;
    int32_t stack[512];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
      const int32_t n = stack[--sp];
      const tree::Node& nd = nodes[n];
      const NodeMoments& m = mom_[n];
      if (!(m.mass != 0)) continue;
      if (short_range && w.box_dist2(nd.lo, nd.hi, p) > rcut2) continue;
      const Vec3 d{w.sep(p.x - m.com.x, 0), w.sep(p.y - m.com.y, 1), w.sep(p.z - m.com.z, 2)};
      const double r2 = d.x * d.x + d.y * d.y + d.z * d.z;
      const double hmax = kSplineSupport * std::max(eps_i, m.eps_max);
      bool open = r2 <= hmax * hmax || m.len > len_open;
      if (!open) {
        const double l2 = m.len * m.len;
        open = relative ? m.mass * l2 > rel * r2 * r2 : l2 > theta2 * r2;
      }
      if (!open) {
        const double cx = w.sep(p.x - m.centre.x, 0), cy = w.sep(p.y - m.centre.y, 1),
                     cz = w.sep(p.z - m.centre.z, 2);
        const double lim = 0.6 * m.len;
        open = std::abs(cx) < lim && std::abs(cy) < lim && std::abs(cz) < lim;
      }
      if (!open) {
        // Multipole term, d = x_target - com.
        const double r = std::sqrt(r2);
        detail::Radial g;
        if (short_range) {
          double E, e;
          tab.lookup(r * inv_rs, E, e);
          g = detail::truncated_from(r, rs, E, e);
        } else {
          g = detail::newtonian(r);
        }
        double ax = m.mass * g.g1 * d.x, ay = m.mass * g.g1 * d.y, az = m.mass * g.g1 * d.z;
        double phi = m.mass * g.g;
        if (par.quadrupole) {
          const double* s = m.s;
          const double sdx = s[0] * d.x + s[1] * d.y + s[2] * d.z;
          const double sdy = s[1] * d.x + s[3] * d.y + s[4] * d.z;
          const double sdz = s[2] * d.x + s[4] * d.y + s[5] * d.z;
          const double dsd = d.x * sdx + d.y * sdy + d.z * sdz;
          const double tr = s[0] + s[3] + s[5];
          const double c1 = 0.5 * (tr * g.g2 + g.g3 * dsd);
          ax += c1 * d.x + g.g2 * sdx;
          ay += c1 * d.y + g.g2 * sdy;
          az += c1 * d.z + g.g2 * sdz;
          phi += 0.5 * (tr * g.g1 + dsd * g.g2);
        }
        a.x += G * ax;
        a.y += G * ay;
        a.z += G * az;
        ph -= G * phi;
        ++inter;
        continue;
      }
      if (nd.child >= 0) {
        for (int32_t c = nd.n_children - 1; c >= 0; --c) stack[sp++] = nd.child + c;
        continue;
      }
      const uint32_t e = nd.first + nd.count;
      for (uint32_t s = nd.first; s < e; ++s) {
        if (tree_->point_of(s) == i) continue;
        const Vec3 ds{w.sep(X[s] - p.x, 0), w.sep(Y[s] - p.y, 1), w.sep(Z[s] - p.z, 2)};
        const double q2 = ds.x * ds.x + ds.y * ds.y + ds.z * ds.z;
        if (q2 > rcut2) continue;
        const double h = kSplineSupport * std::max(eps_i, slot_eps_[s]);
        pair_term(ds, q2, slot_mass_[s], h, rs, G, a, ph, short_range ? &tab : nullptr);
        ++inter;
      }
    }
    acc[k] = a;
    pot[k] = ph;
    interactions += inter;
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
