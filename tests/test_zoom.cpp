// Zoom-in ICs: a 32^3 parent box, a stand-in "z = 0 snapshot" (the same realisation displaced to
// a = 1 by the Zel'dovich approximation, so particles cluster where the parent's field says) and
// a catalogue in the `isph halos` layout; the zoom must enclose the traced particles, have the
// mean density, and reproduce the parent's long-wavelength displacements.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include <unistd.h>

#include "core/error.hpp"
#include "cosmology/background.hpp"
#include "io/hdf5.hpp"
#include "io/snapshot.hpp"
#include "ics/cosmological.hpp"
#include "ics/zoom.hpp"

using namespace isph;
using namespace isph::ics;

namespace {

struct Parent {
  std::string dir, ics, snap, halos;
  BoxParams box;
  double r200c = 0, m200 = 0;
  Vec3 centre;
};

std::string box_toml(int n, double L, uint64_t seed) {
  return "[box]\nsize = " + std::to_string(L) + "\nn = " + std::to_string(n) + "\nseed = " + std::to_string(seed) + "\n";
}

void write_halos(const std::string& path, const std::vector<Vec3>& c, const std::vector<double>& r, const std::vector<double>& m,
                 double box_kpc, double h) {
  h5::File f = h5::File::create(path);
  const h5::Group g = f.root().create_group("Halos");
  std::vector<double> cc, rp;
  for (const Vec3& v : c) cc.insert(cc.end(), {v.x, v.y, v.z});
  for (double x : r) rp.push_back(x / h);  // physical kpc at z = 0
  g.write_dataset<double>("M200", m);
  g.write_dataset<double>("R200", rp);
  g.write_dataset<double>("CenterComoving", cc, 3);
  g.write_dataset<double>("R200Comoving", r);
  g.write_attr<double>("Redshift", 0.0);
  g.write_attr<double>("HubbleParam", h);
  g.write_attr<double>("BoxSize", box_kpc);
  f.close();
}

// ctest runs each Zoom test in its own process, in parallel: every process writes its fixture files
// into a folder of its own, removed when the process ends. ISPH_ZOOM_FIXTURE_DIR names a folder
// that is kept instead (the ctest fixture test_zoom_fixture, read by test_cli_cosmo).
struct ScratchDir {
  bool keep = std::getenv("ISPH_ZOOM_FIXTURE_DIR") != nullptr;
  std::string path = keep ? std::string(std::getenv("ISPH_ZOOM_FIXTURE_DIR"))
                          : std::string(ISPH_BINARY_DIR) + "/test_zoom/pid" + std::to_string(::getpid());
  ScratchDir() { std::filesystem::create_directories(path); }
  ~ScratchDir() {
    std::error_code ec;
    if (!keep) std::filesystem::remove_all(path, ec);
  }
};

const Parent& parent() {
  static const Parent P = [] {
    Parent p;
    static const ScratchDir scratch;
    p.dir = scratch.path;
    p.ics = p.dir + "/parent_ics.hdf5";
    p.snap = p.dir + "/parent_z0.hdf5";
    p.halos = p.dir + "/halos.hdf5";
    const std::string toml = box_toml(32, 100.0, 77);
    const Config cfg = Config::load_string(toml, "parent.toml", box_ics_schema());
    p.box = box_params_from_config(cfg);
    const BoxIcs ics = make_box_ics(p.box);
    write_cosmological_ics(p.ics, ics.ics, p.box.cosmo, ics.a, p.box.gamma, cfg.to_toml());
    BoxParams z0 = p.box;
    z0.z_start = 0;  // the same field displaced to a = 1 (stand-in for the evolved box)
    const BoxIcs s = make_box_ics(z0);
    write_cosmological_ics(p.snap, s.ics, z0.cosmo, 1.0, z0.gamma, cfg.to_toml());
    // The densest 8^3-cell region: its particles' centre, and the radius holding 150 particles.
    const Particles& S = s.ics.particles;
    const int g = 8;
    const double Lk = 1e5;
    std::vector<int> cnt(g * g * g);
    for (std::size_t i = 0; i < S.size(); ++i)
      ++cnt[(int(S.x[i] / Lk * g) % g * g + int(S.y[i] / Lk * g) % g) * g + int(S.z[i] / Lk * g) % g];
    const int best = int(std::max_element(cnt.begin(), cnt.end()) - cnt.begin());
    Vec3 c0{(best / (g * g) + 0.5) * Lk / g, ((best / g) % g + 0.5) * Lk / g, (best % g + 0.5) * Lk / g};
    for (int it = 0; it < 5; ++it) {  // shrinking-sphere-like refinement
      Vec3 m{0, 0, 0};
      int k = 0;
      for (std::size_t i = 0; i < S.size(); ++i) {
        const Vec3 d = S.box.separation({S.x[i], S.y[i], S.z[i]}, c0);
        if (norm(d) < 5000) m += d, ++k;
      }
      c0 += m * (1.0 / std::max(k, 1));
    }
    std::vector<double> r;
    for (std::size_t i = 0; i < S.size(); ++i) r.push_back(norm(S.box.separation({S.x[i], S.y[i], S.z[i]}, c0)));
    std::nth_element(r.begin(), r.begin() + 150, r.end());
    p.r200c = r[150];
    p.centre = c0;
    p.m200 = 150 * S.mass[0] * 1e10 / 0.7;  // Msun
    write_halos(p.halos, {c0, {1e4, 1e4, 1e4}}, {p.r200c, 2000.0}, {p.m200, 1e13}, Lk, 0.7);
    return p;
  }();
  return P;
}

ZoomParams zoom_params(int nl = 32) {
  const Parent& p = parent();
  ZoomParams z;
  z.parent_ics = p.ics;
  z.parent_snapshot = p.snap;
  z.halos = p.halos;
  z.halo = 0;
  z.n_lattice = nl;
  return z;
}

}  // namespace

