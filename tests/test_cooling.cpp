// Radiative cooling (physics/cooling, Q_R of eq. 21, Sect. 2.4) against an independent
// reference: the test reads the Sutherland & Dopita tables itself, builds its own Lambda(T, Z),
// x_e(T), u(T) (explicit in T: no inversion) and integrates dT/dt = (du_ext - Gamma_c / rho) /
// (du/dT) with RK4 in small relative steps. The code under test inverts u -> T, works in GADGET
// code units and takes steps from 1e-3 to 1e3 cooling times.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "physics/cooling/cooling.hpp"

using namespace isph;
using namespace isph::physics;
namespace fs = std::filesystem;

namespace {

std::string tables_dir() {
  const char* e = std::getenv("ISPH_COOLING_DIR");
  return e ? e : "";
}

// ---- the reference model, from the raw table rows ----
struct Rows {
  std::vector<double> lt, ne_nh, lnorm;
};
Rows read_rows(const std::string& file) {
  std::ifstream in(tables_dir() + "/" + file);
  Rows r;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    double v[12];
    int n = 0;
    while (n < 12 && ss >> v[n]) ++n;
    if (n == 12) {
      r.lt.push_back(v[0]);
      r.ne_nh.push_back(v[1] / v[2]);
      r.lnorm.push_back(v[5]);
    }
  }
  return r;
}
// Linear interpolation on a 0.05 dex uniform grid, with the segment index and slope.
double lin(const std::vector<double>& x, const std::vector<double>& y, double v, double* slope = nullptr) {
  std::size_t k = 0;
  while (k + 2 < x.size() && x[k + 1] <= v) ++k;
  const double s = (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
  if (slope) *slope = s;
  return y[k] + s * (v - x[k]);
}

struct Reference {
  double X = 0.76, gamma = 5.0 / 3.0, T_floor = 1e4, nH = 1e-3;  // cm^-3
  double fe_h = -1e300;                                           // [Fe/H]; -inf: primordial
  Rows zero, lo, hi;                                              // hi/lo: the bracketing metal tables
  double w = 0;                                                   // weight of hi in log Lambda

  double rho() const { return nH * cgs::m_p / X; }
  double xe(double T, double* dxe_dT = nullptr) const {
    const double full = 1 + (1 - X) / (2 * X), last = zero.ne_nh.back();
    const double l = std::log10(T);
    if (l <= zero.lt.front() || l >= zero.lt.back()) {
      if (dxe_dT) *dxe_dT = 0;
      return full * (l <= zero.lt.front() ? zero.ne_nh.front() : zero.ne_nh.back()) / last;
    }
    double s;
    const double v = lin(zero.lt, zero.ne_nh, l, &s);
    if (dxe_dT) *dxe_dT = full * s / last / (T * std::numbers::ln10);
    return full * v / last;
  }
  double lambda(double T) const {  // Lambda_norm, erg cm^3 s^-1
    const double l = std::log10(T);
    if (l < 4) return 0;
    auto one = [&](const Rows& r) {
      if (l >= r.lt.back()) return r.lnorm.back() + 0.5 * (l - r.lt.back());
      if (l <= r.lt.front()) return r.lnorm.front();
      return lin(r.lt, r.lnorm, l);
    };
    if (fe_h < -100) return std::pow(10.0, one(zero));
    return std::pow(10.0, (1 - w) * one(lo) + w * one(hi));
  }
  double u_of_T(double T) const {  // erg / g
    return cgs::k_B * T * (1 + 3 * X + 4 * X * xe(T)) / 4 / ((gamma - 1) * cgs::m_p);
  }
  double du_dT(double T) const {
    double d;
    const double x = xe(T, &d);
    return cgs::k_B / ((gamma - 1) * cgs::m_p) * ((1 + 3 * X + 4 * X * x) / 4 + T * X * d);
  }
  // Gamma_c / rho, erg g^-1 s^-1: n_H^2 x_e y_t Lambda / rho.
  double cool(double T) const {
    if (!(T > T_floor)) return 0;
    const double yt = 1 + (1 - X) / (4 * X);
    return nH * nH * xe(T) * yt * lambda(T) / rho();
  }
  double dTdt(double T, double heat) const { return (heat - cool(T)) / du_dT(T); }
};

Reference make_reference(double nH, double z_over_zsun) {
  Reference r;
  r.nH = nH;
  r.zero = read_rows("mzero.cie");
  if (z_over_zsun > 0) {
    r.fe_h = std::log10(z_over_zsun);
    const std::pair<const char*, double> t[] = {{"m-30.cie", -3}, {"m-20.cie", -2}, {"m-15.cie", -1.5},
                                                {"m-10.cie", -1}, {"m-05.cie", -0.5}, {"m-00.cie", 0}};
    for (int k = 0; k + 1 < 6; ++k)
      if (r.fe_h >= t[k].second && r.fe_h <= t[k + 1].second) {
        r.lo = read_rows(t[k].first);
        r.hi = read_rows(t[k + 1].first);
        r.w = (r.fe_h - t[k].second) / (t[k + 1].second - t[k].second);
      }
    EXPECT_FALSE(r.lo.lt.empty()) << "test covers -3 <= [Fe/H] <= 0 only";
  }
  return r;
}

// RK4 in T, relative steps of 1e-4, until t_end; T(t) history; stops at the floor.
struct History {
  std::vector<double> t, lnT;
  double t_floor = INFINITY;
  double at(double time) const {
    if (time >= t.back()) return std::exp(lnT.back());
    const auto k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
    const double f = (time - t[k]) / (t[k + 1] - t[k]);
    return std::exp(lnT[k] + f * (lnT[k + 1] - lnT[k]));
  }
  // The time at which the (monotonically falling) T reaches T_target.
  double time_of(double T_target) const {
    const double l = std::log(T_target);
    if (l >= lnT.front()) return t.front();
    if (l <= lnT.back()) return t.back();
    std::size_t a = 0, b = lnT.size() - 1;
    while (b - a > 1) {
      const std::size_t m = (a + b) / 2;
      (lnT[m] > l ? a : b) = m;
    }
    return t[a] + (t[b] - t[a]) * (l - lnT[a]) / (lnT[b] - lnT[a]);
  }
};
History reference_run(const Reference& r, double T0, double heat, double t_end) {
  History h;
  double t = 0, T = T0;
  h.t.push_back(0);
  h.lnT.push_back(std::log(T));
  while (t < t_end) {
    const double k1 = r.dTdt(T, heat);
    if (k1 == 0) break;
    double dt = std::min(1e-4 * T / std::abs(k1), t_end - t);
    const double k2 = r.dTdt(T + 0.5 * dt * k1, heat), k3 = r.dTdt(T + 0.5 * dt * k2, heat), k4 = r.dTdt(T + dt * k3, heat);
    double Tn = T + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (Tn <= r.T_floor) {  // reaches the floor within this step
      dt *= (T - r.T_floor) / (T - Tn);
      Tn = r.T_floor;
      h.t_floor = t + dt;
    }
    t += dt;
    T = Tn;
    h.t.push_back(t);
    h.lnT.push_back(std::log(T));
    if (T <= r.T_floor) break;
  }
  return h;
}

CoolingParams params() {
  CoolingParams p;
  p.enabled = true;
  return p;  // tables from ISPH_COOLING_DIR
}

const UnitSystem kUnits = UnitSystem::gadget(0.7);

}  // namespace

