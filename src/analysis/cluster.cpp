#include "analysis/cluster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"

namespace isph::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vec3 wrap_point(const Box& b, Vec3 c) {
  for (int k = 0; k < 3; ++k) c[k] = b.wrap(c[k], k);
  return c;
}

// The index range [first, last) of a zoom's boundary particles (PartType2 and 3, contiguous):
// tens of times heavier than the high-resolution ones, they make no halo of their own.
std::pair<std::size_t, std::size_t> boundary_range(const Particles& p) {
  return {p.offset(2), p.offset(3) + p.count_of(3)};
}

// Squared distances of all particles to c (minimum image).
std::vector<double> dist2_all(const Particles& p, const Vec3& c) {
  std::vector<double> r2(p.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 d = p.box.separation(p.pos(i), c);
    r2[i] = dot(d, d);
  }
  return r2;
}

struct Shrunk {
  Vec3 centre;
  int iterations = 0;
};

// Shrinking spheres from (c0, r0) over the candidate set `sel`.
Shrunk shrink_spheres(const Particles& p, Vec3 c, double r, std::vector<uint32_t> sel,
                      const FrameOptions& o, const std::string& path) {
  Shrunk s;
  if (sel.empty()) throw Error(path + ": cluster centre: no particles inside the start sphere (empty selection)");
  const double f = 1.0 - o.shrink;
  if (!(f > 0 && f < 1)) throw Error("cluster centre: shrink must lie in (0, 1)");
  std::vector<uint32_t> next;
  for (;;) {
    // Members of the sphere (c, r) among the candidates.
    next.clear();
    double mt = 0;
    Vec3 acc{0, 0, 0};
    for (uint32_t i : sel) {
      const Vec3 d = p.box.separation(p.pos(i), c);
      if (dot(d, d) < r * r) {
        next.push_back(i);
        mt += p.mass[i];
        acc += p.mass[i] * d;
      }
    }
    if (next.size() < std::max<std::size_t>(o.min_particles, 1) || !(mt > 0)) {
      if (s.iterations == 0 && next.empty())
        throw Error(path + ": cluster centre: no particles inside the start sphere of radius " + std::to_string(r) +
                    " (empty selection)");
      break;
    }
    c = wrap_point(p.box, c + acc * (1.0 / mt));
    sel.swap(next);
    ++s.iterations;
    r *= f;
    if (r <= o.min_radius) break;
  }
  s.centre = c;
  return s;
}

std::size_t densest_gas(const Particles& p, const std::vector<uint8_t>* excluded) {
  std::size_t best = SIZE_MAX;
  double rb = -1;
  for (std::size_t i = 0; i < p.n_gas(); ++i)
    if ((!excluded || !(*excluded)[i]) && p.gas.rho[i] > rb) {
      rb = p.gas.rho[i];
      best = i;
    }
  return best;
}

Vec3 locate_centre(const Dataset& d, const FrameOptions& o, const Vec3* seed, int* iterations) {
  const Particles& p = d.particles;
  if (p.size() == 0) throw Error(d.path + ": cluster centre: the dataset has no particles (empty selection)");
  if (o.method == CentreMethod::Potential) {
    if (!d.has_potential)
      throw Error(d.path + ": cluster centre by potential minimum needs a Potential dataset (PartType*/Potential), "
                           "which the snapshot lacks; use the shrinking-sphere centre instead");
    const auto it = std::min_element(p.potential.begin(), p.potential.end());
    return p.pos(static_cast<std::size_t>(it - p.potential.begin()));
  }
  // The candidates: every particle, except in an open box the zoom boundary, which would pull the
  // spheres onto a clump of its own (3 of the 16 clusters of the default sample ended tens of Mpc
  // from the cluster).
  std::vector<uint32_t> all;
  all.reserve(p.size());
  const auto [b0, b1] = boundary_range(p);
  const bool skip = !p.box.any_periodic() && b1 - b0 < p.size();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(skip && i >= b0 && i < b1)) all.push_back(static_cast<uint32_t>(i));
  Vec3 c0;
  double r0 = 0;
  if (seed) {  // DensestGas start
    c0 = *seed;
    if (o.start_radius) {
      r0 = *o.start_radius;
    } else {
      const std::size_t want = std::min<std::size_t>(p.size(), std::max<std::size_t>(10 * o.min_particles, p.size() / 100));
      auto r2 = dist2_all(p, c0);
      std::nth_element(r2.begin(), r2.begin() + (want - 1), r2.end());
      r0 = std::sqrt(r2[want - 1]) * (1 + 1e-12);
    }
  } else if (o.start == StartMode::Given) {
    if (!o.start_centre || !o.start_radius)
      throw Error("cluster centre: StartMode::Given needs start_centre and start_radius");
    c0 = *o.start_centre;
    r0 = *o.start_radius;
  } else {
    if (p.box.any_periodic()) {
      c0 = p.box.length * 0.5;
    } else {
      double mt = 0;
      Vec3 acc{0, 0, 0};
      for (uint32_t i : all) {
        mt += p.mass[i];
        acc += p.mass[i] * p.pos(i);
      }
      c0 = acc * (1.0 / mt);
    }
    double r2max = 0;
    for (uint32_t i : all) {
      const Vec3 dd = p.box.separation(p.pos(i), c0);
      r2max = std::max(r2max, dot(dd, dd));
    }
    r0 = std::sqrt(r2max) * (1 + 1e-9) + 1e-300;
  }
  if (!(r0 > 0)) throw Error(d.path + ": cluster centre: start radius must be > 0");
  const Shrunk s = shrink_spheres(p, c0, r0, std::move(all), o, d.path);
  if (iterations) *iterations = s.iterations;
  return s.centre;
}

