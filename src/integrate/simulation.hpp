#pragma once
// The simulation driver: kick-drift-kick leapfrog on hierarchical power-of-two time steps with
// the Saitoh & Makino (2009) neighbour time-step limiter, calling the hydro loops (src/hydro),
// self-gravity (src/gravity), external potentials (src/external) and snapshot I/O (src/io). It
// owns the particles and the timeline; physics lives in the modules it calls. The methods are
// spread over one file per stage (propagator.cpp lists them); static and comoving runs take the
// same code path, parameterised by the expansion (a = 1, H = 0 when static; expansion.cpp).
#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/initial_conditions.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "cosmology/background.hpp"
#include "external/potentials.hpp"
#include "gravity/gravity.hpp"
#include "hydro/hydro.hpp"
#include "integrate/energy_log.hpp"
#include "integrate/phases.hpp"
#include "integrate/timeline.hpp"
#include "io/snapshot.hpp"
#include "physics/source_terms.hpp"
#include "tree/octree.hpp"

namespace spdlog {
class logger;
}

namespace isph::integrate {

// [integrator] and the entropy floor, read once.
struct IntegratorParams {
  double acceleration_eta = 0.3;
  double min_entropy = 0;  // hydro.min_entropy: floor of A after a kick
  bool limiter = true;
  int limiter_bins = 1;  // log2(integrator.limiter_ratio)
  bool global_steps = false;
  bool drift_on_demand = true;  // integrator.drift_on_demand (used where drift_on_demand_ says)
  static IntegratorParams from_config(const Config& cfg);
};

// [run] and [output] keys the run loop needs, read once.
struct RunParams {
  int64_t max_steps = 0;     // run.max_steps (0: no limit)
  int64_t log_interval = 1;  // output.log_interval
  static RunParams from_config(const Config& cfg);
};

struct RunOptions {
  std::string restart_snapshot;  // empty: start from the configured ICs
  bool quiet = false;            // no progress lines on stdout (tests)
};

class Simulation {
 public:
  Simulation(Config cfg, RunOptions opt);
  // Uses the given ICs instead of the configured ones (tests, tools).
  Simulation(Config cfg, RunOptions opt, InitialConditions ics);
  ~Simulation();

  // Advances to run.t_end, writing snapshots, energy.csv and the log. Returns steps taken.
  int64_t run();

  const Particles& particles() const { return p_; }
  Particles& particles() { return p_; }
  // Simulation time; for comoving runs the scale factor a (the timeline itself runs in ln a).
  double time() const;
  bool comoving() const { return cosmo_ != nullptr; }
  int64_t steps() const { return step_; }
  const hydro::HydroStats& hydro_stats() const { return hstats_; }
  const hydro::HydroParams& hydro_params() const { return hp_; }
  EnergyRow energy() const;
  const std::map<std::string, double>& phase_seconds() const { return phases_.wall(); }
  // Process CPU time (all threads) per phase.
  const std::map<std::string, double>& phase_cpu_seconds() const { return phases_.cpu(); }
  std::string snapshot_path(int index) const;

  // What set the time bin of each particle step assigned so far (issue 9: which criterion sets
  // the step): the physical criterion that gave the smallest dt, dt_max (no criterion below it),
  // the limiter (a neighbour's bin), the global step, or the timeline's alignment (a particle
  // moves to a coarser bin only where that bin's steps start). Wake-ups count separately.
  enum StepCriterion { kCourant, kAcceleration, kPotential, kSoftening, kDtMax, kLimiter, kGlobal,
                       kAlignment, kNumStepCriteria };
  static const char* step_criterion_name(int c);
  const std::array<uint64_t, kNumStepCriteria>& step_criteria() const { return step_criteria_; }
  uint64_t woken_steps() const { return woken_steps_; }