// Isochoric cooling from 1e8 K to the floor at n_H = 1e-3 and 1e-1 cm^-3, Z = 0 and 0.3 Z_sun,
// for steps from 1e-3 to 1e3 t_cool(1e8 K): T within 1% of the reference at every output time,
// monotone, never below the floor, radiated energy = u0 - u to rounding and = the reference's.
TEST(Cooling, IsochoricCoolingToTheFloor) {
  const Cooling cool(params(), kUnits, 5.0 / 3.0);
  const double t_unit = kUnits.time_s(), u_unit = kUnits.specific_energy_cgs(), rho_unit = kUnits.density_g_cm3();
  for (double nH : {1e-3, 1e-1})
    for (double zf : {0.0, 0.3}) {
      const Reference ref = make_reference(nH, zf);
      const double T0 = 1e8, u0_cgs = ref.u_of_T(T0);
      const double tcool0 = u0_cgs / ref.cool(T0);  // s
      const History H = reference_run(ref, T0, 0, 10 * tcool0);
      ASSERT_TRUE(std::isfinite(H.t_floor));
      const double rho = ref.rho() / rho_unit, Z = zf * 0.02, u0 = u0_cgs / u_unit;
      EXPECT_NEAR(cool.temperature(u0) / T0, 1.0, 1e-10);
      EXPECT_NEAR(cool.cooling_time(rho, u0, Z) * t_unit / tcool0, 1.0, 1e-9);
      for (double f : {1e-3, 1e-2, 1e-1, 1.0, 10.0, 1e3}) {
        const double dt = f * tcool0 / t_unit;
        const double t_end = std::max(1.5 * H.t_floor, 2 * f * tcool0) / t_unit;
        double u = u0, t = 0, radiated = 0, worst = 0, worst_t = 0, prevT = T0;
        int calls = 0, substeps = 0, n_steep = 0;
        while (t < t_end) {
          const auto s = cool.integrate(rho, u, Z, 0.0, dt);
          EXPECT_NEAR(s.radiated, u - s.u, 1e-12 * u0);
          EXPECT_GE(s.radiated, -1e-14 * u0);
          radiated += s.radiated;
          u = s.u;
          t += dt;
          ++calls;
          substeps += s.substeps;
          const double T = cool.temperature(u), Tr = H.at(t * t_unit);
          EXPECT_GE(T, 1e4 * (1 - 1e-9)) << "below the floor";
          EXPECT_LE(T, prevT * (1 + 1e-12)) << "not monotone";
          prevT = T;
          // T within 1% except inside the final collapse, where T falls by more than 10% within
          // +-1e-4 t_cool: there no integrator's T can be compared (1e-6 t_cool of timing error
          // is a percent of T), and instead the time at which the reference has the same T must
          // agree to 1e-4 of the collapse time.
          const bool steep = H.at(t * t_unit - 1e-4 * tcool0) > 1.1 * H.at(t * t_unit + 1e-4 * tcool0);
          if (!steep) {
            worst = std::max(worst, std::abs(T / Tr - 1));
          } else {
            ++n_steep;
            const double t_match = T <= 1e4 * (1 + 1e-9) ? std::max(H.t_floor, t * t_unit) : H.time_of(T);
            worst_t = std::max(worst_t, std::abs(t_match - t * t_unit) / H.t_floor);
          }
          EXPECT_NEAR(radiated / u0, (u0_cgs - ref.u_of_T(Tr)) / u0_cgs, 0.01) << "t = " << t * t_unit / tcool0;
        }
        EXPECT_LT(worst, 0.01) << "n_H " << nH << " Z/Zsun " << zf << " dt/t_cool " << f;
        EXPECT_LT(worst_t, 1e-4) << "n_H " << nH << " Z/Zsun " << zf << " dt/t_cool " << f;
        EXPECT_LE(n_steep, 2);
        EXPECT_NEAR(cool.temperature(u), 1e4, 1e-6 * 1e4);  // on the floor at the end
        std::printf("n_H %.0e  Z %.1f Zsun  dt/t_cool %-6g  calls %5d  substeps/call %7.2f  max |T/T_ref - 1| %.2e  "
                    "collapse outputs %d: max |t - t_ref(T)| / t_floor %.1e  (t_floor %.3f t_cool)\n",
                    nH, zf, f, calls, double(substeps) / calls, worst, n_steep, worst_t, H.t_floor / tcool0);
      }
    }
}