void finish_frame(const Dataset& d, const FrameOptions& o, ClusterFrame& f) {
  const Particles& p = d.particles;
  const double rc = f.rho_crit;
  if (o.r200) {
    if (!(*o.r200 > 0)) throw Error("cluster frame: r200 must be > 0");
    f.r200 = *o.r200;
    const auto r2 = dist2_all(p, f.centre);
    double menc = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (r2[i] < f.r200 * f.r200) { menc += p.mass[i]; ++n; }
    f.n200 = n;
    if (std::isfinite(rc)) {
      f.m200 = 4.0 / 3.0 * std::numbers::pi * 200 * rc * std::pow(f.r200, 3);  // eq. (24)
    } else {
      f.m200 = menc;
      f.m200_enclosed = true;
    }
  } else {
    if (!std::isfinite(rc))
      throw Error(d.path + ": r200 needs rho_c(z), which a dimensionless dataset does not define; give r200 explicitly (--r200)");
    const auto od = spherical_overdensity(d, f.centre, 200, rc);
    if (!od)
      throw Error(d.path + ": r200 not found: the mean density enclosed about the centre (" + std::to_string(f.centre.x) +
                  ", " + std::to_string(f.centre.y) + ", " + std::to_string(f.centre.z) +
                  ") never reaches 200 rho_c(z) = " + std::to_string(200 * rc) +
                  " (no collapsed halo there, e.g. a uniform box near the mean density); give r200 explicitly (--r200) or another centre");
    f.r200 = od->radius;
    f.m200 = od->mass;
    f.n200 = od->count;
  }
  f.r500 = f.m500 = kNaN;
  if (std::isfinite(rc)) {
    if (const auto od = spherical_overdensity(d, f.centre, 500, rc)) {
      f.r500 = od->radius;
      f.m500 = od->mass;
    }
  }
  f.sigma200 = std::sqrt(d.units.G * f.m200 / f.r200);
  // Bulk velocity.
  auto r2 = dist2_all(p, f.centre);
  double rb = o.bulk_fraction * f.r200;
  std::size_t inside = 0;
  for (double x : r2) inside += x < rb * rb;
  const std::size_t want = std::min(p.size(), o.bulk_min_particles);
  if (inside < want) {
    std::vector<double> s = r2;
    std::nth_element(s.begin(), s.begin() + (want - 1), s.end());
    rb = std::sqrt(s[want - 1]) * (1 + 1e-12);
  }
  double mt = 0;
  Vec3 mv{0, 0, 0};
  for (std::size_t i = 0; i < p.size(); ++i)
    if (r2[i] < rb * rb) {
      mt += p.mass[i];
      mv += p.mass[i] * p.vel(i);
    }
  f.bulk_velocity = mt > 0 ? mv * (1.0 / mt) : Vec3{0, 0, 0};
}