 private:
  void setup_params();
  void setup_outputs();
  void setup_gravity(const Box& box);
  double self_gravity_energy() const;  // 1/2 sum m Phi from a fresh evaluation at the current positions
  void start_from_ics(InitialConditions ics);
  void start_from_restart(Particles p, const SnapshotMeta& meta);
  void reorder();
  // One step (propagator.cpp) and its stages.
  void step();
  void collect_active();  // active_all_, active_gas_: the particles whose step ends now
  // The particles by the tick their step ends (propagator.cpp): an entry is current while
  // p_.ti_end[i] equals its key (a woken particle leaves a stale one behind, dropped when met).
  // Rebuilt by one scan where step_index_valid_ is false (start, restart, permutations); then
  // the next step's end, the active set and the particles starting a step cost O(active).
  void index_step_ends();
  void note_step_end(uint32_t i) {
    if (step_index_valid_) step_ends_[p_.ti_end[i]].push_back(i);
  }
  void maybe_reorder();
  void apply_sources();         // sources.cpp
  void convert_gas_to_stars();  // sources.cpp
  void wake_heated();           // sources.cpp: shorter steps for inactive gas heated by feedback
  void log_hydro_warnings();
  void compute_forces(std::span<const uint32_t> active_gas, std::span<const uint32_t> active_all);
  void update_gas_tree();  // refit, or rebuild once the leaves have grown (force_assembly.cpp)
  void open_kick();
  int64_t drift_to_next();  // positions of all, h of the gas (unless drift_on_demand_); the rest on demand:
  // Drift on demand (drift_on_demand_): particle i's position and h (and radii_) from its own
  // last drift to tick ti; all particles to now (snapshots, energy rows, rebuilds, reorders).
  void drift_particle(std::size_t i, int64_t ti);
  void drift_position(std::size_t i, double dt);  // x over the drift factor dt
  void drift_h(std::size_t i, double dt);         // h of gas particle i over it
  void drift_all();
  void choose_drift();  // drift_on_demand_ from the configuration and the run's physics
  void build_gas_tree();
  void predict_gas(std::span<const uint32_t> idx);  // predicted gas state at now (no duplicates in idx)
  // hydro.isph_momentum = "continuity": rho of the active gas to the trapezoidal rule (kick_drift.cpp).
  void complete_continuity_density(std::span<const uint32_t> active_gas);
  void update_neighbour_matrices();  // ISPH: C (eq. 9) of the inactive neighbours at now (force_assembly.cpp)
  void start_continuity_steps();  // div_drift of the gas starting a step now
  void kick_velocity(std::size_t i, double factor);  // v_i += a_i factor (the kick factor)
  void predict_all_gas();
  void close_kick(std::span<const uint32_t> active_all);
  void assign_time_steps(std::span<const uint32_t> active_all, bool initial);
  void shorten_step(uint32_t j, int bin);  // an inactive gas particle's step ends at the next boundary of bin
  double particle_timestep(std::size_t i, int* criterion = nullptr) const;
  void write_snapshot(int index);
  void maybe_outputs(bool force_row);  // force_row: an energy row now, whatever the interval
  void log_progress(std::size_t n_active, double dt);

  // Comoving integration (cosmology.comoving): timeline variable tau = ln a; positions comoving,
  // velocities canonical w = a^2 dx/dt (GADGET-2 convention), so that the drift of x is w times
  // int dt / a^2 and the gravitational kick of w is g times int dt / a (Springel 2005).
  // Gas: the hydro loops get the Expansion (a, H) and return dw/dt and dA/dt per physical time;
  // the hydro dw/dt is multiplied by a so that one kick int dt / a serves all accelerations; the
  // entropy is kicked with int dt. Ticks are doubles so that step midpoints are exact.
  double tau() const { return timeline_.time_of(ti_current_); }
  double a_at(double ti) const;       // the scale factor at tick ti (1 in static runs)
  double hubble_at(double a) const;   // H(a) in code units (0 in static runs)
  // The velocity divergence that moves h and rho_c: div_x(dx/dt) = a^2 (div v - 3 H) of the
  // physical div v held since the particle's last force evaluation at tick ti (div v if static).
  double comoving_divergence(double div_v, int64_t ti) const;
  hydro::Expansion expansion() const;  // (a, H) now; (1, 0) if static
  double time_integral(double ti0, double ti1, double power) const;  // int dt / a^power; dt if static
  double kick_factor(double ti0, double ti1) const { return time_integral(ti0, ti1, 1.0); }
  double entropy_kick_factor(double ti0, double ti1) const { return time_integral(ti0, ti1, 0.0); }
  double drift_factor(double ti0, double ti1) const { return time_integral(ti0, ti1, 2.0); }
  // Comoving runs: each of a(ti), H(a(ti)) and int dt / a^p costs several exp/log/sqrt, and the
  // per-particle loops ask for the same few ticks (the step boundaries and midpoints of the time
  // bins) again and again: one direct-mapped memo per thread holds the recent ones. Values are
  // the function's own, so the memo changes no result.
  struct ExpansionMemo {
    struct Entry {
      double t0 = -1, t1 = -1, key = 0, value = 0;
    };
    std::array<Entry, 256> e;
  };
  template <class F>
  double memoised(double t0, double t1, double key, F&& compute) const;
  mutable std::vector<ExpansionMemo> memo_;  // one per OpenMP thread (sized by step())

