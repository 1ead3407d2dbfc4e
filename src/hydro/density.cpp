// Density, smoothing length and grad-h term: paper eqs. (1), (2), (4).
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "hydro/gradients/common.hpp"
#include "hydro/hydro.hpp"
#include "hydro/soa_view.hpp"

namespace isph::hydro {
namespace {

struct DensityScratch {
  std::vector<uint32_t> cand;
  std::vector<double> r, m;
};

struct DensityResult {
  int iterations = 0;
  bool bisected = false, limited = false;
  int requeries = 0;
  std::size_t pairs = 0;
};

// Sums over the candidate neighbours at smoothing length h (kernel is 0 beyond zeta h, so no
// filtering is needed): rho = sum m W (eq. 1), drho = sum m dW/dh (for eqs. 2 and 4), and the
// number density num = sum W with dnum = sum dW/dh (eq. 2 in its neighbour-number form).
template <class K>
inline void density_sums(const double* __restrict r, const double* __restrict m, std::size_t n,
                         double h, double& rho, double& drho, double& num, double& dnum) {
  const double hinv = 1.0 / h, h3 = hinv * hinv * hinv, h4 = h3 * hinv;
  double s = 0, ds = 0, c = 0, dc = 0;
#pragma omp simd reduction(+ : s, ds, c, dc)
  for (std::size_t k = 0; k < n; ++k) {
    const double q = r[k] * hinv;
    const double f = K::f(q), df = K::df(q), g = 3.0 * f + q * df;
    s += m[k] * f;
    ds += m[k] * g;
    c += f;
    dc += g;
  }
  rho = K::norm * h3 * s;
  drho = -K::norm * h4 * ds;
  num = K::norm * h3 * c;
  dnum = -K::norm * h4 * dc;
}

// Distances and masses of the candidates of particle i (scratch for density_sums).
inline void load_candidates(std::size_t i, std::span<const uint32_t> cand, const detail::GasView& v,
                            const detail::Wrap& wrap, DensityScratch& s) {
  const double xi = v.x[i], yi = v.y[i], zi = v.z[i];
  const std::size_t n = cand.size();
  s.r.resize(n);
  s.m.resize(n);
  double* __restrict r = s.r.data();
  double* __restrict m = s.m.data();
  const uint32_t* c = cand.data();
  const double *X = v.x, *Y = v.y, *Z = v.z, *M = v.m;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t j = c[k];
    double dx = X[j] - xi, dy = Y[j] - yi, dz = Z[j] - zi;
    wrap.apply(dx, dy, dz);
    r[k] = std::sqrt(dx * dx + dy * dy + dz * dz);
    m[k] = M[j];
  }
}

// The first query radius of particle i: the margin times the support of its first guess h.
template <class K>
inline double first_query_radius(double h0, double h_lo_lim, double h_hi_lim, const HydroParams& hp) {
  return hp.query_margin * K::zeta * std::clamp(h0, h_lo_lim, h_hi_lim);
}

// Solves eq. (2) for particle i. N(h) = (4 pi/3) (zeta h)^3 rho(h) / m_i (or with the number
// density n(h) for rho / m_i: hydro.smoothing_length) is non-decreasing in h (h^3 W(r, h) =
// norm f(r/h) grows with h), so bisection on [lo, hi] always works; Newton's step is taken while
// it stays strictly inside the bracket, for at most newton_max_iter iterations.
// `first`: the candidates within first_query_radius (from a grouped tree search), or null to
// query them here; later re-queries (h outgrew the radius) always go through `query`.
template <class K>
DensityResult density_kernel(std::size_t i, const NeighbourQuery& query,
                             const std::span<const uint32_t>* first, const detail::GasView& v,
                             const detail::Wrap& wrap, double h0, double h_lo_lim, double h_hi_lim,
                             const HydroParams& hp, DensityScratch& s, double& h_out,
                             double& rho_out, double& omega_out) {
  DensityResult res;
  const double mi = v.m[i], xi = v.x[i], yi = v.y[i], zi = v.z[i];
  const double Nnn = hp.neighbours, tol = hp.neighbour_tolerance * Nnn;
  // N(h) = (4 pi/3)(zeta h)^3 x (rho / m_i, or the number density n): hydro.smoothing_length.
  const bool by_mass = hp.h_rule == SmoothingLengthRule::Mass;
  const double cN = 4.0 * std::numbers::pi / 3.0 * K::zeta * K::zeta * K::zeta / (by_mass ? mi : 1.0);
  double h = std::clamp(h0, h_lo_lim, h_hi_lim);
  double lo = h_lo_lim, hi = h_hi_lim;
  bool have_lo = false, have_hi = false;
  double r_query = -1;
  double rho = 0, drho = 0;
  if (first) {
    r_query = first_query_radius<K>(h0, h_lo_lim, h_hi_lim, hp);
    load_candidates(i, *first, v, wrap, s);
  }
  for (;;) {
    if (K::zeta * h >= r_query) {  // (re-)query with a margin, eq. (1) needs all j within zeta h
      if (r_query > 0) ++res.requeries;
      r_query = hp.query_margin * K::zeta * h;
      s.cand.clear();
      query(Vec3{xi, yi, zi}, r_query, s.cand);
      load_candidates(i, s.cand, v, wrap, s);
    }
    double num = 0, dnum = 0;
    density_sums<K>(s.r.data(), s.m.data(), s.r.size(), h, rho, drho, num, dnum);
    res.pairs += s.r.size();
    ++res.iterations;
    const double h3 = h * h * h, x = by_mass ? rho : num, dx = by_mass ? drho : dnum;
    const double N = cN * h3 * x;
    const double dN = cN * (3.0 * h * h * x + h3 * dx);
    const double err = N - Nnn;
    if (std::abs(err) <= tol) break;
    if (err < 0) {
      lo = h;
      have_lo = true;
      if (h >= h_hi_lim) { res.limited = true; break; }
    } else {
      hi = h;
      have_hi = true;
      if (h <= h_lo_lim) { res.limited = true; break; }
    }
    if (res.iterations >= hp.max_iter) { res.limited = true; break; }
    double hn = -1;
    if (hp.density_solver == DensitySolver::Newton && res.iterations <= hp.newton_max_iter &&
        dN > 0) {
      // Damped to a factor 2 per iteration: from a first guess far below the solution the few
      // candidates in reach give a poor N'(h), and an undamped step could jump to a radius
      // holding a large part of the box (thousands of candidates per iteration at start-up
      // from ICs whose h was half the solution).
      hn = std::clamp(h - err / dN, 0.5 * h, 2.0 * h);
      if (!(hn > lo && hn < hi)) hn = -1;
    }
    if (hn < 0) {  // bisection: expand until bracketed, then halve
      if (hp.density_solver == DensitySolver::Newton) res.bisected = true;
      if (!have_hi) hn = std::min(h * 1.26, h_hi_lim);
      else if (!have_lo) hn = std::max(h / 1.26, h_lo_lim);
      else hn = 0.5 * (lo + hi);
    }
    h = hn;
  }
  h_out = h;
  rho_out = rho;
  // eq. (4) with dh/drho = -h / (3 rho) from eq. (2) (exact for the mass form and for equal
  // masses; SWIFT takes the same Omega with its neighbour-number h).
  omega_out = 1.0 + h / (3.0 * rho) * drho;
  return res;
}

// The active particles' h, rho, omega, P, c. With a tree, the first candidates of all targets
// come from one grouped search (tree::for_each_gather_list: one walk per group of nearby
// targets, vectorised leaf scans) instead of one walk per particle.
template <class K>
void density_loop(Particles& p, const NeighbourQuery& query, const tree::Octree* tree,
                  const tree::NeighbourList* candidates, std::span<const uint32_t> active,
                  const HydroParams& hp, HydroStats& stats, const Expansion& ex, DensityUpdate mode,
                  std::span<double> summation) {
  const bool keep_rho = mode == DensityUpdate::SmoothingLength;
  if (!summation.empty() && summation.size() < p.n_gas())
    throw std::invalid_argument("compute_density: the summation output needs one entry per gas particle");
  double* rho_sum = summation.empty() ? nullptr : summation.data();
  const detail::GasView v(p);
  const detail::Wrap wrap(p.box);
  const std::size_t ng = p.n_gas();
  const double h_hi = max_smoothing_length(p.box, hp);
  const double h_lo = std::max(hp.h_min, 0.0) > 0 ? hp.h_min : std::numeric_limits<double>::min();
  const double eta = hp.eta(K::zeta);
  double* h = p.gas.h.data();
  double* rho = p.gas.rho.data();
  double* omega = p.gas.omega.data();
  double* P = p.gas.pressure.data();
  double* cs = p.gas.sound_speed.data();
  const double* A = p.gas.entropy_pred.data();
  const double gamma = hp.gamma, cfac = ex.sound_speed_factor(gamma);
  const std::size_t na = active.size();
  // First guess for h <= 0: uniform density over the box, eq. (2) (the O(N) mass sum only when
  // some active particle needs it).
  bool need_guess = false;
  for (uint32_t i : active) need_guess = need_guess || !(h[i] > 0);
  double rho_mean = 1.0;
  if (need_guess && ng > 0) {
    double mtot = 0;
    for (std::size_t i = 0; i < ng; ++i) mtot += p.mass[i];
    rho_mean = mtot / (p.box.length.x * p.box.length.y * p.box.length.z);
  }
  auto guess = [&](uint32_t i) { return h[i] > 0 ? h[i] : eta * std::cbrt(p.mass[i] / rho_mean); };
  std::vector<DensityResult> results(na);
  std::vector<DensityScratch> scratch(static_cast<std::size_t>(omp_get_max_threads()));
  for (auto& s : scratch) {
    s.cand.reserve(256);
    s.r.reserve(256);
    s.m.reserve(256);
  }
  // Solves particle active[k] (first: its candidates, or null) and stores its state.
  auto solve = [&](std::size_t k, const std::span<const uint32_t>* first) {
    const uint32_t i = active[k];
    DensityScratch& s = scratch[static_cast<std::size_t>(omp_get_thread_num())];
    double hn, rn, on;
    results[k] = density_kernel<K>(i, query, first, v, wrap, guess(i), h_lo, h_hi, hp, s, hn, rn, on);
    h[i] = hn;
    if (!keep_rho) rho[i] = rn;
    if (rho_sum) rho_sum[i] = rn;
    omega[i] = on;
    P[i] = A[i] * std::pow(rho[i], gamma);
    cs[i] = cfac * std::sqrt(gamma * P[i] / rho[i]);
  };
  if (candidates) {
    // Candidates within at least each target's first query radius (candidate_lists).
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(na);
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
      const std::span<const uint32_t> nb = candidates->of(static_cast<std::size_t>(k));
      solve(static_cast<std::size_t>(k), &nb);
    }
  } else if (tree) {
    // Query radii by point index (only the targets' entries are read).
    std::vector<double> rq(ng);
    for (uint32_t i : active) rq[i] = first_query_radius<K>(guess(i), h_lo, h_hi, hp);
    // All guesses are known before any h is overwritten: a target's guess is its own h only.
    tree::for_each_gather_list(*tree, rq.data(), active,
                               [&](std::size_t k, std::span<const uint32_t> nb) { solve(k, &nb); });
  } else {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(na);
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t k = 0; k < n; ++k) solve(static_cast<std::size_t>(k), nullptr);
  }
  std::size_t iters = 0, bis = 0, lim = 0, req = 0, pairs = 0;
  int iter_max = 0;
  for (const DensityResult& r : results) {
    iters += r.iterations;
    iter_max = std::max(iter_max, r.iterations);
    bis += r.bisected;
    lim += r.limited;
    req += r.requeries;
    pairs += r.pairs;
  }
  stats.density_particles += na;
  stats.density_iterations += iters;
  stats.density_iterations_max = std::max(stats.density_iterations_max, iter_max);
  stats.bisection_fallbacks += bis;
  stats.h_limited += lim;
  stats.requeries += req;
  stats.pairs_density += pairs;
}

}  // namespace

