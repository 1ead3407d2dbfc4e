#pragma once
// Particle mesh for the long-range force of TreePM in a periodic cube (Springel 2005, Sect. 3.2;
// Bagla 2002): CIC deposit of all masses on an N^3 mesh, FFTW r2c, multiplication by the
// long-range Green's function -4 pi G / k^2 exp(-k^2 r_s^2) with the CIC window deconvolved
// twice (deposit and interpolation: W(k)^-2, W = prod_d sinc^2(k_d Delta / 2)), force by
// spectral differentiation a(k) = -i k Phi(k), four c2r transforms (Phi, a_x, a_y, a_z) and CIC
// interpolation back to the targets. The k = 0 mode is dropped (the mean density does not
// gravitate, as for Ewald). Serial deposit and FFTs: the result does not depend on the thread
// count.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/vec3.hpp"

namespace isph::gravity {

class ParticleMesh {
 public:
  // Mesh of n^3 cells over the periodic cube [0, L)^3, split scale r_s, Newton's constant G.
  ParticleMesh(int n, double L, double r_split, double G);
  ~ParticleMesh();
  ParticleMesh(const ParticleMesh&) = delete;
  ParticleMesh& operator=(const ParticleMesh&) = delete;

  // Deposits all n_points masses and solves for the mesh potential and accelerations.
  void solve(const double* x, const double* y, const double* z, const double* mass, std::size_t n_points);
  // Long-range acceleration and potential at the given points (added to acc[k], pot[k]).
  void interpolate(const double* x, const double* y, const double* z, std::span<const uint32_t> targets,
                   Vec3* acc, double* pot) const;

  int size() const { return n_; }
  double r_split() const { return rs_; }

 private:
  int n_;
  double L_, rs_, G_;
  std::vector<double> phi_, ax_, ay_, az_;  // real-space meshes after solve()
  struct Plans;
  std::unique_ptr<Plans> plans_;
};

}  // namespace isph::gravity
