// The per-cluster summary of radiative snapshots (issue 10 item 6; analysis/core_summary.hpp) and
// the cooling columns of the profiles, on synthetic GADGET-layout snapshots written here, against
// answers independent of the code:
//  * S0 = K(0.01 r500) of a gas core with the power laws n_e ~ 1/r and K = K_s (r / r_s)^1.1 on a
//    lattice (masses rho(x_i) dx^3): the analytic K_s, with r500 from the analytic enclosed mass
//    of a singular isothermal DM sphere plus the gas and the stars (bisection here); the flag both
//    ways; cold and star-forming particles left out of S0 (with them S0 changes);
//  * M_star, M_gas, cold gas within r500 and their fractions by direct sums;
//  * the Gamma_c profile of `isph analyze profiles` (pipeline) in radial bands of given Z at T =
//    1e7 K against n_e n_t Lambda_norm read from the raw table rows, and the --metallicity default;
//  * stars change no gas-only profile column (they enter M(<r) only).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/cluster.hpp"
#include "analysis/core_summary.hpp"
#include "analysis/dataset.hpp"
#include "analysis/derived_fields.hpp"
#include "analysis/pipeline.hpp"
#include "analysis/profiles.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "io/hdf5.hpp"

using namespace isph;
using namespace isph::analysis;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kX = 0.76;
constexpr double kKeV = 1.602176634e-9;
const double kMsunKpc3 = cgs::Msun / std::pow(cgs::kpc, 3);  // g/cm^3 per Msun/kpc^3
const Vec3 kC{5000, 5000, 5000};                               // cluster centre, kpc

fs::path tmpdir() {
  fs::path d = fs::path(ISPH_BINARY_DIR) / "test_cluster_summary_files" / std::to_string(::getpid());
  fs::create_directories(d);
  return d;
}
std::string cooling_dir() { return std::string(ISPH_SHARED_DIR) + "/data/cooling/sutherland-dopita-1993"; }

// u in (km/s)^2 of fully ionised gas (mu = 4 / (3 + 5 X)) at T (K).
double u_of_T(double T) {
  const double mu = 4.0 / (3.0 + 5.0 * kX);
  return cgs::k_B * T / ((2.0 / 3.0) * mu * cgs::m_p) / (cgs::km_s * cgs::km_s);
}

struct Species {
  std::vector<double> x, m;  // x: 3 per particle (kpc), m (Msun)
};
struct Gas : Species {
  std::vector<double> rho, H, u, Z, sfr;  // Msun/kpc^3, support radius (kpc), (km/s)^2; Z, sfr optional
};

// A non-comoving GADGET-4-layout file: kpc, 1e10 Msun, km/s, h = 0.7, z = 0.
void write_snapshot(const std::string& path, const Gas& g, const Species& dm, const Species& st) {
  h5::File f = h5::File::create(path);
  const h5::Group hd = f.root().create_group("Header");
  const std::vector<uint32_t> np = {uint32_t(g.m.size()), uint32_t(dm.m.size()), 0, 0, uint32_t(st.m.size()), 0};
  hd.write_attr_array<uint32_t>("NumPart_ThisFile", np);
  hd.write_attr_array<uint32_t>("NumPart_Total", np);
  hd.write_attr_array<double>("MassTable", std::vector<double>(6, 0.0));
  hd.write_attr<double>("Time", 0.0);
  hd.write_attr<double>("BoxSize", 0.0);
  hd.write_attr<int32_t>("NumFilesPerSnapshot", 1);
  const h5::Group par = f.root().create_group("Parameters");
  par.write_attr<int32_t>("ComovingIntegrationOn", 0);
  par.write_attr<double>("HubbleParam", 0.7);
  par.write_attr<double>("Omega0", 0.3);
  par.write_attr<double>("OmegaLambda", 0.7);
  par.write_attr<double>("OmegaBaryon", 0.05);
  par.write_attr<double>("UnitLength_in_cm", cgs::kpc);
  par.write_attr<double>("UnitMass_in_g", 1e10 * cgs::Msun);
  par.write_attr<double>("UnitVelocity_in_cm_per_s", 1e5);
  uint64_t id = 1;
  auto common = [&](const h5::Group& grp, const Species& s) {
    const std::size_t n = s.m.size();
    std::vector<double> m(n), v(3 * n, 0.0);
    std::vector<uint64_t> ids(n);
    for (std::size_t i = 0; i < n; ++i) {
      m[i] = s.m[i] / 1e10;
      ids[i] = id++;
    }
    grp.write_dataset<double>("Coordinates", s.x, 3);
    grp.write_dataset<double>("Velocities", v, 3);
    grp.write_dataset<double>("Masses", m);
    grp.write_dataset<uint64_t>("ParticleIDs", ids);
  };
  const h5::Group g0 = f.root().create_group("PartType0");
  common(g0, g);
  std::vector<double> rho(g.rho.size());
  for (std::size_t i = 0; i < rho.size(); ++i) rho[i] = g.rho[i] / 1e10;  // 1e10 Msun / kpc^3
  g0.write_dataset<double>("Density", rho);
  g0.write_dataset<double>("SmoothingLength", g.H);
  g0.write_dataset<double>("InternalEnergy", g.u);
  if (!g.Z.empty()) g0.write_dataset<double>("Metallicity", g.Z);
  if (!g.sfr.empty()) g0.write_dataset<double>("StarFormationRate", g.sfr);
  if (!dm.m.empty()) common(f.root().create_group("PartType1"), dm);
  if (!st.m.empty()) common(f.root().create_group("PartType4"), st);
  f.close();
}

