#pragma once
// Self-gravity for the driver: parameters from the [gravity] section, the softening rules and
// one Solver that builds the tree over all particles (and, in a periodic cube, the PM mesh of
// TreePM) and returns accelerations and potentials for a list of targets. The driver only calls
// it: G is given explicitly and the result is -grad Phi in the coordinates given, so that a
// comoving driver can pass comoving positions and scale the result itself.
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "core/box.hpp"
#include "core/config.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "gravity/pm.hpp"
#include "gravity/tree_gravity.hpp"
#include "tree/octree.hpp"

namespace isph::gravity {

enum class SofteningRule { Fixed, MassScaled, Ics };

struct GravityParams {
  bool enabled = false;
  TreeParams tree;  // opening, alpha, theta, quadrupole (G is set by the Solver)
  SofteningRule softening = SofteningRule::Fixed;
  double softening_length = 0;  // for Fixed
  int pm_grid = 0;              // 0: pure tree (open boxes); > 0: TreePM mesh (periodic cubes)
  double asmth = 1.25;          // r_s = asmth * L / pm_grid
  double rcut = 4.5;            // short-range cutoff in units of r_s
  double timestep_eta = 0.025;  // dt <= sqrt(2 eta eps / |a|) (GADGET's ErrTolIntAccuracy)
  int leaf_size = 8;            // particles per tree leaf

  static GravityParams from_config(const Config& cfg);
};

// Sets p.softening for every particle by the rule (Fixed: softening_length; MassScaled: the
// Sect. 3 rule eps = 15 kpc (m / 6.2e8 Msun)^(1/3); Ics: keeps the values read with the ICs and
// checks that they are positive). Throws Error naming the rule and the problem.
void assign_softening(const GravityParams& par, const UnitSystem& units, Particles& p);

struct GravityStats {
  uint64_t interactions = 0;  // tree terms (node + particle) of the last compute()
  std::size_t targets = 0;
};

class Solver {
 public:
  // Checks the box against the parameters: periodic boxes must be periodic cubes and need
  // pm_grid > 0 (TreePM); open boxes need pm_grid = 0. Throws Error otherwise.
  Solver(const GravityParams& par, double G, const Box& box);
  ~Solver();

  // Gravity of all n points (masses, softenings) at the targets: acc[k], pot[k] for targets[k]
  // (overwritten). a_old (per point, may be null): previous |a| for the relative criterion.
  // Periodic potentials follow the Ewald convention (zero-mean Green's function, own images
  // included; see ewald.hpp).
  // reuse_tree: keep the topology of the last build and refit its boxes and moments to the new
  // positions (no key sort), until a tenth of the points have been targets since that build
  // or n or the arrays changed; the caller passes false whenever the points were permuted, and
  // at points a restart must reproduce (the forces depend on the topology). false: a fresh
  // tree for this call alone, which leaves the kept one untouched (energy diagnostics).
  void compute(const double* x, const double* y, const double* z, const double* mass,
               const double* softening, std::size_t n, std::span<const uint32_t> targets,
               const double* a_old, Vec3* acc, double* pot, bool reuse_tree = false);

  // Time-step criterion dt <= sqrt(2 eta eps / |a|) (Springel 2005, eq. 34).
  double timestep(double eps, double acc_mag) const;

  const GravityParams& params() const { return par_; }
  const GravityStats& stats() const { return stats_; }
  double r_split() const { return rs_; }

 private:
  GravityParams par_;
  double G_;
  Box box_;
  double rs_ = 0;
  tree::Octree tree_;
  TreeGravity walk_;
  bool kept_ = false;                    // tree_ holds a build for reuse_tree
  std::size_t targets_since_build_ = 0;  // targets evaluated on tree_ since its build
  std::unique_ptr<ParticleMesh> pm_;
  GravityStats stats_;
};

}  // namespace isph::gravity
