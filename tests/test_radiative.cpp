// The radiative source terms in the engine (issue 10; paper Sect. 2.4): cooling of a uniform box
// against a direct integration of du/dt = -Gamma_c / rho, star formation of a cold dense
// converging cube against the integrated law M_*(t) = sum m (1 - exp(-c_* t / t_dyn)), the
// supernova budgets against the IMF numbers, mass and metal conservation, the energy.csv
// budget, and restarts with cooling, star formation and feedback on.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"
#include "eos/eos.hpp"
#include "integrate/simulation.hpp"
#include "io/snapshot.hpp"
#include "physics/cooling/cooling.hpp"
#include "physics/feedback/feedback.hpp"
#include "physics/star_formation/star_formation.hpp"
#include "support/engine_runs.hpp"

namespace isph {
namespace {

integrate::RunOptions quiet() {
  integrate::RunOptions o;
  o.quiet = true;
  return o;
}

constexpr double kHubble = 0.7;

// An n^3 lattice of gas of hydrogen density n_H (cm^-3) and temperature T (K) in a cube of side L
// (kpc/h), at rest or with the velocity v_x = -eps L / (2 pi) sin(2 pi x / L): div v =
// -eps cos(2 pi x / L), convergent for x < L/4 and x > 3L/4 (eps in km/s per kpc/h).
InitialConditions gas_cube(int n, double L, double n_H, double T, bool periodic, double eps = 0) {
  const UnitSystem u = UnitSystem::gadget(kHubble);
  const double rho = n_H * cgs::m_p / eos::kHydrogenFraction / u.density_g_cm3();
  InitialConditions ic;
  Particles& p = ic.particles;
  std::array<std::size_t, kNumTypes> counts{};
  counts[0] = static_cast<std::size_t>(n) * n * n;
  p.resize(counts);
  const double d = L / n, m = rho * d * d * d;
  // u of T with the ionised (T > 1e5 K) or neutral mu: the run's cooling module recomputes mu(T).
  const double mu = T > 1e5 ? eos::mu_ionised() : eos::mu_neutral();
  const double u_code = eos::IdealGas{}.u_from_temperature(T, mu) / u.specific_energy_cgs();
  std::size_t k = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l, ++k) {
        p.x[k] = (i + 0.5) * d;
        p.y[k] = (j + 0.5) * d;
        p.z[k] = (l + 0.5) * d;
        p.vx[k] = -eps * L / (2 * std::numbers::pi) * std::sin(2 * std::numbers::pi * p.x[k] / L);
        p.mass[k] = m;
        p.id[k] = k + 1;
      }
  p.box.length = {L, L, L};
  p.box.periodic = {periodic, periodic, periodic};
  ic.internal_energy.assign(counts[0], u_code);
  ic.description = "radiative test cube";
  return ic;
}

struct EnergyCsv {
  std::vector<double> time, thermal, total, radiated, feedback, conserved;
};
EnergyCsv read_energy(const std::string& path) {
  EnergyCsv e;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  EXPECT_NE(line.find("radiated,feedback,thermal_to_stars,conserved"), std::string::npos) << line;
  while (std::getline(f, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(std::stod(c));
    if (v.size() < 15) continue;
    e.time.push_back(v[0]);
    e.thermal.push_back(v[2]);
    e.total.push_back(v[4]);
    e.radiated.push_back(v[11]);
    e.feedback.push_back(v[12]);
    e.conserved.push_back(v[14]);
  }
  return e;
}

// Isochoric cooling of a uniform periodic box at rest (the lattice feels no pressure force): the
// temperature of every particle against an RK4 integration, in the test, of du/dt from the
// cooling module's rate (Cooling::du_dt), and the budget thermal + radiated = const.
TEST(RadiativeEngine, CoolingBoxFollowsTheCoolingOde) {
  struct Case {
    double Z, t_end, dt_max;  // code units (t_cool(1e7 K) = 0.111 at Z = 0, 0.058 at 0.3 Zsun)
  };
  // Mid-way (T well above the floor) in steps of 0.2 t_cool and in one step of 0.8 t_cool, and
  // through the floor in steps of 0.3 t_cool.
  for (const Case c : {Case{0.0, 0.09, 0.0225}, Case{0.006, 0.045, 0.045}, Case{0.006, 0.35, 0.0175}}) {
    const double Z = c.Z, n_H = 0.1, T0 = 1e7;
    InitialConditions ic = gas_cube(8, 100.0, n_H, T0, true);
    const std::string toml = R"(
[run]
units = "gadget"
hubble = 0.7
t_end = 1
[hydro]
conduction = false
[output]
dir = "x"
[cooling]
enabled = true
)";
    auto cfg = testsupport::run_config(toml, "cooling_box",
                                       {"cooling.metallicity=" + std::to_string(Z), "run.t_end=" + std::to_string(c.t_end),
                                        "integrator.dt_max=" + std::to_string(c.dt_max)});
    const std::string dir = cfg.get_string("output.dir");
    physics::CoolingParams cp = physics::CoolingParams::from_config(cfg);
    const UnitSystem units = UnitSystem::gadget(kHubble);
    physics::Cooling cool(cp, units, 5.0 / 3.0);
    integrate::Simulation sim(cfg, quiet(), std::move(ic));
    const double rho = sim.particles().gas.rho[0];
    const double u0 = eos::IdealGas{}.u_from_entropy(sim.particles().gas.entropy[0], rho);
    const double tc0 = cool.cooling_time(rho, u0, Z);
    sim.run();
    // Reference: RK4 of du/dt = Cooling::du_dt(rho, u, Z) with 20000 steps.
    double u = u0;
    const int nstep = 20000;
    const double h = c.t_end / nstep, uf = cool.u_floor();
    for (int s = 0; s < nstep; ++s) {
      auto f = [&](double x) { return x <= uf ? 0.0 : cool.du_dt(rho, x, Z); };
      const double k1 = f(u), k2 = f(u + 0.5 * h * k1), k3 = f(u + 0.5 * h * k2), k4 = f(u + h * k3);
      u = std::max(uf, u + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4));
    }
    const double T_ref = cool.temperature(u);
    double worst = 0;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.n_gas(); ++i) {
      const double ui = eos::IdealGas{}.u_from_entropy(p.gas.entropy[i], p.gas.rho[i]);
      worst = std::max(worst, std::abs(cool.temperature(ui) / T_ref - 1));
    }
    std::printf("Z = %g, t_cool(T0) = %.4g (%.3g Myr), to %.2f t_cool in steps of %.2f t_cool: T = %.6g K, "
                "reference %.6g K, worst error %.2e\n",
                Z, tc0, tc0 * units.time_s() / cgs::yr / 1e6, c.t_end / tc0, c.dt_max / tc0,
                cool.temperature(eos::IdealGas{}.u_from_entropy(p.gas.entropy[0], p.gas.rho[0])), T_ref, worst);
    EXPECT_LT(worst, 0.01);
    const EnergyCsv e = read_energy(dir + "/energy.csv");
    ASSERT_GE(e.time.size(), 2u);
    EXPECT_GT(e.radiated.back(), 0.1 * e.thermal.front());
    for (std::size_t r = 0; r < e.time.size(); ++r)
      EXPECT_NEAR(e.thermal[r] + e.radiated[r], e.thermal.front(), 1e-9 * e.thermal.front()) << "row " << r;
  }
}

