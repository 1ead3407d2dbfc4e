#include "physics/cooling/cooling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"

namespace isph::physics {

CoolingParams CoolingParams::from_config(const Config& cfg) {
  CoolingParams p;
  p.enabled = cfg.get_bool("cooling.enabled");
  p.tables = cfg.get_string("cooling.tables");
  p.temperature_floor = cfg.get_float("cooling.temperature_floor");
  p.hydrogen_fraction = cfg.get_float("cooling.hydrogen_fraction");
  p.solar_metallicity = cfg.get_float("cooling.solar_metallicity");
  p.metallicity = cfg.get_float("cooling.metallicity");
  p.max_relative_change = cfg.get_float("cooling.max_relative_change");
  p.floor_shortcut = cfg.get_bool("cooling.floor_shortcut");
  p.long_step_relative_change = cfg.get_float("cooling.long_step_relative_change");
  // The schema's ranges are inclusive; these two ends are not mass fractions the tables can use.
  if (!(p.solar_metallicity < 1)) cfg.fail("cooling.solar_metallicity", "must be < 1");
  if (!(p.metallicity < 1)) cfg.fail("cooling.metallicity", "must be < 1");
  return p;
}

namespace {

void check_params(const CoolingParams& p) {
  auto bad = [](const std::string& key, double v, const std::string& range) {
    throw Error("cooling: " + key + " = " + std::to_string(v) + " is out of range (" + range + ")");
  };
  if (!(p.temperature_floor > 0) || !std::isfinite(p.temperature_floor)) bad("temperature_floor", p.temperature_floor, "> 0 K");
  if (!(p.hydrogen_fraction > 0 && p.hydrogen_fraction <= 1)) bad("hydrogen_fraction", p.hydrogen_fraction, "0 < X <= 1");
  if (!(p.solar_metallicity > 0 && p.solar_metallicity < 1)) bad("solar_metallicity", p.solar_metallicity, "0 < Z_sun < 1");
  if (!(p.metallicity >= 0 && p.metallicity < 1)) bad("metallicity", p.metallicity, "0 <= Z < 1");
  if (!(p.max_relative_change > 0 && p.max_relative_change <= 0.5))
    bad("max_relative_change", p.max_relative_change, "0 < eps <= 0.5");
  if (!(p.long_step_relative_change >= p.max_relative_change && p.long_step_relative_change <= 0.5))
    bad("long_step_relative_change", p.long_step_relative_change, "max_relative_change <= eps <= 0.5");
}

}  // namespace

Cooling::Cooling(const CoolingParams& par, const UnitSystem& units, double gamma)
    : par_((check_params(par), par)),
      table_(cooling_tables_dir(par.tables), par.solar_metallicity),
      gamma_(gamma) {
  if (!(gamma > 1)) throw Error("cooling: the adiabatic index gamma must exceed 1, got " + std::to_string(gamma));
  const double X = par_.hydrogen_fraction;
  xe_full_ = 1 + (1 - X) / (2 * X);
  yt_ = 1 + (1 - X) / (4 * X);
  mu_ionised_ = 4.0 / (1 + 3 * X + 4 * X * xe_full_);  // = 4 / (3 + 5 X)
  u_to_theta_ = (gamma - 1) * cgs::m_p * units.specific_energy_cgs() / cgs::k_B;
  rate_factor_ = (X / cgs::m_p) * (X / cgs::m_p) * yt_ * units.density_g_cm3() * units.time_s() /
                 units.specific_energy_cgs();
  const CieTable& z = table_.primordial();
  t_full_ = std::pow(10.0, z.log_t.back());
  for (std::size_t k = z.log_t.size(); k-- > 0;) {
    if (z.ne_nh[k] < z.ne_nh.back()) break;
    t_full_ = std::pow(10.0, z.log_t[k]);
  }
  theta_knot_.resize(z.log_t.size());
  for (std::size_t k = 0; k < z.log_t.size(); ++k) {
    const double T = std::pow(10.0, z.log_t[k]);
    theta_knot_[k] = T * (1 + 3 * X + 4 * X * x_e(T)) / 4;
    if (k > 0 && !(theta_knot_[k] > theta_knot_[k - 1]))
      throw InputError(z.file, "log(T) = " + std::to_string(z.log_t[k]),
                       "T / mu(T) is not increasing: the ionisation column ne/nH decreases too fast");
  }
  log_theta_knot_.resize(theta_knot_.size());
  for (std::size_t k = 0; k < theta_knot_.size(); ++k) log_theta_knot_[k] = std::log10(theta_knot_[k]);
  u_floor_ = u_from_temperature(par_.temperature_floor);
}

double Cooling::x_e(double T) const { return xe_full_ * table_.electron_fraction(T); }

// T / mu(T) = theta = (gamma - 1) m_p u / k_B, T / mu = T (1 + 3 X + 4 X x_e(T)) / 4 increasing in
// T: above t_full_ mu is the ionised one; below the first knot x_e is the first row's; between
// knots x_e is linear in log T and Newton on log T converges in a few iterations.
double Cooling::temperature(double u) const { return u > 0 ? solve_temperature(u, true).T : 0.0; }

Cooling::TLog Cooling::solve_temperature(double u, bool want_T) const {
  const double theta = u_to_theta_ * u;
  const double T_ion = theta * mu_ionised_;
  if (T_ion >= t_full_) return {T_ion, std::log10(T_ion)};
  const double X = par_.hydrogen_fraction;
  const CieTable& z = table_.primordial();
  if (theta <= theta_knot_.front()) {
    const double T = theta * 4 / (1 + 3 * X + 4 * X * xe_full_ * z.ne_nh.front() / z.ne_nh.back());
    return {T, std::log10(T)};
  }
  const std::size_t k = std::min<std::size_t>(
      static_cast<std::size_t>(std::upper_bound(theta_knot_.begin(), theta_knot_.end(), theta) - theta_knot_.begin()) - 1,
      theta_knot_.size() - 2);
  const double l0 = z.log_t[k], l1 = z.log_t[k + 1];
  const double c = 4 * X * xe_full_ / z.ne_nh.back();
  const double e0 = z.ne_nh[k], slope = (z.ne_nh[k + 1] - z.ne_nh[k]) / (l1 - l0);
  const double target = std::log10(theta);
  // phi(l) = l + log10((1 + 3 X + c e(l)) / 4) - log10(theta), increasing in l.
  double l = l0 + (l1 - l0) * (target - log_theta_knot_[k]) / (log_theta_knot_[k + 1] - log_theta_knot_[k]);
  // Newton converges quadratically (phi'' is small: m varies by < 2x over an interval), so once
  // a correction is below 1e-7 the error left is ~1e-14: one log10 per iteration saved.
  for (int it = 0; it < 30; ++it) {
    const double m = 1 + 3 * X + c * (e0 + slope * (l - l0));
    const double phi = l + std::log10(m / 4) - target;
    const double dphi = 1 + c * slope / (m * std::numbers::ln10);
    const double dl = phi / dphi;
    l = std::clamp(l - dl, l0, l1);
    if (std::abs(dl) < 1e-7) break;
  }
  return {want_T ? std::pow(10.0, l) : 0.0, l};
}

double Cooling::mean_molecular_weight(double u) const {
  const double T = temperature(u);
  return 4.0 / (1 + 3 * par_.hydrogen_fraction + 4 * par_.hydrogen_fraction * x_e(T));
}

double Cooling::electron_abundance(double u) const { return x_e(temperature(u)); }

double Cooling::u_from_temperature(double T) const {
  const double mu = 4.0 / (1 + 3 * par_.hydrogen_fraction + 4 * par_.hydrogen_fraction * x_e(T));
  return T / mu / u_to_theta_;
}

double Cooling::cooling_rate(double rho, double u, const MetalWeights& mw) const {
  if (!(u > u_floor_)) return 0.0;
  // From log10 T of the T(u) solve: no second log per table (the solver's inner loop).
  const double lt = solve_temperature(u, false).lt;
  return rate_factor_ * rho * xe_full_ * table_.electron_fraction_lt(lt) * table_.lambda_norm_lt(lt, mw);
}

double Cooling::du_dt(double rho, double u, double Z) const { return -cooling_rate(rho, u, table_.metal_weights(Z)); }

Cooling::State Cooling::state(double rho, double u, double Z) const {
  State s;
  s.T = temperature(u);
  s.x_e = x_e(s.T);
  const double c = cooling_rate(rho, u, table_.metal_weights(Z));  // the rate exactly as the solver sees it
  s.t_cool = c > 0 ? u / c : std::numeric_limits<double>::infinity();
  return s;
}

double Cooling::cooling_time(double rho, double u, double Z) const {
  const double c = cooling_rate(rho, u, table_.metal_weights(Z));
  return c > 0 ? u / c : std::numeric_limits<double>::infinity();
}

double Cooling::time_to_floor(double rho, double u0, const MetalWeights& mw, double du_ext, double limit) const {
  constexpr double q = 0.9;
  const double inf = std::numeric_limits<double>::infinity();
  double u = u0, g = 1.0 / (cooling_rate(rho, u, mw) - du_ext), t = 0;
  if (!(g > 0)) return inf;
  while (u > u_floor_) {
    const double un = std::max(q * u, u_floor_);
    // At the floor itself C = 0: the rate just above it is the path's last one.
    const double c = cooling_rate(rho, un > u_floor_ ? un : u_floor_ * (1 + 1e-12), mw) - du_ext;
    if (!(c > 0)) return inf;  // heating balances cooling somewhere on the way: an equilibrium
    const double gn = 1.0 / c;
    t += 0.5 * (g + gn) * (u - un);
    if (t > limit) return inf;
    u = un, g = gn;
  }
  return t;
}

// The step solver. du/dt = F(u) = du_ext - C(u), C = Gamma_c / rho >= 0, at fixed rho and Z: an
// autonomous scalar ODE, so the exact solution is monotone and never crosses an equilibrium
// F = 0. It is stiff where t_cool << dt (dense gas, the thermal-instability collapse near 10^5 K).
// Choice: sub-steps h <= eps u / |F(u)| (eps = max_relative_change, default 0.05; where du_ext
// dominates, h <= u / (2 |F|) with h C <= eps u), each the
// trapezoidal rule u1 = u0 + h (F(u0) + F(u1)) / 2 (second order, so 1% accuracy with a few
// hundred sub-steps for a whole 10^8 K -> floor collapse), solved by secant iteration restricted
// to the interval the exact solution can reach (u0 .. the floor, or u0 .. u0 + h du_ext when
// heating), with a bracketed secant/bisection fallback. Where the trapezoidal root would cross
// an equilibrium or the floor (h >> the local relaxation time: its amplification factor tends to
// -1 there, it oscillates) the sub-step is backward Euler instead, which is L-stable and whose
// root always lies on the monotone side (u1 - u0 = h F(u1) has the sign of F(u1)). So a step far
// longer than t_cool costs a few sub-steps and lands on the floor or on the equilibrium; the
// common case (t_cool >> dt) is one sub-step of 2-3 Lambda evaluations. Townsend's (2009) exact
// integration was not chosen: the metallicity mixing (linear in Z below [Fe/H] = -3), mu(T) and
// the external rate break its piecewise power law. GADGET-2/3 use one backward-Euler step (first
// order); the trapezoidal sub-steps keep the collapse time right for every dt.
Cooling::Step Cooling::integrate(double rho, double u0, double Z, double du_ext, double dt) const {
  if (!(rho > 0) || !std::isfinite(rho)) throw Error("cooling: density rho = " + std::to_string(rho) + " must be positive");
  if (!std::isfinite(u0)) throw Error("cooling: internal energy u = " + std::to_string(u0) + " is not finite");
  if (!std::isfinite(du_ext)) throw Error("cooling: external rate du/dt = " + std::to_string(du_ext) + " is not finite");
  if (!(dt >= 0) || !std::isfinite(dt)) throw Error("cooling: time step dt = " + std::to_string(dt) + " must be >= 0");
  const MetalWeights mw = table_.metal_weights(Z);
  auto F = [&](double u) { return du_ext - cooling_rate(rho, u, mw); };

  double u = u0, t = 0;
  int n = 0;
  double F0 = F(u);
  // Steps longer than 10 initial cooling times (cooling.long_step_relative_change): the gas
  // cools onto the slow stretch just above the floor (Lambda falls steeply towards 10^4 K) long
  // before the step ends, and where on it it ends hardly depends on the arrival time, so the
  // descent down to 2 u_floor takes coarser sub-steps (the slow stretch itself keeps eps). In the
  // star-forming gas of the radiative zooms these calls (20-100 sub-steps each at eps = 0.05)
  // were most of the source terms' cost (docs/BENCHMARKS.md).
  const bool long_step = F0 < 0 && dt * -F0 > 10 * std::abs(u0);
  // The floor shortcut (cooling.floor_shortcut): gas that cools to the floor in well under the
  // step lands there whatever the path, so the path (~100 sub-steps for 10^7 K -> 10^4 K in dense
  // gas, the bulk of the source terms' cost in star-forming zooms) need not be resolved. Only
  // for du_ext >= 0, where the floor holds the gas (below it a negative du_ext would act alone
  // for the rest of the step, which needs the arrival time), and only if the estimate of the
  // arrival time is at most half the step, so that the quadrature's error cannot matter.
  if (par_.floor_shortcut && F0 < 0 && du_ext >= 0 && u0 > u_floor_ && dt * -F0 > u0 &&
      time_to_floor(rho, u0, mw, du_ext, 0.5 * dt) <= 0.5 * dt)
    return {u_floor_, u0 + du_ext * dt - u_floor_, 0};
  while (t < dt) {
    if (F0 == 0) break;  // equilibrium (or at/below the floor without external rate)
    const double rem = dt - t;
    if (u <= u_floor_ && F0 < 0) {  // below the floor C = 0: only the (negative) external rate acts
      u += du_ext * rem;
      t = dt;
      break;
    }
    const bool last_resort = n >= 10000;
    const double eps = long_step && u > 2 * u_floor_ ? par_.long_step_relative_change : par_.max_relative_change;
    // Sub-step: relative change of u <= eps; or, where the external rate dominates, relative
    // change <= 1/2 with the cooling removing <= eps u (the trapezoidal rule integrates the
    // constant du_ext exactly; its error comes from the variation of C only).
    const double C0 = du_ext - F0, au = std::abs(u), aF = std::abs(F0);
    const double h_rel = eps * au / aF, h_ext = C0 > 0 ? std::min(0.5 * au / aF, eps * au / C0) : 0.5 * au / aF;
    double h = last_resort ? rem : std::min(rem, std::max(h_rel, h_ext));
    if (!(h > 0)) h = rem;
    if (t + h >= dt || dt - (t + h) < 1e-12 * dt) h = rem;
    // The interval the exact solution can reach over h: cooling down to the floor (further only
    // by a negative external rate, which acts alone below it), heating up to u + h du_ext.
    const double B = F0 < 0 ? (du_ext >= 0 ? u_floor_ : u_floor_ + h * du_ext) : u + h * du_ext;
    const double tol = 1e-13 * std::max(std::abs(u), u_floor_);

    // Solves v - u - h (w0 F0 + w1 F(v)) = 0 for v between u and B; returns false if no root
    // there. Secant from the explicit-Euler guess, then a bracketed secant/bisection.
    double v = u, Fv = F0;
    auto solve = [&](double w0, double w1) -> bool {
      const double lo = std::min(u, B), hi = std::max(u, B);
      auto res = [&](double x, double& Fx) {
        Fx = F(x);
        return x - u - h * (w0 * F0 + w1 * Fx);
      };
      double xa = u, ra = -h * F0;  // residual at u (both schemes: w0 + w1 = 1)
      double x = std::clamp(u + h * F0, lo, hi), Fx;
      double r = res(x, Fx);
      double xp = xa, rp = ra;
      for (int it = 0; it < 6; ++it) {  // unbracketed secant, kept inside [lo, hi]
        if (r == 0 || rp == r) break;
        const double s = x - r * (x - xp) / (r - rp);
        if (!(s >= lo && s <= hi)) break;
        if (std::abs(s - x) <= tol) {
          v = x, Fv = Fx;
          return true;
        }
        xp = x, rp = r;
        x = s;
        r = res(x, Fx);
      }
      if (r == 0) {
        v = x, Fv = Fx;
        return true;
      }
      // Bracketed: the sign change between u and B.
      double FB;
      const double rB = res(B, FB);
      if ((rB > 0) == (ra > 0) && rB != 0) return false;  // no root between u and B
      double a = xa, fa = ra, Fa = F0, b = B, fb = rB;
      if (rB == 0) {
        v = B, Fv = FB;
        return true;
      }
      if (x > lo && x < hi) {  // narrow with the last secant iterate
        if ((r > 0) == (ra > 0)) a = x, fa = r, Fa = Fx;
        else b = x, fb = r;
      }
      for (int it = 0; it < 200 && std::abs(b - a) > tol; ++it) {
        double s = b - fb * (b - a) / (fb - fa);
        if (!(s > std::min(a, b) && s < std::max(a, b)) || it % 3 == 2) s = 0.5 * (a + b);
        double Fs;
        const double rs = res(s, Fs);
        if (rs == 0) {
          a = s, Fa = Fs;
          break;
        }
        if ((rs > 0) == (fa > 0)) a = s, fa = rs, Fa = Fs;
        else b = s, fb = rs;
      }
      v = a, Fv = Fa;  // the end on u's side of the root, within tol of it: never past it
      return true;
    };
    bool ok = !last_resort && solve(0.5, 0.5);
    // Trapezoidal root past an equilibrium or the floor: backward Euler (always has a root).
    if (ok && F0 != 0 && Fv != 0 && (Fv > 0) != (F0 > 0)) ok = false;
    if (!ok && !solve(0.0, 1.0)) v = B, Fv = F(B);  // (cannot happen: BE has a root in [u, B])
    u = v;
    F0 = Fv;
    t += h;
    ++n;
  }
  return {u, u0 + du_ext * dt - u, n};
}

}  // namespace isph::physics
