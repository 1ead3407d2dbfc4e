// Built-in 3D test problems (see problems.hpp).
#include "eos/eos.hpp"
#include "ics/problems.hpp"
#include "hydro/params.hpp"

#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>
#include <string>

#include "ics/arrangement.hpp"
#include "core/error.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::ics {

double smoothing_eta(int n_nn) { return hydro::smoothing_eta(n_nn); }

namespace gresho {
double v_phi(double r) {
  if (r < 0.2) return 5 * r;
  if (r < 0.4) return 2 - 5 * r;
  return 0;
}
double pressure(double r) {
  if (r < 0.2) return 5 + 12.5 * r * r;
  if (r < 0.4) return 9 + 12.5 * r * r - 20 * r + 4 * std::log(5 * r);
  return 3 + 4 * std::log(2.0);
}
}  // namespace gresho

namespace kelvin_helmholtz {
namespace {
constexpr double kRho1 = 1, kRho2 = 2, kU1 = 0.5, kU2 = -0.5, kL = 0.025;
// The smoothed step of McNally et al. (2012): value a outside the strip 0.25 < y < 0.75, b inside.
double profile(double y, double a, double b) {
  const double m = 0.5 * (a - b);
  y -= std::floor(y);
  if (y < 0.25) return a - m * std::exp((y - 0.25) / kL);
  if (y < 0.5) return b + m * std::exp((0.25 - y) / kL);
  if (y < 0.75) return b + m * std::exp((y - 0.75) / kL);
  return a - m * std::exp((0.75 - y) / kL);
}
}  // namespace
double density(double y) { return profile(y, kRho1, kRho2); }
double velocity_x(double y) { return profile(y, kU1, kU2); }
}  // namespace kelvin_helmholtz

namespace square {
Layout layout(double C, int resolution) {
  // Inner/outer spacing ratios: a = p/q in x and y, b = r/s in z, number density ratio a^2 b.
  // C^(1/3) is irrational in general (4^(1/3) for the standard test), so no isotropic pair of
  // integer layer counts tiles both regions; we pick small integers making a^2 b = C exactly
  // where possible (C = 4: a = 8/5, b = 25/16, spacing anisotropy 2.4%) and keep a/b close to 1.
  // Where no exact choice exists the inner masses absorb the small remainder.
  Layout best;
  double best_cost = 1e300;
  for (int q = 1; q <= 8; ++q)
    for (int p = 1; p <= 8; ++p)
      for (int s = 4; s <= 16; ++s)
        for (int r = 1; r <= 64; ++r) {
          const double a = double(p) / q, b = double(r) / s, ratio = a * a * b;
          if (std::gcd(p, q) != 1) continue;
          const double cost = 10 * std::abs(std::log(ratio / C)) + std::abs(std::log(a / b)) +
                              1e-3 * s;  // prefer thin slabs among equals
          if (cost < best_cost - 1e-12) {
            best_cost = cost;
            best.nz_outer = s;
            best.nz_inner = r;
            best.number_density_ratio = ratio;
            best.n_inner_half = p;  // temporarily p and q
            best.n_outer_half = q;
          }
        }
  const std::size_t p = best.n_inner_half, q = best.n_outer_half;
  // n_outer_half must be a multiple of q (so that the inner count is integral) and even (so that
  // the square's edges x, y = 0.25, 0.75 fall between outer lattice planes).
  const std::size_t step = std::lcm<std::size_t>(q, 2);
  std::size_t no = static_cast<std::size_t>(std::llround(0.5 * resolution / step)) * step;
  if (no < step) no = step;
  best.n_outer_half = no;
  best.n_inner_half = no / q * p;
  best.inner_mass_factor = C / best.number_density_ratio;
  if (std::abs(best.inner_mass_factor - 1) < 1e-12) best.inner_mass_factor = 1;
  return best;
}
}  // namespace square

