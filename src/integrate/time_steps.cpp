// Time-step assignment: the criteria of each particle and the Saitoh & Makino (2009) limiter.

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "hydro/hydro.hpp"
#include "integrate/simulation.hpp"

namespace isph::integrate {

const char* Simulation::step_criterion_name(int c) {
  static const char* const names[kNumStepCriteria] = {"Courant",  "acceleration", "external potential",
                                                      "softening", "dt_max",      "limiter",
                                                      "global step", "alignment"};
  return c >= 0 && c < kNumStepCriteria ? names[c] : "?";
}

double Simulation::particle_timestep(std::size_t i, int* criterion) const {
  // The physical criteria, converted to the timeline variable (d ln a = H dt when comoving, as
  // in GADGET-2): the peculiar acceleration is |a| / a^2 for the kick dw = a int dt / a (gravity
  // g / a^2, hydro dw/dt / a), lengths are physical (a eps, a h), the Courant step physical
  // (hydro_timestep with the expansion). Static: a = 1, and the timeline runs in t.
  const hydro::Expansion ex = expansion();
  const double a = ex.a, acc = norm(p_.acc(i)) / (a * a);
  const bool gas = i < p_.n_gas();
  const double len = a * (gas ? p_.gas.h[i] : p_.softening[i]);
  double dt = std::numeric_limits<double>::infinity();
  int c = kDtMax;
  const auto take = [&](double d, int which) {
    if (d < dt) {
      dt = d;
      c = which;
    }
  };
  if (gas) take(hydro::hydro_timestep(p_, i, hp_, ex), kCourant);
  if (acc > 0 && len > 0) take(ip_.acceleration_eta * std::sqrt(len / acc), kAcceleration);
  if (pot_.active()) take(pot_.timestep(p_.pos(i)), kPotential);  // (never in comoving runs)
  if (grav_) take(grav_->timestep(a * p_.softening[i], acc), kSoftening);
  if (criterion) *criterion = c;
  return cosmo_ ? dt * ex.hubble : dt;
}

void Simulation::assign_time_steps(std::span<const uint32_t> active_all, bool initial) {
  const auto timer = phases_.scope("time steps");
  const std::size_t n = active_all.size(), ng = p_.n_gas();
  std::vector<int> new_bin(n);
  std::vector<int8_t> why(n);  // StepCriterion of each new bin
  std::atomic<bool> too_small{false};
  std::atomic<std::size_t> bad{0};
  // Criteria: Courant (hydro), acceleration, external potential; then the limiter against the
  // neighbours' current bins (Saitoh & Makino 2009: dt_i <= ratio dt_j).
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t i = active_all[k];
    int crit = kDtMax;
    const double dt = particle_timestep(i, &crit);
    int b = timeline_.bin_for(dt);
    why[k] = static_cast<int8_t>(b == 0 ? kDtMax : crit);
    if (b > timeline_.max_bins) {
      too_small = true;
      bad = i;
      b = timeline_.max_bins;
    }
    new_bin[k] = b;
  }
  if (too_small) {
    const std::size_t b = bad.load();
    throw Error(fmt::format("time step of particle {} (ID {}, dt = {:.3e}, h = {:.3e}, v_sig = {:.3e}) "
                            "is below dt_max / 2^max_bins = {:.3e} at t = {:.6g}; increase "
                            "integrator.max_bins or check the initial conditions",
                            b, p_.id[b], particle_timestep(b), b < p_.n_gas() ? p_.gas.h[b] : 0.0,
                            b < p_.n_gas() ? p_.gas.v_sig[b] : 0.0, timeline_.dt_of(1), time()));
  }
  // List index of each active gas particle in the neighbour lists of the last force step.
  // (pos_in_list_ stays -1 outside the owners: set here, reset at the end, so no O(N) pass.)
  std::vector<int>& pos_in_list = pos_in_list_;
  if (pos_in_list.size() != ng) pos_in_list.assign(ng, -1);
  if (ip_.limiter && !initial && !nl_owner_.empty()) {
    for (std::size_t k = 0; k < nl_owner_.size(); ++k) pos_in_list[nl_owner_[k]] = static_cast<int>(k);
    // Active gas: no more than limiter_bins coarser than any neighbour's current bin.
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) {
      const uint32_t i = active_all[k];
      if (i >= ng || pos_in_list[i] < 0) continue;
      int bmax = 0;
      for (uint32_t j : nl_.of(pos_in_list[i])) bmax = std::max<int>(bmax, p_.time_bin[j]);
      if (bmax - ip_.limiter_bins > new_bin[k]) {
        new_bin[k] = bmax - ip_.limiter_bins;
        why[k] = kLimiter;
      }
    }
  }
  if (ip_.global_steps || initial) {
    int bmax = 0;
    for (int b : new_bin) bmax = std::max(bmax, b);
    if (ip_.global_steps)
      for (std::size_t k = 0; k < n; ++k)
        if (new_bin[k] < bmax) {
          new_bin[k] = bmax;
          why[k] = kGlobal;
        }
  }
  if (initial && ip_.limiter && ng > 0) {
    // At the start every particle is active: relax the bins over neighbours until consistent.
    for (int pass = 0; pass < 64; ++pass) {
      bool changed = false;
      for (std::size_t k = 0; k < n; ++k) p_.time_bin[active_all[k]] = static_cast<int8_t>(new_bin[k]);
      for (std::size_t k = 0; k < nl_owner_.size(); ++k) {
        const uint32_t i = nl_owner_[k];
        int bmax = 0;
        for (uint32_t j : nl_.of(k)) bmax = std::max<int>(bmax, p_.time_bin[j]);
        if (new_bin[i] < bmax - ip_.limiter_bins) {
          new_bin[i] = bmax - ip_.limiter_bins;
          why[i] = kLimiter;
          changed = true;
        }
      }
      if (!changed) break;
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t i = active_all[k];
    const int b = timeline_.aligned_bin(new_bin[k], ti_current_);
    ++step_criteria_[b != new_bin[k] ? int(kAlignment) : int(why[k])];
    p_.time_bin[i] = static_cast<int8_t>(b);
    p_.ti_begin[i] = ti_current_;
    p_.ti_end[i] = ti_current_ + timeline_.step_ticks(b);
    note_step_end(i);
  }
  if (ip_.limiter && !initial && !nl_owner_.empty() && !ip_.global_steps) {
    // Wake-up (Saitoh & Makino 2009; Durier & Dalla Vecchia 2012): an inactive neighbour whose
    // step is too long for an active particle's new step ends early, at the next boundary of
    // the allowed bin, and its opening half-kick is corrected to the shortened step.
    // need_ is -1 except at the neighbours touched here (listed in woken_, reset below).
    std::vector<int>& need = need_;
    if (need.size() != ng) need.assign(ng, -1);
    woken_.clear();
    for (std::size_t k = 0; k < n; ++k) {
      const uint32_t i = active_all[k];
      if (i >= ng || pos_in_list[i] < 0) continue;
      const int req = p_.time_bin[i] - ip_.limiter_bins;
      for (uint32_t j : nl_.of(pos_in_list[i]))
        if (p_.ti_begin[j] != ti_current_ && p_.time_bin[j] < req) {
          if (need[j] < 0) woken_.push_back(j);
          need[j] = std::max(need[j], req);
        }
    }
    for (uint32_t j : woken_) shorten_step(j, need[j]);
    woken_steps_ += woken_.size();
    for (uint32_t j : woken_) need[j] = -1;
  }
  for (uint32_t i : nl_owner_) pos_in_list[i] = -1;
}

void Simulation::shorten_step(uint32_t j, int bin) {
  // The step of an inactive gas particle ends early, at the next boundary of `bin` after now;
  // the opening half-kick went to the old step's midpoint: the part beyond the new one is taken
  // back.
  const int64_t s = timeline_.step_ticks(bin);
  const int64_t te = (ti_current_ / s + 1) * s;
  if (te >= p_.ti_end[j]) return;
  if (drift_on_demand_) drift_particle(j, ti_current_);  // (it is: it is in an active particle's list)
  const double mid_new = 0.5 * static_cast<double>(p_.ti_begin[j] + te),
               mid_old = 0.5 * static_cast<double>(p_.ti_begin[j] + p_.ti_end[j]);
  const double undo = kick_factor(mid_new, mid_old), undo_a = entropy_kick_factor(mid_new, mid_old);
  kick_velocity(j, -undo);
  p_.gas.entropy[j] -= p_.gas.dentropy_dt[j] * undo_a;
  p_.ti_end[j] = te;
  p_.time_bin[j] = static_cast<int8_t>(bin);
  note_step_end(j);
}

}  // namespace isph::integrate
