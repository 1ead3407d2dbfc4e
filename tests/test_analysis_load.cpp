// Snapshot loading into physical units (GADGET-4, SWIFT, ISPH), the cluster frame (eq. 24), and
// derived fields (T, n_e, S, S500 of eq. 39, Sutherland & Dopita cooling, ISPH div/curl).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "analysis/cluster.hpp"
#include "physics/cooling/cooling_function.hpp"
#include "analysis/dataset.hpp"
#include "analysis/derived_fields.hpp"
#include "analysis/shocks.hpp"
#include "kernels/sph_kernels.hpp"
#include "tree/octree.hpp"
#include "core/error.hpp"
#include "io/hdf5.hpp"
#include "io/snapshot.hpp"

using namespace isph;
using namespace isph::analysis;
using namespace isph::physics;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

std::string snap(int k) {
  return std::string(ISPH_SHARED_DIR) + "/data/snapshots/gadget4-lcdm-gas/snapshot_00" + std::to_string(k) + ".hdf5";
}
std::string cooling_dir() { return std::string(ISPH_SHARED_DIR) + "/data/cooling/sutherland-dopita-1993"; }

fs::path tmpdir() {
  fs::path d = fs::path(ISPH_BINARY_DIR) / "test_analysis_load_files" / std::to_string(::getpid());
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

// ---------------------------------------------------------------------------------------------
// GADGET-4 lcdm_gas: conversion checked against raw datasets read through the HDF5 wrapper.
void check_gadget_conversion(int k) {
  const Dataset d = load_dataset(snap(k));
  const h5::File f = h5::File::open_read(snap(k));
  const auto& r = f.root();
  const h5::Group hd = r.open_group("Header"), par = r.open_group("Parameters");
  const double a = hd.read_attr<double>("Time"), z = hd.read_attr<double>("Redshift");
  const double h = par.read_attr<double>("HubbleParam");
  const double UL = par.read_attr<double>("UnitLength_in_cm") / cgs::kpc;
  const double UM = par.read_attr<double>("UnitMass_in_g") / cgs::Msun;
  const double box = hd.read_attr<double>("BoxSize");
  const auto mt = hd.read_attr_array<double>("MassTable");
  EXPECT_EQ(par.read_attr<int32_t>("ComovingIntegrationOn"), 1);
  std::printf("snapshot_00%d: Time a = %.6f, Redshift z = %.4f (1/a - 1 = %.4f), h = %.2f, BoxSize = %.0f kpc/h\n", k, a,
              z, 1 / a - 1, h, box);
  EXPECT_EQ(d.format, "gadget4");
  EXPECT_TRUE(d.cosmological);
  EXPECT_FALSE(d.dimensionless);
  EXPECT_DOUBLE_EQ(d.a, a);
  EXPECT_DOUBLE_EQ(d.redshift, z);
  EXPECT_DOUBLE_EQ(d.hubble, 0.7);
  EXPECT_DOUBLE_EQ(d.omega_m, 0.3);
  EXPECT_DOUBLE_EQ(d.omega_lambda, 0.7);
  EXPECT_DOUBLE_EQ(d.omega_b, 0.04);
  ASSERT_EQ(d.particles.count[0], 32768u);
  ASSERT_EQ(d.particles.count[1], 32768u);
  EXPECT_NEAR(d.particles.box.length.x, box * UL * a / h, 1e-9 * box);
  EXPECT_TRUE(d.particles.box.periodic[0]);
  EXPECT_TRUE(d.has_density && d.has_h && !d.internal_energy.empty() && !d.has_potential);
  const h5::Group g0 = r.open_group("PartType0"), g1 = r.open_group("PartType1");
  const auto x0 = g0.read_dataset<double>("Coordinates", 32768, 3), v0 = g0.read_dataset<double>("Velocities", 32768, 3);
  const auto rho = g0.read_dataset<double>("Density", 32768), u = g0.read_dataset<double>("InternalEnergy", 32768);
  const auto hs = g0.read_dataset<double>("SmoothingLength", 32768);
  const auto x1 = g1.read_dataset<double>("Coordinates", 32768, 3), v1 = g1.read_dataset<double>("Velocities", 32768, 3);
  const std::size_t off1 = d.particles.offset(1);
  for (std::size_t i : {0ul, 1ul, 777ul, 20000ul, 32767ul}) {
    EXPECT_NEAR(d.particles.x[i], x0[3 * i] * UL * a / h, 1e-9 * box);
    EXPECT_NEAR(d.particles.z[i], x0[3 * i + 2] * UL * a / h, 1e-9 * box);
    EXPECT_NEAR(d.particles.vy[i], v0[3 * i + 1] * std::sqrt(a), 1e-9 * std::abs(v0[3 * i + 1]) + 1e-12);
    EXPECT_NEAR(d.particles.gas.rho[i] / (rho[i] * UM * h * h / (a * a * a * UL * UL * UL)), 1.0, 1e-12);
    EXPECT_NEAR(d.internal_energy[i] / u[i], 1.0, 1e-14);
    EXPECT_NEAR(d.particles.gas.h[i] / (0.5 * hs[i] * UL * a / h), 1.0, 1e-12);
    EXPECT_NEAR(d.particles.mass[i] / (mt[0] * UM / h), 1.0, 1e-12);
    EXPECT_NEAR(d.particles.y[off1 + i], x1[3 * i + 1] * UL * a / h, 1e-9 * box);
    EXPECT_NEAR(d.particles.vx[off1 + i], v1[3 * i] * std::sqrt(a), 1e-9 * std::abs(v1[3 * i]) + 1e-12);
    EXPECT_NEAR(d.particles.mass[off1 + i] / (mt[1] * UM / h), 1.0, 1e-12);
  }
  // Mean density of all matter in the physical box = Omega_m rho_c0 (1+z)^3 (a consistency check
  // of the masses, the box and rho_c: MassTable sums to Omega_m).
  double mtot = 0;
  for (double m : d.particles.mass) mtot += m;
  const Vec3 L = d.particles.box.length;
  Dataset z0 = d;
  z0.redshift = 0;
  const double rho_c0 = critical_density(z0);
  EXPECT_NEAR(mtot / (L.x * L.y * L.z) / (0.3 * rho_c0 * std::pow(1 + z, 3)), 1.0, 2e-3);
}

TEST(GadgetLoad, Snapshot000Conversion) { check_gadget_conversion(0); }
TEST(GadgetLoad, Snapshot004Conversion) { check_gadget_conversion(4); }

TEST(GadgetCluster, LargestHaloAtZ0) {
  Dataset d = load_dataset(snap(4));
  FrameOptions o;
  o.start = StartMode::DensestGas;
  o.n_candidates = 8;
  const ClusterFrame f = find_cluster_frame(d, o);
  std::printf("largest halo (z = %.3f): centre = (%.1f, %.1f, %.1f) kpc, r200 = %.1f kpc, M200 = %.4g Msun "
              "(%.4g Msun/h), N200 = %zu, r500 = %.1f kpc, M500 = %.4g Msun, sigma200 = %.1f km/s, "
              "v_bulk = (%.1f, %.1f, %.1f) km/s\n",
              d.redshift, f.centre.x, f.centre.y, f.centre.z, f.r200, f.m200, f.m200 * d.hubble, f.n200, f.r500, f.m500,
              f.sigma200, f.bulk_velocity.x, f.bulk_velocity.y, f.bulk_velocity.z);
  // eq. (24) holds exactly for the crossing, and the mass is a few 1e14 Msun (FoF reference:
  // 777 DM particles, M_FoF,DM ~ 2.1e14 Msun/h).
  EXPECT_NEAR(f.m200 / (4.0 / 3.0 * kPi * 200 * critical_density(d) * std::pow(f.r200, 3)), 1.0, 1e-10);
  EXPECT_GT(f.m200, 0.5e14);
  EXPECT_LT(f.m200, 6e14);
  EXPECT_GT(f.n200, 200u);
  EXPECT_LT(f.r500, f.r200);
  EXPECT_NEAR(f.sigma200, std::sqrt(d.units.G * f.m200 / f.r200), 1e-9 * f.sigma200);

  // Derived fields on the real snapshot.
  const auto T = temperature(d);
  const auto S = entropy_keV_cm2(d);
  const auto grads = compute_velocity_gradients(d);
  const CoolingFunction cool(cooling_dir());
  const auto tc = cooling_time(d, cool);
  std::size_t i_max = 0;
  for (std::size_t i = 0; i < d.n_gas(); ++i) {
    ASSERT_TRUE(std::isfinite(T[i]) && T[i] >= 0);
    ASSERT_TRUE(std::isfinite(grads.div_v[i]) && std::isfinite(grads.curl_z[i]));
    if (d.particles.gas.rho[i] > d.particles.gas.rho[i_max]) i_max = i;
  }
  const double s500 = std::isfinite(f.m500) ? s500_keV_cm2(d, f.m500) : 0;
  std::printf("densest gas: T = %.3g K, S = %.3g keV cm^2, t_cool = %.3g Gyr, div v = %.3g km/s/kpc; S500 = %.4g keV "
              "cm^2; ISPH fallbacks %zu/%zu\n",
              T[i_max], S[i_max], tc[i_max] / cgs::Gyr, grads.div_v[i_max], s500, grads.isph_fallbacks, d.n_gas());
}

// ---------------------------------------------------------------------------------------------
// A GADGET-layout file without InternalEnergy, Density, SmoothingLength: loads; temperature
// names the missing field; ensure_density computes rho (lattice: the mean density).
TEST(GadgetLoad, MissingFieldsAndEnsureDensity) {
  const std::string path = (tmpdir() / "no_u.hdf5").string();
  const int n = 12;
  const std::size_t N = n * n * n;
  {
    h5::File f = h5::File::create(path);
    const h5::Group hd = f.root().create_group("Header");
    const std::vector<uint32_t> np = {uint32_t(N), 0, 0, 0, 0, 0};
    hd.write_attr_array<uint32_t>("NumPart_ThisFile", np);
    hd.write_attr_array<uint32_t>("NumPart_Total", np);
    const std::vector<double> mt(6, 0.0);
    hd.write_attr_array<double>("MassTable", mt);
    hd.write_attr<double>("Time", 0.0);
    hd.write_attr<double>("BoxSize", 1200.0);
    const h5::Group par = f.root().create_group("Parameters");
    par.write_attr<int32_t>("ComovingIntegrationOn", 0);
    par.write_attr<double>("HubbleParam", 0.7);
    const h5::Group g = f.root().create_group("PartType0");
    std::vector<double> x(3 * N), v(3 * N, 0.0), m(N, 1e-4);
    std::size_t q = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k, ++q) {
          x[3 * q] = (i + 0.5) * 100;
          x[3 * q + 1] = (j + 0.5) * 100;
          x[3 * q + 2] = (k + 0.5) * 100;
        }
    g.write_dataset<double>("Coordinates", x, 3);
    g.write_dataset<double>("Velocities", v, 3);
    g.write_dataset<double>("Masses", m);
    f.close();
  }
  Dataset d = load_dataset(path);
  EXPECT_FALSE(d.cosmological);
  EXPECT_FALSE(d.has_density);
  EXPECT_TRUE(d.internal_energy.empty());
  const std::string e = error_of([&] { temperature(d); });
  std::printf("missing u: %s\n", e.c_str());
  EXPECT_NE(e.find("PartType0/InternalEnergy is required for temperature"), std::string::npos);
  EXPECT_NE(e.find("the snapshot has only Coordinates, Masses, Velocities"), std::string::npos);
  const std::string e2 = error_of([&] { electron_density(d); });
  EXPECT_NE(e2.find("PartType0/Density"), std::string::npos);
  EXPECT_NE(e2.find("ensure_density"), std::string::npos);
  ASSERT_TRUE(ensure_density(d));
  // 1e-4 * 1e10 Msun / (100 kpc)^3, non-comoving: no a, h factors.
  const double rho0 = 1e6 / 1e6;
  for (std::size_t i = 0; i < N; ++i) ASSERT_NEAR(d.particles.gas.rho[i] / rho0, 1.0, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// SWIFT layout written here: h-free comoving units with a-scale exponents.
void write_swift(const std::string& path, bool with_nan, std::size_t n_star = 0) {
  const std::size_t N = 64;
  h5::File f = h5::File::create(path);
  const auto& r = f.root();
  const double a = 0.5;
  const h5::Group u = r.create_group("Units");
  u.write_attr<double>("Unit length in cgs (U_L)", cgs::Mpc);
  u.write_attr<double>("Unit mass in cgs (U_M)", 1e10 * cgs::Msun);
  u.write_attr<double>("Unit time in cgs (U_t)", cgs::Mpc / cgs::km_s);
  u.write_attr<double>("Unit current in cgs (U_I)", 1.0);
  u.write_attr<double>("Unit temperature in cgs (U_T)", 1.0);
  const h5::Group c = r.create_group("Cosmology");
  c.write_attr<int32_t>("Cosmological run", 1);
  c.write_attr<double>("Omega_m", 0.3);
  c.write_attr<double>("Omega_lambda", 0.7);
  c.write_attr<double>("Omega_b", 0.05);
  c.write_attr<double>("h", 0.7);
  c.write_attr<double>("Scale-factor", a);
  c.write_attr<double>("Redshift", 1 / a - 1);
  // A Wendland C2 run (SWIFT's Kernel gamma 1.936492, not the cubic spline's 1.825742) with a
  // non-default X and ionisation temperature; SWIFT's seven-entry Header arrays.
  const h5::Group hs = r.create_group("HydroScheme");
  hs.write_attr<float>("Kernel gamma", 1.936492f);
  hs.write_attr_string("Kernel function", "Wendland C2");
  hs.write_attr<float>("Hydrogen mass fraction", 0.7f);
  hs.write_attr<float>("Hydrogen ionization transition temperature", 2e4f);
  hs.write_attr<float>("Adiabatic index", 1.6666666f);
  const h5::Group hd = r.create_group("Header");
  const std::vector<uint64_t> np = {N, N, 0, 0, n_star, 0, 0};
  hd.write_attr_array<uint64_t>("NumPart_ThisFile", np);
  hd.write_attr_array<uint64_t>("NumPart_Total", np);
  const std::vector<double> box = {10, 10, 10};
  hd.write_attr_array<double>("BoxSize", box);
  hd.write_attr<double>("Scale-factor", a);
  hd.write_attr<double>("Redshift", 1 / a - 1);
  hd.write_attr<int32_t>("NumFilesPerSnapshot", 1);
  for (int k = 0; k < 2; ++k) {
    const h5::Group g = r.create_group("PartType" + std::to_string(k));
    std::vector<double> x(3 * N), v(3 * N), m(N), hs(N), rho(N), e(N);
    std::vector<uint64_t> id(N);
    for (std::size_t i = 0; i < N; ++i) {
      for (int q = 0; q < 3; ++q) {
        x[3 * i + q] = 0.1 + 0.15 * double((i >> (2 * q)) & 3) + 0.01 * k;
        v[3 * i + q] = 100.0 * q - 3.0 * double(i) + k;
      }
      m[i] = 0.5 + 0.01 * double(i);
      hs[i] = 0.2;
      rho[i] = 2.0 + double(i);
      e[i] = 1e4 * (1 + double(i));
      id[i] = 1000 * k + i;
    }
    if (with_nan && k == 0) e[7] = std::numeric_limits<double>::quiet_NaN();
    auto ds = [&](const char* name, const std::vector<double>& data, std::size_t nc, double aexp, double eL, double eM,
                  double et) {
      g.write_dataset<double>(name, data, nc);
      const h5::Group o = g.open_object(name);
      o.write_attr<float>("a-scale exponent", float(aexp));
      o.write_attr<float>("h-scale exponent", 0.0f);
      o.write_attr<float>("U_L exponent", float(eL));
      o.write_attr<float>("U_M exponent", float(eM));
      o.write_attr<float>("U_t exponent", float(et));
    };
    ds("Coordinates", x, 3, 1, 1, 0, 0);
    ds("Velocities", v, 3, 0, 1, 0, -1);
    ds("Masses", m, 1, 0, 0, 1, 0);
    g.write_dataset<uint64_t>("ParticleIDs", id);
    if (k == 0) {
      ds("SmoothingLengths", hs, 1, 1, 1, 0, 0);
      ds("Densities", rho, 1, -3, -3, 1, 0);
      ds("InternalEnergies", e, 1, -2, 2, 0, -2);
    }
  }
  if (n_star > 0) {  // stars (SWIFT names; no unit attributes: the standard exponents apply)
    const h5::Group g = r.create_group("PartType4");
    std::vector<double> x(3 * n_star, 1.0), v(3 * n_star, 0.0), m(n_star), a_b(n_star), m0(n_star), z(n_star);
    std::vector<uint64_t> id(n_star);
    for (std::size_t k = 0; k < n_star; ++k) {
      x[3 * k] = 1.0 + 0.5 * double(k);
      m[k] = 0.1 * double(k + 1);
      m0[k] = m[k] + 0.1;
      a_b[k] = 0.1 * double(k + 1);
      z[k] = 0.01 * double(k + 1);
      id[k] = 5000 + k;
    }
    g.write_dataset<double>("Coordinates", x, 3);
    g.write_dataset<double>("Velocities", v, 3);
    g.write_dataset<double>("Masses", m);
    g.write_dataset<uint64_t>("ParticleIDs", id);
    g.write_dataset<double>("BirthScaleFactors", a_b);
    g.write_dataset<double>("InitialMasses", m0);
    g.write_dataset<double>("MetalMassFractions", z);
  }
  f.close();
}

TEST(SwiftLoad, PhysicalUnits) {
  const std::string path = (tmpdir() / "swift.hdf5").string();
  write_swift(path, false);
  EXPECT_EQ(detect_format(path), "swift");
  const Dataset d = load_dataset(path);
  const double a = 0.5;
  EXPECT_EQ(d.format, "swift");
  EXPECT_TRUE(d.cosmological);
  EXPECT_DOUBLE_EQ(d.a, a);
  EXPECT_DOUBLE_EQ(d.redshift, 1.0);
  EXPECT_DOUBLE_EQ(d.hubble, 0.7);
  EXPECT_DOUBLE_EQ(d.omega_b, 0.05);
  EXPECT_EQ(d.kernel, kernels::KernelKind::WendlandC2);
  EXPECT_TRUE(d.kernel_exact);
  EXPECT_DOUBLE_EQ(d.gas.X, double(0.7f));
  EXPECT_DOUBLE_EQ(d.gas.T_ionisation, 2e4);
  EXPECT_DOUBLE_EQ(d.gamma, double(1.6666666f));
  EXPECT_EQ(d.time_kind, "cosmic time");
  ASSERT_EQ(d.particles.count[0], 64u);
  ASSERT_EQ(d.particles.count[1], 64u);
  EXPECT_NEAR(d.particles.box.length.y, 10 * 1000 * a, 1e-9);
  for (std::size_t i : {0ul, 5ul, 63ul}) {
    const double x = 0.1 + 0.15 * double((i >> 2) & 3);
    EXPECT_NEAR(d.particles.y[i], x * 1000 * a, 1e-9);             // comoving Mpc -> physical kpc, no h
    EXPECT_NEAR(d.particles.vz[i], 200.0 - 3.0 * double(i), 1e-9);  // peculiar km/s (a-exponent 0)
    EXPECT_NEAR(d.particles.mass[i] / ((0.5 + 0.01 * double(i)) * 1e10), 1.0, 1e-12);
    EXPECT_NEAR(d.particles.gas.h[i], 0.2 * 1000 * a * double(1.936492f) / 2, 1e-9);  // h_ours = H/2 = gamma_K h_SWIFT / 2
    EXPECT_NEAR(d.particles.gas.rho[i] / ((2.0 + double(i)) * 1e10 / 1e9 / (a * a * a)), 1.0, 1e-12);
    EXPECT_NEAR(d.internal_energy[i] / (1e4 * (1 + double(i)) / (a * a)), 1.0, 1e-12);
    EXPECT_EQ(d.particles.id[d.particles.offset(1) + i], 1000 + i);
  }
}

TEST(SwiftLoad, NaNIsAnError) {
  const std::string path = (tmpdir() / "swift_nan.hdf5").string();
  write_swift(path, true);
  std::string e;
  try {
    load_dataset(path);
  } catch (const InputError& x) {
    e = static_cast<const std::exception&>(x).what();
  }
  std::printf("NaN: %s\n", e.c_str());
  EXPECT_NE(e.find("PartType0/InternalEnergies"), std::string::npos);
  EXPECT_NE(e.find("particle 7"), std::string::npos);
  // With the load check off, the derived field reports it.
  LoadOptions lo;
  lo.check_finite = false;
  const Dataset d = load_dataset(path, lo);
  const std::string e2 = error_of([&] { temperature(d); });
  EXPECT_NE(e2.find("InternalEnergies: gas particle 7"), std::string::npos) << e2;
}

// ---------------------------------------------------------------------------------------------
// NFW halo (M200 = 1e15 Msun, c = 5, h = 0.7, z = 0), gas + DM, offset in a 10 Mpc box with a
// uniform background at 0.3 rho_c.
double nfw_m(double x) { return std::log1p(x) - x / (1 + x); }

Dataset nfw_dataset(double M200, double c, Vec3 centre, std::size_t n_halo, double* r200_out) {
  Dataset d;
  d.units = physical_units();
  d.hubble = 0.7;
  d.has_hubble = true;
  d.omega_m = 0.3;
  d.omega_lambda = 0.7;
  d.cosmological = true;
  d.path = "nfw";
  const double rc = critical_density(d);
  const double r200 = std::cbrt(3 * M200 / (4 * kPi * 200 * rc));
  *r200_out = r200;
  const double rs = r200 / c, xmax = 2 * c;
  const double mtot = M200 * nfw_m(xmax) / nfw_m(c), mp = mtot / double(n_halo);
  const double L = 10000;
  const std::size_t n_bg = std::size_t(0.3 * rc * L * L * L / mp);
  const std::size_t N = n_halo + n_bg, ng = N / 2;
  d.particles.resize({ng, N - ng, 0, 0, 0, 0});
  d.particles.box.length = {L, L, L};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(0, 1);
  for (std::size_t i = 0; i < N; ++i) {
    Vec3 pos;
    if (i < n_halo) {
      const double target = U(rng) * nfw_m(xmax);
      double lo = 0, hi = xmax;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (nfw_m(mid) < target ? lo : hi) = mid;
      }
      const double r = 0.5 * (lo + hi) * rs, mu = 2 * U(rng) - 1, ph = 2 * kPi * U(rng);
      const double s = std::sqrt(1 - mu * mu);
      pos = centre + Vec3{r * s * std::cos(ph), r * s * std::sin(ph), r * mu};
    } else {
      pos = {L * U(rng), L * U(rng), L * U(rng)};
    }
    // Alternate halo/background particles between gas and DM so both species matter.
    const std::size_t slot = (i % 2 == 0) ? i / 2 : ng + i / 2;
    if (slot >= N) continue;
    d.particles.x[slot] = pos.x;
    d.particles.y[slot] = pos.y;
    d.particles.z[slot] = pos.z;
    d.particles.mass[slot] = mp;
    d.particles.vx[slot] = 300;  // bulk flow
  }
  return d;
}

TEST(ClusterFrame, NfwHalo) {
  const double M200 = 1e15, c = 5;
  const Vec3 centre{3000, 4200, 5500};
  double r200 = 0;
  const Dataset d = nfw_dataset(M200, c, centre, 200000, &r200);
  const ClusterFrame f = find_cluster_frame(d);
  const double rs = r200 / c, rc = critical_density(d);
  // Analytic M500: M200 m(x)/m(c) = (4 pi / 3) 500 rho_c (x rs)^3.
  double lo = 0.1, hi = c;
  for (int it = 0; it < 100; ++it) {
    const double x = 0.5 * (lo + hi);
    (M200 * nfw_m(x) / nfw_m(c) > 4.0 / 3.0 * kPi * 500 * rc * std::pow(x * rs, 3) ? lo : hi) = x;
  }
  const double r500 = 0.5 * (lo + hi) * rs, m500 = M200 * nfw_m(r500 / rs) / nfw_m(c);
  const double off = norm(f.centre - centre);
  std::printf("NFW: r200 %.2f (true %.2f) kpc, M200 %.4g (1e15), r500 %.2f (%.2f), M500 %.4g (%.4g), centre offset "
              "%.2f kpc = %.4f r_s, sigma200 %.1f km/s, bulk vx %.1f, %d iterations\n",
              f.r200, r200, f.m200, f.r500, r500, f.m500, m500, off, off / rs, f.sigma200, f.bulk_velocity.x,
              f.iterations);
  EXPECT_NEAR(f.r200 / r200, 1.0, 0.02);
  EXPECT_NEAR(f.m200 / M200, 1.0, 0.02);
  EXPECT_NEAR(f.m500 / m500, 1.0, 0.02);
  EXPECT_NEAR(f.r500 / r500, 1.0, 0.02);
  EXPECT_LT(off, 0.05 * rs);
  EXPECT_NEAR(f.bulk_velocity.x, 300, 1e-9);
  EXPECT_NEAR(f.sigma200, std::sqrt(physical_units().G * f.m200 / f.r200), 1e-9);
  EXPECT_NEAR(physical_units().G, 4.3009e-6, 1e-9);

  // Overrides: centre and r200 explicit -> M200 from eq. (24).
  FrameOptions o;
  o.centre = centre;
  o.r200 = 2000;
  const ClusterFrame g = find_cluster_frame(d, o);
  EXPECT_NEAR(g.m200, 4.0 / 3.0 * kPi * 200 * rc * 8e9, 1e-6 * g.m200);
  EXPECT_DOUBLE_EQ(g.centre.x, centre.x);
}

TEST(ClusterFrame, ZoomBoundaryDoesNotPullTheCentre) {
  // A zoom snapshot: the high-resolution NFW halo plus a compact clump of boundary particles
  // (PartType2, 50x heavier, 3x the halo's mass) 5 Mpc away. The shrinking spheres of an open box
  // run over the high-resolution particles only, so the frame is the halo's; with the boundary
  // counted (as before session 8) the spheres ended on the clump.
  const double M200 = 1e15, c = 5;
  const Vec3 centre{3000, 4200, 5500};
  double r200 = 0;
  const Dataset hi = nfw_dataset(M200, c, centre, 100000, &r200);
  const Particles& H = hi.particles;
  const std::size_t ng = H.n_gas(), nd = H.count_of(1), nb = 12000;
  Dataset d = hi;
  d.particles.resize({ng, nd, nb, 0, 0, 0});
  for (std::size_t i = 0; i < ng + nd; ++i) {
    d.particles.x[i] = H.x[i], d.particles.y[i] = H.y[i], d.particles.z[i] = H.z[i];
    d.particles.mass[i] = H.mass[i];
    d.particles.vx[i] = H.vx[i];
  }
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N01(0, 1);
  const double mb = 3 * M200 / double(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    const std::size_t i = ng + nd + k;
    d.particles.x[i] = 8000 + 100 * N01(rng), d.particles.y[i] = 8000 + 100 * N01(rng), d.particles.z[i] = 8000 + 100 * N01(rng);
    d.particles.mass[i] = mb;
  }
  ASSERT_FALSE(d.particles.box.any_periodic());
  const ClusterFrame f = find_cluster_frame(d);
  std::printf("zoom with a boundary clump: centre offset %.2f kpc, r200 %.1f (true %.1f)\n", norm(f.centre - centre), f.r200, r200);
  EXPECT_LT(norm(f.centre - centre), 0.05 * r200 / c);
  EXPECT_NEAR(f.r200 / r200, 1.0, 0.03);
}

TEST(ClusterFrame, Errors) {
  // Uniform box at 0.3 rho_c: r200 not found.
  Dataset d;
  d.units = physical_units();
  d.hubble = 0.7;
  d.has_hubble = true;
  d.omega_m = 0.3;
  d.omega_lambda = 0.7;
  d.path = "uniform";
  const double rc = critical_density(d), L = 5000;
  const std::size_t N = 20000;
  d.particles.resize({N, 0, 0, 0, 0, 0});
  d.particles.box.length = {L, L, L};
  d.particles.box.periodic = {true, true, true};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0, L);
  for (std::size_t i = 0; i < N; ++i) {
    d.particles.x[i] = U(rng);
    d.particles.y[i] = U(rng);
    d.particles.z[i] = U(rng);
    d.particles.mass[i] = 0.3 * rc * L * L * L / double(N);
  }
  FrameOptions o;
  o.start = StartMode::Given;
  o.start_centre = Vec3{2500, 2500, 2500};
  o.start_radius = 2000;
  const std::string e = error_of([&] { find_cluster_frame(d, o); });
  std::printf("uniform: %s\n", e.c_str());
  EXPECT_NE(e.find("r200 not found"), std::string::npos);
  EXPECT_NE(e.find("--r200"), std::string::npos);
  // Empty selection.
  o.start_radius = 1e-3;
  EXPECT_NE(error_of([&] { find_cluster_frame(d, o); }).find("empty selection"), std::string::npos);
  // Dimensionless: no rho_c unless r200 is given.
  Dataset u = d;
  u.dimensionless = true;
  u.units = UnitSystem::dimensionless();
  o.start_radius = 2000;
  EXPECT_NE(error_of([&] { find_cluster_frame(u, o); }).find("give r200 explicitly"), std::string::npos);
  EXPECT_NE(error_of([&] { temperature(u); }).find("not meaningful"), std::string::npos);
  o.r200 = 1000;
  const ClusterFrame f = find_cluster_frame(u, o);
  EXPECT_TRUE(f.m200_enclosed);
  EXPECT_TRUE(std::isnan(f.m500));
  EXPECT_GT(f.m200, 0);
}