// N points at radius r on a spherical Fibonacci spiral about kC (k0: phase offset).
void sphere_points(Species& s, std::size_t n, double r, double m, double k0 = 0) {
  const double golden = kPi * (3 - std::sqrt(5.0));
  for (std::size_t k = 0; k < n; ++k) {
    const double z = 1 - (2 * double(k) + 1) / double(n), q = std::sqrt(std::max(0.0, 1 - z * z));
    const double ph = golden * (double(k) + k0);
    s.x.insert(s.x.end(), {kC.x + r * q * std::cos(ph), kC.y + r * q * std::sin(ph), kC.z + r * z});
    s.m.push_back(m);
  }
}

// Singular isothermal DM sphere: M(<r) = M_dm r / R_dm, equal-mass shells of Fibonacci points.
constexpr double kMdm = 2.1e14, kRdm = 1500;
constexpr std::size_t kNdm = 40000;
Species sis_dm() {
  Species dm;
  const double golden = kPi * (3 - std::sqrt(5.0));
  for (std::size_t k = 0; k < kNdm; ++k) {
    const double r = (double(k) + 0.5) / double(kNdm) * kRdm;
    const double z = 1 - (2 * double(k) + 1) / double(kNdm), q = std::sqrt(std::max(0.0, 1 - z * z));
    const double ph = golden * double(k);
    dm.x.insert(dm.x.end(), {kC.x + r * q * std::cos(ph), kC.y + r * q * std::sin(ph), kC.z + r * z});
    dm.m.push_back(kMdm / double(kNdm));
  }
  return dm;
}

// rho_c(z = 0) for h = 0.7 in Msun/kpc^3 (eq. 24), from first principles.
double rho_crit() {
  const double H = 70 * cgs::km_s / cgs::Mpc;
  return 3 * H * H / (8 * kPi * cgs::G) / kMsunKpc3;
}

// r500 of the analytic mass M(<r) = M_dm r / R_dm + M_in (all baryons inside): bisection on
// 3 M(<r) / (4 pi r^3) = 500 rho_c.
double analytic_r500(double m_in) {
  const double target = 500 * rho_crit();
  double lo = 100, hi = kRdm;
  for (int it = 0; it < 200; ++it) {
    const double r = 0.5 * (lo + hi);
    const double mean = 3 * (kMdm * r / kRdm + m_in) / (4 * kPi * r * r * r);
    (mean > target ? lo : hi) = r;
  }
  return 0.5 * (lo + hi);
}

