#pragma once
// The cluster frame of a Dataset: centre, bulk velocity, spherical-overdensity radii and masses
// (paper Sect. 3, eq. 24: M_Delta = (4 pi / 3) Delta rho_c(z) R_Delta^3, rho_c = 3 H(z)^2 / 8 pi G,
// H(z) = H0 sqrt(Omega_m (1+z)^3 + Omega_L)), sigma200 = sqrt(G M200 / r200).
//
// Centre (CentreMethod):
//   ShrinkingSphere (default; Power et al. 2003): start sphere -> centre of mass of ALL species
//     inside it (minimum image about the current centre where periodic) -> radius *= (1 -
//     shrink), repeated while the sphere holds >= min_particles particles and r > min_radius;
//     the centre is that of the last sphere with >= min_particles particles.
//     Start sphere (StartMode): All = every particle (centre of mass, or the box centre in a
//     periodic box; radius = the farthest particle); Given = start_centre, start_radius;
//     DensestGas = the gas particle of maximum SPH density (needs gas.rho: derived_fields'
//     ensure_density supplies it) with radius start_radius, or by default the radius holding
//     max(10 min_particles, N / 100) particles. In a cosmological box a shrinking sphere from
//     the whole box ends on an arbitrary clump; the densest gas particle sits in a deep potential
//     well (the most massive halo in adiabatic runs, not guaranteed), hence DensestGas there.
//     With n_candidates > 1, DensestGas tries the n densest gas particles lying outside each
//     other's r200 and keeps the frame with the largest M200 (a FoF-free "largest halo").
//   Potential: the particle with the lowest stored Potential (needs a Potential dataset).
//   `centre` set: used as is (no search).
// Bulk velocity: mass-weighted mean velocity of all species within bulk_fraction * r200 (default
//   0.1 r200), the sphere enlarged to hold at least bulk_min_particles particles if needed.
// Spherical overdensity: particles sorted by radius, M(<r_k) cumulative (all species); the
//   outermost k with M_k / (4 pi r_k^3 / 3) >= Delta rho_c; since the enclosed mass stays M_k up to
//   r_{k+1}, the crossing is at R = (3 M_k / (4 pi Delta rho_c))^(1/3), M_Delta = M_k exactly
//   (eq. 24 holds exactly). r200 not found -> isph::Error (suggesting an explicit r200).
// Explicit r200: M200 from eq. (24); when rho_c is unknown (dimensionless dataset without
//   rho_crit) M200 is the enclosed mass instead (m200_enclosed = true) and r500 / M500 are NaN.
#include <cstddef>
#include <optional>

#include "analysis/dataset.hpp"
#include "core/vec3.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {

enum class CentreMethod { ShrinkingSphere, Potential };
enum class StartMode { All, Given, DensestGas };

struct FrameOptions {
  CentreMethod method = CentreMethod::ShrinkingSphere;
  StartMode start = StartMode::All;
  std::optional<Vec3> centre;         // explicit centre (skips the search)
  std::optional<Vec3> start_centre;   // StartMode::Given
  std::optional<double> start_radius; // Given (required) / DensestGas (optional)
  double shrink = 0.025;              // radius reduction per iteration
  std::size_t min_particles = 100;
  double min_radius = 0;
  int n_candidates = 1;               // DensestGas: number of density peaks tried
  std::optional<double> r200;         // explicit r200 (dataset length units)
  std::optional<double> rho_crit;     // overrides rho_c(z) (e.g. for dimensionless datasets)
  double bulk_fraction = 0.1;         // bulk velocity within bulk_fraction * r200
  std::size_t bulk_min_particles = 100;
};

struct ClusterFrame {
  Vec3 centre;
  Vec3 bulk_velocity;
  double rho_crit = 0;                // NaN when unknown
  double r200 = 0, m200 = 0, r500 = 0, m500 = 0;  // r500/m500 NaN when not found / unknown
  double sigma200 = 0;                // sqrt(G M200 / r200) (km/s in physical units)
  std::size_t n200 = 0;               // particles within r200
  bool m200_enclosed = false;         // M200 = enclosed mass (rho_c unknown)
  int iterations = 0;                 // shrinking-sphere iterations
};

ClusterFrame find_cluster_frame(const Dataset& d, const FrameOptions& options = {});

// Spherical overdensity about `centre` (all species): the radius where the enclosed mean density
// crosses delta * rho_c (outermost crossing) and the mass inside; nullopt when never reached.
struct Overdensity {
  double radius = 0, mass = 0;
  std::size_t count = 0;
};
std::optional<Overdensity> spherical_overdensity(const Dataset& d, const Vec3& centre, double delta,
                                                 double rho_crit);

// ---- many frames from one tree (halo catalogues, src/halos) ----
// `tree` is an Octree over d.particles' positions (x, y, z in storage order, d.particles.box), so a
// frame costs the particles near the centre instead of a sort of all N per centre.
//
// The shrinking-sphere centre (as above, same iteration and stopping rule) from (start_centre,
// start_radius) over the particles inside the start sphere; start_radius is capped at
// tree.max_radius().
Vec3 shrinking_sphere_centre(const Dataset& d, const tree::Octree& tree, const Vec3& start_centre,
                             double start_radius, const FrameOptions& o, int* iterations = nullptr);
// The frame about a given centre (eq. 24: r200/M200, r500/M500, sigma200, n200, bulk velocity as
// in find_cluster_frame with o.bulk_fraction / o.bulk_min_particles): particles within a search
// radius R, starting at 2 r_guess and grown by 1.5x until the mean density enclosed by R is below
// 100 rho_c (half the r200 threshold), so that the r200 and r500 crossings lie inside R; the
// outermost crossings inside R (the same rule as spherical_overdensity, applied to the local
// profile: a bigger neighbour further out than R cannot capture the halo). nullopt when 200 rho_c
// is never reached about the centre or R would exceed tree.max_radius().
std::optional<ClusterFrame> frame_about(const Dataset& d, const tree::Octree& tree, const Vec3& centre,
                                        double rho_crit, double r_guess, const FrameOptions& o = {});

}  // namespace isph::analysis