TEST(Zoom, EnclosesTheHaloAndHasTheMeanDensity) {
  const ZoomResult z = make_zoom_ics(zoom_params());
  std::printf("  %s\n  L_c requested %.3f Mpc/h, final %.3f (enlarged: %d), traced %zu particles\n",
              z.ics.description.c_str(), z.lc_requested, z.lc, int(z.enlarged), z.traced.size());
  ASSERT_GE(z.traced.size(), 100u);
  double rmax = 0;
  for (const Vec3& t : z.traced) rmax = std::max(rmax, norm(t));
  EXPECT_LT(rmax, 500 * z.lc);  // inside the sphere of radius L_c / 2 (kpc/h)
  EXPECT_GE(z.lc, z.lc_requested * (1 - 1e-12));
  EXPECT_GE(z.n_eff, 32);
  // Sphere mass vs rho_m (4 pi / 3) (L_c / 2)^3, shell mass vs rho_m (4 pi / 3) (L_c^3 - (L_c/2)^3).
  const Particles& Q = z.ics.particles;
  double mf = 0, ms = 0;
  for (std::size_t i = 0; i < Q.offset(2); ++i) mf += Q.mass[i];
  for (std::size_t i = Q.offset(2); i < Q.size(); ++i) ms += Q.mass[i];
  const cosmology::PowerSpectrum ps{parent().box.cosmo};
  const double rho = ps.rho_mean() / 1e10, rs = 0.5 * z.lc;
  const double m_sphere = rho * 4 * std::numbers::pi / 3 * rs * rs * rs;
  const double m_shell = rho * 4 * std::numbers::pi / 3 * (z.lc * z.lc * z.lc - rs * rs * rs);
  std::printf("  sphere mass / (rho_m V) = %.5f, shell mass / (rho_m V) = %.5f\n", mf / m_sphere, ms / m_shell);
  EXPECT_NEAR(mf / m_sphere, 1.0, 0.02);
  EXPECT_NEAR(ms / m_shell, 1.0, 0.03);
  EXPECT_NEAR(Q.mass[0] / Q.mass[Q.offset(1)], 0.0486 / (0.3 - 0.0486), 1e-12);
  EXPECT_EQ(Q.count_of(0), Q.count_of(1));  // one gas per DM
  EXPECT_FALSE(Q.box.any_periodic());
}