const char* kStarCube = R"(
[run]
t_end = 0.033
units = "gadget"
hubble = 0.7
[hydro]
conduction = false
[integrator]
dt_max = 0.00165
[output]
dir = "x"
snapshot_interval = 0.0165
[cooling]
enabled = true
[star_formation]
enabled = true
[feedback]
enabled = true
snia = false
)";

struct CubeRun {
  double m0 = 0, expected = 0, m_gas0 = 0;  // initial gas mass, integrated law, particle mass
  double m_gas = 0, m_star = 0, m_formed = 0, metals = 0;
  std::size_t n_star = 0;
  EnergyCsv energy;
};

// A periodic box at n_H = 1 cm^-3 at the 1e4 K floor with a slow sine flow (Mach 0.1; density
// changes by ~2% over the run): the half of the particles where div v < 0 are eligible (KWH), for
// 2 t_dyn (the flow pattern does not change over that time: the sound crossing time of the box
// is 30 t_dyn).
CubeRun run_star_cube(const std::string& name, bool feedback, std::vector<std::string> overrides = {}) {
  const UnitSystem units = UnitSystem::gadget(kHubble);
  const double rho_cgs = 1.0 * cgs::m_p / eos::kHydrogenFraction;
  const double t_dyn = physics::dynamical_time_s(rho_cgs) / units.time_s();
  InitialConditions ic = gas_cube(12, 12.0, 1.0, 1e4, true, 0.01 / t_dyn);
  overrides.push_back(std::string("feedback.enabled=") + (feedback ? "true" : "false"));
  auto cfg = testsupport::run_config(kStarCube, name, overrides);
  integrate::Simulation sim(cfg, quiet(), std::move(ic));
  const Particles& p0 = sim.particles();
  const double c_star = cfg.get_float("star_formation.efficiency"), t_end = cfg.get_float("run.t_end");
  CubeRun r;
  for (std::size_t i = 0; i < p0.n_gas(); ++i) {
    r.m0 += p0.mass[i];
    if (std::cos(2 * std::numbers::pi * p0.x[i] / 12.0) <= 0) continue;  // not convergent
    const double td = physics::dynamical_time_s(p0.gas.rho[i] * units.density_g_cm3()) / units.time_s();
    r.expected += p0.mass[i] * (1 - std::exp(-c_star * t_end / td));
  }
  r.m_gas0 = p0.mass[0];
  std::printf("t_dyn = %.4g code, run to %.2f t_dyn\n", t_dyn, t_end / t_dyn);
  sim.run();
  const Particles& p = sim.particles();
  const std::size_t o4 = p.offset(4);
  r.n_star = p.count_of(4);
  for (std::size_t i = 0; i < p.n_gas(); ++i) {
    r.m_gas += p.mass[i];
    r.metals += p.mass[i] * p.gas.metallicity[i];
  }
  for (std::size_t k = 0; k < r.n_star; ++k) {
    r.m_star += p.mass[o4 + k];
    r.m_formed += p.stars.initial_mass[k];
    r.metals += p.mass[o4 + k] * p.stars.metallicity[k];
  }
  r.energy = read_energy(cfg.get_string("output.dir") + "/energy.csv");
  return r;
}