// The two fast paths of long steps -- the floor shortcut (cooling.floor_shortcut) and the coarser
// sub-steps of steps beyond 10 cooling times (cooling.long_step_relative_change) -- against the
// fully sub-cycled solver at eps = 0.05: dense gas from 10^5.5-10^7.5 K, steps of 1-1000 cooling
// times, no external rate and heating at 1% and 30% of the initial cooling rate. The final u
// agrees to 1% of its distance from the floor (plus 1e-9 u0), the radiated energy likewise, and
// without heating the longest steps take the shortcut (no sub-step).
TEST(Cooling, FastPathsMatchTheSubCycledSolver) {
  CoolingParams pf = params(), ps = params();
  ps.floor_shortcut = false;
  ps.long_step_relative_change = ps.max_relative_change;
  const Cooling fast(pf, kUnits, 5.0 / 3.0), slow(ps, kUnits, 5.0 / 3.0);
  const double u_unit = kUnits.specific_energy_cgs(), rho_unit = kUnits.density_g_cm3();
  int taken = 0, cases = 0, sub_slow = 0, sub_fast = 0;
  double worst = 0;
  for (double nH : {1e-2, 1.0, 10.0})
    for (double lT : {5.5, 6.5, 7.5})
      for (double zf : {0.0, 0.3}) {
        const Reference ref = make_reference(nH, zf);
        const double rho = ref.rho() / rho_unit, Z = zf * 0.02;
        const double u0 = ref.u_of_T(std::pow(10.0, lT)) / u_unit;
        const double c0 = -fast.du_dt(rho, u0, Z), tc = u0 / c0;
        for (double heat : {0.0, 0.01, 0.3})
          for (double f : {1.0, 3.0, 30.0, 1e3}) {
            const double du_ext = heat * c0, dt = f * tc;
            const auto a = fast.integrate(rho, u0, Z, du_ext, dt), b = slow.integrate(rho, u0, Z, du_ext, dt);
            ++cases;
            sub_slow += b.substeps;
            sub_fast += a.substeps;
            if (a.substeps == 0) ++taken;
            const double tol = 1e-2 * (b.u - fast.u_floor()) + 1e-9 * u0;
            worst = std::max(worst, std::abs(a.u - b.u) / (b.u - fast.u_floor() + 1e-9 * u0));
            EXPECT_NEAR(a.u, b.u, tol) << "n_H " << nH << " log T " << lT << " Z " << zf << " heat " << heat << " f " << f;
            EXPECT_NEAR(a.radiated, b.radiated, tol);
            // Without heating the floor is reached in 1-1.5 t_cool(u0) (metal-rich gas from 10^5.5 K:
            // tens of t_cool(u0), the slow last stretch above 10^4 K): a long step takes the shortcut.
            // (With heating above ~1e-3 of C(u0) an equilibrium lies just above the floor, where
            // Lambda(T) falls steeply, and the sub-cycled descent finds it: no shortcut.)
            if (f >= 1000 && heat == 0) EXPECT_EQ(a.substeps, 0) << "n_H " << nH << " log T " << lT << " f " << f;
          }
      }
  std::printf("fast paths: shortcut taken in %d of %d cases; sub-steps per case %.1f (fully sub-cycled %.1f); "
              "max |du| / (u - u_floor) %.2e\n", taken, cases, double(sub_fast) / cases, double(sub_slow) / cases, worst);
  EXPECT_GE(taken, cases / 6);
  EXPECT_LT(sub_fast, sub_slow / 2);
}

