// Halo finding (src/halos): friends-of-friends against a brute-force O(N^2) reference (open and
// periodic, groups wrapping across the box), the linking-length rules, spherical overdensity
// (eq. 24) on sampled NFW halos of known M200 and c, the catalogue on the real GADGET-4 snapshot
// against analysis::find_cluster_frame, and the error messages.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "analysis/cluster.hpp"
#include "analysis/dataset.hpp"
#include "core/error.hpp"
#include "halos/catalogue.hpp"
#include "halos/fof.hpp"
#include "io/hdf5.hpp"

using namespace isph;
using namespace isph::halos;
using analysis::Dataset;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

std::string g4_snapshot() {
  return std::string(ISPH_SHARED_DIR) + "/data/snapshots/gadget4-lcdm-gas/snapshot_004.hdf5";
}

// UnitLength_in_cm of the GADGET-4 snapshot in kpc (read directly, not through the loader).
double file_unit_length_kpc() {
  const h5::File f = h5::File::open_read(g4_snapshot());
  return f.root().open_group("Parameters").read_attr<double>("UnitLength_in_cm") / 3.0856775814913673e21;
}

fs::path tmpdir() {
  fs::path d = fs::path(ISPH_BINARY_DIR) / "test_halos_files" / std::to_string(::getpid());
  fs::create_directories(d);
  return d;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// ---- brute-force FoF: all pairs, minimum image, plain union-find ----
std::vector<std::vector<uint32_t>> brute_fof(const std::vector<double>& x, const std::vector<double>& y,
                                             const std::vector<double>& z, const Box& box, double ll,
                                             std::size_t min_members) {
  const std::size_t n = x.size();
  std::vector<uint32_t> parent(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = uint32_t(i);
  auto find = [&](uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec3 d = box.separation(Vec3{x[i], y[i], z[i]}, Vec3{x[j], y[j], z[j]});
      if (dot(d, d) < ll * ll) {
        const uint32_t a = find(uint32_t(i)), b = find(uint32_t(j));
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      }
    }
  std::vector<std::vector<uint32_t>> groups(n);
  for (std::size_t i = 0; i < n; ++i) groups[find(uint32_t(i))].push_back(uint32_t(i));
  std::vector<std::vector<uint32_t>> out;
  for (auto& g : groups)
    if (g.size() >= min_members) out.push_back(g);
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return out;
}

// Uniform points plus Gaussian clumps; in a periodic box some clumps sit on faces, edges and a
// corner, so their groups wrap across the boundary.
struct PointSet {
  std::vector<double> x, y, z;
  Box box;
};
PointSet clustered_points(bool periodic, std::size_t n_uniform, int n_clumps, std::size_t per_clump, uint64_t seed) {
  PointSet s;
  s.box.length = {10, 12, 8};
  s.box.periodic = {periodic, periodic, periodic};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> G(0, 1);
  for (std::size_t i = 0; i < n_uniform; ++i) {
    s.x.push_back(s.box.length.x * U(rng));
    s.y.push_back(s.box.length.y * U(rng));
    s.z.push_back(s.box.length.z * U(rng));
  }
  for (int c = 0; c < n_clumps; ++c) {
    Vec3 ctr{s.box.length.x * U(rng), s.box.length.y * U(rng), s.box.length.z * U(rng)};
    if (c == 0) ctr = {0.05, 0.1, 7.95};        // a corner
    if (c == 1) ctr = {9.9, 6.0, 4.0};          // an x face
    if (c == 2) ctr = {5.0, 0.02, 0.03};        // a y-z edge
    const double sig = 0.15 + 0.25 * U(rng);
    const std::size_t m = per_clump / 2 + std::size_t(U(rng) * double(per_clump));
    for (std::size_t k = 0; k < m; ++k) {
      Vec3 p = ctr + Vec3{G(rng), G(rng), G(rng)} * sig;
      for (int d = 0; d < 3; ++d) p[d] = s.box.wrap(p[d], d);
      s.x.push_back(p.x);
      s.y.push_back(p.y);
      s.z.push_back(p.z);
    }
  }
  return s;
}

void expect_same_groups(const PointSet& s, double ll, std::size_t min_members, bool expect_wrapping) {
  const auto ref = brute_fof(s.x, s.y, s.z, s.box, ll, min_members);
  ASSERT_FALSE(ref.empty());
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const auto got = fof_groups(s.x.data(), s.y.data(), s.z.data(), s.x.size(), s.box, ll, min_members);
    ASSERT_EQ(got.size(), ref.size()) << threads << " threads";
    for (std::size_t g = 0; g < ref.size(); ++g) EXPECT_EQ(got[g], ref[g]) << "group " << g;
  }
  // Groups spanning more than half the box along some axis in raw coordinates wrap across it.
  int wrapping = 0;
  for (const auto& g : ref) {
    bool w = false;
    for (int d = 0; d < 3; ++d) {
      const auto& v = d == 0 ? s.x : d == 1 ? s.y : s.z;
      double lo = 1e30, hi = -1e30;
      for (uint32_t i : g) lo = std::min(lo, v[i]), hi = std::max(hi, v[i]);
      w = w || hi - lo > 0.5 * s.box.length[d];
    }
    wrapping += w;
  }
  std::printf("FoF vs brute force: %zu points, l = %g: %zu groups of >= %zu (largest %zu), %d wrapping\n",
              s.x.size(), ll, ref.size(), min_members, ref.front().size(), wrapping);
  if (expect_wrapping) EXPECT_GE(wrapping, 3);
  else EXPECT_EQ(wrapping, 0);
}

// ---- NFW halo sampler: M(<r) = M200 mu(r/r_s)/mu(c), mu(x) = ln(1+x) - x/(1+x), to x_max = 2c ----
double nfw_mu(double x) { return std::log1p(x) - x / (1 + x); }

Dataset cosmo_dataset(double L, bool periodic) {
  Dataset d;
  d.units = analysis::physical_units();
  d.hubble = 0.7;
  d.has_hubble = true;
  d.omega_m = 0.3;
  d.omega_lambda = 0.7;
  d.cosmological = true;
  d.path = "nfw";
  d.format = "test";
  d.particles.box.length = {L, L, L};
  d.particles.box.periodic = {periodic, periodic, periodic};
  return d;
}

struct NfwSpec {
  double m200, c;
  Vec3 centre;
  std::size_t n;  // particles out to 2 c r_s
};

double r200_of(const Dataset& d, double m200) {
  return std::cbrt(3 * m200 / (4 * kPi * 200 * analysis::critical_density(d)));
}

// DM particles of the given halos (one particle mass, that of halos[0]), a uniform background at
// 0.3 rho_c, and (with_potential) the exact NFW potential of the halos.
void fill_nfw(Dataset& d, const std::vector<NfwSpec>& halos, bool with_potential, uint64_t seed) {
  const double L = d.particles.box.length.x;
  const double rc = analysis::critical_density(d);
  const double mp = halos[0].m200 * nfw_mu(2 * halos[0].c) / nfw_mu(halos[0].c) / double(halos[0].n);
  std::vector<Vec3> pos;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  for (const NfwSpec& h : halos) {
    const double rs = r200_of(d, h.m200) / h.c, xmax = 2 * h.c;
    const std::size_t n = std::size_t(h.m200 * nfw_mu(xmax) / nfw_mu(h.c) / mp);
    for (std::size_t i = 0; i < n; ++i) {
      const double target = U(rng) * nfw_mu(xmax);
      double lo = 0, hi = xmax;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (nfw_mu(mid) < target ? lo : hi) = mid;
      }
      const double r = 0.5 * (lo + hi) * rs, mu = 2 * U(rng) - 1, ph = 2 * kPi * U(rng);
      const double s = std::sqrt(1 - mu * mu);
      pos.push_back(h.centre + Vec3{r * s * std::cos(ph), r * s * std::sin(ph), r * mu});
    }
  }
  const std::size_t n_bg = std::size_t(0.3 * rc * L * L * L / mp);
  for (std::size_t i = 0; i < n_bg; ++i) pos.push_back({L * U(rng), L * U(rng), L * U(rng)});
  Particles& p = d.particles;
  p.resize({0, pos.size(), 0, 0, 0, 0});
  const double G = d.units.G;
  for (std::size_t i = 0; i < pos.size(); ++i) {
    Vec3 q = pos[i];
    for (int k = 0; k < 3; ++k) q[k] = p.box.wrap(q[k], k);
    p.x[i] = q.x;
    p.y[i] = q.y;
    p.z[i] = q.z;
    p.mass[i] = mp;
    p.id[i] = 1000 + i;
    p.vx[i] = 250;
    if (with_potential)
      for (const NfwSpec& h : halos) {
        // Phi = -G M200 / mu(c) ln(1 + x) / r (untruncated NFW).
        const double rs = r200_of(d, h.m200) / h.c;
        const Vec3 dd = p.box.separation(q, h.centre);
        const double r = std::max(norm(dd), 1e-6 * rs);
        p.potential[i] += -G * h.m200 / nfw_mu(h.c) * std::log1p(r / rs) / r;
      }
  }
  d.has_potential = with_potential;
}