// The gas core: n_l^3 lattice over [-L, L]^3 about kC (no particle at r = 0),
// n_e = kNe (r / kRs)^-1, K = K_s (r / kRs)^1.1 keV cm^2 -> T = K n_e^(2/3) / k_B; rho = n_e m_p / (X + (1 - X) / 2).
// Every 7th particle (lattice pattern) is cold (T = 5e4 K), every 11th (another pattern) star-forming.
constexpr double kNe = 0.05, kL = 28.0;
struct Core {
  Gas gas;
  double m_gas = 0, m_cold = 0;
};
Core gas_core(double K_s, double r_s, bool cold_and_sf, int kNl = 40) {
  Core c;
  const double dx = 2 * kL / kNl, ne_per_rho = (kX + (1 - kX) / 2) / cgs::m_p * kMsunKpc3;
  for (int i = 0; i < kNl; ++i)
    for (int j = 0; j < kNl; ++j)
      for (int k = 0; k < kNl; ++k) {
        const Vec3 d{-kL + (i + 0.5) * dx, -kL + (j + 0.5) * dx, -kL + (k + 0.5) * dx};
        const double r = norm(d);
        const double ne = kNe * r_s / r, K = K_s * std::pow(r / r_s, 1.1);
        double T = K * kKeV * std::pow(ne, 2.0 / 3.0) / cgs::k_B;
        const bool cold = cold_and_sf && (i + j + k) % 7 == 0;
        const bool sf = cold_and_sf && (3 * i + j + 5 * k) % 11 == 0;
        if (cold) T = 5e4;
        const double rho = ne / ne_per_rho;
        c.gas.x.insert(c.gas.x.end(), {kC.x + d.x, kC.y + d.y, kC.z + d.z});
        c.gas.rho.push_back(rho);
        c.gas.m.push_back(rho * dx * dx * dx);
        c.gas.H.push_back(2.4 * dx);
        c.gas.u.push_back(u_of_T(T));
        c.gas.sfr.push_back(sf ? 1.0 : 0.0);
        c.m_gas += rho * dx * dx * dx;
        if (cold || sf) c.m_cold += rho * dx * dx * dx;
      }
  return c;
}

// The single data row of a CSV written by analysis/outputs.hpp: {name: value}.
std::map<std::string, double> read_row(const std::string& path) {
  std::ifstream in(path);
  std::string line, header, row;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') {
      if (header.empty()) header = line;
      else if (row.empty()) row = line;
    }
  std::map<std::string, double> out;
  std::stringstream hs(header), rs(row);
  std::string h, v;
  while (std::getline(hs, h, ',') && std::getline(rs, v, ',')) out[h.substr(0, h.find(" ["))] = std::stod(v);
  return out;
}
std::map<std::string, std::vector<double>> read_columns(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> out;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string c;
    if (names.empty()) {
      while (std::getline(ss, c, ',')) names.push_back(c.substr(0, c.find(" [")));
      continue;
    }
    for (std::size_t k = 0; std::getline(ss, c, ','); ++k) out[names.at(k)].push_back(std::stod(c));
  }
  return out;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

}  // namespace