// ---------------------------------------------------------------------------------------------
// Cooling tables: raw rows, interpolation, the README normalisation, metallicity.
struct RawRow {
  double logT, ne, nh, nt, lnet, lnorm, taucool;
};
std::vector<RawRow> raw_rows(const std::string& file) {
  std::ifstream in(cooling_dir() + "/" + file);
  std::string line;
  std::vector<RawRow> rows;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    double v[12];
    int n = 0;
    while (n < 12 && ss >> v[n]) ++n;
    if (n == 12) rows.push_back({v[0], v[1], v[2], v[3], v[4], v[5], v[7]});
  }
  return rows;
}

TEST(Cooling, TablesAndNormalisation) {
  const CoolingFunction cf(cooling_dir());
  const auto rows = raw_rows("mzero.cie");
  ASSERT_EQ(rows.size(), 91u);
  EXPECT_EQ(cf.metal_tables().size(), 7u);
  for (const RawRow& r : rows) {
    if (std::abs(r.logT - 6.0) < 1e-9 || std::abs(r.logT - 7.5) < 1e-9 || std::abs(r.logT - 8.0) < 1e-9) {
      EXPECT_NEAR(cf.lambda_norm(std::pow(10.0, r.logT)) / std::pow(10.0, r.lnorm), 1.0, 1e-9) << r.logT;
      // README: lambda_norm = lambda_net / (ne nt) (rounded to 0.01 dex in the file).
      EXPECT_NEAR(r.lnorm, r.lnet - std::log10(r.ne * r.nt), 0.011);
      // taucool = N_r U / Lambda_net = (3/2) k T / Lambda_norm: our t_cool times N_r.
      const double T = std::pow(10.0, r.logT), ne = r.ne, nt = r.nt;
      const double G = ne * nt * cf.lambda_norm(T);
      const double tcool = 1.5 * (ne + nt) * cgs::k_B * T / G;
      EXPECT_NEAR(std::log10(tcool * ne * nt / (ne + nt)), r.taucool, 0.011) << r.logT;
    }
  }
  // Interpolation in log T between 7.00 and 7.05.
  const RawRow *a = nullptr, *b = nullptr;
  for (const RawRow& r : rows) {
    if (std::abs(r.logT - 7.0) < 1e-9) a = &r;
    if (std::abs(r.logT - 7.05) < 1e-9) b = &r;
  }
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(std::log10(cf.lambda_norm(std::pow(10.0, 7.025))), 0.5 * (a->lnorm + b->lnorm), 1e-9);
  EXPECT_EQ(cf.lambda_norm(5e3), 0.0);
  EXPECT_NEAR(cf.lambda_norm(std::pow(10.0, 9.0)) / (std::pow(10.0, rows.back().lnorm) * std::pow(10.0, 0.25)), 1.0,
              1e-9);
  // Metallicity: Z = Z_sun -> m-00 row; [Fe/H] = -0.25 -> geometric mean of m-05 and m-00.
  const auto solar = raw_rows("m-00.cie"), half = raw_rows("m-05.cie");
  const double T6 = 1e6;
  double ls = 0, lh = 0;
  for (std::size_t i = 0; i < solar.size(); ++i)
    if (std::abs(solar[i].logT - 6.0) < 1e-9) ls = solar[i].lnorm;
  for (std::size_t i = 0; i < half.size(); ++i)
    if (std::abs(half[i].logT - 6.0) < 1e-9) lh = half[i].lnorm;
  EXPECT_NEAR(std::log10(cf.lambda_norm(T6, 0.02)), ls, 1e-9);
  EXPECT_NEAR(std::log10(cf.lambda_norm(T6, 0.02 * std::pow(10.0, -0.25))), 0.5 * (ls + lh), 1e-9);
  EXPECT_GT(cf.lambda_norm(T6, 0.02), 5 * cf.lambda_norm(T6, 0));
  EXPECT_NEAR(cf.electron_fraction(1e7), 1.0, 1e-12);
}

