// Lattices and glasses for generated initial conditions (see arrangement.hpp).
#include "ics/arrangement.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "kernels/sph_kernels.hpp"
#include "core/particles.hpp"
#include "hydro/hydro.hpp"
#include "tree/octree.hpp"

namespace isph::ics {

namespace {

using kernels::M4;

// eta of h = eta (m / rho)^(1/3) for N_nn neighbours: N_nn = (4 pi / 3) (2 eta)^3.

Box periodic_box(const Vec3& L) {
  Box b;
  b.length = L;
  b.periodic = {true, true, true};
  return b;
}

// Divisor t of n used as the glass tile count along one dimension (see glass_block).
std::size_t tile_count(std::size_t n, std::size_t max_tile) {
  if (n <= max_tile) return n;
  std::size_t best = n;
  double best_score = 1e300;
  for (std::size_t t = 8; t <= 2 * max_tile && t <= n; ++t) {
    if (n % t) continue;
    const double score = std::abs(std::log(static_cast<double>(t) / max_tile));
    if (score < best_score) { best_score = score; best = t; }
  }
  return best;
}

}  // namespace

void Points::append(const Points& o) {
  x.insert(x.end(), o.x.begin(), o.x.end());
  y.insert(y.end(), o.y.begin(), o.y.end());
  z.insert(z.end(), o.z.begin(), o.z.end());
}

Arrangement arrangement_from_name(const std::string& name) {
  if (name == "lattice") return Arrangement::Lattice;
  if (name == "glass") return Arrangement::Glass;
  throw std::invalid_argument("unknown arrangement '" + name + "'");
}

Points cubic_lattice(const Counts& n, const Vec3& d, bool offset_layers) {
  Points p;
  const std::size_t total = n[0] * n[1] * n[2];
  p.x.reserve(total);
  p.y.reserve(total);
  p.z.reserve(total);
  const double Lx = n[0] * d.x, Ly = n[1] * d.y;
  for (std::size_t k = 0; k < n[2]; ++k) {
    const double s = (offset_layers && (k & 1)) ? 0.5 : 0.0;
    for (std::size_t j = 0; j < n[1]; ++j)
      for (std::size_t i = 0; i < n[0]; ++i) {
        double x = (i + 0.5 + s) * d.x, y = (j + 0.5 + s) * d.y;
        if (x >= Lx) x -= Lx;
        if (y >= Ly) y -= Ly;
        p.push(x, y, (k + 0.5) * d.z);
      }
  }
  return p;
}

Points random_points(const Vec3& L, std::size_t n, uint64_t seed) {
  SplitMix rng{seed * 0x2545F4914F6CDD1Dull + 12345};
  Points p;
  p.x.reserve(n);
  p.y.reserve(n);
  p.z.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = rng.uniform() * L.x, b = rng.uniform() * L.y, c = rng.uniform() * L.z;
    p.push(a, b, c);
  }
  return p;
}

void relax_glass(Points& p, const Vec3& L, const GlassParams& par) {
  const std::size_t n = p.size();
  if (n < 2 || par.iterations <= 0) return;
  const Box box = periodic_box(L);
  const double vol = L.x * L.y * L.z;
  const double d = std::cbrt(vol / n);  // mean spacing
  const double h = hydro::smoothing_eta(par.neighbours) * d;
  const double mass = 1.0;
  const double rho_mean = n * mass / vol;
  std::vector<double> dx(n), dy(n), dz(n);
  const double decay = par.iterations > 1
      ? std::pow(par.final_step / par.max_step, 1.0 / (par.iterations - 1)) : 1.0;
  double limit = par.max_step * d;
  tree::Octree tree;
  for (int it = 0; it < par.iterations; ++it) {
    tree.build(p.x.data(), p.y.data(), p.z.data(), n, box);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double gx = 0, gy = 0, gz = 0;
      // Move down the gradient of the kernel-smoothed density (d = x_j - x_i).
      tree.for_each_in_radius(p.pos(i), 2 * h, [&](uint32_t j, const Vec3& d, double r2) {
        if (j == i || r2 == 0) return;
        const double r = std::sqrt(r2);
        const double w = mass * kernels::dW_dr<M4>(r, h) / r;
        gx -= w * d.x;
        gy -= w * d.y;
        gz -= w * d.z;
      });
      double sx = -h * h * gx / rho_mean, sy = -h * h * gy / rho_mean, sz = -h * h * gz / rho_mean;
      const double s = std::sqrt(sx * sx + sy * sy + sz * sz);
      if (s > limit) {
        const double f = limit / s;
        sx *= f;
        sy *= f;
        sz *= f;
      }
      dx[i] = sx;
      dy[i] = sy;
      dz[i] = sz;
    }
    for (std::size_t i = 0; i < n; ++i) {
      p.x[i] = box.wrap(p.x[i] + dx[i], 0);
      p.y[i] = box.wrap(p.y[i] + dy[i], 1);
      p.z[i] = box.wrap(p.z[i] + dz[i], 2);
    }
    limit *= decay;
  }
}