  Config cfg_;
  // This run's log (output.dir/isph.log and the console), made by setup_outputs; until then the
  // messages go nowhere. Never the process's default logger.
  std::shared_ptr<spdlog::logger> log_ = null_logger();
  static std::shared_ptr<spdlog::logger> null_logger();
  RunOptions opt_;
  std::unique_ptr<cosmology::Background> cosmo_;
  Particles p_;
  UnitSystem units_;
  hydro::HydroParams hp_;
  hydro::HydroStats hstats_;
  IntegratorParams ip_;
  RunParams rp_;
  external::Potential pot_;
  gravity::GravityParams gp_;
  std::unique_ptr<gravity::Solver> grav_;  // null when gravity.enabled = false
  std::vector<Vec3> grav_acc_;             // per active particle of the last force step
  std::vector<double> grav_pot_, a_old_;   // potential per active particle; |a| before it (per particle)
  Timeline timeline_;
  tree::Octree gas_tree_;
  tree::NeighbourList nl_;             // symmetric lists of the active gas of the last force step
  // Scratch lists of each force evaluation, kept so that their storage is reused from step to step:
  // the candidates of eq. (2)'s solver, and the gather sets of the inactive neighbours (ISPH C).
  tree::NeighbourList candidate_lists_, matrix_lists_;
  std::vector<uint32_t> nl_owner_;     // active gas index per list
  std::vector<double> radii_;          // zeta * h of all gas (symmetric searches)
  std::vector<double> cont_scratch_;  // continuity_divergence output (kick_drift.cpp)
  std::vector<double> cont_saved_v_;  // start_continuity_steps: v of the active gas, kept
  std::vector<double> rho_sum_;       // eq. (1)'s rho of the active gas (continuity form)
  std::size_t continuity_resets_logged_ = 0;
  bool gas_tree_valid_ = false;        // gas_tree_ built over the current order (else rebuild)
  std::size_t gas_tree_builds_ = 0;    // builds of the gas tree (the rest were refits)
  static constexpr double kTreeRebuildGrowth = 1.15;  // leaf growth that triggers a rebuild
  std::vector<int> pos_in_list_, need_;  // assign_time_steps scratch, -1 between calls
  std::vector<uint32_t> woken_;          // gas whose need_ entry is set
  std::vector<int64_t> ti_pred_;         // tick of each gas particle's predicted state (vp, A, rho, P, c)
  // Drift on demand (kick_drift.cpp, choose_drift): the gas tree drifts the leaves its searches
  // reach (tree::Octree::enable_lazy): h, and x where nothing else needs every position every
  // step. ti_drift_: the tick of each gas particle's h (and x).
  bool drift_on_demand_ = false;            // h of the gas and the gas tree
  bool drift_positions_on_demand_ = false;  // and the positions (no self-gravity, gas only)
  std::vector<int64_t> ti_drift_;
  double drift_h_max_ = 0, zeta_ = 0;
  std::vector<uint8_t> predict_mark_;    // compute_forces scratch, 0 between calls
  std::vector<uint32_t> predict_todo_, matrix_todo_;
  EnergyLog energy_;
  std::string out_dir_;
  int64_t ti_current_ = 0;
  int64_t step_ = 0;
  int64_t last_reorder_step_ = 0;  // maybe_reorder: the next reorder is due 64 steps after it
  double snapshot_interval_ = 0, energy_interval_ = 0;
  int64_t snap_ticks_ = 0;             // snapshot spacing in ticks (0: only t_end)
  double next_energy_time_ = 0;
  std::vector<uint32_t> active_all_, active_gas_;  // of the current step
  std::map<int64_t, std::vector<uint32_t>> step_ends_;  // index_step_ends
  bool step_index_valid_ = false;  // step_ends_ holds every particle; active_all_ = the particles starting a step now
  std::vector<uint32_t> kicked_gas_;               // close_kick: the active gas (= active_gas_) and
  std::vector<double> kicked_gas_dt_;              // the physical length of the step each ended
  // Radiative physics (src/physics; null when cooling, star formation and feedback are off).
  std::unique_ptr<physics::SourceTerms> sources_;
  std::vector<Vec3> hydro_acc_;                    // hydro part of a per active particle (sources_ only)
  physics::SourceResult pending_;                  // conversions left for convert_gas_to_stars
  int64_t gas_tree_tick_ = -1;                     // tick of the gas tree's positions
  double last_step_ = 0;                           // the last step's length (timeline units)
  Phases phases_;
  std::chrono::steady_clock::time_point wall_start_;
  double t_wall_start_sim_ = 0;
  std::size_t isph_fallbacks_logged_ = 0;
  std::array<uint64_t, kNumStepCriteria> step_criteria_{};  // step_criteria()
  uint64_t woken_steps_ = 0;
  uint64_t entropy_clamped_ = 0;  // close kicks whose entropy decrease was limited to half (kick_drift.cpp)
  bool grav_rebuild_ = true;  // next gravity evaluation builds its tree (force_assembly.cpp)
  std::size_t z_clamped_logged_ = 0;
  std::size_t h_limited_logged_ = 0;
};

}  // namespace isph::integrate