Dataset gas_particle(double rho_msun_kpc3, double u_kms2) {
  Dataset d;
  d.units = physical_units();
  d.path = "one";
  d.hubble = 0.7;
  d.has_hubble = true;
  d.particles.resize({1, 0, 0, 0, 0, 0});
  d.particles.gas.rho[0] = rho_msun_kpc3;
  d.particles.mass[0] = 1e8;
  d.has_density = true;
  d.internal_energy = {u_kms2};
  return d;
}

// T from u with the ionisation state (SWIFT's cooling-free rule, cooling/none/cooling.h):
// neutral mu = 4 / (1 + 3 X) below T_ion, ionised mu = 4 / (3 + 5 X) above, T_ion in between;
// the file's ElectronAbundance (GADGET: mu = 4 / (1 + 3 X + 4 X x_e)) or Temperature take
// precedence. Values by hand for X = 0.76 and for a file's X = 0.7, T_ion = 2e4 K.
TEST(DerivedFields, TemperatureFollowsTheIonisationState) {
  const double kT_per_u = (2.0 / 3.0) * cgs::m_p / cgs::k_B * cgs::km_s * cgs::km_s;  // T / (mu u)
  auto u_of = [&](double T, double mu) { return T / (mu * kT_per_u); };
  const double mu_n = 4.0 / (1.0 + 3.0 * 0.76), mu_i = 4.0 / (3.0 + 5.0 * 0.76);
  EXPECT_NEAR(mu_n, 1.2195, 1e-4);
  EXPECT_NEAR(mu_i, 0.5882, 1e-4);
  Dataset d = gas_particle(1.0, 0.0);
  d.particles.resize({4, 0, 0, 0, 0, 0}, Storage::Analysis);
  d.internal_energy = {u_of(100, mu_n), u_of(5e3, mu_n), u_of(1e6, mu_i), u_of(1e4, 0.9)};
  const auto T = temperature(d);
  EXPECT_NEAR(T[0], 100, 1e-9);   // neutral: the old fixed mu = 0.588 read 48 K
  EXPECT_NEAR(T[1], 5e3, 1e-7);
  EXPECT_NEAR(T[2], 1e6, 1e-4);   // ionised
  EXPECT_DOUBLE_EQ(T[3], 1e4);    // in the transition: T_ion
  // The file's X and T_ion (SWIFT HydroScheme attributes) change the answer.
  d.gas.X = 0.7;
  d.gas.T_ionisation = 2e4;
  EXPECT_NEAR(temperature(d)[1], 5e3 * (4.0 / (1.0 + 2.1)) / mu_n, 1e-7);
  EXPECT_NEAR(temperature(d)[3], 1e4 / 0.9 * 4.0 / 3.1, 1e-7);  // neutral now (T / mu < 2e4 / mu_n)
  d.internal_energy[3] = u_of(2e4, 1.0);                       // T / mu = 2e4: between the branches
  EXPECT_DOUBLE_EQ(temperature(d)[3], 2e4);
  // ElectronAbundance x_e = 1.16 (fully ionised for X = 0.76: n_e / n_H = 1 + (1 - X) / (2 X)).
  d.gas = GasModel{};
  d.electron_abundance.assign(4, 1 + 0.24 / (2 * 0.76));
  EXPECT_NEAR(temperature(d)[2], 1e6, 1e-4);
  EXPECT_NEAR(temperature(d)[0], 100 * mu_i / mu_n, 1e-9);  // the file says ionised: hotter
  // A temperature field in the file wins.
  d.temperature_file = {1, 2, 3, 4};
  EXPECT_EQ(temperature(d), d.temperature_file);
}

