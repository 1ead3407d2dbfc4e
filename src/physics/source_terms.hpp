#pragma once
// The source terms of the gas (paper Sect. 2.4): radiative cooling (Q_R of eq. 21), star
// formation and supernova feedback, applied once per step to the particles whose step ends now,
// after the closing kick. Operator splitting: the kicks integrate the hydro part of eq. (21)
// over the step, this the sources over the same step (first order, unconditionally stable: the
// cooling update is implicit, physics/cooling/cooling.hpp). The integrator calls `apply` at one
// place (integrate/propagator.cpp); the recipes are functions of one particle in
// physics/cooling, physics/star_formation and physics/feedback.
//
// What a step does, for the active gas in index order (everything thread-count independent):
//   1. cooling: u -> Cooling::integrate(rho, u, Z, 0, dt), A from u (eos::IdealGas);
//   2. star formation: KWH criteria, SH03 stochastic spawning with counter-based random numbers
//      of (seed, ID, tick); a spawned star takes the gas particle's state (Particles::spawn_star);
//      the last generation converts the whole particle (done by the driver after the time steps,
//      `converted`);
//   3. feedback: a new star's SNII energy, returned mass and metals go at once to the gas
//      neighbours of its parent (kernel weights, physics/feedback), the SNIa of the active stars
//      over their step to the gas around them.
// Budgets (cumulative, code units) close the energy equation of energy.csv:
//   E_kin + E_th + E_pot + radiated + thermal_to_stars - feedback = const
// (a star keeps its parent's velocity, so the kinetic energy of the mass turned into stars
// stays in E_kin; its thermal energy leaves the gas).
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "core/config.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "kernels/sph_kernels.hpp"
#include "physics/cooling/cooling.hpp"
#include "physics/feedback/feedback.hpp"
#include "physics/star_formation/star_formation.hpp"
#include "tree/octree.hpp"

namespace isph::physics {

// Cumulative totals since the start of the run (stored in snapshots, so restarts continue them).
struct SourceBudget {
  double radiated = 0;             // energy lost to radiation (code units)
  double feedback = 0;             // supernova energy given to the gas (code units)
  double metals_produced = 0;      // metal mass made by SNII yields and SNIa (code mass)
  double stellar_mass_formed = 0;  // mass of all star particles at their formation (code mass)
  double stars_formed = 0;         // star particles made (spawned or converted)
  double thermal_to_stars = 0;     // thermal energy of the gas mass that became stars (code units)
};

// The state of the step the integrator hands over.
struct SourceStep {
  double a = 1;                  // scale factor now (1 in static runs)
  bool comoving = false;
  double formation_stamp = 0;    // StellarFormationTime of a star formed now: a (comoving) or t
  uint64_t tick = 0;             // integer time now (the random numbers' counter)
  // Physical time (code units) elapsed since a StellarFormationTime stamp.
  std::function<double(double stamp)> age_since;
  double mean_baryon_density_cgs = 0;  // comoving runs: for the overdensity criterion
  // The active gas and the physical length (code time) of the step each just ended.
  std::span<const uint32_t> gas;
  std::span<const double> gas_dt;
  // The active stars (global indices) and their steps' physical lengths.
  std::span<const uint32_t> stars;
  std::span<const double> star_dt;
  // The symmetric neighbour lists of this step (list k for active gas list_owner[k]) and the
  // gas tree at the current positions (stars' SNIa search).
  const tree::NeighbourList* lists = nullptr;
  std::span<const int> list_of;  // gas index -> list position (-1: none); sized n_gas
  const tree::Octree* gas_tree = nullptr;
  // Predicts the given gas particles (no duplicates) to now: the SNIa receivers found by the
  // tree search need not be neighbours of an active particle (the lists' ones are predicted).
  std::function<void(std::span<const uint32_t>)> predict;
};

struct SourceResult {
  std::vector<uint32_t> spawned;     // global indices of the new stars (active now)
  std::vector<uint32_t> spawned_parent;  // the gas particle each was split off
  std::vector<std::size_t> converted;  // gas indices to convert into stars whole (ascending)
  std::vector<double> converted_stamp; // their formation stamps
  std::vector<double> converted_initial_mass;  // their mass before the SNII return (InitialMass)
  std::vector<uint32_t> heated;        // gas that received feedback energy (ascending)
};

class SourceTerms {
 public:
  // Null when [cooling], [star_formation] and [feedback] are all disabled. Checks the
  // combinations (star formation needs cooling: it uses T and t_cool; feedback needs star
  // formation) and reads the cooling tables.
  static std::unique_ptr<SourceTerms> from_config(const Config& cfg, const UnitSystem& units, double gamma,
                                                  kernels::KernelKind kernel, double neighbours);

  // At the start of a run from ICs: Z = cooling.metallicity where the ICs gave none (flag),
  // InitialMass of the gas, the electron abundance; throws InputError for a Z outside [0, 1).
  void initialise(Particles& p, bool ics_have_metallicity, double a) const;

  // The sources of one step (see the file comment). The particles' masses, entropies (A and
  // the predicted A, P, c), metallicities and star fields change; spawned stars are appended.
  SourceResult apply(Particles& p, const SourceStep& s);

  bool cooling() const { return cooling_ != nullptr; }
  bool star_formation() const { return sf_.enabled; }
  bool feedback() const { return fb_.enabled; }
  const SourceBudget& budget() const { return budget_; }
  void set_budget(const SourceBudget& b) { budget_ = b; }
  std::size_t clamped_metallicity() const { return z_clamped_; }

 private:
  SourceTerms(const UnitSystem& units, double gamma, kernels::KernelKind kernel, double neighbours)
      : units_(units), gamma_(gamma), kernel_(kernel), neighbours_(neighbours) {}
  void cool(Particles& p, const SourceStep& s, std::vector<double>& t_cool, std::vector<double>& temp);
  void form_stars(Particles& p, const SourceStep& s, const std::vector<double>& t_cool,
                  const std::vector<double>& temp, SourceResult& out);
  // Gives energy (code), mass and metal mass (code) to the gas neighbours `nb` of a point x
  // moving with v, with kernel weights of smoothing length h.
  // Particles converted whole this step receive nothing. Returns false (and changes nothing)
  // when no neighbour can receive.
  bool distribute(Particles& p, const Vec3& x, const Vec3& v, double h, std::span<const uint32_t> nb,
                  double energy, double mass, double metals, double a);
  void snia(Particles& p, const SourceStep& s);

  UnitSystem units_;
  double gamma_;
  kernels::KernelKind kernel_;
  double neighbours_;
  std::unique_ptr<Cooling> cooling_;
  StarFormationParams sf_;
  FeedbackParams fb_;
  SourceBudget budget_;
  std::size_t z_clamped_ = 0;
  std::vector<double> w_, r_, m_;  // distribute() scratch
  std::vector<uint32_t> found_;
  std::vector<uint8_t> mark_;      // per gas particle: heated (1) or converting (2) this step; 0 between steps
  std::vector<uint32_t> heated_;
};

}  // namespace isph::physics