namespace {

using kernels::M4;

// Particles under construction: positions plus per-particle state.
struct Builder {
  Points pts;
  std::vector<double> mass, rho, vx, vy, vz, pressure;

  void add(const Points& p, double m, double density, double press) {
    pts.append(p);
    mass.insert(mass.end(), p.size(), m);
    rho.insert(rho.end(), p.size(), density);
    pressure.insert(pressure.end(), p.size(), press);
    vx.insert(vx.end(), p.size(), 0.0);
    vy.insert(vy.end(), p.size(), 0.0);
    vz.insert(vz.end(), p.size(), 0.0);
  }
  std::size_t size() const { return pts.size(); }
};

struct Common {
  Arrangement arrangement;
  int resolution;
  double gamma;
  uint64_t seed;
  GlassParams glass;
  int n_nn;
};

Common read_common(const Config& cfg) {
  Common c;
  c.arrangement = arrangement_from_name(cfg.get_string("ics.arrangement"));
  c.resolution = static_cast<int>(cfg.get_int("ics.resolution"));
  c.gamma = cfg.get_float("ics.gamma");
  c.seed = static_cast<uint64_t>(cfg.get_int("run.seed"));
  c.glass.iterations = static_cast<int>(cfg.get_int("ics.glass_iterations"));
  c.n_nn = cfg.has("hydro.neighbours") ? static_cast<int>(cfg.get_int("hydro.neighbours")) : 32;
  return c;
}

Points block(const Common& c, const Counts& n, const Vec3& d, uint64_t salt) {
  return make_block(c.arrangement, n, d, c.glass, c.seed * 1000003ull + salt);
}

void shift(Points& p, const Vec3& s, const Box& box) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = box.wrap(p.x[i] + s.x, 0);
    p.y[i] = box.wrap(p.y[i] + s.y, 1);
    p.z[i] = box.wrap(p.z[i] + s.z, 2);
  }
}

std::size_t count_of(double L, int res) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(L * res)));
}

InitialConditions finish(Builder& b, const Box& box, const Common& c, std::string description) {
  InitialConditions ic;
  Particles& P = ic.particles;
  const std::size_t n = b.size();
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = n;
  P.resize(counts);
  P.box = box;
  ic.internal_energy.resize(n);
  const double eta = smoothing_eta(c.n_nn);
  for (std::size_t i = 0; i < n; ++i) {
    P.x[i] = b.pts.x[i];
    P.y[i] = b.pts.y[i];
    P.z[i] = b.pts.z[i];
    P.vx[i] = b.vx[i];
    P.vy[i] = b.vy[i];
    P.vz[i] = b.vz[i];
    P.mass[i] = b.mass[i];
    P.id[i] = i + 1;
    P.gas.h[i] = eta * std::cbrt(b.mass[i] / b.rho[i]);
    P.gas.rho[i] = b.rho[i];
    P.gas.pressure[i] = b.pressure[i];
    ic.internal_energy[i] = eos::IdealGas{c.gamma}.u_from_pressure(b.pressure[i], b.rho[i]);
  }
  ic.has_smoothing_length = true;
  ic.has_density = true;
  std::ostringstream o;
  o << description << " (" << (c.arrangement == Arrangement::Glass ? "glass" : "lattice") << ", "
    << c.resolution << " per unit length, " << n << " particles)";
  ic.description = o.str();
  return ic;
}

Box make_box(const Vec3& L, bool periodic) {
  Box b;
  b.length = L;
  b.periodic = {periodic, periodic, periodic};
  return b;
}

void reject_box_size(const Config& cfg, const std::string& problem) {
  if (cfg.has("ics.box_size"))
    cfg.fail("ics.box_size", "is not supported by ics.problem = \"" + problem +
                                 "\" (its geometry is fixed; only uniform and sedov take a box size)");
}