// Outermost crossing of eq. (24) on a profile sorted by radius: r2[k] ascending, m[k] the mass of
// the k-th particle. nullopt when never reached or still above the target at the last particle.
std::optional<Overdensity> outermost_crossing(const std::vector<double>& r2, const std::vector<double>& m_k,
                                              double target) {
  const std::size_t n = r2.size();
  double m = 0;
  std::optional<Overdensity> best;
  for (std::size_t k = 0; k < n; ++k) {
    m += m_k[k];
    const double r = std::sqrt(r2[k]);
    if (r > 0 && m >= target * (4.0 / 3.0) * std::numbers::pi * r * r * r) {
      // Mean density still above target at r_k: crossing in [r_k, r_{k+1}) at fixed mass m.
      best = Overdensity{std::cbrt(3 * m / (4 * std::numbers::pi * target)), m, k + 1};
    }
  }
  if (best && best->count == n) return std::nullopt;  // still above at the last particle: not enclosed
  return best;
}

}  // namespace

std::optional<Overdensity> spherical_overdensity(const Dataset& d, const Vec3& centre, double delta,
                                                 double rho_crit) {
  const Particles& p = d.particles;
  const std::size_t n = p.size();
  if (n == 0) return std::nullopt;
  const auto r2 = dist2_all(p, centre);
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return r2[a] < r2[b]; });
  std::vector<double> sr2(n), sm(n);
  for (std::size_t k = 0; k < n; ++k) {
    sr2[k] = r2[order[k]];
    sm[k] = p.mass[order[k]];
  }
  return outermost_crossing(sr2, sm, delta * rho_crit);
}

Vec3 shrinking_sphere_centre(const Dataset& d, const tree::Octree& tree, const Vec3& start_centre,
                             double start_radius, const FrameOptions& o, int* iterations) {
  const Particles& p = d.particles;
  if (tree.size() != p.size()) throw Error(d.path + ": shrinking sphere: the tree does not cover the dataset");
  const Vec3 c0 = wrap_point(p.box, start_centre);
  const double r0 = std::min(start_radius, tree.max_radius() * (1 - 1e-12));
  if (!(r0 > 0)) throw Error(d.path + ": cluster centre: start radius must be > 0");
  std::vector<uint32_t> sel;
  tree.for_each_in_radius(c0, r0, [&](uint32_t j, const Vec3&, double) { sel.push_back(j); });
  std::sort(sel.begin(), sel.end());  // storage order, as the all-particle search sums
  const Shrunk s = shrink_spheres(p, c0, r0, std::move(sel), o, d.path);
  if (iterations) *iterations = s.iterations;
  return s.centre;
}

std::optional<ClusterFrame> frame_about(const Dataset& d, const tree::Octree& tree, const Vec3& centre,
                                        double rho_crit, double r_guess, const FrameOptions& o) {
  const Particles& p = d.particles;
  if (tree.size() != p.size()) throw Error(d.path + ": frame: the tree does not cover the dataset");
  if (!(rho_crit > 0) || !(r_guess > 0)) throw Error(d.path + ": frame: rho_crit and r_guess must be > 0");
  ClusterFrame f;
  f.centre = wrap_point(p.box, centre);
  f.rho_crit = rho_crit;
  std::vector<std::pair<double, uint32_t>> near;
  for (double R = 2 * r_guess;; R *= 1.5) {
    if (R >= tree.max_radius()) return std::nullopt;
    near.clear();
    double m = 0;
    tree.for_each_in_radius(f.centre, R, [&](uint32_t j, const Vec3&, double r2) {
      near.emplace_back(r2, j);
      m += p.mass[j];
    });
    if (m < 100 * rho_crit * (4.0 / 3.0) * std::numbers::pi * R * R * R) break;
  }
  std::sort(near.begin(), near.end());  // by radius, ties by index: deterministic
  std::vector<double> r2(near.size()), mk(near.size());
  for (std::size_t k = 0; k < near.size(); ++k) {
    r2[k] = near[k].first;
    mk[k] = p.mass[near[k].second];
  }
  const auto od200 = outermost_crossing(r2, mk, 200 * rho_crit);
  if (!od200) return std::nullopt;
  f.r200 = od200->radius;
  f.m200 = od200->mass;
  f.n200 = od200->count;
  f.r500 = f.m500 = kNaN;
  if (const auto od500 = outermost_crossing(r2, mk, 500 * rho_crit)) {
    f.r500 = od500->radius;
    f.m500 = od500->mass;
  }
  f.sigma200 = std::sqrt(d.units.G * f.m200 / f.r200);
  // Bulk velocity within bulk_fraction r200, at least bulk_min_particles (as finish_frame).
  const double rb = o.bulk_fraction * f.r200;
  std::size_t nb = std::lower_bound(r2.begin(), r2.end(), rb * rb) - r2.begin();
  nb = std::min(near.size(), std::max(nb, o.bulk_min_particles));
  double mt = 0;
  Vec3 mv{0, 0, 0};
  for (std::size_t k = 0; k < nb; ++k) {
    const uint32_t i = near[k].second;
    mt += p.mass[i];
    mv += p.mass[i] * p.vel(i);
  }
  f.bulk_velocity = mt > 0 ? mv * (1.0 / mt) : Vec3{0, 0, 0};
  return f;
}

