// The driver's side of the radiative source terms (physics/source_terms.hpp): it hands the
// step's active particles, their physical step lengths, the neighbour lists and the gas tree to
// SourceTerms::apply, and keeps its own per-particle arrays in step when stars are spawned or
// gas particles are converted into stars. The physics itself lives in src/physics.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "integrate/simulation.hpp"

namespace isph::integrate {

void Simulation::apply_sources() {
  if (!sources_) return;
  const auto t = phases_.scope("sources");
  const std::size_t ng = p_.n_gas(), o4 = p_.offset(static_cast<int>(PartType::Star)),
                    n4 = p_.count_of(static_cast<int>(PartType::Star));
  physics::SourceStep s;
  s.a = a_at(static_cast<double>(ti_current_));
  s.comoving = cosmo_ != nullptr;
  s.formation_stamp = time();
  s.tick = static_cast<uint64_t>(ti_current_);
  const double now = static_cast<double>(ti_current_);
  if (cosmo_) {
    s.age_since = [this, a = s.a](double a_form) { return cosmo_->dt_integral(std::min(a_form, a), a, 0.0); };
    s.mean_baryon_density_cgs =
        physics::mean_baryon_density_cgs(cosmo_->params().omega_b, units_.hubble, s.a);
  } else {
    s.age_since = [tnow = time()](double t_form) { return tnow - t_form; };
  }
  s.gas = kicked_gas_;
  s.gas_dt = kicked_gas_dt_;
  std::vector<uint32_t> stars;
  std::vector<double> star_dt;
  for (uint32_t i : active_all_)
    if (i >= o4 && i < o4 + n4) {
      stars.push_back(i);
      star_dt.push_back(entropy_kick_factor(static_cast<double>(p_.ti_begin[i]), now));
    }
  s.stars = stars;
  s.star_dt = star_dt;
  // List position of each active gas particle (pos_in_list_ is -1 between uses).
  if (pos_in_list_.size() != ng) pos_in_list_.assign(ng, -1);
  for (std::size_t k = 0; k < nl_owner_.size(); ++k) pos_in_list_[nl_owner_[k]] = static_cast<int>(k);
  s.lists = &nl_;
  s.list_of = pos_in_list_;
  if (!stars.empty() && ng > 0 && gas_tree_tick_ != ti_current_) update_gas_tree();  // no gas was active this step
  s.gas_tree = &gas_tree_;
  s.predict = [this](std::span<const uint32_t> idx) { predict_gas(idx); };
  pending_ = sources_->apply(p_, s);
  if (!pending_.spawned.empty()) grav_rebuild_ = true;  // new particles: the indices moved
  for (uint32_t i : nl_owner_) pos_in_list_[i] = -1;
  if (sources_->clamped_metallicity() > z_clamped_logged_) {
    log_->warn("cooling: {} particle updates so far had Z above the top Sutherland & Dopita table "
               "(Z_sun 10^0.5); Lambda was taken at its edge", sources_->clamped_metallicity());
    z_clamped_logged_ = sources_->clamped_metallicity() * 2;
  }
  // A new star is active now (its step ends now, as its parent's): it gets its own step in
  // assign_time_steps, and the parent's acceleration less the hydro part (stars feel gravity
  // only). Active gas k is active_all_[k] (gas first, both lists ascending).
  for (std::size_t q = 0; q < pending_.spawned.size(); ++q) {
    const uint32_t star = pending_.spawned[q], parent = pending_.spawned_parent[q];
    const auto k = static_cast<std::size_t>(
        std::lower_bound(active_gas_.begin(), active_gas_.end(), parent) - active_gas_.begin());
    p_.ax[star] -= hydro_acc_[k].x;
    p_.ay[star] -= hydro_acc_[k].y;
    p_.az[star] -= hydro_acc_[k].z;
    active_all_.push_back(star);
  }
}

void Simulation::wake_heated() {
  // Gas that received supernova energy mid-step has a higher sound speed than its step was
  // chosen for: an inactive one ends its step at the next boundary of the bin its new Courant
  // step needs (as the limiter's wake-up, Durier & Dalla Vecchia 2012).
  if (!sources_ || pending_.heated.empty() || ip_.global_steps) return;
  for (uint32_t j : pending_.heated) {
    if (p_.ti_begin[j] == ti_current_) continue;  // active: assign_time_steps saw the new state
    const int b = std::min(timeline_.bin_for(particle_timestep(j)), timeline_.max_bins);
    if (b > p_.time_bin[j]) shorten_step(j, b);
  }
}

void Simulation::convert_gas_to_stars() {
  if (!sources_ || pending_.converted.empty()) return;
  const auto t = phases_.scope("sources");
  const ParticleMoves mv = p_.convert_gas_to_stars(pending_.converted, pending_.converted_stamp);
  grav_rebuild_ = true;  // particles moved between the type ranges
  step_index_valid_ = false;
  // The driver's own gas arrays follow the moves; the rest is rebuilt by the next force step.
  mv.apply_gas(ti_pred_);
  if (!a_old_.empty()) mv.apply(a_old_);
  const std::size_t ng = p_.n_gas();
  pos_in_list_.assign(ng, -1);
  need_.assign(ng, -1);
  predict_mark_.assign(ng, 0);
  nl_owner_.clear();
  gas_tree_valid_ = false;
  const std::size_t o4 = p_.offset(static_cast<int>(PartType::Star));
  for (std::size_t q = 0; q < mv.created.size(); ++q)
    p_.stars.initial_mass[mv.created[q] - o4] = pending_.converted_initial_mass[q];
  pending_ = {};
}

}  // namespace isph::integrate