// Without feedback: the star mass formed follows the integrated law of SH03 eq. (39) within its
// Poisson error; gas + stars mass to rounding.
TEST(RadiativeEngine, StarFormationFollowsTheIntegratedLaw) {
  const CubeRun r = run_star_cube("star_cube", false);
  // Each formation event makes m_gas0 / 2 (N_g = 2): Poisson error of the number of events.
  const double sigma = 0.5 * r.m_gas0 * std::sqrt(r.expected / (0.5 * r.m_gas0));
  std::printf("stars %zu, formed %.5g, expected %.5g (integrated law), sigma %.3g: %.2f sigma\n", r.n_star,
              r.m_formed, r.expected, sigma, (r.m_formed - r.expected) / sigma);
  ASSERT_GT(r.n_star, 20u);
  EXPECT_LT(std::abs(r.m_formed - r.expected), 4 * sigma + 0.02 * r.expected);
  EXPECT_NEAR(r.m_gas + r.m_star, r.m0, 1e-12 * r.m0);
  EXPECT_NEAR(r.m_star, r.m_formed, 1e-12 * r.m0);
}

// With SNII feedback (instantaneous recycling): energy = N_SNII per Msun x 1e51 erg x M_formed,
// metals made = y (1 - R) M_formed (the ICs have Z = 0), star mass (1 - R) M_formed, gas + stars
// mass to rounding, and the energy.csv budget closes up to the SPH response to the masses moved:
// a particle whose mass (or whose neighbours' masses) changed gets a new summation density at its
// next density evaluation, and so a new u at fixed A; it shrinks with the mass of a star particle
// (measured: 4.7% of the feedback energy with N_g = 2 generations, 1.5% with N_g = 8).
TEST(RadiativeEngine, SupernovaBudgetsClose) {
  for (int generations : {2, 8}) {
    const CubeRun r = run_star_cube("star_cube_feedback_g" + std::to_string(generations), true,
                                    {"star_formation.generations=" + std::to_string(generations)});
    const UnitSystem units = UnitSystem::gadget(kHubble);
    const physics::FeedbackParams fb;  // the defaults the run used
    const double msun = cgs::Msun / units.mass_g;
    const double e_expected = physics::snii_number_per_msun(fb) * fb.snii_energy_erg * fb.snii_efficiency *
                              (r.m_formed / msun) / units.energy_erg();
    const EnergyCsv& e = r.energy;
    ASSERT_FALSE(e.time.empty());
    ASSERT_GT(r.n_star, 0u);
    const double z_expected = fb.snii_metal_yield * (1 - fb.snii_return_fraction) * r.m_formed;
    const double drift = (e.conserved.back() - e.conserved.front()) / e.feedback.back();
    std::printf("N_g = %d: stars %zu; feedback %.6g (IMF: %.6g), metals %.6g (y (1 - R) M: %.6g), conserved drift %.3g of it\n",
                generations, r.n_star, e.feedback.back(), e_expected, r.metals, z_expected, drift);
    EXPECT_NEAR(e.feedback.back(), e_expected, 1e-9 * e_expected);
    EXPECT_NEAR(r.metals, z_expected, 1e-9 * z_expected);
    EXPECT_NEAR(r.m_star, (1 - fb.snii_return_fraction) * r.m_formed, 1e-9 * r.m_star);
    EXPECT_NEAR(r.m_gas + r.m_star, r.m0, 1e-12 * r.m0);
    EXPECT_LT(std::abs(drift), generations == 2 ? 0.08 : 0.03);
  }
}

