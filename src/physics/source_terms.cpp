#include "physics/source_terms.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "eos/eos.hpp"

namespace isph::physics {

namespace {
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
constexpr uint8_t kHeated = 1, kConverting = 2;  // mark_ values
}

std::unique_ptr<SourceTerms> SourceTerms::from_config(const Config& cfg, const UnitSystem& units, double gamma,
                                                      kernels::KernelKind kernel, double neighbours) {
  const CoolingParams cp = CoolingParams::from_config(cfg);
  const StarFormationParams sp = StarFormationParams::from_config(cfg);
  const FeedbackParams fp = FeedbackParams::from_config(cfg);
  if (!cp.enabled && !sp.enabled && !fp.enabled) return nullptr;
  if (units.name != "gadget")
    cfg.fail(cp.enabled ? "cooling.enabled" : sp.enabled ? "star_formation.enabled" : "feedback.enabled",
             "radiative physics needs physical units: run.units = \"gadget\" (kpc/h, 1e10 Msun/h, km/s)");
  if (sp.enabled && !cp.enabled)
    cfg.fail("star_formation.enabled", "star formation needs cooling.enabled = true (its criteria use T and t_cool)");
  if (fp.enabled && !sp.enabled)
    cfg.fail("feedback.enabled", "supernova feedback needs star_formation.enabled = true (no star particle forms otherwise)");
  std::unique_ptr<SourceTerms> s(new SourceTerms(units, gamma, kernel, neighbours));
  if (cp.enabled) {
    try {
      s->cooling_ = std::make_unique<Cooling>(cp, units, gamma);
    } catch (const ConfigError&) {
      throw;
    } catch (const Error& e) {
      cfg.fail("cooling.tables", e.what());
    }
  }
  s->sf_ = sp;
  s->sf_.hydrogen_fraction = cp.hydrogen_fraction;
  s->fb_ = fp;
  return s;
}

void SourceTerms::initialise(Particles& p, bool ics_have_metallicity, double a) const {
  auto& g = p.gas;
  const std::size_t ng = p.n_gas();
  if (p.count[5] > 0 && sf_.enabled)
    throw Error("star formation with PartType5 particles in the ICs is not supported (the star range must be last)");
  const double z0 = cooling_ ? cooling_->params().metallicity : 0.0;
  for (std::size_t i = 0; i < ng; ++i) {
    if (!ics_have_metallicity) g.metallicity[i] = z0;
    if (cooling_) {
      const double u = eos::IdealGas{gamma_}.u_from_entropy(g.entropy[i], g.rho[i], a);
      g.electron_abundance[i] = cooling_->electron_abundance(u);
    }
  }
  p.set_missing_initial_masses();
}

SourceResult SourceTerms::apply(Particles& p, const SourceStep& s) {
  SourceResult out;
  heated_.clear();
  if (mark_.size() != p.n_gas()) mark_.assign(p.n_gas(), 0);
  std::vector<double> t_cool(s.gas.size(), std::numeric_limits<double>::infinity()), temp(s.gas.size(), 0.0);
  if (cooling_) cool(p, s, t_cool, temp);
  // SNIa before star formation: spawning appends to the particle arrays, which the gas tree's
  // searches must not see move (and a star formed now has no SNIa yet).
  if (fb_.enabled && fb_.snia) snia(p, s);
  if (sf_.enabled) form_stars(p, s, t_cool, temp, out);
  for (uint32_t j : heated_) mark_[j] = 0;
  for (std::size_t j : out.converted) mark_[j] = 0;
  std::sort(heated_.begin(), heated_.end());
  out.heated = heated_;
  return out;
}

// Step 1: Q_R of eq. (21) over each active particle's step at its end-of-step density
// (implicit, Cooling::integrate); the hydro part was integrated by the kicks (du_ext = 0).
void SourceTerms::cool(Particles& p, const SourceStep& s, std::vector<double>& t_cool, std::vector<double>& temp) {
  auto& g = p.gas;
  const eos::IdealGas gas{gamma_};
  const double a = s.a, a3 = a * a * a;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(s.gas.size());
  std::vector<double> rad(s.gas.size());
  std::size_t clamped = 0;
  const CoolingFunction& table = cooling_->function();
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : clamped)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    const uint32_t i = s.gas[static_cast<std::size_t>(k)];
    const double rho_c = g.rho[i], rho = rho_c / a3, Z = g.metallicity[i];
    if (!table.within_table(Z)) ++clamped;
    const double u0 = gas.u_from_entropy(g.entropy[i], rho_c, a);
    const Cooling::Step st = cooling_->integrate(rho, u0, Z, 0.0, s.gas_dt[static_cast<std::size_t>(k)]);
    rad[static_cast<std::size_t>(k)] = p.mass[i] * (u0 - st.u);
    const double A = gas.entropy_from_u(st.u, rho_c, a);
    g.entropy[i] = A;
    g.entropy_pred[i] = A;
    g.pressure[i] = gas.pressure(A, rho_c);
    g.sound_speed[i] = gas.sound_speed(g.pressure[i], rho_c, a);
    const Cooling::State cs = cooling_->state(rho, st.u, Z);  // one T(u) solve
    g.electron_abundance[i] = cs.x_e;
    temp[static_cast<std::size_t>(k)] = cs.T;
    t_cool[static_cast<std::size_t>(k)] = cs.t_cool;
  }
  double sum = 0;  // in index order: the same for any thread count
  for (double r : rad) sum += r;
  budget_.radiated += sum;
  z_clamped_ += clamped;
}