// ---- sod ---------------------------------------------------------------------------------
// Periodic tube x in [0, 2): left state on [0, 0.5) U [1.5, 2) (one contiguous periodic block
// [1.5, 2.5)), right state on [0.5, 1.5): the discontinuity at x = 0.5 is the standard Sod
// diaphragm, the one at 1.5 its mirror. Left spacing d = 1/resolution, right 2d; y and z span
// 16 d = 8 right-hand spacings. The default states (8x density) then have equal masses; other
// densities keep the spacings and set the masses from the densities.
InitialConditions make_sod(const Config& cfg, const Common& c) {
  reject_box_size(cfg, "sod");
  if (c.resolution % 2) cfg.fail("ics.resolution", "must be even for sod (right spacing 2/resolution)");
  const double rl = cfg.get_float("ics.sod.rho_left"), pl = cfg.get_float("ics.sod.p_left");
  const double rr = cfg.get_float("ics.sod.rho_right"), pr = cfg.get_float("ics.sod.p_right");
  if (!(rl > 0) || !(rr > 0)) cfg.fail("ics.sod.rho_left", "densities must be positive");
  if (!(pl > 0) || !(pr > 0)) cfg.fail("ics.sod.p_left", "pressures must be positive");
  const double d = 1.0 / c.resolution;
  const std::size_t nt = 16;
  const Box box = make_box({2.0, nt * d, nt * d}, true);
  Builder b;
  Points left = block(c, {static_cast<std::size_t>(c.resolution), nt, nt}, {d, d, d}, 1);
  shift(left, {1.5, 0, 0}, box);
  b.add(left, rl * d * d * d, rl, pl);
  Points right = block(c, {static_cast<std::size_t>(c.resolution / 2), nt / 2, nt / 2}, {2 * d, 2 * d, 2 * d}, 2);
  shift(right, {0.5, 0, 0}, box);
  b.add(right, rr * 8 * d * d * d, rr, pr);
  return finish(b, box, c, "sod");
}

// ---- sedov -------------------------------------------------------------------------------
InitialConditions make_sedov(const Config& cfg, const Common& c) {
  const double E = cfg.get_float("ics.sedov.energy"), rho0 = cfg.get_float("ics.sedov.rho0");
  const double p0 = cfg.get_float("ics.sedov.p0");
  const Vec3 L = cfg.has("ics.box_size") ? cfg.get_vec3("ics.box_size") : Vec3{1, 1, 1};
  const Counts n = {count_of(L.x, c.resolution), count_of(L.y, c.resolution), count_of(L.z, c.resolution)};
  const Vec3 d{L.x / n[0], L.y / n[1], L.z / n[2]};
  const Box box = make_box(L, true);
  Builder b;
  const double m = rho0 * L.x * L.y * L.z / (n[0] * n[1] * n[2]);
  b.add(block(c, n, d, 1), m, rho0, p0);
  // Deposit E as thermal energy with M4 weights W(|r_i - centre|, h), h the first-guess
  // smoothing length: the N_nn particles within 2h of the centre get the blast.
  const double h = smoothing_eta(c.n_nn) * std::cbrt(m / rho0);
  const Vec3 centre = 0.5 * L;
  std::vector<double> w(b.size(), 0.0);
  double wsum = 0;
  std::size_t nearest = 0;
  double rmin = 1e300;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double r = norm(box.separation({b.pts.x[i], b.pts.y[i], b.pts.z[i]}, centre));
    w[i] = kernels::W<M4>(r, h);
    wsum += w[i];
    if (r < rmin) { rmin = r; nearest = i; }
  }
  if (!(wsum > 0)) { w[nearest] = 1; wsum = 1; }
  // pressure[i] = (gamma - 1) rho u: the blast enters u (and thus the pressure) of each particle.
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double du = E * w[i] / wsum / m;
    b.pressure[i] += eos::IdealGas{c.gamma}.pressure_from_u(du, rho0);
  }
  return finish(b, box, c, "sedov");
}

