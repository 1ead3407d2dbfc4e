#pragma once
// Particle arrangements for generated initial conditions: cubic lattices and glasses.
//
// Every arrangement fills a periodic block [0, n_x d_x) x [0, n_y d_y) x [0, n_z d_z) with
// exactly n_x n_y n_z points at mean spacing d (per dimension); the problems of problems.cpp
// shift, cut and combine such blocks. A glass is made from a seeded uniform random distribution
// that is relaxed (relax_glass) in its periodic block; large blocks are filled by replicating a
// smaller relaxed glass tile whose counts divide the block's counts, so that the result is still
// seamless across the periodic boundaries and the particle count stays exact.
//
// Neighbour searches use the octree of src/tree, and densities the hydro's own solver
// (hydro::compute_density), so glass quality is measured as the simulation sees it.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/box.hpp"
#include "core/vec3.hpp"

namespace isph::ics {

struct Points {
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
  Vec3 pos(std::size_t i) const { return {x[i], y[i], z[i]}; }
  void push(double a, double b, double c) {
    x.push_back(a);
    y.push_back(b);
    z.push_back(c);
  }
  void append(const Points& o);
};

// SplitMix64 (Steele, Lea & Flood 2014): the small deterministic generator of the ICs.
struct SplitMix {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

enum class Arrangement { Lattice, Glass };
Arrangement arrangement_from_name(const std::string& name);  // "lattice" | "glass"

using Counts = std::array<std::size_t, 3>;

// Cubic lattice: point (i + 1/2, j + 1/2, k + 1/2) * d. With offset_layers, every odd z layer is
// shifted by d/2 in x and y (wrapped within the block).
Points cubic_lattice(const Counts& n, const Vec3& spacing, bool offset_layers = false);

// n uniformly distributed random points in the periodic box [0, L) (deterministic for a seed).
Points random_points(const Vec3& L, std::size_t n, uint64_t seed);

struct GlassParams {
  int iterations = 60;
  int neighbours = 32;         // N_nn of the relaxation's smoothing length
  double max_step = 0.1;       // largest displacement per iteration, in units of the mean spacing
  double final_step = 0.01;    // the step limit decays geometrically to this by the last iteration
};

// Relaxes points in the periodic box [0, L): each iteration moves every particle down the
// gradient of the kernel-smoothed (M4) density, dx_i = -h^2 grad(rho_i) / rho_mean, limited to
// a (decaying) fraction of the mean spacing. Deterministic.
void relax_glass(Points& p, const Vec3& L, const GlassParams& par);

// A glass of exactly n_x n_y n_z points in the periodic block [0, n d): relaxed tiles of at most
// about max_tile points per dimension are made once and replicated (see file comment).
Points glass_block(const Counts& n, const Vec3& spacing, const GlassParams& par, uint64_t seed,
                   std::size_t max_tile = 16);

// Either arrangement for a block.
Points make_block(Arrangement a, const Counts& n, const Vec3& spacing, const GlassParams& par,
                  uint64_t seed);

// SPH density (M4) of equal- or unequal-mass points, with each h_i solved from
// (4 pi / 3) (2 h_i)^3 rho_i / m_i = n_nn (bisection), in the given box (periodic dims wrap).
std::vector<double> sph_density(const Points& p, const std::vector<double>& mass, const Box& box,
                                int n_nn = 32, std::vector<double>* h_out = nullptr);

struct DensityStats {
  double mean = 0;      // mean of rho_i / rho_ref
  double rms = 0;       // rms of rho_i / mean(rho) - 1
  double max_dev = 0;   // largest |rho_i / mean(rho) - 1|
};
// Density statistics of equal-mass points in a periodic box of mean density rho_ref.
DensityStats density_stats(const Points& p, double mass, const Box& box, double rho_ref,
                           int n_nn = 32);

}  // namespace isph::ics