// Heating + cooling: a constant external rate equal to the cooling rate at T_eq = 10^7.8 K (a
// stable equilibrium: Lambda rises with T there) drives the gas to T_eq from above and below,
// for short and very long steps; T_eq is found here by bisection on the reference rates.
TEST(Cooling, HeatingAndCoolingEquilibrium) {
  const Cooling cool(params(), kUnits, 5.0 / 3.0);
  const double t_unit = kUnits.time_s(), u_unit = kUnits.specific_energy_cgs(), rho_unit = kUnits.density_g_cm3();
  const Reference ref = make_reference(1e-1, 0.3);
  const double heat = ref.cool(std::pow(10.0, 7.8)) * 1.03;  // erg g^-1 s^-1
  double a = 7.5, b = 8.2;  // log T: heat - cool > 0 at a, < 0 at b
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (heat - ref.cool(std::pow(10.0, m)) > 0 ? a : b) = m;
  }
  const double T_eq = std::pow(10.0, 0.5 * (a + b));
  const double rho = ref.rho() / rho_unit, Z = 0.3 * 0.02, du_ext = heat * t_unit / u_unit;
  const double t_rel = ref.u_of_T(T_eq) / heat / t_unit;  // the cooling time at T_eq, code units
  for (double T0 : {std::pow(10.0, 7.6), std::pow(10.0, 8.3)})
    for (double f : {0.1, 3.0, 1e3}) {
      double u = cool.u_from_temperature(T0), prev = T0;
      const int n = std::max(1, static_cast<int>(200 / f));
      for (int i = 0; i < n; ++i) {
        const auto s = cool.integrate(rho, u, Z, du_ext, f * t_rel);
        EXPECT_NEAR(s.radiated, u + du_ext * f * t_rel - s.u, 1e-12 * u);
        u = s.u;
        const double T = cool.temperature(u);
        // Monotone towards T_eq, never past it.
        if (T0 < T_eq) EXPECT_TRUE(T >= prev * (1 - 1e-12) && T <= T_eq * (1 + 1e-9)) << T;
        else EXPECT_TRUE(T <= prev * (1 + 1e-12) && T >= T_eq * (1 - 1e-9)) << T;
        prev = T;
      }
      EXPECT_NEAR(cool.temperature(u) / T_eq, 1.0, 2e-3) << "T0 " << T0 << " dt/t_cool " << f;
    }
  // The transient from below against the reference ODE (same heating), dt = 0.1 t_cool(T_eq).
  const History H = reference_run(ref, std::pow(10.0, 7.6), heat, 5 * t_rel * t_unit);
  double u = cool.u_from_temperature(std::pow(10.0, 7.6)), t = 0, worst = 0;
  while (t < 5 * t_rel * (1 - 1e-9)) {
    u = cool.integrate(rho, u, Z, du_ext, 0.1 * t_rel).u;
    t += 0.1 * t_rel;
    worst = std::max(worst, std::abs(cool.temperature(u) / H.at(t * t_unit) - 1));
  }
  EXPECT_LT(worst, 1e-3);
  std::printf("heating: T_eq = %.4e K, transient max |T/T_ref - 1| = %.2e\n", T_eq, worst);
}

