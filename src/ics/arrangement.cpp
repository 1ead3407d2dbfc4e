// Lattices and glasses for generated initial conditions (see arrangement.hpp).
#include "ics/arrangement.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "kernels/sph_kernels.hpp"

namespace isph::ics {

namespace {

using kernels::M4;

// eta of h = eta (m / rho)^(1/3) for N_nn neighbours: N_nn = (4 pi / 3) (2 eta)^3.
double eta_of(int n_nn) { return 0.5 * std::cbrt(3.0 * n_nn / (4.0 * std::numbers::pi)); }

// SplitMix64: a portable, seedable generator (std distributions differ between libraries).
struct SplitMix {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

// Cell-linked list over points in a Box: periodic dims use [0, L) and the minimum image, open
// dims the points' bounding box.
class CellGrid {
 public:
  CellGrid(const Points& p, const Box& box, double cell_size) : p_(p), box_(box) {
    const std::size_t n = p.size();
    const double* c[3] = {p.x.data(), p.y.data(), p.z.data()};
    std::size_t total = 1;
    for (int k = 0; k < 3; ++k) {
      double lo = 0, ext = box.length[k];
      if (!box.periodic[k]) {
        lo = n ? *std::min_element(c[k], c[k] + n) : 0.0;
        const double hi = n ? *std::max_element(c[k], c[k] + n) : 1.0;
        ext = std::max(hi - lo, 1e-300) * (1 + 1e-12);
      }
      int nc = static_cast<int>(std::floor(ext / cell_size));
      nc = std::clamp(nc, 1, 512);
      lo_[k] = lo;
      nc_[k] = nc;
      w_[k] = ext / nc;
      total *= static_cast<std::size_t>(nc);
    }
    start_.assign(total + 1, 0);
    std::vector<uint32_t> cell_of(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = static_cast<uint32_t>(cell_index(p.x[i], p.y[i], p.z[i]));
      ++start_[cell_of[i] + 1];
    }
    for (std::size_t c2 = 0; c2 < total; ++c2) start_[c2 + 1] += start_[c2];
    idx_.resize(n);
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) idx_[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
  }

  // Calls f(j, dx, dy, dz, r2) for every point j with |x_j - q| < R (minimum image), where
  // (dx, dy, dz) = q - x_j.
  template <class F>
  void for_each_within(double qx, double qy, double qz, double R, F&& f) const {
    const double q[3] = {qx, qy, qz};
    int c0[3], m[3];
    bool all[3];
    for (int k = 0; k < 3; ++k) {
      c0[k] = coord(q[k], k);
      m[k] = static_cast<int>(std::ceil(R / w_[k]));
      all[k] = box_.periodic[k] && (2 * m[k] + 1 >= nc_[k]);
    }
    auto range = [&](int k, int& a, int& b) {
      if (all[k]) { a = 0; b = nc_[k] - 1; }
      else if (box_.periodic[k]) { a = c0[k] - m[k]; b = c0[k] + m[k]; }
      else { a = std::max(0, c0[k] - m[k]); b = std::min(nc_[k] - 1, c0[k] + m[k]); }
    };
    int ax, bx, ay, by, az, bz;
    range(0, ax, bx);
    range(1, ay, by);
    range(2, az, bz);
    const double R2 = R * R;
    for (int cz = az; cz <= bz; ++cz)
      for (int cy = ay; cy <= by; ++cy)
        for (int cx = ax; cx <= bx; ++cx) {
          const std::size_t cell = (static_cast<std::size_t>(wrapc(cz, 2)) * nc_[1] + wrapc(cy, 1)) * nc_[0] + wrapc(cx, 0);
          for (uint32_t s = start_[cell]; s < start_[cell + 1]; ++s) {
            const uint32_t j = idx_[s];
            double dx = qx - p_.x[j], dy = qy - p_.y[j], dz = qz - p_.z[j];
            if (box_.periodic[0]) dx = Box::nearest(dx, box_.length[0]);
            if (box_.periodic[1]) dy = Box::nearest(dy, box_.length[1]);
            if (box_.periodic[2]) dz = Box::nearest(dz, box_.length[2]);
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 < R2) f(j, dx, dy, dz, r2);
          }
        }
  }