void compute_density(Particles& p, const NeighbourQuery& query, std::span<const uint32_t> active,
                     const HydroParams& hp, HydroStats& stats, const Expansion& ex, DensityUpdate mode,
                     std::span<double> summation) {
  for (uint32_t i : active)
    if (i >= p.n_gas()) throw std::out_of_range("compute_density: active index is not gas");
  p.gas.ensure_density_fields();
  kernels::with_kernel(hp.kernel, [&](auto k) {
    density_loop<decltype(k)>(p, query, nullptr, nullptr, active, hp, stats, ex, mode, summation);
  });
}

void compute_density(Particles& p, const tree::Octree& gas_tree, std::span<const uint32_t> active,
                     const HydroParams& hp, HydroStats& stats, const Expansion& ex, DensityUpdate mode,
                     std::span<double> summation) {
  for (uint32_t i : active)
    if (i >= p.n_gas()) throw std::out_of_range("compute_density: active index is not gas");
  if (gas_tree.size() != p.n_gas() || gas_tree.x() != p.x.data())
    throw std::invalid_argument("compute_density: the tree is not built over this particle set's gas");
  p.gas.ensure_density_fields();
  const NeighbourQuery q = [&gas_tree](const Vec3& c, double r, std::vector<uint32_t>& out) {
    gas_tree.query_radius(c, r, out);
  };
  kernels::with_kernel(hp.kernel, [&](auto k) {
    density_loop<decltype(k)>(p, q, &gas_tree, nullptr, active, hp, stats, ex, mode, summation);
  });
}