TEST(DerivedFields, TemperatureEntropyCoolingByHand) {
  // T = 1e7 K: u = k T / ((gamma - 1) mu m_p), fully ionised mu = 4 / (3 + 5 X) = 0.5882 (X = 0.76).
  const double T0 = 1e7, mu = 4.0 / (3.0 + 5.0 * 0.76);
  const double u = cgs::k_B * T0 / ((2.0 / 3.0) * mu * cgs::m_p) / (cgs::km_s * cgs::km_s);
  // rho such that n_e = 1e-3 cm^-3: rho = 1e-3 m_p / 0.88 (g/cm^3) -> Msun/kpc^3.
  const double rho_cgs = 1e-3 * cgs::m_p / 0.88;
  const double rho = rho_cgs / (cgs::Msun / std::pow(cgs::kpc, 3));
  Dataset d = gas_particle(rho, u);
  EXPECT_NEAR(temperature(d)[0] / T0, 1.0, 1e-12);
  EXPECT_NEAR(electron_density(d)[0] / 1e-3, 1.0, 1e-12);
  EXPECT_NEAR(entropy_keV_cm2(1e8, 1e-3), 861.73, 0.01);
  EXPECT_NEAR(entropy_keV_cm2(d)[0], 86.173, 0.001);
  // Cooling rate by hand: n_e n_t Lambda_norm(1e7), n_t = 0.82 rho / m_p.
  const CoolingFunction cf(cooling_dir());
  const double ne = 1e-3, nt = rho_cgs / cgs::m_p * 0.82;
  double l7 = 0;
  for (const RawRow& r : raw_rows("mzero.cie"))
    if (std::abs(r.logT - 7.0) < 1e-9) l7 = std::pow(10.0, r.lnorm);
  const double G = ne * nt * l7;
  EXPECT_NEAR(cooling_rate(d, cf)[0] / G, 1.0, 1e-9);
  EXPECT_NEAR(cooling_time(d, cf)[0] / (1.5 * (ne + nt) * cgs::k_B * T0 / G), 1.0, 1e-9);
  std::printf("T = 1e7 K, n_e = 1e-3: Gamma_c = %.4g erg/cm^3/s, t_cool = %.3g Gyr\n", G,
              cooling_time(d, cf)[0] / cgs::Gyr);
  // Metallicity field -> metal tables.
  d.metallicity = {0.02};
  EXPECT_NEAR(cooling_rate(d, cf)[0] / (ne * nt * cf.lambda_norm(T0, 0.02)), 1.0, 1e-12);
  // NaN in u -> clear error.
  d.internal_energy[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { temperature(d); }).find("PartType0/InternalEnergy: gas particle 0"), std::string::npos);
}