// Restart from the middle snapshot of a run with cooling, star formation and feedback: the same
// final state bit for bit (random numbers per particle ID and tick, new IDs from next_particle_id,
// the budgets from the snapshot).
TEST(RadiativeEngine, RestartIsBitIdentical) {
  const UnitSystem units = UnitSystem::gadget(kHubble);
  const double t_dyn = physics::dynamical_time_s(1.0 * cgs::m_p / eos::kHydrogenFraction) / units.time_s();
  auto cfg_a = testsupport::run_config(kStarCube, "star_restart_a");
  const std::string dir_a = cfg_a.get_string("output.dir");
  integrate::Simulation a(cfg_a, quiet(), gas_cube(8, 8.0, 1.0, 1e4, true, 0.01 / t_dyn));
  a.run();
  auto cfg_b = testsupport::run_config(kStarCube, "star_restart_b");
  integrate::RunOptions ro = quiet();
  ro.restart_snapshot = dir_a + "/snapshot_001.hdf5";
  integrate::Simulation b(cfg_b, ro);
  b.run();
  ASSERT_GT(a.particles().count_of(4), 0u);
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_EQ(testsupport::first_difference(a.particles(), b.particles()), "");
  const EnergyCsv ea = read_energy(dir_a + "/energy.csv"), eb = read_energy(cfg_b.get_string("output.dir") + "/energy.csv");
  ASSERT_FALSE(eb.time.empty());
  EXPECT_EQ(ea.radiated.back(), eb.radiated.back());
  EXPECT_EQ(ea.feedback.back(), eb.feedback.back());
}

TEST(RadiativeEngine, BadCombinationsNameTheKey) {
  auto expect_error = [](const std::string& extra, const std::string& key) {
    const std::string toml = "[run]\nt_end = 0.01\nunits = \"gadget\"\n[output]\ndir = \"x\"\n" + extra;
    try {
      auto cfg = testsupport::run_config(toml, "radiative_bad");
      integrate::Simulation sim(cfg, quiet(), gas_cube(4, 4.0, 1.0, 1e4, true));
      ADD_FAILURE() << "no error for " << extra;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_error("[star_formation]\nenabled = true\n", "star_formation.enabled");
  expect_error("[cooling]\nenabled = true\n[feedback]\nenabled = true\n", "feedback.enabled");
  expect_error("[cooling]\nenabled = true\ntables = \"/nonexistent/dir\"\n", "cooling.tables");
  try {
    auto cfg = Config::load_string("[run]\nt_end = 1\n[ics]\nproblem = \"sod\"\n[output]\ndir = \"" +
                                       testsupport::test_output_dir("radiative_units") + "\"\n[cooling]\nenabled = true\n",
                                   "u.toml", run_schema());
    integrate::Simulation sim(cfg, quiet());
    ADD_FAILURE() << "no error for cooling in dimensionless units";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("run.units"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace isph