// Step 2 (and the SNII of step 3): KWH criteria and SH03 eq. (39) per active particle in
// parallel; the spawning and the feedback serially in index order.
void SourceTerms::form_stars(Particles& p, const SourceStep& s, const std::vector<double>& t_cool,
                             const std::vector<double>& temp, SourceResult& out) {
  auto& g = p.gas;
  const double a = s.a, a3 = a * a * a, t_unit = units_.time_s();
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(s.gas.size());
  std::vector<SpawnDecision> dec(s.gas.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const uint32_t i = s.gas[kk];
    StarFormationGas sg;
    sg.density_cgs = g.rho[i] / a3 * units_.density_g_cm3();
    sg.div_v = g.div_v[i];
    sg.temperature_K = temp[kk];
    sg.t_cool_s = t_cool[kk] * t_unit;
    sg.comoving = s.comoving;
    sg.mean_baryon_density_cgs = s.mean_baryon_density_cgs;
    const StarFormationCriteria c = star_formation_criteria(sg, sf_);
    if (!c.eligible() || p.mass[i] <= 0) {
      g.sfr[i] = 0;
      continue;
    }
    const double t_dyn = c.t_dyn_s / t_unit;
    g.sfr[i] = sf_.efficiency * p.mass[i] / t_dyn;
    const double u = counter_uniform(sf_.seed, p.id[i], s.tick, 0);
    dec[kk] = star_formation_decision(p.mass[i], g.initial_mass[i], s.gas_dt[kk], t_dyn, sf_, u);
  }
  const double msun = cgs::Msun / units_.mass_g;
  // Particles converted whole this step receive no feedback (they become stars).
  for (std::size_t k = 0; k < s.gas.size(); ++k)
    if (dec[k].spawn && dec[k].whole_conversion) mark_[s.gas[k]] = kConverting;
  for (std::size_t k = 0; k < s.gas.size(); ++k) {
    if (!dec[k].spawn) continue;
    const uint32_t i = s.gas[k];
    const double z = g.metallicity[i];
    const double m_star = dec[k].whole_conversion ? p.mass[i] : dec[k].star_mass;
    std::size_t star = kNone;
    if (dec[k].whole_conversion) {
      out.converted.push_back(i);
      out.converted_stamp.push_back(s.formation_stamp);
      out.converted_initial_mass.push_back(m_star);
    } else {
      const ParticleMoves mv = p.spawn_star(i, m_star, s.formation_stamp);
      star = mv.created.at(0);
      out.spawned.push_back(static_cast<uint32_t>(star));
      out.spawned_parent.push_back(i);
    }
    budget_.stellar_mass_formed += m_star;
    budget_.thermal_to_stars += m_star * eos::IdealGas{gamma_}.u_from_entropy(g.entropy_pred[i], g.rho[i], a);
      budget_.stars_formed += 1;
    if (!fb_.enabled) continue;
    // SNII at once (instantaneous recycling): energy, R m_* of gas and its metals to the parent's
    // neighbours; a converted parent gives, the others (and a parent that stays gas) receive.
    const SupernovaRelease r = snii_release(fb_, m_star / msun, z);
    const double energy = r.energy_erg / units_.energy_erg(), mass = r.mass_msun * msun,
                 metals = r.metal_mass_msun * msun;
    const int list = s.list_of[i];
    if (list < 0) throw Error("star formation: the parent gas particle has no neighbour list this step");
    const Vec3 xs = p.pos(i), vs = p.vel(i);
    if (!distribute(p, xs, vs, g.h[i], s.lists->of(static_cast<std::size_t>(list)), energy, mass, metals, a))
      continue;  // no gas neighbour: nothing returned
    if (star != kNone) p.mass[star] -= mass;
    else p.mass[i] -= mass;  // the particle becomes a star of the rest (converted by the driver)
    budget_.metals_produced += metals - z * mass;
  }
}

