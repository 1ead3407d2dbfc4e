#pragma once
// SPH interpolation of per-particle gas fields onto a cubic N_g^3 grid (paper Sect. 4.1: "in
// accordance with the SPH prescription the velocity field u_w(x_p) is then evaluated at the grid
// points x_p"). The cube has side L_sp and is centred at a given point; values live at the cell
// centres x_p = lo + (i + 1/2) Delta, Delta = L_sp / N_g, lo = centre - L_sp / 2.
//
// Two estimators (GridInterp):
//   Standard   f(x_p) = sum_j (m_j/rho_j) f_j W(|x_p - x_j|, h_j)            (the SPH sum, eq. 1 form)
//   Normalised f(x_p) = sum_j (m_j/rho_j) f_j W / sum_j (m_j/rho_j) W       (Shepard-normalised; DEFAULT)
// The standard sum is the textbook SPH estimate; it is biased wherever the kernel sum
// sum_j (m_j/rho_j) W deviates from 1 (particle disorder, edges of the particle distribution,
// under-resolved kernels) and it does not reproduce a constant field exactly. The normalised form
// reproduces constants exactly and weights every particle reaching a cell by its kernel share;
// cells that no particle reaches get 0 (counted in Grid::n_empty).
// Particles with h smaller than a cell would be missed when no cell centre falls inside their
// support zeta*h: both estimators therefore smooth with h_eff = max(h_j, h_floor_cells * Delta)
// (default 1 cell: the support 2 Delta always contains the nearest cell centre, at most
// sqrt(3)/2 Delta away, and the kernel is resolved by the grid so the standard form still
// conserves sum_cells f Delta^3 to ~1%). h_floor_cells = 0 gives the plain SPH sum at points.
//
// Deposit is a scatter over particles onto the cells within zeta*h_eff of each particle.
// Parallelisation is atomic-free: the grid is cut into slabs of x-planes, every particle is listed
// in each slab its support overlaps, and each slab is filled by one thread in particle order, so
// the result is bitwise independent of the thread count.
//
// Periodicity: a grid dimension wraps only if the box is periodic along it and the cube spans the
// box (L_sp == L_box); positions along periodic box dimensions are taken as the minimum image
// relative to the cube centre. Otherwise particles outside the cube simply contribute to the cells
// their kernels reach.
#include <cstddef>
#include <span>
#include <vector>

#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::analysis {

enum class GridInterp { Normalised, Standard };
// Velocity weighting of Sect. 4.1: u_w = w u with w = 1 (Unit) or w = sqrt(rho) (SqrtRho,
// Kitsionas et al. 2009). Also used by the structure functions (eq. 28).
enum class VelocityWeight { Unit, SqrtRho };

struct GridParams {
  Vec3 centre{0.5, 0.5, 0.5};
  double side = 1.0;  // L_sp
  int n = 64;         // N_g
  kernels::KernelKind kernel = kernels::KernelKind::M4;
  GridInterp interp = GridInterp::Normalised;
  double h_floor_cells = 1.0;  // h_eff = max(h, h_floor_cells * Delta); 0 disables
  int n_threads = 0;           // 0: omp_get_max_threads()
};

// ncomp fields on an n^3 grid, component-major: value(c, i, j, k) = data[c*n^3 + (i*n + j)*n + k],
// i along x (slowest), k along z (fastest, contiguous).
struct Grid {
  int n = 0;
  int ncomp = 0;
  double side = 0;
  Vec3 lo;                    // lower corner of the cube
  std::vector<double> data;
  std::vector<double> kernel_sum;  // sum_j (m_j/rho_j) W at each cell (filled by deposit)
  std::size_t n_empty = 0;         // cells reached by no particle

  Grid() = default;
  Grid(int n_, int ncomp_, double side_, const Vec3& lo_);
  std::size_t cells() const { return std::size_t(n) * n * n; }
  double cell_size() const { return side / n; }
  std::size_t index(int i, int j, int k) const { return (std::size_t(i) * n + j) * n + k; }
  double& at(int c, int i, int j, int k) { return data[c * cells() + index(i, j, k)]; }
  double at(int c, int i, int j, int k) const { return data[c * cells() + index(i, j, k)]; }
  std::span<double> component(int c) { return {data.data() + c * cells(), cells()}; }
  std::span<const double> component(int c) const { return {data.data() + c * cells(), cells()}; }
  Vec3 cell_centre(int i, int j, int k) const {
    const double d = cell_size();
    return {lo.x + (i + 0.5) * d, lo.y + (j + 0.5) * d, lo.z + (k + 0.5) * d};
  }
};

// Interpolates fields[c][j] (one array per component, indexed by gas particle j) of the gas of p.
// Needs p.gas.rho, p.gas.h, p.mass and gas positions.
Grid deposit(const Particles& p, std::span<const double* const> fields, const GridParams& gp);
Grid grid_scalar(const Particles& p, std::span<const double> f, const GridParams& gp);
// rho itself (normalised: sum m W / sum (m/rho) W; standard: sum m W).
Grid grid_density(const Particles& p, const GridParams& gp);
// The weighted velocity u_w = w (vx, vy, vz), three components.
Grid grid_velocity(const Particles& p, VelocityWeight w, const GridParams& gp);

}  // namespace isph::analysis