TEST(Zoom, ReproducesTheParentsLongWavelengthDisplacements) {
  const ZoomParams zp = zoom_params();
  const ZoomResult z = make_zoom_ics(zp);
  const Particles& Q = z.ics.particles;
  // Lagrangian positions of the fine DM particles (IDs -> lattice) and their displacements.
  const int NL = zp.n_lattice;
  const double dg = 1000 * z.lc / NL;
  LptPoints pts;
  std::vector<Vec3> disp;
  Vec3 rel_sum{0, 0, 0};
  const int64_t half = NL / 2;
  // Zoom lattice origin on the effective grid: centre / dg - N_L / 2 (wrap-free in the test box).
  std::array<int64_t, 3> i0{};
  for (int c = 0; c < 3; ++c) i0[c] = int64_t(std::llround(z.centre[c] / dg)) - half;
  for (std::size_t k = Q.offset(1); k < Q.offset(1) + Q.count_of(1); ++k) {
    const uint64_t q = Q.id[k] - 1;  // ID = 1 + node index in the (N_L + 1)^3 block
    const int64_t N1 = NL + 1;
    const int64_t m[3] = {int64_t(q / (N1 * N1)), int64_t((q / N1) % N1), int64_t(q % N1)};
    pts.index.push_back({i0[0] + m[0], i0[1] + m[1], i0[2] + m[2]});
    const Vec3 rel{double(m[0] - half) * dg, double(m[1] - half) * dg, double(m[2] - half) * dg};
    disp.push_back(Vec3{Q.x[k], Q.y[k], Q.z[k]} - rel);
    rel_sum += rel;
  }
  // The kept nodes are symmetric about the zoom centre, as the boundary shell is: an off-centre
  // high-resolution sphere inside the shell's hole is pulled sideways during the run.
  EXPECT_LT(norm(rel_sum * (1.0 / double(Q.count_of(1)))), 1e-9 * dg);
  // The parent's field (its modes only, |k_i| < 16) evaluated at the same Lagrangian points.
  LptSpec s;
  s.box = parent().box.box;
  s.n = z.n_eff;
  s.seed = parent().box.seed;
  s.k_cut = parent().box.n / 2;
  const auto par = lpt_displacements(cosmology::PowerSpectrum{parent().box.cosmo}, s, {pts})[0].psi1;
  double sxy = 0, sxx = 0, syy = 0, sdd = 0;
  for (std::size_t i = 0; i < disp.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double a = disp[i][c], b = 1000 * z.growth * par[i][c];
      sxy += a * b, sxx += a * a, syy += b * b, sdd += (a - b) * (a - b);
    }
  const double corr = sxy / std::sqrt(sxx * syy), rel = std::sqrt(sdd / syy);
  std::printf("  zoom vs parent-mode displacements: correlation %.5f, rms difference / rms %.4f\n", corr, rel);
  EXPECT_GT(corr, 0.99);
  EXPECT_LT(rel, 0.15);
  // Assembly: the zoom displacement is D times the full effective-grid field at those points.
  s.k_cut = 0;
  const auto full = lpt_displacements(cosmology::PowerSpectrum{parent().box.cosmo}, s, {pts})[0].psi1;
  double maxd = 0;
  for (std::size_t i = 0; i < disp.size(); ++i) maxd = std::max(maxd, norm(disp[i] - full[i] * (1000 * z.growth)));
  EXPECT_LT(maxd, 1e-9 * std::sqrt(sxx / disp.size()));
  s.k_cut = parent().box.n / 2;
  // The parent ICs file itself: the particle at the lattice point nearest the zoom centre.
  const InitialConditions pics = read_initial_conditions(parent().ics);
  const double dp = 1e5 / 32;
  const std::array<int64_t, 3> ip{std::llround(z.centre.x / dp), std::llround(z.centre.y / dp), std::llround(z.centre.z / dp)};
  const uint64_t id = 1 + ((uint64_t(ip[0] % 32) * 32 + uint64_t(ip[1] % 32)) * 32 + uint64_t(ip[2] % 32));
  std::size_t k = 0;
  while (pics.particles.id[k] != id) ++k;
  const Vec3 dfile = pics.particles.box.separation({pics.particles.x[k], pics.particles.y[k], pics.particles.z[k]},
                                                  Vec3{double(ip[0] % 32) * dp, double(ip[1] % 32) * dp, double(ip[2] % 32) * dp});
  // Same point on the zoom's effective grid is generally off-grid; evaluate the parent modes there
  // by a shift: index = floor(x / dg), shift = the remainder in cells.
  LptPoints one;
  std::array<int64_t, 3> gi{};
  for (int c = 0; c < 3; ++c) {
    const double u = double(ip[c] % 32) * dp / (1e5 / z.n_eff);
    gi[c] = int64_t(std::floor(u));
    one.shift[c] = u - std::floor(u);
  }
  one.index.push_back(gi);
  const auto pv = lpt_displacements(cosmology::PowerSpectrum{parent().box.cosmo}, s, {one})[0].psi1[0];
  const Vec3 pz = pv * (1000 * z.growth);
  std::printf("  parent ICs particle displacement (%.3f %.3f %.3f) vs parent modes at its point (%.3f %.3f %.3f) kpc/h\n",
              dfile.x, dfile.y, dfile.z, pz.x, pz.y, pz.z);
  EXPECT_LT(norm(dfile - pz), 1e-8 * norm(dfile));
}