 private:
  int coord(double v, int k) const {
    int c = static_cast<int>(std::floor((v - lo_[k]) / w_[k]));
    if (box_.periodic[k]) return ((c % nc_[k]) + nc_[k]) % nc_[k];
    return std::clamp(c, 0, nc_[k] - 1);
  }
  int wrapc(int c, int k) const { return ((c % nc_[k]) + nc_[k]) % nc_[k]; }
  std::size_t cell_index(double x, double y, double z) const {
    return (static_cast<std::size_t>(coord(z, 2)) * nc_[1] + coord(y, 1)) * nc_[0] + coord(x, 0);
  }

  const Points& p_;
  Box box_;
  double lo_[3], w_[3];
  int nc_[3];
  std::vector<uint32_t> start_, idx_;
};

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
  const double h = eta_of(par.neighbours) * d;
  const double mass = 1.0;
  const double rho_mean = n * mass / vol;
  std::vector<double> dx(n), dy(n), dz(n);
  const double decay = par.iterations > 1
      ? std::pow(par.final_step / par.max_step, 1.0 / (par.iterations - 1)) : 1.0;
  double limit = par.max_step * d;
  for (int it = 0; it < par.iterations; ++it) {
    CellGrid grid(p, box, 2 * h);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double gx = 0, gy = 0, gz = 0;
      grid.for_each_within(p.x[i], p.y[i], p.z[i], 2 * h,
                           [&](uint32_t j, double rx, double ry, double rz, double r2) {
                             if (j == i || r2 == 0) return;
                             const double r = std::sqrt(r2);
                             const double w = mass * kernels::dW_dr<M4>(r, h) / r;
                             gx += w * rx;
                             gy += w * ry;
                             gz += w * rz;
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
  const std::size_t n = p.size();
  std::vector<double> rho(n, 0.0), hs(n, 0.0);
  if (n == 0) return rho;
  // Mean density over the box (periodic dims) or the bounding box (open dims): the h guess.
  double vol = 1;
  const double* c[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (int k = 0; k < 3; ++k) {
    if (box.periodic[k]) vol *= box.length[k];
    else vol *= std::max(*std::max_element(c[k], c[k] + n) - *std::min_element(c[k], c[k] + n), 1e-300);
  }
  const double eta = eta_of(n_nn);
  const double h_mean = eta * std::cbrt(vol / n);
  CellGrid grid(p, box, 2 * h_mean);
  const double target = n_nn / ((4.0 * std::numbers::pi / 3.0) * 8.0);  // (h^3 rho / m) target
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> r;
    std::vector<double> mj;
    double R = 3 * h_mean;
    // f(h) = h^3 sum_j m_j W(r_ij, h) / m_i - target, increasing in h.
    auto f = [&](double h) {
      double s = 0;
      for (std::size_t k = 0; k < r.size(); ++k) s += mj[k] * kernels::W<M4>(r[k], h);
      return h * h * h * s / mass[i] - target;
    };
    for (int attempt = 0; attempt < 40; ++attempt) {
      r.clear();
      mj.clear();
      grid.for_each_within(p.x[i], p.y[i], p.z[i], R, [&](uint32_t j, double, double, double, double r2) {
        r.push_back(std::sqrt(r2));
        mj.push_back(mass[j]);
      });
      if (f(0.5 * R) >= 0) break;
      R *= 1.5;
    }
    double lo = 0, hi = 0.5 * R;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (f(mid) < 0 ? lo : hi) = mid;
    }
    const double h = hi;
    double s = 0;
    for (std::size_t k = 0; k < r.size(); ++k) s += mj[k] * kernels::W<M4>(r[k], h);
    rho[i] = s;
    hs[i] = h;
  }
  if (h_out) *h_out = std::move(hs);
  return rho;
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