// Heating-dominated: du_ext = 20 Gamma_c/rho at 10^6 K (shock or compression heating); the gas
// heats past 10^7 K. Against the reference for steps of 0.03 .. 3 u0 / du_ext.
TEST(Cooling, HeatingDominated) {
  const Cooling cool(params(), kUnits, 5.0 / 3.0);
  const double t_unit = kUnits.time_s(), u_unit = kUnits.specific_energy_cgs(), rho_unit = kUnits.density_g_cm3();
  const Reference ref = make_reference(1e-1, 0.3);
  const double T0 = 1e6, heat = 20 * ref.cool(T0), t_heat = ref.u_of_T(T0) / heat;  // s
  const History H = reference_run(ref, T0, heat, 10 * t_heat);
  const double rho = ref.rho() / rho_unit, Z = 0.3 * 0.02, du_ext = heat * t_unit / u_unit;
  for (double f : {0.03, 0.3, 3.0}) {
    double u = cool.u_from_temperature(T0), t = 0, worst = 0, rad = 0;
    int sub = 0, calls = 0;
    while (t < 9 * t_heat * (1 - 1e-9)) {
      const auto s = cool.integrate(rho, u, Z, du_ext, f * t_heat / t_unit);
      u = s.u, rad += s.radiated, sub += s.substeps, ++calls;
      t += f * t_heat;
      worst = std::max(worst, std::abs(cool.temperature(u) / H.at(t) - 1));
    }
    EXPECT_LT(worst, 1e-3) << "dt / t_heat " << f;
    EXPECT_GT(rad, 0);
    std::printf("heating-dominated: dt/t_heat %-5g sub-steps/call %.2f  T(9 t_heat) = %.3e K  max |T/T_ref - 1| %.2e\n",
                f, double(sub) / calls, cool.temperature(u), worst);
  }
}

