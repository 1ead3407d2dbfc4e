// The propagator: the order of one step of the hierarchical kick-drift-kick leapfrog, and the
// run loop around it. Each stage is one function of its own file:
//   kick_drift.cpp      open_kick, drift_to_next, close_kick (and the on-demand gas prediction)
//   force_assembly.cpp  compute_forces: hydro (src/hydro) + self-gravity + external + vacuum term
//   time_steps.cpp      assign_time_steps: the criteria and the Saitoh & Makino (2009) limiter
//   sources.cpp         apply_sources: the source terms of physics/ (cooling, SF, feedback)
//   expansion.cpp       a(t), H(a) and the kick/drift integrals (static runs: a = 1, H = 0)
//   outputs.cpp         energy.csv, snapshots, progress lines
#include <spdlog/spdlog.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "hydro/hydro.hpp"
#include "integrate/simulation.hpp"

namespace isph::integrate {

void Simulation::step() {
  if (memo_.size() < static_cast<std::size_t>(omp_get_max_threads())) memo_.resize(omp_get_max_threads());
  open_kick();                              // v, A of the particles starting a step: to mid-step
  const int64_t ti_prev = ti_current_;
  drift_to_next();                          // to the earliest step end: x of all, h of the gas
  collect_active();                         // the particles whose step ends now
  compute_forces(active_gas_, active_all_); // at the new positions
  close_kick(active_all_);                  // v, A of the active particles: to the step end
  apply_sources();                          // cooling, star formation, feedback (src/physics)
  ++step_;
  log_hydro_warnings();
  // New steps are assigned (and a due reorder done) before outputs, so that a snapshot holds
  // exactly the state the next step starts from: restarts are bit-identical.
  if (ti_current_ < timeline_.ti_end) {
    assign_time_steps(active_all_, false);
    wake_heated();                          // feedback-heated gas: a step for its new sound speed
    start_continuity_steps();               // hydro.isph_momentum = "continuity": rho's rate
  }
  convert_gas_to_stars();                   // the last star generations (moves particles)
  maybe_reorder();
  last_step_ = timeline_.dt_of(ti_current_ - ti_prev);
}

int64_t Simulation::run() {
  t_wall_start_sim_ = tau();
  wall_start_ = std::chrono::steady_clock::now();
  int64_t steps_here = 0;
  while (ti_current_ < timeline_.ti_end) {
    if (rp_.max_steps > 0 && steps_here >= rp_.max_steps) {
      log_->warn("stopping after run.max_steps = {} steps at t = {} (no final snapshot)", rp_.max_steps, time());
      break;
    }
    step();
    ++steps_here;
    maybe_outputs(false);
    if (step_ % rp_.log_interval == 0) log_progress(active_all_.size(), last_step_);
  }
  predict_all_gas();  // the particles() seen after run() are all at the current time
  double total = 0;
  for (const auto& [k, v] : phases_.wall()) total += v;
  log_->info("done: {} steps, t = {:.6g}; time per phase:", steps_here, time());
  for (const auto& [k, v] : phases_.wall())
    log_->info("  {:<16} {:9.3f} s  ({:5.1f}%)  cpu {:9.3f} s", k, v, 100 * v / std::max(total, 1e-300),
               phases_.cpu().count(k) ? phases_.cpu().at(k) : 0.0);
  uint64_t nsteps = 0;
  for (uint64_t c : step_criteria_) nsteps += c;
  std::string why;
  for (int c = 0; c < kNumStepCriteria; ++c)
    if (step_criteria_[c] > 0)
      why += fmt::format("{}{} {:.1f}%", why.empty() ? "" : ", ", step_criterion_name(c),
                         100.0 * double(step_criteria_[c]) / double(std::max<uint64_t>(nsteps, 1)));
  log_->info("particle steps: {} assigned, set by {}; {} shortened by the limiter's wake-up; {} closing kicks "
             "limited the entropy decrease to half", nsteps, why.empty() ? "-" : why, woken_steps_, entropy_clamped_);
  log_->info("smoothing lengths (eq. 2): {} solutions, {:.2f} iterations each (max {}), {} bisections, {} neighbour "
             "re-queries, {:.1f} candidate pairs per iteration; {} of {} force evaluations searched the lists "
             "again after a re-query", hstats_.density_particles,
             hstats_.density_iterations_mean(), hstats_.density_iterations_max, hstats_.bisection_fallbacks,
             hstats_.requeries,
             double(hstats_.pairs_density) / double(std::max<std::size_t>(hstats_.density_iterations, 1)),
             hstats_.list_searches_repeated, hstats_.list_searches);
  log_->info("gas tree: {} builds in {} steps (refitted in between)", gas_tree_builds_, steps_here);
  return steps_here;
}

void Simulation::index_step_ends() {
  step_ends_.clear();
  for (std::size_t i = 0; i < p_.size(); ++i) step_ends_[p_.ti_end[i]].push_back(static_cast<uint32_t>(i));
  step_index_valid_ = true;
}

void Simulation::collect_active() {
  {
    const auto t = phases_.scope("bookkeeping");
    const std::size_t ng = p_.n_gas();
    active_all_.clear();
    active_gas_.clear();
    // The current entries of this tick's bucket, in index order (as a scan would give them).
    const auto it = step_ends_.find(ti_current_);
    if (it != step_ends_.end()) {
      for (uint32_t i : it->second)
        if (p_.ti_end[i] == ti_current_) active_all_.push_back(i);
      step_ends_.erase(it);
    }
    std::sort(active_all_.begin(), active_all_.end());
    active_all_.erase(std::unique(active_all_.begin(), active_all_.end()), active_all_.end());
    for (uint32_t i : active_all_)
      if (i < ng) active_gas_.push_back(i);
    // Every step ends at a bin-0 boundary at the latest: there every particle is active.
    if (ti_current_ % timeline_.ticks_per_bin0() == 0 && active_all_.size() != p_.size())
      throw Error("internal error: " + std::to_string(p_.size() - active_all_.size()) +
                  " particles missing from the active set at a synchronisation point (step-end index)");
  }
  if (drift_on_demand_) {
    // The active particles at the step's end (the group boxes of their searches); their
    // neighbours are drifted by the gas tree as its searches reach them.
    const auto tk = phases_.scope("kick/drift");
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(active_gas_.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t k = 0; k < n; ++k) drift_particle(active_gas_[static_cast<std::size_t>(k)], ti_current_);
  }
}

void Simulation::maybe_reorder() {
  // At the first synchronisation point (every particle starts a step now) 64 or more steps after
  // the last reorder, the space-filling-curve order of each type is restored (reorder). Until
  // session 18 it had to fall on a step that is a multiple of 64, which with individual time
  // steps (a synchronisation point every ~10^2 steps) almost never happened: the particles of the
  // 74^3 zoom drifted out of Morton order for thousands of steps, the neighbour searches' groups of
  // consecutive targets lost their coherence and every list needed a full sort (1.8x the list
  // time of a run in Morton order, 2.3-2.8x per search; docs/BENCHMARKS.md, session 18). last_reorder_step_ goes into snapshots for restarts.
  if (step_ - last_reorder_step_ < 64 || ti_current_ >= timeline_.ti_end) return;
  // Not a synchronisation point unless every particle was active (stars formed this step,
  // with source terms, start a step too: the scan decides then).
  if (!sources_ && active_all_.size() != p_.size()) return;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.ti_begin[i] != ti_current_) return;
  predict_all_gas();  // (a no-op at a synchronisation point: everyone was just updated)
  const auto t = phases_.scope("reorder");
  reorder();
  last_reorder_step_ = step_;
  nl_owner_.clear();  // lists refer to the old order; rebuilt by the next force step
  gas_tree_valid_ = false;
}