// ---- gresho ------------------------------------------------------------------------------
constexpr std::size_t kSlabLayers = 8;  // z layers of the thin periodic slabs (2h ~ 2 spacings)

InitialConditions make_gresho(const Config& cfg, const Common& c) {
  reject_box_size(cfg, "gresho");
  const double d = 1.0 / c.resolution;
  const std::size_t n = static_cast<std::size_t>(c.resolution);
  const Box box = make_box({1, 1, kSlabLayers * d}, true);
  Builder b;
  b.add(block(c, {n, n, kSlabLayers}, {d, d, d}, 1), d * d * d, 1.0, 0.0);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double dx = b.pts.x[i] - 0.5, dy = b.pts.y[i] - 0.5, r = std::hypot(dx, dy);
    b.pressure[i] = gresho::pressure(r);
    if (r > 0) {
      const double v = gresho::v_phi(r);
      b.vx[i] = -v * dy / r;
      b.vy[i] = v * dx / r;
    }
  }
  return finish(b, box, c, "gresho");
}

// ---- kelvin_helmholtz --------------------------------------------------------------------
// Density contrast by MASSES on a uniform arrangement: the McNally profile is smooth over
// L = 0.025 (under two spacings at resolution 64), so the spacing would have to vary
// continuously with y, which no lattice tiling the periodic x and z directions can do, and the
// plateau ratio 2^(1/3) is irrational, so even two sharp lattices do not tile integer layers.
// m_i = rho(y_i) V / N reproduces the smoothed profile exactly with isotropic spacing (mass
// ratio 2 between the plateaus).
InitialConditions make_kelvin_helmholtz(const Config& cfg, const Common& c) {
  reject_box_size(cfg, "kelvin_helmholtz");
  const double amp = cfg.get_float("ics.kelvin_helmholtz.amplitude");
  const double d = 1.0 / c.resolution;
  const std::size_t n = static_cast<std::size_t>(c.resolution);
  const Box box = make_box({1, 1, kSlabLayers * d}, true);
  Builder b;
  b.add(block(c, {n, n, kSlabLayers}, {d, d, d}, 1), 0.0, 1.0, kelvin_helmholtz::kPressure);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double y = b.pts.y[i];
    b.rho[i] = kelvin_helmholtz::density(y);
    b.mass[i] = b.rho[i] * d * d * d;
    b.vx[i] = kelvin_helmholtz::velocity_x(y);
    b.vy[i] = amp * std::sin(4 * std::numbers::pi * b.pts.x[i]);
  }
  return finish(b, box, c, "kelvin_helmholtz");
}

// ---- square ------------------------------------------------------------------------------
InitialConditions make_square(const Config& cfg, const Common& c) {
  reject_box_size(cfg, "square");
  const double C = cfg.get_float("ics.square.density_contrast");
  const square::Layout lay = square::layout(C, c.resolution);
  const double d_o = 0.5 / lay.n_outer_half;
  const double Lz = lay.nz_outer * d_o;
  const double d_ix = 0.5 / lay.n_inner_half, d_iz = Lz / lay.nz_inner;
  const Box box = make_box({1, 1, Lz}, true);
  const double P = 2.5, m = d_o * d_o * d_o;  // outer density 1
  Builder b;
  Points outer = block(c, {2 * lay.n_outer_half, 2 * lay.n_outer_half, lay.nz_outer}, {d_o, d_o, d_o}, 1);
  Points frame;
  for (std::size_t i = 0; i < outer.size(); ++i) {
    const bool inside = outer.x[i] > 0.25 && outer.x[i] < 0.75 && outer.y[i] > 0.25 && outer.y[i] < 0.75;
    if (!inside) frame.push(outer.x[i], outer.y[i], outer.z[i]);
  }
  b.add(frame, m, 1.0, P);
  Points inner = block(c, {lay.n_inner_half, lay.n_inner_half, lay.nz_inner}, {d_ix, d_ix, d_iz}, 2);
  shift(inner, {0.25, 0.25, 0}, box);
  b.add(inner, m * lay.inner_mass_factor, C, P);
  return finish(b, box, c, "square");
}