// S0, the cool-core flag, M_star / cold gas within r500 through `isph analyze summary` (the
// pipeline: frame.csv columns) and core_summary itself.
TEST(CoreSummary, PowerLawEntropyCoreStarsAndColdGas) {
  // Stars: 100 at 0.3 r500 (inside), 60 at 2000 kpc (outside r500, beyond the DM): 1e9 Msun each.
  const double m_star = 1e9;
  const double K_s = 30;  // keV cm^2 at r_s = 0.01 r500: a cool core
  // r500 depends on the baryons inside it; the gas and inner stars are inside: solve once with
  // the gas mass of a first core (the gas mass does not depend on K_s or r_s... it does on r_s
  // through n_e: iterate r_s = 0.01 r500 to a fixed point).
  double r500 = analytic_r500(100 * m_star), r_s = 0.01 * r500;
  for (int it = 0; it < 5; ++it) {
    const Core c = gas_core(K_s, r_s, false);
    r500 = analytic_r500(100 * m_star + c.m_gas);
    r_s = 0.01 * r500;
  }
  Species st;
  sphere_points(st, 100, 0.3 * r500, m_star);
  sphere_points(st, 60, 2000, m_star, 0.5);
  const Species dm = sis_dm();
  const fs::path dir = tmpdir();
  struct Case {
    std::string name;
    double K_s;
    bool cold;
  };
  for (const Case& cs : {Case{"cc", K_s, true}, Case{"ncc", 3 * K_s, true}, Case{"cc_all_hot", K_s, false}}) {
    SCOPED_TRACE(cs.name);
    const Core core = gas_core(cs.K_s, r_s, cs.cold);
    const std::string snap = (dir / (cs.name + ".hdf5")).string(), out = (dir / (cs.name + "_summary.csv")).string();
    write_snapshot(snap, core.gas, dm, st);
    AnalysisOptions o;
    o.snapshot = snap;
    o.out = out;
    o.center = num(kC.x) + "," + num(kC.y) + "," + num(kC.z);
    o.threads = 1;
    run_analysis("summary", o);
    const auto row = read_row(out);
    const double m500_exact = 500 * rho_crit() * 4.0 / 3.0 * kPi * std::pow(r500, 3);
    std::printf("%s: r500 = %.5g kpc (analytic %.5g), M500 = %.5g (analytic %.5g) Msun; S0 = %.5g keV cm^2 "
                "(analytic %.5g), cool_core = %g; f_star = %.5g, f_cold = %.5g (direct %.5g)\n",
                cs.name.c_str(), row.at("r500"), r500, row.at("m500"), m500_exact, row.at("S0"), cs.K_s,
                row.at("cool_core"), row.at("f_star_500"), row.at("f_cold_500"), core.m_cold / core.m_gas);
    EXPECT_NEAR(row.at("r500") / r500, 1, 2e-3);
    EXPECT_NEAR(row.at("m500") / m500_exact, 1, 6e-3);
    EXPECT_NEAR(row.at("S0_radius") / r_s, 1, 2e-3);
    EXPECT_NEAR(row.at("S0") / cs.K_s, 1, 0.03);
    EXPECT_NEAR(row.at("n_e_S0") / kNe, 1, 0.03);
    EXPECT_EQ(row.at("cool_core"), cs.K_s < 60 ? 1.0 : 0.0);
    // Stellar and gas masses within r500: direct sums (all gas and the inner 100 stars are inside);
    // 1e-9: the CSV keeps 10 significant digits.
    EXPECT_NEAR(row.at("m_star_500") / (100 * m_star), 1, 1e-9);
    EXPECT_EQ(row.at("n_star_500"), 100);
    EXPECT_NEAR(row.at("m_gas_500") / core.m_gas, 1, 1e-9);
    EXPECT_NEAR(row.at("f_star_500") / (100 * m_star / row.at("m500")), 1, 1e-9);
    EXPECT_NEAR(row.at("f_gas_500") / (core.m_gas / row.at("m500")), 1, 1e-9);
    if (cs.cold) {
      EXPECT_NEAR(row.at("m_cold_500") / core.m_cold, 1, 1e-9);
      EXPECT_NEAR(row.at("f_cold_500") / (core.m_cold / core.m_gas), 1, 1e-9);
      EXPECT_GT(row.at("f_cold_500"), 0.1);
    } else {
      EXPECT_EQ(row.at("f_cold_500"), 0);
    }
    // S500 (eq. 39) with the file's h, Omega_b / Omega_m and the measured M500.
    EXPECT_NEAR(row.at("S0_S500") * row.at("S500") / row.at("S0"), 1, 1e-9);
  }
  // The cold gas matters: counted as hot (cold threshold 1 K, and without the SFR dataset), the
  // 5e4 K particles pull S0 down.
  {
    Core core = gas_core(K_s, r_s, true);
    core.gas.sfr.clear();
    const std::string snap = (dir / "cc_cold_counted.hdf5").string();
    write_snapshot(snap, core.gas, dm, st);
    LoadOptions lo;
    Dataset d = load_dataset(snap, lo);
    FrameOptions fo;
    fo.centre = kC;
    const ClusterFrame fr = find_cluster_frame(d, fo);
    CoreSummaryParams sp;
    const CoreSummary hot_only = core_summary(d, fr, sp);
    sp.cold_temperature = 1;
    const CoreSummary all = core_summary(d, fr, sp);
    std::printf("S0 hot gas only %.4g, with the cold particles %.4g keV cm^2\n", hot_only.S0, all.S0);
    EXPECT_NEAR(hot_only.S0 / K_s, 1, 0.03);
    EXPECT_LT(all.S0 / K_s, 0.9);
    EXPECT_EQ(all.f_cold_500, 0);
  }
}

