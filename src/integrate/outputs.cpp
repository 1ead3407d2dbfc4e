// Outputs of a run: energy.csv rows, snapshots, the progress log.

#include <spdlog/spdlog.h>

#include <cmath>

#include "eos/eos.hpp"
#include "integrate/simulation.hpp"

namespace isph::integrate {

double Simulation::self_gravity_energy() const {
  // 1/2 sum m_i Phi_i from a fresh evaluation at the current (synchronised) positions of all
  // particles: inactive particles' stored potentials are from their last force step.
  if (!grav_) return 0;
  std::vector<uint32_t> all(p_.size());
  std::vector<double> aold(p_.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    all[i] = static_cast<uint32_t>(i);
    aold[i] = norm(p_.acc(i));
  }
  std::vector<Vec3> acc(all.size());
  std::vector<double> phi(all.size());
  grav_->compute(p_.x.data(), p_.y.data(), p_.z.data(), p_.mass.data(), p_.softening.data(),
                 p_.size(), all, aold.data(), acc.data(), phi.data());
  double e = 0;
  for (std::size_t i = 0; i < all.size(); ++i) e += 0.5 * p_.mass[i] * phi[i];
  return e;
}

EnergyRow Simulation::energy() const {
  EnergyRow r;
  r.time = time();
  const std::size_t ng = p_.n_gas();
  const auto& g = p_.gas;
  // Comoving: peculiar velocities w / a and the physical u of A at rho_c (eos::IdealGas).
  const eos::IdealGas gas{hp_.gamma};
  const double a = a_at(static_cast<double>(ti_current_)), ainv = 1.0 / a;
  double ek = 0, eth = 0, ep = 0, px = 0, py = 0, pz = 0, lx = 0, ly = 0, lz = 0;
#pragma omp parallel for reduction(+ : ek, eth, ep, px, py, pz, lx, ly, lz) schedule(static)
  for (std::size_t i = 0; i < p_.size(); ++i) {
    Vec3 v = p_.vel(i);
    if (i < ng) {
      v = {g.vpx[i], g.vpy[i], g.vpz[i]};
      eth += p_.mass[i] * gas.u_from_entropy(g.entropy_pred[i], g.rho[i], a);
    } else if (p_.ti_begin[i] != ti_current_) {
      // Mid-step: velocity at the current time from the half-kicked one (gas: vp, set by the
      // drift). A particle starting a step now has its full velocity (no opening kick yet).
      v += p_.acc(i) * kick_factor(0.5 * static_cast<double>(p_.ti_begin[i] + p_.ti_end[i]),
                                   static_cast<double>(ti_current_));
    }
    v = v * ainv;
    const double m = p_.mass[i];
    ek += 0.5 * m * dot(v, v);
    if (pot_.active()) ep += m * pot_.phi(p_.pos(i));
    px += m * v.x;
    py += m * v.y;
    pz += m * v.z;
    const Vec3 l = cross(p_.pos(i), v) * m;
    lx += l.x;
    ly += l.y;
    lz += l.z;
  }
  r.kinetic = ek;
  r.thermal = eth;
  r.potential = ep + self_gravity_energy();
  r.momentum = {px, py, pz};
  r.angular_momentum = {lx, ly, lz};
  if (sources_) {
    r.radiated = sources_->budget().radiated;
    r.feedback = sources_->budget().feedback;
    r.thermal_to_stars = sources_->budget().thermal_to_stars;
  }
  return r;
}

void Simulation::write_snapshot(int index) {
  predict_all_gas();  // every field at the snapshot time (restarts read them as they are)
  grav_rebuild_ = true;  // a restart from this snapshot starts with a fresh gravity tree
  // ... and gas tree: with drift on demand the leaves a search reaches (hence the intervals each
  // particle is drifted over, and the rounding of its position) depend on the tree.
  gas_tree_valid_ = false;
  const auto t = phases_.scope("snapshots");
  SnapshotMeta meta;
  meta.time = time();
  if (cosmo_) {
    meta.comoving = true;
    meta.redshift = 1.0 / meta.time - 1.0;
    meta.omega0 = cosmo_->params().omega_m;
    meta.omega_lambda = cosmo_->params().omega_lambda;
  }
  meta.units = units_;
  meta.hubble_param = units_.hubble;
  meta.used_parameters = cfg_.to_toml();
  meta.step = step_;
  meta.last_reorder_step = last_reorder_step_;
  meta.ti_current = ti_current_;
  meta.dt_max = timeline_.dt_max;
  meta.max_bins = timeline_.max_bins;
  meta.t_begin = timeline_.t_begin;
  meta.gamma = hp_.gamma;
  if (sources_) {
    meta.flag_cooling = sources_->cooling();
    meta.flag_sfr = sources_->star_formation();
    meta.flag_metals = true;
    meta.flag_feedback = sources_->feedback();
    const physics::SourceBudget& b = sources_->budget();
    meta.radiated_energy = b.radiated;
    meta.feedback_energy = b.feedback;
    meta.metals_produced = b.metals_produced;
    meta.stellar_mass_formed = b.stellar_mass_formed;
    meta.stars_formed = b.stars_formed;
    meta.thermal_to_stars = b.thermal_to_stars;
  }
  p_.time = meta.time;
  const std::string path = snapshot_path(index);
  isph::write_snapshot(path, p_, meta);
  log_->info("wrote {} (t = {:.6g})", path, meta.time);
}

void Simulation::maybe_outputs(bool force_row) {
  const double t = tau();  // energy_interval is in timeline units (ln a when comoving)
  const bool at_end = ti_current_ >= timeline_.ti_end;
  // A row at every energy_interval (0: every step; < 0, the default: at every synchronisation
  // point, where every particle is active and the O(N) prediction of the gas costs nothing
  // extra) and always one at t_end (the final budgets).
  const bool due = energy_interval_ == 0 ||
                   (energy_interval_ < 0 ? active_all_.size() >= p_.size()
                                         : t >= next_energy_time_ - 1e-12 * std::max(1.0, std::abs(t)));
  if (due || force_row || at_end) {
    predict_all_gas();
    const auto et = phases_.scope("energy log");
    energy_.write(energy());
    if (energy_interval_ > 0)
      while (next_energy_time_ <= t + 1e-12 * std::max(1.0, std::abs(t))) next_energy_time_ += energy_interval_;
  }
  if (snap_ticks_ > 0 && ti_current_ % snap_ticks_ == 0 && !at_end)
    write_snapshot(static_cast<int>(ti_current_ / snap_ticks_));
  if (at_end) {
    const int idx = snap_ticks_ > 0 ? static_cast<int>((ti_current_ + snap_ticks_ - 1) / snap_ticks_) : 0;
    write_snapshot(idx);
  }
}

void Simulation::log_progress(std::size_t n_active, double dt) {
  const double t = tau(), t_end = timeline_.time_of(timeline_.ti_end);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  const double frac = (t - t_wall_start_sim_) / std::max(1e-300, t_end - t_wall_start_sim_);
  const double eta = frac > 0 ? wall * (1 - frac) / frac : 0;
  if (cosmo_)
    log_->info("step {:>7} a = {:<10.6g} z = {:<9.4g} dln a = {:<11.4g} active {:>9}/{:<9} ETA {:.0f}:{:02.0f}",
                 step_, std::exp(t), 1.0 / std::exp(t) - 1.0, dt, n_active, p_.size(), std::floor(eta / 60),
                 std::fmod(eta, 60.0));
  else
    log_->info("step {:>7} t = {:<12.6g} dt = {:<11.4g} active {:>9}/{:<9} ETA {:.0f}:{:02.0f}", step_, t,
                 dt, n_active, p_.size(), std::floor(eta / 60), std::fmod(eta, 60.0));
}

}  // namespace isph::integrate