// ---- noh ---------------------------------------------------------------------------------
// Unit sphere centred in the open box [0, 2)^3, cut from a block of spacing 1/resolution.
InitialConditions make_noh(const Config& cfg, const Common& c) {
  reject_box_size(cfg, "noh");
  const double d = 1.0 / c.resolution;
  const std::size_t n = 2 * static_cast<std::size_t>(c.resolution);
  const Box box = make_box({2, 2, 2}, false);
  Points all = block(c, {n, n, n}, {d, d, d}, 1);
  Points sphere;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const double dx = all.x[i] - 1, dy = all.y[i] - 1, dz = all.z[i] - 1;
    if (dx * dx + dy * dy + dz * dz < 1.0) sphere.push(all.x[i], all.y[i], all.z[i]);
  }
  Builder b;
  b.add(sphere, d * d * d, 1.0, 1e-6);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double dx = b.pts.x[i] - 1, dy = b.pts.y[i] - 1, dz = b.pts.z[i] - 1;
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (r > 1e-12 * d) {
      b.vx[i] = -dx / r;
      b.vy[i] = -dy / r;
      b.vz[i] = -dz / r;
    }
  }
  return finish(b, box, c, "noh");
}

// ---- uniform -----------------------------------------------------------------------------
InitialConditions make_uniform(const Config& cfg, const Common& c) {
  const Vec3 L = cfg.has("ics.box_size") ? cfg.get_vec3("ics.box_size") : Vec3{1, 1, 1};
  const Counts n = {count_of(L.x, c.resolution), count_of(L.y, c.resolution), count_of(L.z, c.resolution)};
  const Vec3 d{L.x / n[0], L.y / n[1], L.z / n[2]};
  Builder b;
  b.add(block(c, n, d, 1), L.x * L.y * L.z / (n[0] * n[1] * n[2]), 1.0, 1.0);
  return finish(b, make_box(L, true), c, "uniform");
}

}  // namespace

// ---- plummer -----------------------------------------------------------------------------
InitialConditions plummer_sphere(std::size_t n, uint64_t seed, double r_max) {
  if (n < 2) throw Error("plummer: need at least 2 particles");
  SplitMix rng{seed * 0x9E3779B97F4A7C15ull + 0x5EED};
  const double x_max = std::pow(1.0 + 1.0 / (r_max * r_max), -1.5);  // M(<r_max)
  InitialConditions ic;
  Particles& P = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[1] = n;
  P.resize(counts);
  auto direction = [&](double len, double& a, double& b, double& c) {
    const double ct = 2 * rng.uniform() - 1, phi = 2 * std::numbers::pi * rng.uniform();
    const double st = std::sqrt(std::max(0.0, 1 - ct * ct));
    a = len * st * std::cos(phi);
    b = len * st * std::sin(phi);
    c = len * ct;
  };
  for (std::size_t i = 0; i < n; ++i) {
    double X = 0;
    while (!(X > 0)) X = rng.uniform() * x_max;
    const double r = 1.0 / std::sqrt(std::pow(X, -2.0 / 3.0) - 1.0);
    direction(r, P.x[i], P.y[i], P.z[i]);
    // q = v / v_esc from g(q) = q^2 (1 - q^2)^(7/2) (max 0.0920 at q^2 = 2/9).
    double q = 0;
    for (;;) {
      q = rng.uniform();
      const double g = q * q * std::pow(1 - q * q, 3.5);
      if (0.1 * rng.uniform() < g) break;
    }
    const double v_esc = std::sqrt(2.0) * std::pow(1.0 + r * r, -0.25);
    direction(q * v_esc, P.vx[i], P.vy[i], P.vz[i]);
    P.mass[i] = 1.0 / static_cast<double>(n);
    P.id[i] = i + 1;
  }
  Vec3 cm{}, cv{};
  for (std::size_t i = 0; i < n; ++i) {
    cm += P.pos(i) * P.mass[i];
    cv += P.vel(i) * P.mass[i];
  }
  const double L = 2 * r_max;
  for (std::size_t i = 0; i < n; ++i) {
    P.x[i] += 0.5 * L - cm.x;
    P.y[i] += 0.5 * L - cm.y;
    P.z[i] += 0.5 * L - cm.z;
    P.vx[i] -= cv.x;
    P.vy[i] -= cv.y;
    P.vz[i] -= cv.z;
  }
  P.box = make_box({L, L, L}, false);
  std::ostringstream o;
  o << "plummer (G = M = a = 1, " << n << " particles, r_max = " << r_max << ")";
  ic.description = o.str();
  return ic;
}

