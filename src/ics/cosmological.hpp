#pragma once
// Cosmological initial conditions (paper Sect. 3): a Gaussian random field with the linear P(k)
// of cosmology/power_spectrum.hpp, realised by Lagrangian perturbation theory on a lattice in a
// periodic box, and the zoom-in initial conditions of one halo of such a box (zoom.hpp).
//
// The realisation. On an n^3 grid over a periodic box of side L (Mpc/h) the density contrast is
// delta(q) = sum_k delta_k e^{ik.q}, k = 2 pi / L (kx, ky, kz), |k_i| < n/2 (modes with any
// |k_i| >= n/2 are zero: the grid's Nyquist modes have no partner on other grids), with
// delta_k = w(kx, ky, kz) sqrt(P(k) / L^3) and w a complex white noise with <|w|^2> = 1 and
// w(-k) = w(k)* (Hermitian), computed per mode by a counter-based hash (splitmix64) of
// (seed, kx, ky, kz). A mode therefore has the same value on EVERY grid that resolves it: a 32^3
// and a 64^3 realisation of one box share their common modes exactly, and a zoom-in region
// evaluated on an effective grid of N_eff^3 reproduces the parent box's modes and adds the finer
// ones consistently. Nothing depends on the thread count (FFTs single-threaded, fills per mode).
//
// Displacements (Zel'dovich / 1LPT): psi_k = i k / k^2 delta_k, x = q + D(a) psi.
// 2LPT (optional): lap phi2 = sum_{i>j} (phi_ii phi_jj - phi_ij^2), phi_ij(k) = k_i k_j / k^2
// delta_k; x = q + D psi + D2 grad phi2, D2 = -3/7 D^2 Omega_m(a)^(-1/143) (Bouchet et al. 1995).
// Velocities: peculiar v = a H(a) (f D psi + f2 D2 grad phi2), f = dlnD/dlna, f2 = 2 Omega_m^(6/11).
//
// Written in GADGET units: comoving kpc/h, 1e10 Msun/h, and Velocities = v / sqrt(a) km/s.
// IDs (trace a particle back to its Lagrangian lattice point (ix, iy, iz), q = (ix, iy, iz) L / n):
//   DM  ID = 1 + (ix n + iy) n + iz,   gas ID = DM ID + n^3, gas at q + (L / 2n)(1, 1, 1).
// Masses: one DM (and one gas) particle per lattice point, m = rho_m (L/n)^3 split in the ratio
// (Omega_m - Omega_b) : Omega_b (DM only: all to DM). Gas u = k_B T / ((gamma - 1) mu m_p),
// mu = 4 / (1 + 3 X) = 1.22 (neutral, X = 0.76).
#include <array>
#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/initial_conditions.hpp"
#include "core/vec3.hpp"
#include "cosmology/background.hpp"
#include "cosmology/power_spectrum.hpp"

namespace isph::ics {

uint64_t splitmix64(uint64_t x);
// Complex white noise of mode (kx, ky, kz): Hermitian, <|w|^2> = 1, w(0) = 0; |w|^2 is Exp(1).
std::complex<double> white_noise(uint64_t seed, int64_t kx, int64_t ky, int64_t kz);

struct LptSpec {
  double box = 100;            // L, Mpc/h
  int n = 64;                  // grid points per side (even)
  uint64_t seed = 1;
  int lpt = 1;                 // 1 or 2
  int k_cut = 0;               // > 0: also zero modes with any |k_i| >= k_cut (a coarser grid's field)
  double max_memory_gb = 8;    // refuse larger FFT work sets
};

// Points of the grid where the displacement is wanted: q = (index + shift) L / n.
struct LptPoints {
  Vec3 shift{0, 0, 0};                     // in cells, common to the set
  std::vector<std::array<int64_t, 3>> index;  // any integers (taken modulo n); empty: all n^3, x slowest
};
struct LptResult {
  std::vector<Vec3> psi1;  // first-order displacement for D = 1, Mpc/h
  std::vector<Vec3> psi2;  // grad phi2 for D = 1 (lpt 2 only): x = q + D psi1 + D2 psi2
};

// Memory of lpt_displacements' FFT work arrays in GB (without the outputs).
double lpt_memory_gb(int n, int lpt);
// Throws isph::Error when the memory exceeds spec.max_memory_gb, n is odd or < 2, lpt not 1|2.
std::vector<LptResult> lpt_displacements(const cosmology::PowerSpectrum& ps, const LptSpec& spec,
                                         const std::vector<LptPoints>& sets);

// 2LPT growth: D2 / D^2 = -3/7 Omega_m(a)^(-1/143), f2 = 2 Omega_m(a)^(6/11).
double lpt2_growth(const cosmology::Background& bg, double a);
double lpt2_rate(const cosmology::Background& bg, double a);

struct BoxParams {
  cosmology::Parameters cosmo;
  double box = 100;           // Mpc/h
  int n = 64;
  double z_start = 49;
  bool gas = false;
  int lpt = 1;
  uint64_t seed = 1;
  double temperature = 100;   // K, initial gas temperature
  double gamma = 5.0 / 3.0;
  int neighbours = 32;        // N_nn of the first smoothing length guess (eq. 2)
  double max_memory_gb = 8;
};

struct BoxIcs {
  InitialConditions ics;  // GADGET units (see above); gas first, then DM
  double a = 0, growth = 0, growth_rate = 0, hubble_a = 0;  // a, D, f, H(a) [km/s per kpc/h]
  double m_dm = 0, m_gas = 0;                               // 1e10 Msun/h
  double rms_displacement = 0;                              // of the DM particles, kpc/h
};

BoxIcs make_box_ics(const BoxParams& p);

// `isph ics box` parameter file: [cosmology] (cosmology/config.hpp) and [box].
const Schema& box_ics_schema();
BoxParams box_params_from_config(const Config& cfg);

}  // namespace isph::ics
