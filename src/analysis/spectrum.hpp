#pragma once
// Velocity power spectrum of Sect. 4.1 (eqs. 25-27) from a gridded (weighted) velocity field.
//
// Conventions. The grid field u_w(x_p) (N_g^3 cells, cube side L_sp, treated as periodic, as in
// the paper) is transformed with FFTW (r2c) and normalised as Fourier coefficients,
//     u^d(k) = N_g^-3 sum_p u_w(x_p) exp(-i k.x_p),    so that   <|u_w - <u_w>|^2> = sum_{k!=0} |u^d(k)|^2
// (Parseval). Modes are binned in shells of integer k_r = round(|k| L_sp / 2 pi), k_r = 1..N_g/2;
// P^d(k_r) = <|u^d|^2> over the n_modes(k_r) modes of the shell (each half-complex mode with
// 0 < k_z < N_g/2 counted with its conjugate). Eq. (25), with k = 2 pi k_r / L_sp:
//     E(k) = [2 pi k^2 P^d(k) (L_sp / 2 pi)^3] / (L_sp sigma_v^2).
// Parseval for this normalisation (Delta k = 2 pi / L_sp, E(k) Delta k = 2 pi k_r^2 P^d / (L sigma^2)):
//     sum_shells E(k) Delta k * n_modes / (4 pi k_r^2) = sum_shells n_modes P^d / (2 L_sp sigma_v^2)
//                                                    = <|u_w|^2>_{k_r <= N_g/2} / (2 L_sp sigma_v^2),
// exactly; with n_modes ~ 4 pi k_r^2 (good for k_r >~ 4; shell 1 holds 18 modes, not 4 pi) the
// plain sum gives sum E Delta k ~ <|u_w|^2> / (2 L_sp sigma_v^2): the "known factor" is 1/(2 L_sp).
// Hence for a field with 1/2 <u^2> = int E_1(k) dk (the usual 1D-shell spectrum),
// E_1 = L_sp sigma_v^2 E.
//
// Helmholtz split (eqs. 26, 27): u_comp = k.u/|k| (scalar), u_shear = k x u/|k|;
// |u_shear|^2 + |u_comp|^2 = |u|^2 for each mode, so E = E_s + E_c (E_s from |k x u|^2/k^2 and E_c
// from |k.u|^2/k^2, accumulated separately); Psi = E_c / (E_c + E_s).
#include <complex>
#include <cstdint>
#include <vector>

#include "analysis/grid.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::analysis {

struct SpectrumParams {
  double sigma_v = 1.0;  // sigma_200 for clusters (eq. 25)
  int n_threads = 0;     // FFTW and shell loops; 0: omp_get_max_threads()
};

// Columns over shells k_r = 1..N_g/2 (index b = k_r - 1).
struct Spectrum {
  std::vector<int> k_r;
  std::vector<double> k;        // 2 pi k_r / L_sp
  std::vector<double> k_mean;   // mean |k| of the shell's modes (shell 1: 18 modes at 1 and sqrt 2)
  std::vector<double> E, E_s, E_c, Psi;
  std::vector<double> P;        // P^d: shell mean of |u^d|^2 (all components)
  std::vector<uint64_t> n_modes;
  double side = 0, sigma_v = 1;
  double mean_u2 = 0;           // sum_{k != 0} |u^d|^2 = <|u_w - <u_w>|^2> (all modes)
  double mean_u2_shells = 0;    // sum over shells 1..N/2 of n_modes P^d
};

// u: a Grid with 3 components (e.g. grid_velocity). Throws if ncomp != 3 or n is odd.
Spectrum power_spectrum(const Grid& u, const SpectrumParams& sp = {});

// Fourier transform of the kernel, W~(k) = int W(r, h) exp(-i k.r) d^3r as a function of k*h
// (W~(0) = 1). SPH gridding multiplies a field's spectrum by ~W~(k h)^2 where h is uniform.
double kernel_window(kernels::KernelKind kind, double kh);

namespace detail {
// Thin FFTW3 wrappers (double, FFTW_ESTIMATE; threads through fftw_init_threads when
// libfftw3_omp/threads is linked, detected at run time). n^3 real array, x slowest;
// half-complex output n*n*(n/2+1), unnormalised (FFTW sign -1 forward).
void fft_r2c_3d(int n, const double* in, std::complex<double>* out, int n_threads);
// Inverse (sign +1, unnormalised); `in` is destroyed.
void fft_c2r_3d(int n, std::complex<double>* in, double* out, int n_threads);
}  // namespace detail

}  // namespace isph::analysis