// ---- evrard ------------------------------------------------------------------------------
InitialConditions evrard_sphere(const Config& cfg) {
  reject_box_size(cfg, "evrard");
  const Common c = read_common(cfg);
  const double d = 1.0 / c.resolution;
  const std::size_t nb = 2 * static_cast<std::size_t>(c.resolution);
  Points all = block(c, {nb, nb, nb}, {d, d, d}, 1);
  Points sphere;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const double dx = all.x[i] - 1, dy = all.y[i] - 1, dz = all.z[i] - 1;
    const double r0 = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (!(r0 < 1.0) || r0 == 0) continue;
    const double f = std::sqrt(r0);  // r = r0^(3/2): M(<r) = r0^3 = r^2
    sphere.push(1 + dx * f, 1 + dy * f, 1 + dz * f);
  }
  const double m = 1.0 / static_cast<double>(sphere.size()), u = 0.05;
  Builder b;
  b.add(sphere, m, 1.0, 0.0);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double dx = b.pts.x[i] - 1, dy = b.pts.y[i] - 1, dz = b.pts.z[i] - 1;
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    b.rho[i] = 1.0 / (2 * std::numbers::pi * r);
    b.pressure[i] = eos::IdealGas{c.gamma}.pressure_from_u(u, b.rho[i]);
  }
  return finish(b, make_box({2, 2, 2}, false), c, "evrard");
}

namespace {
InitialConditions make_plummer(const Config& cfg) {
  reject_box_size(cfg, "plummer");
  return plummer_sphere(static_cast<std::size_t>(cfg.get_int("ics.plummer.particles")),
                        static_cast<uint64_t>(cfg.get_int("run.seed")),
                        cfg.get_float("ics.plummer.r_max"));
}
}  // namespace

InitialConditions make_problem(const Config& cfg) {
  if (!cfg.has("ics.problem")) cfg.fail("ics.problem", "no built-in problem named");
  const std::string name = cfg.get_string("ics.problem");
  const Common c = read_common(cfg);
  InitialConditions ic;
  if (name == "sod") ic = make_sod(cfg, c);
  else if (name == "sedov") ic = make_sedov(cfg, c);
  else if (name == "gresho") ic = make_gresho(cfg, c);
  else if (name == "kelvin_helmholtz") ic = make_kelvin_helmholtz(cfg, c);
  else if (name == "square") ic = make_square(cfg, c);
  else if (name == "noh") ic = make_noh(cfg, c);
  else if (name == "uniform") ic = make_uniform(cfg, c);
  else if (name == "plummer") ic = make_plummer(cfg);
  else if (name == "evrard") ic = evrard_sphere(cfg);
  else cfg.fail("ics.problem", "unknown problem '" + name + "'");
  if (cfg.has("ics.periodic")) {
    const bool p = cfg.get_bool("ics.periodic");
    ic.particles.box.periodic = {p, p, p};
  }
  return ic;
}

}  // namespace isph::ics