// Analytic r500, M500 of an NFW halo.
void nfw_500(const Dataset& d, double m200, double c, double& r500, double& m500) {
  const double rc = analysis::critical_density(d), rs = r200_of(d, m200) / c;
  double lo = 0.1, hi = c;
  for (int it = 0; it < 100; ++it) {
    const double x = 0.5 * (lo + hi);
    (m200 * nfw_mu(x) / nfw_mu(c) > 4.0 / 3.0 * kPi * 500 * rc * std::pow(x * rs, 3) ? lo : hi) = x;
  }
  r500 = 0.5 * (lo + hi) * rs;
  m500 = m200 * nfw_mu(r500 / rs) / nfw_mu(c);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
TEST(Fof, MatchesBruteForceOpenRandom) {
  const PointSet s = clustered_points(false, 3000, 0, 0, 1);
  expect_same_groups(s, 0.45, 3, false);
}

TEST(Fof, MatchesBruteForceOpenClustered) {
  const PointSet s = clustered_points(false, 1500, 12, 150, 2);
  expect_same_groups(s, 0.2, 8, false);
}

TEST(Fof, MatchesBruteForcePeriodicClusteredWrapping) {
  const PointSet s = clustered_points(true, 1500, 12, 150, 3);
  expect_same_groups(s, 0.2, 8, true);
  // The open-box answer differs (the wrapped clumps split): the periodic links matter.
  PointSet o = s;
  o.box.periodic = {false, false, false};
  const auto a = fof_groups(s.x.data(), s.y.data(), s.z.data(), s.x.size(), s.box, 0.2, 8);
  const auto b = fof_groups(o.x.data(), o.y.data(), o.z.data(), o.x.size(), o.box, 0.2, 8);
  EXPECT_NE(a, b);
}

TEST(Fof, MatchesBruteForcePeriodicRandomPercolating) {
  // Near the percolation threshold (b ~ 0.7 for uniform points): long, branched, wrapping groups.
  const PointSet s = clustered_points(true, 2500, 0, 0, 4);
  const double d = std::cbrt(10.0 * 12 * 8 / 2500);
  expect_same_groups(s, 0.75 * d, 5, true);
}

TEST(Fof, DatasetLinkingRules) {
  // Periodic box: d = (V / N_DM)^(1/3); gas and boundary particles do not link by default, and
  // boundary particles never link.
  Dataset d = cosmo_dataset(1000, true);
  Particles& p = d.particles;
  // 4 gas, 6 DM (two pairs of 3 in a line at spacing 10), 2 boundary bridging the two lines.
  p.resize({4, 6, 2, 0, 0, 0});
  const double pts[12][3] = {{100, 100, 100}, {110, 100, 100}, {120, 100, 100}, {130, 100, 100},  // gas
                             {500, 500, 500}, {510, 500, 500}, {520, 500, 500},                   // DM A
                             {550, 500, 500}, {560, 500, 500}, {570, 500, 500},                   // DM B
                             {530, 500, 500}, {540, 500, 500}};                                   // boundary
  for (int i = 0; i < 12; ++i) {
    p.x[i] = pts[i][0];
    p.y[i] = pts[i][1];
    p.z[i] = pts[i][2];
    p.mass[i] = 1e9;
  }
  FofOptions o;
  o.min_members = 2;
  o.mean_separation = 100;  // l = 20: the lines link internally, the 30 gap does not
  const FofResult r = find_fof_groups(d, o);
  ASSERT_EQ(r.groups.size(), 2u);
  EXPECT_EQ(r.groups[0], (std::vector<uint32_t>{4, 5, 6}));
  EXPECT_EQ(r.groups[1], (std::vector<uint32_t>{7, 8, 9}));
  EXPECT_EQ(r.n_linked, 6u);
  o.link = LinkTypes::All;  // gas now links; the boundary bridge still does not
  const FofResult ra = find_fof_groups(d, o);
  ASSERT_EQ(ra.groups.size(), 3u);
  EXPECT_EQ(ra.groups[0], (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(ra.n_linked, 10u);
  // Default separation: boundary particles present -> from the lightest DM mass and rho_dm.
  o.link = LinkTypes::DarkMatter;
  o.mean_separation.reset();
  const FofResult rz = find_fof_groups(d, o);
  Dataset z0 = d;
  const double rho_dm = 0.3 * analysis::critical_density(z0);  // z = 0, no Omega_b
  EXPECT_NEAR(rz.mean_separation, std::cbrt(1e9 / rho_dm), 1e-9 * rz.mean_separation);
  EXPECT_NE(rz.separation_source.find("lightest"), std::string::npos);
  // Without boundary particles: (V / N)^(1/3).
  Dataset e = cosmo_dataset(1000, true);
  e.particles.resize({0, 8, 0, 0, 0, 0});
  for (int i = 0; i < 8; ++i) e.particles.x[i] = 10.0 * i;
  const FofResult re = find_fof_groups(e, FofOptions{});
  EXPECT_NEAR(re.mean_separation, 500.0, 1e-9);
  EXPECT_NEAR(re.linking_length, 100.0, 1e-9);
}

// ---------------------------------------------------------------------------------------------
TEST(Halos, NfwSphericalOverdensity) {
  Dataset d = cosmo_dataset(8000, true);
  const double m200 = 3e14, c = 5;
  const Vec3 ctr{7900, 150, 4000};  // near a corner: the halo wraps across the box
  fill_nfw(d, {{m200, c, ctr, 60000}}, false, 7);
  const Catalogue cat = find_halos(d);
  ASSERT_GE(cat.halos.size(), 1u);
  const Halo& h = cat.halos[0];
  const double r200 = r200_of(d, m200), rs = r200 / c;
  double r500, m500;
  nfw_500(d, m200, c, r500, m500);
  const double off = norm(d.particles.box.separation(h.centre, ctr));
  std::printf("NFW SO: M200 %.4g (true %.4g), r200 %.2f (%.2f) kpc, M500 %.4g (%.4g), r500 %.2f (%.2f), centre "
              "offset %.2f kpc = %.3f r_s, %zu FoF members of %zu, %zu halos\n",
              h.m200, m200, h.r200, r200, h.m500, m500, h.r500, r500, off, off / rs, h.n_members,
              d.particles.size(), cat.halos.size());
  EXPECT_NEAR(h.m200 / m200, 1.0, 0.02);
  EXPECT_NEAR(h.r200 / r200, 1.0, 0.01);
  EXPECT_NEAR(h.m500 / m500, 1.0, 0.03);  // 28000 particles inside r500: ~0.9% scatter of M500
  EXPECT_NEAR(h.r500 / r500, 1.0, 0.01);
  EXPECT_LT(off, 0.05 * rs);
  EXPECT_NEAR(h.bulk_velocity.x, 250, 1e-9);
  // eq. (24) exactly at the crossing.
  EXPECT_NEAR(h.m200, 4.0 / 3.0 * kPi * 200 * cat.rho_crit * std::pow(h.r200, 3), 1e-9 * h.m200);
  // The same answer as the all-particle spherical_overdensity about the same centre.
  const auto so = analysis::spherical_overdensity(d, h.centre, 200, cat.rho_crit);
  ASSERT_TRUE(so);
  EXPECT_DOUBLE_EQ(so->mass, h.m200);
  EXPECT_NEAR(so->radius, h.r200, 1e-12 * h.r200);
  EXPECT_FALSE(h.potential_centre);
  // A Potential dataset that is flat (zeros, as our runs without self-gravity write) is ignored.
  d.has_potential = true;
  const Catalogue flat = find_halos(d);
  EXPECT_FALSE(flat.halos[0].potential_centre);
  EXPECT_EQ(flat.halos[0].centre.x, h.centre.x);
  EXPECT_NE(flat.centre_method.find("flat potential"), std::string::npos) << flat.centre_method;
}

TEST(Halos, OpenBoundaries) {
  // An isolated NFW halo with open boundaries (no background): d from the lightest DM mass,
  // d = (m / (Omega_m rho_c0))^(1/3); SO without periodic images.
  Dataset d = cosmo_dataset(1, false);
  const double m200 = 3e14, c = 5;
  const Vec3 ctr{-200, 300, 50};
  NfwSpec spec{m200, c, ctr, 30000};
  std::vector<NfwSpec> one{spec};
  // fill_nfw adds a 0.3 rho_c background over the box: with a 1 kpc box that is none.
  fill_nfw(d, one, false, 5);
  const Catalogue cat = find_halos(d);
  const double mp = d.particles.mass[0];
  EXPECT_NEAR(cat.fof.mean_separation, std::cbrt(mp / (0.3 * analysis::critical_density(d))),
              1e-9 * cat.fof.mean_separation);
  ASSERT_EQ(cat.halos.size(), 1u);
  const Halo& h = cat.halos[0];
  std::printf("open NFW: M200 %.4g (%.4g), r200 %.2f (%.2f), offset %.2f kpc, %zu members of %zu\n", h.m200, m200,
              h.r200, r200_of(d, m200), norm(h.centre - ctr), h.n_members, d.particles.size());
  EXPECT_NEAR(h.m200 / m200, 1.0, 0.025);
  EXPECT_LT(norm(h.centre - ctr), 0.05 * r200_of(d, m200) / c);
}

TEST(Halos, PotentialCentreAndNeighbours) {
  // A big halo and a small one at 2.5 r200_big: both measured locally (the small halo's M200 is
  // not captured by its big neighbour), sorted by M200, centres at the potential minima.
  Dataset d = cosmo_dataset(10000, true);
  const double mb = 5e14, ms = 2e13;
  const Vec3 cb{4000, 5000, 5000};
  const double rb = r200_of(d, mb);
  const Vec3 cs = cb + Vec3{2.5 * rb, 0, 0};
  fill_nfw(d, {{mb, 5, cb, 60000}, {ms, 8, cs, 0}}, true, 11);
  const Catalogue cat = find_halos(d);
  ASSERT_GE(cat.halos.size(), 2u);
  EXPECT_EQ(cat.centre_method, "potential minimum of the FoF members");
  for (const Halo& x : cat.halos) EXPECT_TRUE(x.potential_centre);
  const Halo &b = cat.halos[0], &s = cat.halos[1];
  std::printf("two NFW halos: M200 %.4g (%.4g) and %.4g (%.4g); offsets %.2f, %.2f kpc; %zu FoF groups, %zu "
              "halos, %zu dropped inside a bigger r200, %zu without r200\n",
              b.m200, mb, s.m200, ms, norm(b.centre - cb), norm(s.centre - cs), cat.fof.groups.size(),
              cat.halos.size(), cat.n_overlapping, cat.n_without_r200);
  EXPECT_NEAR(b.m200 / mb, 1.0, 0.03);
  EXPECT_NEAR(s.m200 / ms, 1.0, 0.06);  // ~1500 particles inside r200: 2.5% Poisson noise
  // No catalogue centre inside another's r200.
  for (std::size_t i = 0; i < cat.halos.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GE(norm(d.particles.box.separation(cat.halos[i].centre, cat.halos[j].centre)), cat.halos[j].r200);
  EXPECT_LT(norm(b.centre - cb), 0.05 * rb / 5);
  EXPECT_LT(norm(s.centre - cs), 0.05 * r200_of(d, ms) / 8 * 3);
  EXPECT_GT(b.m200, s.m200);
  EXPECT_EQ(b.fof_group, 0);
}

// ---------------------------------------------------------------------------------------------
TEST(HalosGadget, CatalogueAndLargestHalo) {
  const Dataset d = analysis::load_dataset(g4_snapshot());
  const HaloOptions ho;
  omp_set_num_threads(2);
  const Catalogue cat = find_halos(d, ho);
  const Halo& h = cat.halos[0];
  std::printf("GADGET-4 z = %.3f: l = %.4g kpc (d = %.5g kpc, %s), %zu FoF groups >= 32 DM (largest %zu DM), %zu "
              "halos (%zu without r200); largest M200: %.4g Msun, r200 %.1f kpc, centre (%.1f, %.1f, %.1f), %zu "
              "members, M_FoF %.4g Msun/h\n",
              d.redshift, cat.fof.linking_length, cat.fof.mean_separation, cat.fof.separation_source.c_str(),
              cat.fof.groups.size(), cat.fof.groups[0].size(), cat.halos.size(), cat.n_without_r200, h.m200, h.r200,
              h.centre.x, h.centre.y, h.centre.z, h.n_members, h.mass_fof * d.hubble);
  // The reference FoF (SOURCE.md, approximate): 65 groups of >= 32, the largest with 777 DM.
  EXPECT_EQ(cat.fof.groups.size(), 65u);  // also equal to an independent scipy FoF (test_cli_halos)
  EXPECT_EQ(cat.fof.groups[0].size(), 777u);
  // (V / N)^(1/3) in physical kpc; GADGET's UnitLength_in_cm = 3.08568e21 is 1 kpc to 6e-6.
  EXPECT_NEAR(cat.fof.mean_separation, d.particles.box.length.x / 32, 1e-9 * cat.fof.mean_separation);
  EXPECT_NEAR(cat.fof.mean_separation, 50000 / 0.7 / 32, 1e-4 * cat.fof.mean_separation);
  for (std::size_t i = 1; i < cat.halos.size(); ++i) EXPECT_GE(cat.halos[i - 1].m200, cat.halos[i].m200);
  // analysis::find_cluster_frame on the same snapshot (densest-gas seeds, as test_analysis_load).
  analysis::Dataset dd = d;
  analysis::FrameOptions fo;
  fo.start = analysis::StartMode::DensestGas;
  fo.n_candidates = 8;
  const analysis::ClusterFrame f = analysis::find_cluster_frame(dd, fo);
  const double off = norm(d.particles.box.separation(h.centre, f.centre));
  std::printf("find_cluster_frame: centre (%.1f, %.1f, %.1f), r200 %.1f, M200 %.4g; offset %.2f kpc = %.4f r200, "
              "M200 ratio %.4f, M500 ratio %.4f\n",
              f.centre.x, f.centre.y, f.centre.z, f.r200, f.m200, off, off / f.r200, h.m200 / f.m200, h.m500 / f.m500);
  EXPECT_LT(off, 0.1 * f.r200);
  EXPECT_NEAR(h.m200 / f.m200, 1.0, 0.03);
  EXPECT_NEAR(h.r200 / f.r200, 1.0, 0.01);

  // Thread count does not change the catalogue.
  omp_set_num_threads(1);
  const Catalogue one = find_halos(d, ho);
  omp_set_num_threads(2);
  ASSERT_EQ(one.halos.size(), cat.halos.size());
  for (std::size_t i = 0; i < one.halos.size(); ++i) {
    EXPECT_EQ(one.halos[i].fof_group, cat.halos[i].fof_group);
    EXPECT_EQ(one.halos[i].m200, cat.halos[i].m200);
    EXPECT_EQ(one.halos[i].centre.x, cat.halos[i].centre.x);
  }

  // Every halo: the local SO (analysis::frame_about) equals the all-particle
  // analysis::spherical_overdensity about the same centre (no bigger structure beyond the search
  // radius captures a halo in this box), for Delta = 200 and 500.
  int same200 = 0, same500 = 0, n500 = 0;
  for (const Halo& x : cat.halos) {
    const auto s200 = analysis::spherical_overdensity(d, x.centre, 200, cat.rho_crit);
    const auto s500 = analysis::spherical_overdensity(d, x.centre, 500, cat.rho_crit);
    same200 += s200 && s200->mass == x.m200 && std::abs(s200->radius / x.r200 - 1) < 1e-12;
    same500 += s500 ? (s500->mass == x.m500 && std::abs(s500->radius / x.r500 - 1) < 1e-12) : std::isnan(x.m500);
    n500 += !std::isnan(x.m500);
  }
  std::printf("local vs all-particle SO: %d / %zu halos identical at 200, %d at 500 (%d with an r500); %zu "
              "dropped inside a bigger r200\n",
              same200, cat.halos.size(), same500, n500, cat.n_overlapping);
  EXPECT_EQ(std::size_t(same200), cat.halos.size());
  EXPECT_EQ(std::size_t(same500), cat.halos.size());

  // Files: layout and values round trip.
  const fs::path dir = tmpdir();
  write_catalogue_hdf5((dir / "halos.hdf5").string(), d, cat, ho);
  write_catalogue_csv((dir / "halos.csv").string(), d, cat, ho);
  write_fof_membership((dir / "fof_groups.hdf5").string(), d, cat, ho);
  const h5::File file = h5::File::open_read((dir / "halos.hdf5").string());
  const h5::Group g = file.root().open_group("Halos");
  const std::size_t n = cat.halos.size();
  const auto m200 = g.read_dataset<double>("M200", n);
  const auto ctr = g.read_dataset<double>("Center", n, 3);
  const auto ctr_c = g.read_dataset<double>("CenterComoving", n, 3);
  const auto r200_c = g.read_dataset<double>("R200Comoving", n);
  const auto r200 = g.read_dataset<double>("R200", n);
  for (const char* name : {"M500", "R500", "MassFoF"}) EXPECT_EQ(g.read_dataset<double>(name, n).size(), n);
  EXPECT_EQ(g.read_dataset<double>("BulkVelocity", n, 3).size(), 3 * n);
  EXPECT_EQ(g.read_dataset<int64_t>("NumMembers", n)[0], int64_t(h.n_members));
  EXPECT_EQ(g.read_dataset<int32_t>("FoFGroup", n)[0], h.fof_group);
  EXPECT_DOUBLE_EQ(m200[0], h.m200);
  // GADGET units: comoving kpc/h, code = physical * h / (a UnitLength_in_kpc).
  const double ul = file_unit_length_kpc();
  EXPECT_NEAR(ctr_c[0], ctr[0] * d.hubble / (d.a * ul), 1e-9 * ctr_c[0]);
  EXPECT_NEAR(r200_c[0], r200[0] * d.hubble / (d.a * ul), 1e-9 * r200_c[0]);
  EXPECT_NEAR(g.read_attr<double>("BoxSize"), 50000, 1e-6);
  EXPECT_NEAR(g.read_attr<double>("HubbleParam"), 0.7, 1e-12);
  EXPECT_NEAR(g.read_attr<double>("Omega0"), 0.3, 1e-12);
  EXPECT_NEAR(g.read_attr<double>("OmegaLambda"), 0.7, 1e-12);
  EXPECT_NEAR(g.read_attr<double>("ScaleFactor"), 1.0, 1e-9);
  EXPECT_NEAR(g.read_attr<double>("LinkingLength"), 0.2, 1e-12);
  EXPECT_EQ(g.read_attr<int64_t>("MinMembers"), 32);
  EXPECT_EQ(g.read_attr_string("Snapshot"), g4_snapshot());
  EXPECT_NEAR(g.read_attr<double>("Redshift"), d.redshift, 1e-12);
  // Membership file: one row per DM particle, the largest group's count.
  const h5::File mf = h5::File::open_read((dir / "fof_groups.hdf5").string());
  const auto grp = mf.root().read_dataset<int32_t>("FoFGroup", d.particles.count_of(1));
  EXPECT_EQ(std::count(grp.begin(), grp.end(), 0), std::ptrdiff_t(cat.fof.groups[0].size()));
  EXPECT_TRUE(fs::exists(dir / "halos.csv"));
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
TEST(Halos, Errors) {
  // No DM particles.
  Dataset gas = cosmo_dataset(1000, true);
  gas.particles.resize({10, 0, 0, 0, 0, 0});
  const std::string e1 = error_of([&] { find_fof_groups(gas); });
  EXPECT_NE(e1.find("no dark-matter particles"), std::string::npos) << e1;
  EXPECT_NE(e1.find("--link all"), std::string::npos) << e1;
  // Bad options.
  FofOptions o;
  o.b = 1.5;
  EXPECT_NE(error_of([&] { o.validate(); }).find("b: the linking parameter"), std::string::npos);
  o.b = 0.2;
  o.min_members = 1;
  EXPECT_NE(error_of([&] { o.validate(); }).find("min-members"), std::string::npos);
  o.min_members = 32;
  o.mean_separation = -1;
  EXPECT_NE(error_of([&] { o.validate(); }).find("mean-separation"), std::string::npos);
  // Open boundaries, linking all types: the separation must be given.
  Dataset open = cosmo_dataset(1000, false);
  open.particles.resize({5, 5, 0, 0, 0, 0});
  FofOptions oa;
  oa.link = LinkTypes::All;
  const std::string e2 = error_of([&] { find_fof_groups(open, oa); });
  EXPECT_NE(e2.find("--mean-separation"), std::string::npos) << e2;
  // Sparse uniform DM: no group.
  Dataset u = cosmo_dataset(1000, true);
  u.particles.resize({0, 2000, 0, 0, 0, 0});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 1000);
  for (std::size_t i = 0; i < 2000; ++i) {
    u.particles.x[i] = U(rng);
    u.particles.y[i] = U(rng);
    u.particles.z[i] = U(rng);
    u.particles.mass[i] = 1e8;
  }
  const std::string e3 = error_of([&] { find_halos(u); });
  EXPECT_NE(e3.find("no friends-of-friends group of >= 32"), std::string::npos) << e3;
  // Groups but none reaching 200 rho_c (low-mass clumps in a huge-rho_c setting).
  HaloOptions lo;
  lo.fof.min_members = 2;
  lo.fof.b = 0.5;
  u.particles.mass.assign(2000, 1.0);  // 1 Msun particles: far below 200 rho_c anywhere
  const std::string e4 = error_of([&] { find_halos(u, lo); });
  EXPECT_NE(e4.find("200 rho_c"), std::string::npos) << e4;
  // Dimensionless dataset.
  Dataset dl = u;
  dl.dimensionless = true;
  dl.units = UnitSystem::dimensionless();
  EXPECT_NE(error_of([&] { find_halos(dl); }).find("dimensionless"), std::string::npos);
  // Missing snapshot.
  HalosCommand c;
  c.snapshot = "/nonexistent/snap.hdf5";
  c.out = (tmpdir() / "never").string();
  EXPECT_FALSE(error_of([&] { run_halos(c); }).empty());
  EXPECT_FALSE(fs::exists(c.out));
}