TEST(DerivedFields, S500Eq39) {
  // Eq. (39) coefficient 3070 vs the first-principles self-similar entropy (mu = 0.59, mu_e = 1.14).
  const double h = 0.7, fb = 0.162, M = 1e15 / h;
  const double s39 = s_delta_keV_cm2(M, 500, h, fb, 1.0);
  const double s1 = s_delta_first_principles(M, 500, h, fb, 1.0);
  std::printf("S500(1e15 Msun/h, h = 0.7, f_b = 0.162, z = 0): eq. (39) %.1f, first principles %.1f keV cm^2\n", s39, s1);
  EXPECT_NEAR(s39, 3070 * std::pow(500 * fb * fb, -1.0 / 3.0) * std::pow(h, -4.0 / 3.0), 1e-9);
  EXPECT_NEAR(s1 / s39, 1.0, 0.015);
  // E(z)^(-2/3) and M^(2/3) scalings.
  EXPECT_NEAR(s_delta_keV_cm2(8 * M, 500, h, fb, 2.0) / s39, 4.0 / std::pow(2.0, 2.0 / 3.0), 1e-12);
  EXPECT_NEAR(s_delta_first_principles(8 * M, 500, h, fb, 2.0) / s1, 4.0 / std::pow(2.0, 2.0 / 3.0), 1e-9);
}

// ---------------------------------------------------------------------------------------------
// ISPH gradients are exact for a linear velocity field (eq. 9): perturbed lattice, open box.
TEST(DerivedFields, DivCurlLinearFieldExact) {
  const int n = 14;
  const std::size_t N = n * n * n;
  Dataset d;
  d.dimensionless = true;
  d.units = UnitSystem::dimensionless();
  d.path = "lattice";
  Particles& p = d.particles;
  p.resize({N, 0, 0, 0, 0, 0});
  p.box.length = {1, 1, 1};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-0.2, 0.2);
  const double A[3][3] = {{0.3, -1.2, 0.7}, {2.0, -0.5, 0.4}, {-0.9, 1.1, 0.8}};
  std::size_t q = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++q) {
        const double x[3] = {(i + 0.5 + U(rng)) / n, (j + 0.5 + U(rng)) / n, (k + 0.5 + U(rng)) / n};
        p.x[q] = x[0];
        p.y[q] = x[1];
        p.z[q] = x[2];
        p.mass[q] = 1.0 / double(N);
        p.vx[q] = 5 + A[0][0] * x[0] + A[0][1] * x[1] + A[0][2] * x[2];
        p.vy[q] = -2 + A[1][0] * x[0] + A[1][1] * x[1] + A[1][2] * x[2];
        p.vz[q] = A[2][0] * x[0] + A[2][1] * x[1] + A[2][2] * x[2];
      }
  EXPECT_NE(error_of([&] { compute_velocity_gradients(d); }).find("SmoothingLength"), std::string::npos);
  ASSERT_TRUE(ensure_density(d));
  const auto g = compute_velocity_gradients(d);
  const double div = A[0][0] + A[1][1] + A[2][2];
  const double cx = A[2][1] - A[1][2], cy = A[0][2] - A[2][0], cz = A[1][0] - A[0][1];
  std::size_t checked = 0;
  double err = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (p.gas.isph_fallback[i]) continue;
    ++checked;
    err = std::max({err, std::abs(g.div_v[i] - div), std::abs(g.curl_x[i] - cx), std::abs(g.curl_y[i] - cy),
                    std::abs(g.curl_z[i] - cz)});
  }
  std::printf("linear field: %zu/%zu particles without fallback, max |error| of div/curl = %.3g\n", checked, N, err);
  EXPECT_EQ(checked, N);
  EXPECT_LT(err, 1e-9);
}

}  // namespace