// T(u) and back; mu between the ionised and neutral values; x_e of ionised gas; du/dt by hand.
TEST(Cooling, TemperatureIonisationAndRate) {
  const Cooling cool(params(), kUnits, 5.0 / 3.0);
  const Reference ref = make_reference(1e-3, 0);
  const double X = 0.76, mu_n = 4 / (1 + 3 * X), mu_i = 4 / (3 + 5 * X);
  for (double l = 2.0; l <= 9.0; l += 0.0137) {
    const double T = std::pow(10.0, l);
    const double u = cool.u_from_temperature(T);
    EXPECT_NEAR(u * kUnits.specific_energy_cgs() / ref.u_of_T(T), 1.0, 1e-12) << T;
    EXPECT_NEAR(cool.temperature(u) / T, 1.0, 1e-11) << T;
    const double mu = cool.mean_molecular_weight(u);
    EXPECT_TRUE(mu >= mu_i * (1 - 1e-12) && mu <= mu_n * (1 + 1e-12)) << T << " mu " << mu;
  }
  EXPECT_NEAR(cool.mean_molecular_weight(cool.u_from_temperature(1e7)), mu_i, 1e-12);
  EXPECT_NEAR(cool.mean_molecular_weight(cool.u_from_temperature(5e3)), mu_n, 3e-3);
  const double xe = cool.electron_abundance(cool.u_from_temperature(1e7));
  EXPECT_NEAR(xe, 1 + (1 - X) / (2 * X), 1e-12);
  EXPECT_TRUE(xe > 1.15 && xe < 1.2);
  EXPECT_LT(cool.electron_abundance(cool.u_from_temperature(1e4)), 0.01);
  // du/dt at the knot log T = 7.0 (Lambda_norm straight from the file): -n_H^2 x_e y_t Lambda / rho.
  const double T = 1e7, rho_cgs = ref.rho();
  const double expect = -ref.nH * ref.nH * xe * (1 + (1 - X) / (4 * X)) * std::pow(10.0, -23.12) / rho_cgs;
  const double got = cool.du_dt(rho_cgs / kUnits.density_g_cm3(), cool.u_from_temperature(T), 0) *
                     kUnits.specific_energy_cgs() / kUnits.time_s();
  EXPECT_NEAR(got / expect, 1.0, 1e-9);
  EXPECT_EQ(cool.du_dt(1.0, cool.u_floor(), 0), 0.0);
  EXPECT_TRUE(std::isinf(cool.cooling_time(1.0, 0.5 * cool.u_floor(), 0)));
  // Below the floor only the external rate acts, and the module never lifts u to the floor.
  const auto s = cool.integrate(1.0, 0.5 * cool.u_floor(), 0, -0.1 * cool.u_floor(), 1.0);
  EXPECT_NEAR(s.u, 0.4 * cool.u_floor(), 1e-12 * cool.u_floor());
  EXPECT_NEAR(s.radiated, 0.0, 1e-12 * cool.u_floor());
  // Metallicity policy: within_table up to Z_sun 10^0.5, clamped above.
  const auto& cf = cool.function();
  EXPECT_NEAR(cf.z_max(), 0.02 * std::pow(10.0, 0.5), 1e-15);
  EXPECT_TRUE(cf.within_table(0) && cf.within_table(0.02) && cf.within_table(cf.z_max()));
  EXPECT_FALSE(cf.within_table(0.1));
  EXPECT_FALSE(cf.within_table(-1e-3));
  EXPECT_EQ(cf.lambda_norm(1e6, 0.1), cf.lambda_norm(1e6, cf.z_max()));
  // state(): the three quantities of one T(u) solve equal the separate calls.
  for (double l = 3.5; l <= 8.5; l += 0.25)
    for (double Z : {0.0, 0.006}) {
      const double u = cool.u_from_temperature(std::pow(10.0, l)), rho = 1e-3;
      const Cooling::State st = cool.state(rho, u, Z);
      EXPECT_EQ(st.T, cool.temperature(u));
      EXPECT_EQ(st.x_e, cool.electron_abundance(u));
      EXPECT_EQ(st.t_cool, cool.cooling_time(rho, u, Z));
    }
}