ClusterFrame find_cluster_frame(const Dataset& d, const FrameOptions& o) {
  const Particles& p = d.particles;
  if (p.size() == 0) throw Error(d.path + ": cluster frame: the dataset has no particles (empty selection)");
  ClusterFrame f;
  f.rho_crit = o.rho_crit ? *o.rho_crit : (d.dimensionless ? kNaN : critical_density(d));
  if (!o.r200 && !std::isfinite(f.rho_crit))
    throw Error(d.path + ": r200 needs rho_c(z), which a dimensionless dataset does not define; give r200 explicitly (--r200)");
  if (o.centre) {
    f.centre = wrap_point(p.box, *o.centre);
    finish_frame(d, o, f);
    return f;
  }
  if (o.method == CentreMethod::ShrinkingSphere && o.start == StartMode::DensestGas) {
    if (p.n_gas() == 0) throw Error(d.path + ": DensestGas start needs gas particles (PartType0 is empty)");
    d.require(d.has_density, "Density", "the densest-gas cluster centre",
              "analysis::ensure_density computes it from the gas positions and masses");
    std::vector<uint8_t> excluded(p.n_gas(), 0);
    std::optional<ClusterFrame> best;
    for (int c = 0; c < std::max(1, o.n_candidates); ++c) {
      const std::size_t s = densest_gas(p, &excluded);
      if (s == SIZE_MAX) break;
      const Vec3 seed = p.pos(s);
      ClusterFrame cf = f;
      cf.centre = locate_centre(d, o, &seed, &cf.iterations);
      try {
        finish_frame(d, o, cf);
      } catch (const Error&) {
        if (c == 0 && o.n_candidates <= 1) throw;
        cf.m200 = -1;
      }
      // A density peak among boundary particles has a large "M200" but is not a resolved halo:
      // candidates with more than 10% of M200 in boundary particles within r200 are not chosen.
      if (cf.m200 > 0 && o.n_candidates > 1) {
        double mb = 0;
        const auto [b0, b1] = boundary_range(p);
        for (std::size_t i = b0; i < b1; ++i) {
          const Vec3 dd = p.box.separation(p.pos(i), cf.centre);
          if (dot(dd, dd) < cf.r200 * cf.r200) mb += p.mass[i];
        }
        if (mb > 0.1 * cf.m200) cf.m200 = -cf.m200;  // negative: excluded from the choice below
      }
      // Exclude gas within this candidate's r200 (or its start neighbourhood) from further seeds.
      const double rx = cf.m200 != 0 && std::isfinite(cf.r200) && cf.r200 > 0 ? cf.r200 : 0.0;
      for (std::size_t i = 0; i < p.n_gas(); ++i) {
        const Vec3 dd = p.box.separation(p.pos(i), rx > 0 ? cf.centre : seed);
        if (i == s || (rx > 0 && dot(dd, dd) < rx * rx)) excluded[i] = 1;
      }
      if (cf.m200 > 0 && (!best || cf.m200 > best->m200)) best = cf;
    }
    if (!best)
      throw Error(d.path + ": r200 not found about any of the densest gas particles (or each candidate had more than 10% of "
                           "its M200 in zoom boundary particles); give the centre and r200 explicitly (--center, --r200)");
    return *best;
  }
  f.centre = locate_centre(d, o, nullptr, &f.iterations);
  finish_frame(d, o, f);
  return f;
}

}  // namespace isph::analysis