Points glass_block(const Counts& n, const Vec3& d, const GlassParams& par, uint64_t seed,
                   std::size_t max_tile) {
  const Counts t = {tile_count(n[0], max_tile), tile_count(n[1], max_tile), tile_count(n[2], max_tile)};
  const Vec3 Lt{t[0] * d.x, t[1] * d.y, t[2] * d.z};
  Points tile = random_points(Lt, t[0] * t[1] * t[2], seed);
  relax_glass(tile, Lt, par);
  Points p;
  const std::size_t total = n[0] * n[1] * n[2];
  p.x.reserve(total);
  p.y.reserve(total);
  p.z.reserve(total);
  for (std::size_t c = 0; c < n[2] / t[2]; ++c)
    for (std::size_t b = 0; b < n[1] / t[1]; ++b)
      for (std::size_t a = 0; a < n[0] / t[0]; ++a)
        for (std::size_t i = 0; i < tile.size(); ++i)
          p.push(tile.x[i] + a * Lt.x, tile.y[i] + b * Lt.y, tile.z[i] + c * Lt.z);
  return p;
}

Points make_block(Arrangement a, const Counts& n, const Vec3& spacing, const GlassParams& par,
                  uint64_t seed) {
  if (a == Arrangement::Glass) return glass_block(n, spacing, par, seed);
  return cubic_lattice(n, spacing);
}

std::vector<double> sph_density(const Points& p, const std::vector<double>& mass, const Box& box,
                                int n_nn, std::vector<double>* h_out) {
  // The simulation's own density solver (eqs. 1-2), so that glass quality is measured exactly as
  // the hydro will see it.
  const std::size_t n = p.size();
  if (n == 0) return {};
  Particles parts;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = n;
  parts.resize(counts);
  parts.box = box;
  for (std::size_t i = 0; i < n; ++i) {
    parts.x[i] = p.x[i];
    parts.y[i] = p.y[i];
    parts.z[i] = p.z[i];
    parts.mass[i] = mass[i];
    parts.gas.entropy_pred[i] = 1.0;
  }
  tree::Octree tree;
  tree.build(parts.x.data(), parts.y.data(), parts.z.data(), n, box);
  hydro::HydroParams hp;
  hp.kernel = kernels::KernelKind::M4;
  hp.neighbours = n_nn;
  hydro::HydroStats stats;
  std::vector<uint32_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = static_cast<uint32_t>(i);
  hydro::compute_density(parts, tree, all, hp, stats);
  if (h_out) *h_out = parts.gas.h;
  return parts.gas.rho;
}

DensityStats density_stats(const Points& p, double mass, const Box& box, double rho_ref, int n_nn) {
  DensityStats st;
  const std::size_t n = p.size();
  if (n == 0) return st;
  std::vector<double> m(n, mass);
  const auto rho = sph_density(p, m, box, n_nn);
  double mean = 0;
  for (double r : rho) mean += r;
  mean /= n;
  double s2 = 0, mx = 0;
  for (double r : rho) {
    const double e = r / mean - 1;
    s2 += e * e;
    mx = std::max(mx, std::abs(e));
  }
  st.mean = mean / rho_ref;
  st.rms = std::sqrt(s2 / n);
  st.max_dev = mx;
  return st;
}

}  // namespace isph::ics