void compute_density(Particles& p, const tree::Octree& gas_tree, const tree::NeighbourList& candidates,
                     std::span<const uint32_t> active, const HydroParams& hp, HydroStats& stats,
                     const Expansion& ex, DensityUpdate mode, std::span<double> summation) {
  for (uint32_t i : active)
    if (i >= p.n_gas() || !(p.gas.h[i] > 0))
      throw std::out_of_range("compute_density: an active index is not gas, or has no h > 0 for its candidates");
  if (gas_tree.size() != p.n_gas() || gas_tree.x() != p.x.data())
    throw std::invalid_argument("compute_density: the tree is not built over this particle set's gas");
  if (candidates.size() != active.size())
    throw std::invalid_argument("compute_density: one candidate list per active particle is needed");
  p.gas.ensure_density_fields();
  const NeighbourQuery q = [&gas_tree](const Vec3& c, double r, std::vector<uint32_t>& out) {
    gas_tree.query_radius(c, r, out);
  };
  kernels::with_kernel(hp.kernel, [&](auto k) {
    density_loop<decltype(k)>(p, q, &gas_tree, &candidates, active, hp, stats, ex, mode, summation);
  });
}

double density_query_radius(double h, const Box& box, const HydroParams& hp) {
  const double h_hi = max_smoothing_length(box, hp);
  const double h_lo = std::max(hp.h_min, 0.0) > 0 ? hp.h_min : std::numeric_limits<double>::min();
  return kernels::with_kernel(hp.kernel, [&](auto k) { return first_query_radius<decltype(k)>(h, h_lo, h_hi, hp); });
}

double max_smoothing_length(const Box& box, const HydroParams& hp) {
  const double zeta = kernels::with_kernel(hp.kernel, [](auto k) { return decltype(k)::zeta; });
  double h_hi = hp.h_max;
  for (int d = 0; d < 3; ++d)  // minimum image needs zeta h < L/2 (with the query margin)
    if (box.periodic[d]) h_hi = std::min(h_hi, 0.5 * box.length[d] / (zeta * hp.query_margin) * 0.999);
  return h_hi;
}

}  // namespace isph::hydro