// Step 3 for the active stars: the SNIa of their population over the step just ended (the exact
// integral of the delay-time distribution), to the gas around them.
void SourceTerms::snia(Particles& p, const SourceStep& s) {
  const std::size_t o4 = p.offset(static_cast<int>(PartType::Star));
  const double msun = cgs::Msun / units_.mass_g, gyr = cgs::Gyr / units_.time_s();
  const double support = kernels::with_kernel(kernel_, [](auto k) { return decltype(k)::zeta; });
  for (std::size_t k = 0; k < s.stars.size(); ++k) {
    const std::size_t i = s.stars[k], ks = i - o4;
    const double age1 = s.age_since(p.stars.formation_time[ks]), age0 = std::max(0.0, age1 - s.star_dt[k]);
    const SupernovaRelease r = snia_release(fb_, p.stars.initial_mass[ks] / msun, age0 / gyr, age1 / gyr);
    if (!(r.number > 0) || p.n_gas() == 0) continue;
    // The N_nn nearest gas particles, about: the radius doubles from the star's softening until
    // it holds N_nn of them; h = radius / zeta.
    double rad = std::max(p.softening[i], 1e-30);
    for (int it = 0; it < 60; ++it) {
      found_.clear();
      s.gas_tree->query_radius(p.pos(i), rad, found_);
      if (static_cast<double>(found_.size()) >= neighbours_) break;
      rad *= 1.26;
    }
    if (found_.empty()) continue;
    std::sort(found_.begin(), found_.end());  // index order: deterministic sums
    if (s.predict) s.predict(found_);         // their state at now (u, rho, velocities)
    const double mass = std::min(r.mass_msun * msun, 0.5 * p.mass[i]), metals = mass;
    const double energy = r.energy_erg / units_.energy_erg();
    if (!distribute(p, p.pos(i), p.vel(i), rad / support, found_, energy, mass, metals, s.a)) continue;
    p.mass[i] -= mass;
    budget_.metals_produced += metals - p.stars.metallicity[ks] * mass;
  }
}

// Kernel-weighted deposit (physics/feedback: feedback_weights) of energy, mass and metals at x
// (the source moving with velocity v). Momentum is conserved: the mass arrives with the source's
// velocity; the kinetic energy this inelastic mixing loses is thermalised, so that kinetic +
// thermal energy rise by exactly `energy` (the potential energy of the moved mass is not
// followed). A: from the new u at the particle's predicted density (eos::IdealGas).
bool SourceTerms::distribute(Particles& p, const Vec3& x, const Vec3& v, double h, std::span<const uint32_t> nb,
                             double energy, double mass, double metals, double a) {
  auto& g = p.gas;
  const eos::IdealGas gas{gamma_};
  m_.clear();
  r_.clear();
  for (uint32_t j : nb) {
    m_.push_back(mark_[j] == kConverting ? 0.0 : p.mass[j]);
    r_.push_back(norm(p.box.separation(p.pos(j), x)));
  }
  w_.assign(nb.size(), 0.0);
  if (nb.empty()) return false;
  feedback_weights(kernel_, m_, r_, h, w_);
  // A converting particle (mass weight 0) may only have been the nearest-neighbour fallback.
  double wsum = 0;
  for (std::size_t q = 0; q < nb.size(); ++q) wsum += mark_[nb[q]] == kConverting ? 0.0 : w_[q];
  if (!(wsum > 0)) return false;
  for (double& w : w_) w /= wsum;
  for (std::size_t q = 0; q < nb.size(); ++q) {
    const uint32_t j = nb[q];
    const double w = w_[q];
    if (mark_[j] == kConverting || w <= 0) continue;
    const double m0 = p.mass[j], dm = w * mass, m1 = m0 + dm;
    const Vec3 vp{g.vpx[j], g.vpy[j], g.vpz[j]};
    const Vec3 vp1 = (vp * m0 + v * dm) * (1.0 / m1);
    const double ke_loss = 0.5 * m0 * dot(vp, vp) + 0.5 * dm * dot(v, v) - 0.5 * m1 * dot(vp1, vp1);
    const double u0 = gas.u_from_entropy(g.entropy_pred[j], g.rho[j], a);
    const double u1 = (m0 * u0 + w * energy + ke_loss) / m1;
    // The half-kicked velocity and entropy move with the predicted ones (same shifts).
    const Vec3 vh{p.vx[j], p.vy[j], p.vz[j]};
    const Vec3 vh1 = (vh * m0 + v * dm) * (1.0 / m1);
    p.vx[j] = vh1.x, p.vy[j] = vh1.y, p.vz[j] = vh1.z;
    g.vpx[j] = vp1.x, g.vpy[j] = vp1.y, g.vpz[j] = vp1.z;
    const double A1 = gas.entropy_from_u(u1, g.rho[j], a);
    g.entropy[j] += A1 - g.entropy_pred[j];
    g.entropy_pred[j] = A1;
    g.pressure[j] = gas.pressure(A1, g.rho[j]);
    g.sound_speed[j] = gas.sound_speed(g.pressure[j], g.rho[j], a);
    // The signal velocity of the next time step (hydro_timestep) sees the new sound speed; the
    // driver shortens the steps of heated inactive particles (SourceResult::heated).
    g.v_sig[j] = std::max(g.v_sig[j], 2.0 * g.sound_speed[j]);
    if (mark_[j] == 0) {
      mark_[j] = kHeated;
      heated_.push_back(j);
    }
    g.metallicity[j] = (g.metallicity[j] * m0 + w * metals) / m1;
    p.mass[j] = m1;
    budget_.feedback += w * energy;
  }
  return true;
}

}  // namespace isph::physics