TEST(Cooling, BadInput) {
  const Cooling cool(params(), kUnits, 5.0 / 3.0);
  auto message = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_NE(message([&] { cool.du_dt(1.0, 1.0, -0.01); }).find("-0.01"), std::string::npos);
  EXPECT_NE(message([&] { cool.integrate(1.0, 1.0, std::nan(""), 0, 1); }).find("nan"), std::string::npos);
  EXPECT_NE(message([&] { cool.function().lambda_norm(1e6, -1.0); }).find("metallicity"), std::string::npos);
  EXPECT_NE(message([&] { cool.integrate(0.0, 1.0, 0, 0, 1); }).find("density"), std::string::npos);
  EXPECT_NE(message([&] { cool.integrate(1.0, 1.0, 0, 0, -1); }).find("dt"), std::string::npos);
  // Tables: a missing directory, a directory without mzero.cie, a malformed row.
  const fs::path tmp = fs::temp_directory_path() / ("isph_test_cooling_" + std::to_string(::getpid()));
  fs::create_directories(tmp / "empty");
  CoolingParams p = params();
  p.tables = (tmp / "nowhere").string();
  EXPECT_NE(message([&] { Cooling c(p, kUnits, 5.0 / 3.0); }).find("nowhere"), std::string::npos);
  p.tables = (tmp / "empty").string();
  EXPECT_NE(message([&] { Cooling c(p, kUnits, 5.0 / 3.0); }).find("mzero.cie"), std::string::npos);
  fs::create_directories(tmp / "bad");
  {
    std::ifstream in(tables_dir() + "/mzero.cie");
    std::ofstream out(tmp / "bad" / "mzero.cie");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) out << (++n == 10 ? std::string("4.20\t0.5669\t1.000\tx") : line) << "\n";
  }
  p.tables = (tmp / "bad").string();
  const std::string bad = message([&] { Cooling c(p, kUnits, 5.0 / 3.0); });
  EXPECT_NE(bad.find("mzero.cie"), std::string::npos) << bad;
  EXPECT_NE(bad.find("line 10"), std::string::npos) << bad;
  // No directory at all: the message says how to give one.
  const std::string saved = tables_dir();
  ::unsetenv("ISPH_COOLING_DIR");
  const std::string none = message([&] { Cooling c(params(), kUnits, 5.0 / 3.0); });
  ::setenv("ISPH_COOLING_DIR", saved.c_str(), 1);
  EXPECT_NE(none.find("ISPH_COOLING_DIR"), std::string::npos) << none;
  fs::remove_all(tmp);
  // The [cooling] schema: ranges and the cross checks of from_config name the key.
  const std::string base = "[run]\nt_end = 1.0\n[output]\ndir = \"x\"\n[cooling]\nenabled = true\n";
  auto cfg_error = [&](const std::string& line) {
    return message([&] {
      const Config c = Config::load_string(base + line + "\n", "c.toml", run_schema());
      CoolingParams::from_config(c);
    });
  };
  EXPECT_NE(cfg_error("temperature_floor = 0.0").find("cooling.temperature_floor"), std::string::npos);
  EXPECT_NE(cfg_error("hydrogen_fraction = 1.5").find("cooling.hydrogen_fraction"), std::string::npos);
  EXPECT_NE(cfg_error("hydrogen_fraction = 0.0").find("cooling.hydrogen_fraction"), std::string::npos);
  EXPECT_NE(cfg_error("solar_metallicity = 1.0").find("cooling.solar_metallicity"), std::string::npos);
  EXPECT_NE(cfg_error("metallicity = -0.1").find("cooling.metallicity"), std::string::npos);
  EXPECT_NE(cfg_error("metallicity = 1.0").find("cooling.metallicity"), std::string::npos);
  EXPECT_NE(cfg_error("max_relative_change = 0.9").find("cooling.max_relative_change"), std::string::npos);
  const Config ok = Config::load_string(base + "metallicity = 0.006\n", "c.toml", run_schema());
  const CoolingParams q = CoolingParams::from_config(ok);
  EXPECT_TRUE(q.enabled);
  EXPECT_EQ(q.metallicity, 0.006);
  EXPECT_EQ(q.temperature_floor, 1e4);
  EXPECT_EQ(q.tables, "");
}