TEST(Zoom, Errors) {
  ZoomParams z = zoom_params();
  z.halo = 2;
  EXPECT_THROW(make_zoom_ics(z), InputError);  // only 2 halos
  z = zoom_params();
  z.lc_factor = 20;  // 2 L_c > L_box
  try {
    make_zoom_ics(z);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("larger than the parent box"), std::string::npos) << e.what();
  }
  z = zoom_params(8);  // N_eff < 32
  EXPECT_THROW(make_zoom_ics(z), Error);
  z = zoom_params(64);
  z.max_memory_gb = 1e-3;
  try {
    make_zoom_ics(z);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_memory_gb"), std::string::npos) << e.what();
  }
  // Inconsistent parents: a catalogue of another box.
  const std::string bad = parent().dir + "/halos_other_box.hdf5";
  write_halos(bad, {parent().centre}, {parent().r200c}, {parent().m200}, 2e5, 0.7);
  z = zoom_params();
  z.halos = bad;
  EXPECT_THROW(make_zoom_ics(z), InputError);
  // A snapshot of another parent (different n).
  const std::string other = parent().dir + "/other_z0.hdf5";
  BoxParams b = parent().box;
  b.n = 16;
  b.z_start = 0;
  write_cosmological_ics(other, make_box_ics(b).ics, b.cosmo, 1.0, b.gamma, "");
  z = zoom_params();
  z.parent_snapshot = other;
  EXPECT_THROW(make_zoom_ics(z), InputError);
}

TEST(Zoom, WrittenFileIsReadable) {
  const ZoomResult z = make_zoom_ics(zoom_params());
  const std::string path = parent().dir + "/zoom.hdf5";
  write_cosmological_ics(path, z.ics, z.parent.cosmo, z.a, z.parent.gamma, "", {{"ZoomCentre", {z.centre.x, z.centre.y, z.centre.z}}});
  const InitialConditions back = read_initial_conditions(path);
  EXPECT_EQ(back.particles.size(), z.ics.particles.size());
  EXPECT_EQ(back.particles.count_of(2), z.ics.particles.count_of(2));
  EXPECT_FALSE(back.particles.box.any_periodic());
  EXPECT_NEAR(back.internal_energy[0], z.ics.internal_energy[0], 1e-12 * z.ics.internal_energy[0]);
  const h5::File f = h5::File::open_read(path);
  const auto zc = f.root().open_group("Header").read_attr_array<double>("ZoomCentre");
  ASSERT_EQ(zc.size(), 3u);
  EXPECT_EQ(zc[0], z.centre.x);
  EXPECT_EQ(f.root().open_group("Header").read_attr<double>("BoxSize"), 0.0);
}

// A halo at the box corner: its zoom region wraps around the periodic parent box.
TEST(Zoom, RegionAcrossThePeriodicBoundary) {
  const std::string cat = parent().dir + "/halos_corner.hdf5";
  // Centre on the z = 0 particle nearest to the corner (0, 0, 0).
  const InitialConditions snap = read_initial_conditions(parent().snap);
  const Particles& S = snap.particles;
  std::size_t best = 0;
  double bd = 1e300;
  for (std::size_t i = 0; i < S.size(); ++i) {
    const double d = norm(S.box.separation({S.x[i], S.y[i], S.z[i]}, {0, 0, 0}));
    if (d < bd) bd = d, best = i;
  }
  write_halos(cat, {{S.x[best], S.y[best], S.z[best]}}, {4000.0}, {1e14}, 1e5, 0.7);
  ZoomParams zp = zoom_params();
  zp.halos = cat;
  const ZoomResult z = make_zoom_ics(zp);
  std::printf("  %s; centre (%.1f %.1f %.1f) kpc/h, traced %zu\n", z.ics.description.c_str(), z.centre.x, z.centre.y,
              z.centre.z, z.traced.size());
  ASSERT_FALSE(z.traced.empty());
  double edge = 1e300;  // distance of the zoom centre to the nearest box face
  for (int c = 0; c < 3; ++c) edge = std::min({edge, z.centre[c], 1e5 - z.centre[c]});
  ASSERT_LT(edge, 500 * z.lc) << "the test needs a sphere that crosses the box boundary";
  for (const Vec3& t : z.traced) EXPECT_LT(norm(t), 500 * z.lc);
  const Particles& Q = z.ics.particles;
  double mf = 0;
  for (std::size_t i = 0; i < Q.offset(2); ++i) mf += Q.mass[i];
  const double rho = cosmology::PowerSpectrum{parent().box.cosmo}.rho_mean() / 1e10, rs = 0.5 * z.lc;
  EXPECT_NEAR(mf / (rho * 4 * std::numbers::pi / 3 * rs * rs * rs), 1.0, 0.03);
  // Positions stay within the region (no box-length jumps from the wrap).
  double dmax = 0;
  for (std::size_t i = 0; i < Q.size(); ++i) dmax = std::max(dmax, std::max({std::abs(Q.x[i]), std::abs(Q.y[i]), std::abs(Q.z[i])}));
  EXPECT_LT(dmax, 1000 * z.lc * 1.1);
}