namespace {

// Multi-file GADGET set name.0.hdf5, name.1.hdf5 (MassTable masses, no Masses dataset).
TEST(GadgetLoad, MultiFileSet) {
  const fs::path dir = tmpdir();
  const std::size_t n0 = 5, n1 = 7;
  for (int fi = 0; fi < 2; ++fi) {
    h5::File f = h5::File::create((dir / ("multi." + std::to_string(fi) + ".hdf5")).string());
    const h5::Group hd = f.root().create_group("Header");
    const std::size_t n = fi == 0 ? n0 : n1;
    const std::vector<uint32_t> tf = {0, uint32_t(n), 0, 0, 0, 0}, tot = {0, uint32_t(n0 + n1), 0, 0, 0, 0};
    hd.write_attr_array<uint32_t>("NumPart_ThisFile", tf);
    hd.write_attr_array<uint32_t>("NumPart_Total", tot);
    const std::vector<double> mt = {0, 2.0, 0, 0, 0, 0};
    hd.write_attr_array<double>("MassTable", mt);
    hd.write_attr<double>("Time", 0.5);
    hd.write_attr<double>("Redshift", 1.0);
    hd.write_attr<double>("BoxSize", 1000.0);
    hd.write_attr<int32_t>("NumFilesPerSnapshot", 2);
    hd.write_attr<double>("Omega0", 0.3);
    hd.write_attr<double>("OmegaLambda", 0.7);
    hd.write_attr<double>("HubbleParam", 0.5);
    const h5::Group g = f.root().create_group("PartType1");
    std::vector<double> x(3 * n), v(3 * n, 4.0);
    std::vector<uint64_t> id(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[3 * i] = x[3 * i + 1] = x[3 * i + 2] = 10.0 * double(i + fi * n0);
      id[i] = i + fi * n0;
    }
    g.write_dataset<double>("Coordinates", x, 3);
    g.write_dataset<double>("Velocities", v, 3);
    g.write_dataset<uint64_t>("ParticleIDs", id);
    f.close();
  }
  // GADGET-2 style header (no Parameters): comoving from Omega0 > 0; defaults kpc/h, 1e10 Msun/h.
  const Dataset d = load_dataset((dir / "multi.1.hdf5").string());
  ASSERT_EQ(d.particles.count[1], n0 + n1);
  EXPECT_TRUE(d.cosmological);
  const double UL = 3.085678e21 / cgs::kpc, UM = 1.989e43 / cgs::Msun;
  for (std::size_t i = 0; i < n0 + n1; ++i) {
    EXPECT_EQ(d.particles.id[i], i);
    EXPECT_NEAR(d.particles.x[i], 10.0 * double(i) * UL * 0.5 / 0.5, 1e-9);
    EXPECT_NEAR(d.particles.vz[i], 4.0 * std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(d.particles.mass[i], 2.0 * UM / 0.5, 1e-3);
  }
  EXPECT_NEAR(d.particles.box.length.x, 1000.0 * UL, 1e-9);
}

// Potential-minimum centre where a Potential is stored.
TEST(ClusterFrame, PotentialMinimum) {
  double r200 = 0;
  const Vec3 centre{3000, 4200, 5500};
  Dataset d = nfw_dataset(1e15, 5, centre, 50000, &r200);
  d.has_potential = true;
  std::size_t imin = 0;
  for (std::size_t i = 0; i < d.particles.size(); ++i) {
    const double r = norm(d.particles.pos(i) - Vec3{3010, 4190, 5505});
    d.particles.potential[i] = -1.0 / (r + 1.0);
    if (d.particles.potential[i] < d.particles.potential[imin]) imin = i;
  }
  FrameOptions o;
  o.method = CentreMethod::Potential;
  const ClusterFrame f = find_cluster_frame(d, o);
  EXPECT_DOUBLE_EQ(f.centre.x, d.particles.x[imin]);
  EXPECT_NEAR(f.r200 / r200, 1.0, 0.03);
  d.has_potential = false;
  EXPECT_NE(error_of([&] { find_cluster_frame(d, o); }).find("Potential dataset"), std::string::npos);
}

}  // namespace

namespace {

// Our own snapshots: dimensionless stays dimensionless; "gadget" units convert (non-comoving).
TEST(IsphLoad, DimensionlessAndGadgetUnits) {
  Particles p;
  p.resize({8, 0, 0, 0, 0, 0});
  p.box.length = {1, 1, 1};
  p.box.periodic = {true, true, true};
  for (std::size_t i = 0; i < 8; ++i) {
    p.x[i] = 0.25 + 0.5 * double(i & 1);
    p.y[i] = 0.25 + 0.5 * double((i >> 1) & 1);
    p.z[i] = 0.25 + 0.5 * double((i >> 2) & 1);
    p.vx[i] = 0.1 * double(i);
    p.mass[i] = 0.125;
    p.id[i] = i + 1;
    p.gas.h[i] = 0.3;
    p.gas.rho[i] = 2.0;
    p.gas.entropy[i] = 1.5;
    p.gas.entropy_pred[i] = 1.5;
    p.gas.omega[i] = 1.0;
  }
  const std::string path = (tmpdir() / "isph.hdf5").string();
  write_snapshot(path, p, SnapshotMeta{});
  const Dataset d = load_dataset(path);
  EXPECT_EQ(d.format, "isph");
  EXPECT_TRUE(d.dimensionless);
  EXPECT_NEAR(d.internal_energy[3], 1.5 * std::pow(2.0, 2.0 / 3.0) / (2.0 / 3.0), 1e-12);
  EXPECT_NE(error_of([&] { temperature(d); }).find("dimensionless"), std::string::npos);
  SnapshotMeta m;
  m.units = UnitSystem::gadget(0.7);
  m.hubble_param = 0.7;
  write_snapshot(path, p, m);
  const Dataset g = load_dataset(path);
  EXPECT_FALSE(g.dimensionless);
  EXPECT_NEAR(g.particles.x[1], 0.75 / 0.7, 1e-12);          // kpc/h -> kpc
  EXPECT_NEAR(g.particles.mass[1] / (0.125e10 / 0.7), 1.0, 1e-12);  // 1e10 Msun/h -> Msun
  EXPECT_NEAR(g.particles.gas.h[1], 0.3 / 0.7, 1e-12);
  EXPECT_NEAR(g.particles.vx[2], 0.2, 1e-12);
  EXPECT_NEAR(g.particles.box.length.x, 1 / 0.7, 1e-12);
  EXPECT_GT(temperature(g)[0], 0);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// A real SWIFT snapshot (SWIFT commit 8a8f0d794, GADGET-2 SPH, cubic spline, 48 neighbours; z = 0,
// 100 Mpc/h, 32^3 gas + 32^3 DM; shared/data/snapshots/swift-cosmo/SOURCE.md). Checked against
// the file's own numbers read raw here: its densities equal our M4 summation at the loaded h
// (which needs the file's Kernel gamma), P = (gamma - 1) rho u with the file's rho and u, u kept
// when the density is recomputed, and the time / redshift / age of its header.
namespace {
std::string swift_snapshot() { return std::string(ISPH_SHARED_DIR) + "/data/snapshots/swift-cosmo/snapshot_z0.hdf5"; }
}  // namespace

TEST(SwiftRealSnapshot, FileDensityUAndTime) {
  const std::string path = swift_snapshot();
  if (!fs::exists(path)) GTEST_SKIP() << "no " << path << " (shared data absent)";
  LoadOptions lo;
  lo.morton_order = true;
  Dataset d = load_dataset(path, lo);
  ASSERT_EQ(d.format, "swift");
  ASSERT_EQ(d.particles.count[0], 32768u);
  ASSERT_EQ(d.particles.count[1], 32768u);
  const h5::File f = h5::File::open_read(path);
  const auto& r = f.root();
  const double gamma_K = r.open_group("HydroScheme").read_attr<double>("Kernel gamma");
  const double Ut = r.open_group("Units").read_attr<double>("Unit time in cgs (U_t)");
  const double t_file = r.open_group("Header").read_attr<double>("Time");
  EXPECT_DOUBLE_EQ(d.kernel_support_per_h, gamma_K);
  EXPECT_EQ(d.redshift, 0.0);  // the header says 2.2e-16
  EXPECT_NEAR(d.a, 1.0, 1e-12);
  EXPECT_EQ(d.time_kind, "cosmic time");
  EXPECT_NEAR(d.cosmic_time_gyr, t_file * Ut / cgs::Gyr, 1e-9);
  EXPECT_NEAR(d.cosmic_time_gyr, 13.467, 0.01);  // flat LCDM, Omega_m = 0.3, h = 0.7
  EXPECT_NEAR(d.gas.X, 0.76, 1e-6);
  EXPECT_NEAR(d.gas.T_ionisation, 1e4, 1e-6);
  // Raw gas fields by ParticleID (the loader reorders along the Morton curve).
  const h5::Group g = r.open_group("PartType0");
  const std::size_t n = 32768;
  const auto id = g.read_dataset<uint64_t>("ParticleIDs", n);
  const auto rho_raw = g.read_dataset<double>("Densities", n);
  const auto u_raw = g.read_dataset<double>("InternalEnergies", n);
  const auto h_raw = g.read_dataset<double>("SmoothingLengths", n);
  // Physical cgs factors stated by the file (a = 1), to our kpc / Msun / km/s.
  auto cgs_factor = [&](const char* name) {
    return g.open_object(name).read_attr<double>("Conversion factor to physical CGS (including cosmological corrections)");
  };
  const double rho_f = cgs_factor("Densities") / (cgs::Msun / std::pow(cgs::kpc, 3));
  const double u_f = cgs_factor("InternalEnergies") / (cgs::km_s * cgs::km_s);
  const double h_f = cgs_factor("SmoothingLengths") / cgs::kpc;
  std::unordered_map<uint64_t, std::size_t> row;
  for (std::size_t i = 0; i < n; ++i) row[id[i]] = i;
  const Particles& p = d.particles;
  for (std::size_t i = 0; i < n; i += 97) {
    const std::size_t j = row.at(p.id[i]);
    ASSERT_NEAR(p.gas.rho[i] / (rho_raw[j] * rho_f), 1.0, 1e-6);
    ASSERT_NEAR(d.internal_energy[i] / (u_raw[j] * u_f), 1.0, 1e-6);
    ASSERT_NEAR(p.gas.h[i] / (0.5 * gamma_K * h_raw[j] * h_f), 1.0, 1e-6);
  }
  // The file's densities are the M4 summation over the kernel support gamma_K h (direct sum,
  // minimum image): our h = support / 2 reproduces them.
  double worst = 0;
  for (std::size_t i = 0; i < n; i += 331) {
    double s = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3 dx = p.box.separation(p.pos(i), p.pos(k));
      s += p.mass[k] * kernels::W<kernels::M4>(norm(dx), p.gas.h[i]);
    }
    worst = std::max(worst, std::abs(s / p.gas.rho[i] - 1));
  }
  std::printf("SWIFT densities vs direct M4 summation at the loaded h: max |rel diff| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-4);
  // The analysis keeps the file's h and rho (recompute_density = false): P = (gamma - 1) rho u.
  tree::Octree t;
  hydro::HydroParams hp;
  hp.gamma = d.gamma;
  prepare_shock_fields(d.particles, t, hp, false);
  for (std::size_t i = 0; i < n; i += 97) {
    const std::size_t j = row.at(p.id[i]);
    ASSERT_NEAR(p.gas.pressure[i] / ((d.gamma - 1) * rho_raw[j] * rho_f * u_raw[j] * u_f), 1.0, 1e-6);
  }
  // --density recompute: our rho (32 neighbours), still the file's u.
  Dataset e = load_dataset(path, lo);
  e.has_density = false;
  ASSERT_TRUE(ensure_density(e));
  double drho = 0;
  std::vector<double> ratios;
  for (std::size_t i = 0; i < n; i += 97) {
    const std::size_t j = row.at(e.particles.id[i]);
    const double u = e.particles.gas.entropy[i] * std::pow(e.particles.gas.rho[i], e.gamma - 1) / (e.gamma - 1);
    ASSERT_NEAR(u / (u_raw[j] * u_f), 1.0, 1e-9);
    drho = std::max(drho, std::abs(e.particles.gas.rho[i] / (rho_raw[j] * rho_f) - 1));
    ratios.push_back(e.particles.gas.rho[i] / (rho_raw[j] * rho_f));
  }
  std::sort(ratios.begin(), ratios.end());
  std::printf("rho_ours / rho_file: 5%% %.4f, median %.4f, 95%% %.4f, max %.4f\n", ratios[ratios.size() / 20],
              ratios[ratios.size() / 2], ratios[ratios.size() * 19 / 20], ratios.back());
  std::printf("recomputed (32 neighbours) vs file (48) densities: max |rel diff| = %.3f\n", drho);
  EXPECT_GT(drho, 1e-3);  // a different estimate, so the check above is not vacuous
}

// Lengths from the command line: plain numbers in the file's units (SWIFT: comoving Mpc, here
// a = 1; our kpc snapshots: kpc), or with a unit.
TEST(LengthOptions, FileUnitsOrExplicitUnits) {
  Dataset s;
  s.units = physical_units();
  s.path = "swift.hdf5";
  s.code_length = 1000;  // Mpc file, a = 1
  s.hubble = 0.7;
  s.has_hubble = true;
  s.a = 0.5;
  Dataset k = s;
  k.path = "ours.hdf5";
  k.code_length = 1;  // kpc
  EXPECT_DOUBLE_EQ(parse_length(s, "0.5", "--r200"), 500);
  EXPECT_DOUBLE_EQ(parse_length(k, "0.5", "--r200"), 0.5);
  for (const Dataset* d : {&s, &k}) {
    EXPECT_DOUBLE_EQ(parse_length(*d, "500kpc", "--r200"), 500);
    EXPECT_DOUBLE_EQ(parse_length(*d, " 0.5 Mpc ", "--r200"), 500);
    EXPECT_NEAR(parse_length(*d, "0.35Mpc/h", "--r200"), 500, 1e-9);
    EXPECT_DOUBLE_EQ(parse_length(*d, "1cMpc", "--r200"), 500);  // a = 0.5
    EXPECT_NEAR(parse_length(*d, "700ckpc/h", "--size"), 500, 1e-9);
  }
  const Vec3 c = parse_position(s, "1,2,3", "--center");
  EXPECT_DOUBLE_EQ(c.z, 3000);
  const Vec3 c2 = parse_position(k, "1,2,3Mpc", "--center");
  EXPECT_DOUBLE_EQ(c2.y, 2000);
  EXPECT_NE(error_of([&] { parse_length(s, "0.5pc", "--r200"); }).find("unknown length unit 'pc'"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_length(s, "abc", "--size"); }).find("--size"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_position(s, "1kpc,2,3", "--center"); }).find("after the last number"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_position(s, "1,2", "--center"); }).find("--center expects three numbers"), std::string::npos);
  Dataset u = k;
  u.dimensionless = true;
  EXPECT_DOUBLE_EQ(parse_length(u, "0.4", "--r200"), 0.4);
  EXPECT_NE(error_of([&] { parse_length(u, "0.4kpc", "--r200"); }).find("dimensionless"), std::string::npos);
  Dataset noh = s;
  noh.has_hubble = false;
  EXPECT_NE(error_of([&] { parse_length(noh, "1Mpc/h", "--r200"); }).find("/h"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Stars and metallicity (issue 10): read from our snapshots (and the same file as a plain GADGET-4
// file) and SWIFT files; stars count in M200 (direct sum) and enter no gas field.
namespace {

// Gas (4^3 random positions) + DM + stars in a comoving GADGET-unit ISPH snapshot; gas
// Metallicity and ElectronAbundance (with their Header flags) when `radiative`.
std::string write_isph_with_stars(const std::string& name, bool radiative) {
  const int n = 4;
  const double L = 1000;
  Particles p;
  p.resize({std::size_t(n * n * n), 8, 0, 0, 6, 0});
  p.box.length = {L, L, L};
  p.box.periodic = {true, true, true};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = L * U(rng);
    p.y[i] = L * U(rng);
    p.z[i] = L * U(rng);
    p.mass[i] = i < 64 ? 0.01 : i < 72 ? 0.1 : 0.003 + 0.001 * double(i - 72);
    p.id[i] = 1000 - i;  // not in storage order
    p.softening[i] = 1;
  }
  for (std::size_t i = 0; i < p.n_gas(); ++i) {
    p.gas.rho[i] = 1e-4 * (1 + 0.1 * double(i % 7));
    p.gas.h[i] = 100;
    p.gas.entropy[i] = 1e7 * (1 + 0.03 * double(i));  // T ~ 5e6 .. 1.5e7 K
    if (!radiative) continue;  // an adiabatic run: no Z, no n_e
    p.gas.metallicity[i] = 0.0005 * double(i % 40);
    p.gas.electron_abundance[i] = 1.1 + 0.001 * double(i);
  }
  for (std::size_t k = 0; k < p.n_star(); ++k) {
    p.stars.formation_time[k] = 0.1 + 0.1 * double(k);
    p.stars.initial_mass[k] = 2 * p.mass[p.offset(4) + k];
    p.stars.metallicity[k] = 0.01 + 0.001 * double(k);
  }
  SnapshotMeta m;
  m.time = 0.8;
  m.redshift = 0.25;
  m.omega0 = 0.3;
  m.omega_lambda = 0.7;
  m.hubble_param = 0.7;
  m.units = UnitSystem::gadget(0.7);
  m.comoving = true;
  m.flag_metals = m.flag_cooling = radiative;
  const std::string path = (tmpdir() / name).string();
  write_snapshot(path, p, m);
  return path;
}

}  // namespace

TEST(StarsLoad, IsphAndGadgetFilesWithStarsAndMetallicity) {
  const std::string path = write_isph_with_stars("stars.hdf5", true);
  const Particles raw = read_snapshot(path, nullptr);
  const double h = 0.7;
  auto check = [&](const Dataset& d, const char* what) {
    SCOPED_TRACE(what);
    ASSERT_EQ(d.particles.n_star(), 6u);
    EXPECT_TRUE(d.has_star_formation_time && d.has_star_initial_mass && d.has_star_metallicity);
    EXPECT_EQ(d.star_time_kind, "scale factor");
    std::unordered_map<uint64_t, std::size_t> at;  // ID -> storage index in the raw file
    for (std::size_t i = 0; i < raw.size(); ++i) at[raw.id[i]] = i;
    const std::size_t o = d.particles.offset(4), o_raw = raw.offset(4);
    for (std::size_t k = 0; k < 6; ++k) {
      const std::size_t j = at.at(d.particles.id[o + k]) - o_raw;  // star index in the file
      EXPECT_EQ(d.particles.stars.formation_time[k], raw.stars.formation_time[j]);
      EXPECT_EQ(d.particles.stars.metallicity[k], raw.stars.metallicity[j]);
      EXPECT_NEAR(d.particles.stars.initial_mass[k] / (raw.stars.initial_mass[j] * 1e10 / h), 1, 1e-12);
      EXPECT_NEAR(d.particles.mass[o + k] / (raw.mass[o_raw + j] * 1e10 / h), 1, 1e-12);
    }
    ASSERT_EQ(d.metallicity.size(), 64u);
    ASSERT_EQ(d.electron_abundance.size(), 64u);
    for (std::size_t i = 0; i < 64; ++i) {
      const std::size_t j = at.at(d.particles.id[i]);
      EXPECT_EQ(d.metallicity[i], raw.gas.metallicity[j]);
      EXPECT_EQ(d.electron_abundance[i], raw.gas.electron_abundance[j]);
    }
  };
  check(load_dataset(path), "isph");
  LoadOptions mo;
  mo.morton_order = true;  // every type reordered: star fields and gas Z must follow their particle
  check(load_dataset(path, mo), "isph, Morton order");
  // The same file without the ISPH group is a plain GADGET-4 snapshot (unit attributes).
  const std::string gpath = (tmpdir() / "stars_gadget.hdf5").string();
  fs::copy_file(path, gpath, fs::copy_options::overwrite_existing);
  {
    const hid_t f = H5Fopen(gpath.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    H5Ldelete(f, "ISPH", H5P_DEFAULT);
    H5Ldelete(f, "Units", H5P_DEFAULT);  // SWIFT's ICs group, which would make it a SWIFT file
    H5Fclose(f);
  }
  const Dataset g = load_dataset(gpath, mo);
  EXPECT_EQ(g.format, "gadget4");
  check(g, "gadget4");
  // An adiabatic snapshot (no Header flags): no gas Z or n_e, so T uses the ionisation rule.
  const Dataset a = load_dataset(write_isph_with_stars("stars_adiabatic.hdf5", false));
  EXPECT_TRUE(a.metallicity.empty());
  EXPECT_TRUE(a.electron_abundance.empty());
  EXPECT_EQ(a.particles.n_star(), 6u);
}

// The analysis' cooling rate uses each particle's own T_i and Z_i (paper Fig. 8):
// Gamma_c,i = n_e,i n_t,i Lambda(T_i, Z_i) by hand from the loaded fields and the tables.
TEST(StarsLoad, CoolingRateUsesEachParticlesMetallicity) {
  Dataset d = load_dataset(write_isph_with_stars("stars_cooling.hdf5", true));
  d.electron_abundance.clear();  // T from the ionisation rule, as in the by-hand formula below
  const CoolingFunction cf(cooling_dir());
  const auto T = temperature(d);
  const auto G = cooling_rate(d, cf);
  const double X = d.gas.X, rc = (cgs::Msun / std::pow(cgs::kpc, 3)) / cgs::m_p;
  ASSERT_EQ(G.size(), d.n_gas());
  int distinct = 0;
  std::printf("T %.3g .. %.3g K\n", *std::min_element(T.begin(), T.end()), *std::max_element(T.begin(), T.end()));
  for (std::size_t i = 0; i < d.n_gas(); ++i) {
    const double rho = d.particles.gas.rho[i] * rc;
    const double ne = rho * (X + (1 - X) / 2) * cf.electron_fraction(T[i]), nt = rho * (X + (1 - X) / 4);
    EXPECT_NEAR(G[i] / (ne * nt * cf.lambda_norm(T[i], d.metallicity[i])), 1, 1e-12) << i;
    distinct += cf.lambda_norm(T[i], d.metallicity[i]) != cf.lambda_norm(T[i], 0.0);
  }
  EXPECT_GT(distinct, 50);  // the metallicities matter
}

TEST(StarsLoad, SwiftStarFields) {
  const std::string path = (tmpdir() / "swift_stars.hdf5").string();
  write_swift(path, false, 3);
  const Dataset d = load_dataset(path);
  ASSERT_EQ(d.particles.n_star(), 3u);
  EXPECT_EQ(d.star_time_kind, "scale factor");
  EXPECT_EQ(d.particles.stars.formation_time, (std::vector<double>{0.1, 0.2, 0.30000000000000004}));
  EXPECT_EQ(d.particles.stars.metallicity, (std::vector<double>{0.01, 0.02, 0.03}));
  EXPECT_NEAR(d.particles.stars.initial_mass[1] / 0.3e10, 1, 1e-12);  // 1e10 Msun units, h-free
  EXPECT_NEAR(d.particles.mass[d.particles.offset(4) + 2] / 0.30000000000000004e10, 1, 1e-12);
  EXPECT_TRUE(d.metallicity.empty());  // the gas has no metal dataset in this file
}

// An NFW halo whose particles are half gas, a quarter DM, a quarter stars: M200 / M500 are
// the direct sums of every type's mass within r200 / r500 (stars included: without them the
// halo would be a quarter lighter), and the gas density recomputed by SPH summation ignores the stars.
TEST(StarsLoad, StarsCountInM200AndNotInGasFields) {
  double r200 = 0;
  const Vec3 centre{5000, 5000, 5000};
  Dataset nfw = nfw_dataset(1e15, 5, centre, 20000, &r200);
  // Re-type: the second half (DM) is split into DM and stars.
  const Particles& q = nfw.particles;
  const std::size_t ng = q.n_gas(), nd = (q.size() - ng) / 2, ns = q.size() - ng - nd;
  Dataset d = nfw;
  d.particles.resize({ng, nd, 0, 0, ns, 0}, Storage::Analysis);
  for (std::size_t i = 0; i < q.size(); ++i) d.particles.id[i] = i + 1;
  const ClusterFrame f = find_cluster_frame(d);
  double m200 = 0, m500 = 0, star200 = 0;
  for (std::size_t i = 0; i < d.particles.size(); ++i) {
    const double r = norm(d.particles.pos(i) - f.centre);
    if (r < f.r200) m200 += d.particles.mass[i];
    if (r < f.r500) m500 += d.particles.mass[i];
    if (r < f.r200 && i >= d.particles.offset(4)) star200 += d.particles.mass[i];
  }
  std::printf("stars in r200: %.3g of M200 = %.4g Msun (direct sum %.4g); M500 %.4g (direct %.4g)\n", star200 / m200,
              f.m200, m200, f.m500, m500);
  EXPECT_NEAR(f.m200 / m200, 1, 1e-12);
  EXPECT_NEAR(f.m500 / m500, 1, 1e-12);
  EXPECT_GT(star200 / m200, 0.2);
  EXPECT_NEAR(f.m200 / 1e15, 1, 0.03);
  // Gas fields: the stars (here given the gas particles' positions, 10x their mass) change no
  // gas density.
  Dataset gas_only = d, with_stars = d;
  for (std::size_t k = 0; k < std::min(ns, ng); ++k) {
    const std::size_t s = with_stars.particles.offset(4) + k;
    with_stars.particles.x[s] = d.particles.x[k];
    with_stars.particles.y[s] = d.particles.y[k];
    with_stars.particles.z[s] = d.particles.z[k];
    with_stars.particles.mass[s] = 10 * d.particles.mass[k];
  }
  gas_only.particles.resize({ng, 0, 0, 0, 0, 0}, Storage::Analysis);  // the first ng: the same gas
  for (Dataset* x : {&gas_only, &with_stars}) {
    x->has_density = x->has_h = false;
    x->internal_energy.assign(ng, 100.0);
    ensure_density(*x);
  }
  ASSERT_EQ(with_stars.particles.gas.rho.size(), ng);
  for (std::size_t i = 0; i < ng; i += 97) EXPECT_EQ(with_stars.particles.gas.rho[i], gas_only.particles.gas.rho[i]) << i;
  EXPECT_EQ(temperature(with_stars).size(), ng);
}