// A snapshot without r500 (too little mass) or without thermal data: S0 and the flag unknown, said so.
TEST(CoreSummary, UnknownWithoutR500) {
  Core core = gas_core(30, 5, false, 16);
  const std::string snap = (tmpdir() / "no_r500.hdf5").string();
  write_snapshot(snap, core.gas, {}, {});
  Dataset d = load_dataset(snap);
  FrameOptions fo;
  fo.centre = kC;
  fo.r200 = 100.0;
  const ClusterFrame fr = find_cluster_frame(d, fo);
  ASSERT_FALSE(std::isfinite(fr.r500) && fr.r500 > 0) << fr.r500;
  const CoreSummary s = core_summary(d, fr);
  EXPECT_TRUE(std::isnan(s.S0));
  EXPECT_EQ(s.cool_core, -1);
  EXPECT_NE(s.note.find("r500 not found"), std::string::npos) << s.note;
  AnalysisOptions o;
  o.snapshot = snap;
  o.out = (tmpdir() / "x.csv").string();
  o.metallicity = -0.1;
  try {
    run_analysis("summary", o);
    ADD_FAILURE() << "negative --metallicity accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--metallicity"), std::string::npos) << e.what();
  }
}

// The Gamma_c profile (pipeline `profiles`, per-particle T_i and Z_i): a uniform lattice at T = 1e7 K
// with Z in radial bands (table metallicities [Fe/H] = -0.5 inside 30 kpc, 0 in 45-75 kpc, Z = 0
// beyond 90 kpc); in each band's bins Gamma_c = n_e n_t Lambda_norm(10^7, Z) from the raw rows.
TEST(CoolingProfile, GammaCInMetallicityBandsAgainstRawTables) {
  const int nl = 36;
  const double L = 120, dx = 2 * L / nl, ne0 = 1e-3;
  const double rho = ne0 * cgs::m_p / (kX + (1 - kX) / 2) / kMsunKpc3;  // Msun/kpc^3
  const double Zsun = 0.02;
  auto Z_of = [&](double r) { return r < 37.5 ? Zsun * std::pow(10.0, -0.5) : r < 82.5 ? Zsun : 0.0; };
  Gas g;
  for (int i = 0; i < nl; ++i)
    for (int j = 0; j < nl; ++j)
      for (int k = 0; k < nl; ++k) {
        const Vec3 d{-L + (i + 0.5) * dx, -L + (j + 0.5) * dx, -L + (k + 0.5) * dx};
        g.x.insert(g.x.end(), {kC.x + d.x, kC.y + d.y, kC.z + d.z});
        g.rho.push_back(rho);
        g.m.push_back(rho * dx * dx * dx);
        g.H.push_back(2.4 * dx);
        g.u.push_back(u_of_T(1e7));
        g.Z.push_back(Z_of(norm(d)));
      }
  // Raw rows at log T = 7.00: Lambda_norm, and n_e / n_H for the table's ionisation fraction.
  auto row_at = [](const std::string& file, double logT, double& lnorm, double& ne_nh) {
    std::ifstream in(cooling_dir() + "/" + file);
    std::string line;
    double last_ne_nh = 0;
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      double v[12];
      int n = 0;
      while (n < 12 && ss >> v[n]) ++n;
      if (n != 12) continue;
      last_ne_nh = v[1] / v[2];
      if (std::abs(v[0] - logT) < 1e-9) {
        lnorm = v[5];
        ne_nh = v[1] / v[2];
      }
    }
    return last_ne_nh;
  };
  double l_m05 = 0, l_m00 = 0, l_zero = 0, ne_nh7 = 0, dummy = 0;
  row_at("m-05.cie", 7.0, l_m05, dummy);
  row_at("m-00.cie", 7.0, l_m00, dummy);
  const double ne_nh_top = row_at("mzero.cie", 7.0, l_zero, ne_nh7);
  const double nt = rho * kMsunKpc3 / cgs::m_p * (kX + (1 - kX) / 4), ne = ne0 * ne_nh7 / ne_nh_top;
  const fs::path dir = tmpdir();
  for (const bool with_z : {true, false}) {
    SCOPED_TRACE(with_z ? "per-particle Z" : "no Metallicity: --metallicity 0.02");
    Gas gg = g;
    if (!with_z) gg.Z.clear();
    const std::string snap = (dir / (with_z ? "bands.hdf5" : "bands_noz.hdf5")).string();
    const std::string out = (dir / (with_z ? "bands_profiles.csv" : "bands_noz_profiles.csv")).string();
    write_snapshot(snap, gg, {}, {});
    AnalysisOptions o;
    o.snapshot = snap;
    o.out = out;
    o.center = num(kC.x) + "," + num(kC.y) + "," + num(kC.z);
    o.r200 = "300kpc";
    o.bins = 40;  // bin centres 59.2 and 100.6 kpc fall in the outer bands
    o.filter = "tsc";
    o.threads = 1;
    o.cooling_tables = cooling_dir();
    if (!with_z) o.metallicity = Zsun;
    run_analysis("profiles", o);
    const auto c = read_columns(out);
    ASSERT_TRUE(c.count("Gamma_c_cgs") && c.count("t_cool_Gyr") && c.count("S"));
    int checked = 0;
    for (std::size_t b = 0; b < c.at("r").size(); ++b) {
      const double r = c.at("r")[b] * 300;
      double lnorm = 0;
      // Bins whose shell and kernel support (16 kpc) lie inside one band and inside the lattice.
      if (r < 5 || r > 104) continue;
      if (!with_z) lnorm = l_m00;
      else if (r < 37.5 - 16) lnorm = l_m05;
      else if (r > 37.5 + 16 && r < 82.5 - 16) lnorm = l_m00;
      else if (r > 82.5 + 16) lnorm = l_zero;
      else continue;
      const double G = ne * nt * std::pow(10.0, lnorm);
      const double tcool = 1.5 * (ne + nt) * cgs::k_B * 1e7 / G / cgs::Gyr;
      std::printf("r = %6.2f kpc: Gamma_c = %.5g (tables %.5g) erg/cm^3/s, t_cool = %.4g (%.4g) Gyr, S = %.4g keV cm^2\n", r,
                  c.at("Gamma_c_cgs")[b], G, c.at("t_cool_Gyr")[b], tcool, c.at("S")[b]);
      EXPECT_NEAR(c.at("Gamma_c_cgs")[b] / G, 1, 0.01) << r;
      EXPECT_NEAR(c.at("t_cool_Gyr")[b] / tcool, 1, 0.01) << r;
      EXPECT_NEAR(c.at("S")[b] / (cgs::k_B * 1e7 / kKeV / std::pow(ne0, 2.0 / 3.0)), 1, 1e-3) << r;
      ++checked;
    }
    EXPECT_GE(checked, with_z ? 7 : 20);
  }
  EXPECT_GT(l_m00 - l_m05, 0.05);  // the bands differ by more than the tolerance
  EXPECT_GT(l_m05 - l_zero, 0.05);
}

