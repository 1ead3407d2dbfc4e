// `make validate`: resolution studies of the engine against exact answers, ISPH and standard
// SPH side by side. Each test prints a table row and appends it to
// <build>/validation/engine.csv; the numbers are copied into docs/VALIDATION.md.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "integrate/simulation.hpp"
#include "io/snapshot.hpp"
#include "support/engine_runs.hpp"
#include "support/sedov_exact.hpp"

using namespace isph;
using namespace isph::testsupport;

namespace {

integrate::RunOptions quiet() {
  integrate::RunOptions o;
  o.quiet = true;
  return o;
}

void record(const std::string& row) {
  const std::string dir = std::string(ISPH_BINARY_DIR) + "/validation";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/engine.csv", std::ios::app) << row << "\n";
  std::printf("%s\n", row.c_str());
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

struct Run {
  std::unique_ptr<integrate::Simulation> sim;
  double wall = 0;
};

Run run(const std::string& toml, const std::string& name, std::vector<std::string> ov) {
  auto cfg = run_config(toml, name, std::move(ov));
  Run r;
  const auto t0 = std::chrono::steady_clock::now();
  r.sim = std::make_unique<integrate::Simulation>(std::move(cfg), quiet());
  r.sim->run();
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

const char* kSod = "[run]\nt_end = 0.2\n[ics]\nproblem = \"sod\"\narrangement = \"glass\"\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n";
const char* kSedov = "[run]\nt_end = 0.05\n[ics]\nproblem = \"sedov\"\narrangement = \"glass\"\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.005\n";
const char* kGresho = "[run]\nt_end = 1.0\n[ics]\nproblem = \"gresho\"\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n";
const char* kSquare = "[run]\nt_end = 1.0\n[ics]\nproblem = \"square\"\n[output]\ndir = \"x\"\n[integrator]\ndt_max = 0.01\n";
const char* kKH = "[run]\nt_end = 2.0\n[ics]\nproblem = \"kelvin_helmholtz\"\n[output]\ndir = \"x\"\nsnapshot_interval = 0.5\n[integrator]\ndt_max = 0.01\n";

}  // namespace

TEST(ValidateSod, L1ErrorsFallWithResolution) {
  for (const char* g : {"integral", "standard"}) {
    double prev = 1e9;
    for (int res : {16, 32, 64}) {
      auto r = run(kSod, std::string("v_sod_") + g + std::to_string(res),
                   {"ics.resolution=" + std::to_string(res), std::string("hydro.gradients=") + g});
      const auto e = sod_errors(r.sim->particles(), 0.2, 5.0 / 3.0);
      const auto e0 = r.sim->energy();
      record(std::string("sod,") + g + "," + std::to_string(res) + "," + std::to_string(r.sim->particles().n_gas()) +
             fmt(",L1_rho=%.4f,L1_P=%.4f,L1_v=%.4f,wall_s=%.1f", e.rho, e.p, e.v, r.wall) +
             fmt(",E_total=%.6f", e0.total()));
      EXPECT_LT(e.rho, prev);
      prev = e.rho;
    }
  }
}

// The criteria (issue 9): the energy error below 0.5% at every resolution (both schemes),
// ISPH's shock radius error falling with resolution and no larger than standard SPH's from 32^3
// on (standard SPH's stalls: -4.7% at 32^3 and 48^3 in session 19). (Until session 19 this asserted |R / R_exact - 1| < 3% for ISPH at
// 32^3 and 48^3, a bound of session 1's energy-inconsistent form, which reached -0.6% at 32^3 with
// a +0.9% energy error; the consistent form lags like standard SPH, less: -4.2% against -4.7%.)
TEST(ValidateSedov, ShockRadiusAndEnergyWithResolution) {
  const double R_exact = exact::SedovSolution(5.0 / 3.0, 1.0, 1.0).shock_radius(0.05);
  std::map<std::string, std::vector<double>> err;  // |R / R_exact - 1| per scheme, by resolution
  for (const char* g : {"integral", "standard"}) {
    for (int res : {16, 32, 48}) {
      auto cfg = run_config(kSedov, std::string("v_sedov_") + g + std::to_string(res),
                            {"ics.resolution=" + std::to_string(res), std::string("hydro.gradients=") + g});
      const auto t0 = std::chrono::steady_clock::now();
      integrate::Simulation sim(std::move(cfg), quiet());
      const double e0 = sim.energy().total();
      sim.run();
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double R = shock_radius(sim.particles());
      record(std::string("sedov,") + g + "," + std::to_string(res) + "," + std::to_string(sim.particles().n_gas()) +
             fmt(",R=%.4f,R_exact=%.4f,R_err_pct=%.2f,energy_err=%.2e", R, R_exact, 100 * (R / R_exact - 1),
                 sim.energy().total() / e0 - 1) +
             fmt(",wall_s=%.1f", wall));
      EXPECT_LT(std::abs(sim.energy().total() / e0 - 1), 5e-3) << g << " " << res;
      err[g].push_back(std::abs(R / R_exact - 1));
    }
  }
  const std::vector<double>& e = err["integral"];
  for (std::size_t k = 1; k < e.size(); ++k) EXPECT_LT(e[k], e[k - 1]) << "ISPH's radius error must fall with resolution";
  for (std::size_t k = 1; k < err["integral"].size(); ++k) EXPECT_LE(err["integral"][k], err["standard"][k]);
}

TEST(ValidateGresho, IsphVersusStandardWithResolution) {
  for (int res : {24, 32, 48}) {
    double e[2];
    for (int s = 0; s < 2; ++s) {
      const char* g = s == 0 ? "integral" : "standard";
      auto r = run(kGresho, std::string("v_gresho_") + g + std::to_string(res),
                   {"ics.resolution=" + std::to_string(res), std::string("hydro.gradients=") + g});
      e[s] = gresho_l1(r.sim->particles());
      record(std::string("gresho,") + g + "," + std::to_string(res) + "," + std::to_string(r.sim->particles().n_gas()) +
             fmt(",L1_vphi=%.4f,wall_s=%.1f", e[s], r.wall));
    }
    EXPECT_LT(e[0], e[1]);
  }
}

TEST(ValidateSquare, IsphVersusStandard) {
  for (const char* g : {"integral", "standard"}) {
    for (const char* cond : {"true", "false"}) {
      auto r = run(kSquare, std::string("v_square_") + g + cond,
                   {"ics.resolution=32", std::string("hydro.gradients=") + g, std::string("hydro.conduction=") + cond});
      const auto [e, v] = square_errors(r.sim->particles());
      record(std::string("square,") + g + ",conduction=" + cond + "," + std::to_string(r.sim->particles().n_gas()) +
             fmt(",L1_rho=%.4f,v_rms=%.4f,wall_s=%.1f", e, v, r.wall));
    }
  }
}

TEST(ValidateKelvinHelmholtz, ModeGrowth) {
  for (const char* g : {"integral", "standard"}) {
    auto cfg = run_config(kKH, std::string("v_kh_") + g, {"ics.resolution=64", std::string("hydro.gradients=") + g});
    const std::string dir = cfg.get_string("output.dir");
    integrate::Simulation sim(std::move(cfg), quiet());
    std::string row = std::string("kh,") + g + ",64," + std::to_string(sim.particles().n_gas()) +
                      fmt(",M(0)=%.4f", kh_mode_amplitude(sim.particles()));
    sim.run();
    for (int k = 1; k <= 4; ++k)
      row += fmt(",M(%.1f)=%.4f", 0.5 * k,
                 kh_mode_amplitude(read_snapshot(dir + "/snapshot_00" + std::to_string(k) + ".hdf5", nullptr)));
    record(row);
  }
}