void Simulation::log_hydro_warnings() {
  if (hstats_.h_limited > h_limited_logged_) {
    const double hmax = hydro::max_smoothing_length(p_.box, hp_);
    if (std::isfinite(hmax))
      log_->warn("{} smoothing lengths so far were clamped at the largest h the periodic box allows ({:.4g}) "
                 "or did not converge: the box is too small for the kernel there",
                 hstats_.h_limited, hmax);
    else
      log_->warn("{} smoothing-length solutions so far did not converge (eq. 2): isolated gas particles "
                 "without N_nn neighbours, or a blown-up state", hstats_.h_limited);
    h_limited_logged_ = hstats_.h_limited * 2;
  }
  if (hstats_.continuity_resets > continuity_resets_logged_) {
    log_->info("continuity density: {} particle updates so far strayed beyond hydro.continuity_max_ratio = {} "
               "of the summation density and were put back at fixed u", hstats_.continuity_resets,
               hp_.continuity_max_ratio);
    continuity_resets_logged_ = hstats_.continuity_resets * 2;
  }
  if (hstats_.isph_fallbacks > isph_fallbacks_logged_) {
    log_->warn("ISPH: {} ill-conditioned tau matrices so far fell back to kernel gradients",
               hstats_.isph_fallbacks);
    isph_fallbacks_logged_ = hstats_.isph_fallbacks * 2;
  }
}

}  // namespace isph::integrate