// Stars enter M(<r) only: the gas-only profile columns, and the spectrum, structure functions and
// power ratios (frame fixed by --center, --r200, --aperture), are identical with and without them.
TEST(CoolingProfile, StarsChangeNoGasColumn) {
  Core core = gas_core(30, 5, false, 16);
  Species st;
  sphere_points(st, 500, 10, 1e9);
  const fs::path dir = tmpdir();
  std::map<std::string, std::vector<double>> cols[2];
  for (int w = 0; w < 2; ++w) {
    const std::string snap = (dir / (w ? "with_stars.hdf5" : "no_stars.hdf5")).string();
    const std::string out = (dir / (w ? "with_stars.csv" : "no_stars.csv")).string();
    write_snapshot(snap, core.gas, {}, w ? st : Species{});
    AnalysisOptions o;
    o.snapshot = snap;
    o.out = out;
    o.center = num(kC.x) + "," + num(kC.y) + "," + num(kC.z);
    o.r200 = "40kpc";
    o.filter = "tsc";
    o.threads = 1;
    o.cooling_tables = cooling_dir();
    run_analysis("profiles", o);
    cols[w] = read_columns(out);
    o.grid = 16;
    o.aperture = "20kpc";
    for (const char* cmd : {"spectrum", "structure", "power-ratios"}) {
      o.out = (dir / (std::string(cmd) + (w ? "_with_stars.csv" : "_no_stars.csv"))).string();
      run_analysis(cmd, o);
    }
  }
  for (const char* cmd : {"spectrum", "structure", "power-ratios"}) {
    const auto a = read_columns((dir / (std::string(cmd) + "_no_stars.csv")).string());
    const auto b = read_columns((dir / (std::string(cmd) + "_with_stars.csv")).string());
    ASSERT_FALSE(a.empty()) << cmd;
    for (const auto& [name, v] : a) {
      const auto& v1 = b.at(name);
      ASSERT_EQ(v.size(), v1.size()) << cmd << " " << name;
      for (std::size_t k = 0; k < v.size(); ++k)
        EXPECT_TRUE(v[k] == v1[k] || (std::isnan(v[k]) && std::isnan(v1[k]))) << cmd << " " << name << " " << k;
    }
  }
  int compared = 0;
  for (const auto& [name, v] : cols[0]) {
    // M(<r) counts every type; omega_BV, P_BV and Fr depend on it too (Fr = 0 here: dv = 0).
    if (name == "omega_BV" || name == "P_BV" || name == "Fr") continue;
    const bool mass_dependent = name == "M" || name == "Omega_K" || name == "t_ff";
    const auto& v1 = cols[1].at(name);
    ASSERT_EQ(v.size(), v1.size());
    bool same = true;
    for (std::size_t b = 0; b < v.size(); ++b)
      same = same && (v[b] == v1[b] || (std::isnan(v[b]) && std::isnan(v1[b])));
    if (mass_dependent) {
      EXPECT_FALSE(same) << name;
    } else {
      EXPECT_TRUE(same) << name;
      ++compared;
    }
  }
  EXPECT_GT(compared, 20);
}

