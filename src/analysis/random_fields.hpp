#pragma once
// Seeded Gaussian random velocity fields on a periodic grid, for tests and for stirring idealised
// clusters. The field has an isotropic shell spectrum E(k) ∝ k^-slope (i.e. per-mode power
// |u(k)|^2 ∝ k^-(slope+2)) for k_min <= k_r <= k_max (k_r = |k| L / 2 pi) and zero elsewhere,
// optionally projected onto its solenoidal (k.u = 0) or compressive (k x u = 0) part, and is
// rescaled so that its rms |u|, sqrt(<|u|^2>) over the grid, equals `rms` exactly (zero mean).
// Construction: white Gaussian noise per component (std::mt19937_64 seeded with `seed`) ->
// FFT -> amplitude filter and projection -> inverse FFT; real by construction.
//
// Grid nodes are at origin + (i, j, k) * L / n (periodic with period L). sample() interpolates
// trilinearly and is exact at the nodes (put particles on the nodes to sample without filtering).
#include <cstdint>
#include <vector>

#include "analysis/grid.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace isph::analysis {

enum class Projection { None, Solenoidal, Compressive };

struct RandomFieldParams {
  int n = 64;            // grid points per dimension (even)
  double side = 1.0;     // period L
  Vec3 origin{0, 0, 0};  // position of node (0, 0, 0)
  double slope = 5.0 / 3.0;  // E(k) ∝ k^-slope
  double k_min = 1, k_max = 16;  // in units of 2 pi / L; k_max <= n/2
  double rms = 1.0;      // sqrt(<|u|^2>)
  Projection projection = Projection::None;
  uint64_t seed = 1;
  int n_threads = 0;     // FFTW threads; 0: omp_get_max_threads()
};

struct VelocityField {
  int n = 0;
  double side = 1;
  Vec3 origin;
  std::vector<double> ux, uy, uz;  // node (i, j, k) at index (i*n + j)*n + k
  std::size_t index(int i, int j, int k) const { return (std::size_t(i) * n + j) * n + k; }
  Vec3 node(int i, int j, int k) const {
    const double d = side / n;
    return {origin.x + i * d, origin.y + j * d, origin.z + k * d};
  }
};

VelocityField make_gaussian_velocity_field(const RandomFieldParams& rp);
// Trilinear periodic interpolation at x.
Vec3 sample(const VelocityField& f, const Vec3& x);
// Sets the gas velocities (vx, vy, vz and the predicted gas.vpx/vpy/vpz) to scale * f(x_j).
void assign_gas_velocities(const VelocityField& f, Particles& p, double scale = 1.0);
// The field as a 3-component Grid (cells centred on the nodes), e.g. for power_spectrum.
Grid to_grid(const VelocityField& f);

}  // namespace isph::analysis