// Power ratios see the hot phase only: a dense 2e4 K blob (the bolometric CIE peak) off the centre
// changes no power ratio (the same as the file without it); counted as hot (--cold-temperature 1)
// it dominates Sigma_X.
TEST(PowerRatiosHotGas, ColdBlobEmitsNoXrays) {
  Core core = gas_core(30, 5, false, 20);
  // A hot clump (3e7 K) for non-zero P_m, then the cold blob.
  auto add_block = [](Gas& g, const Vec3& at, int n, double dx, double rho, double T) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          g.x.insert(g.x.end(), {kC.x + at.x + (i - n / 2.0) * dx, kC.y + at.y + (j - n / 2.0) * dx, kC.z + at.z + (k - n / 2.0) * dx});
          g.rho.push_back(rho);
          g.m.push_back(rho * dx * dx * dx);
          g.H.push_back(2.4 * dx);
          g.u.push_back(u_of_T(T));
          g.sfr.push_back(0);
        }
  };
  const double rho_local = core.gas.rho[core.gas.rho.size() / 2];
  add_block(core.gas, {15, 0, 5}, 5, 0.8, 3 * rho_local, 3e7);
  Gas with_blob = core.gas;
  add_block(with_blob, {-12, 8, 0}, 4, 0.3, 50 * rho_local, 2e4);
  const fs::path dir = tmpdir();
  std::map<std::string, std::vector<double>> pr[3];
  for (int w = 0; w < 3; ++w) {
    const std::string snap = (dir / (w ? "pr_blob.hdf5" : "pr_noblob.hdf5")).string();
    write_snapshot(snap, w ? with_blob : core.gas, {}, {});
    AnalysisOptions o;
    o.snapshot = snap;
    o.out = (dir / ("pr_" + std::to_string(w) + ".csv")).string();
    o.center = num(kC.x) + "," + num(kC.y) + "," + num(kC.z);
    o.r200 = "40kpc";
    o.aperture = "25kpc";
    o.threads = 1;
    o.cooling_tables = cooling_dir();
    if (w == 2) o.cold_temperature = 1;  // the blob counted as X-ray gas
    run_analysis("power-ratios", o);
    pr[w] = read_columns(o.out);
  }
  for (const char* col : {"P0", "P1_P0", "P2_P0", "P3_P0", "P4_P0", "Pi3", "origin_X", "origin_Y"})
    for (std::size_t l = 0; l < 4; ++l) {
      const double a = pr[0].at(col)[l], b = pr[1].at(col)[l];
      if (std::isnan(a)) {
        EXPECT_TRUE(std::isnan(b)) << col << " los " << l;
        continue;
      }
      EXPECT_NEAR(b, a, 1e-9 * std::abs(a) + 1e-12) << col << " los " << l;
    }
  std::printf("Pi3_bar: no blob %.4f, cold blob left out %.4f, cold blob counted %.4f\n", pr[0].at("Pi3")[3],
              pr[1].at("Pi3")[3], pr[2].at("Pi3")[3]);
  EXPECT_GT(std::abs(pr[2].at("Pi3")[3] - pr[0].at("Pi3")[3]), 0.3);
  EXPECT_GT(pr[2].at("P0")[3], 1.05 * pr[0].at("P0")[3]);  // measured 1.068
}
