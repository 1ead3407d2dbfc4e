#include "analysis/spectrum.hpp"

#include <fftw3.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <mutex>
#include <numbers>
#include <stdexcept>

// fftw_init_threads/fftw_plan_with_nthreads live in libfftw3_omp (or _threads), which CMake links
// only where it finds it: weak references let this file link either way.
#pragma weak fftw_init_threads
#pragma weak fftw_plan_with_nthreads

namespace isph::analysis {

namespace detail {
namespace {
std::mutex& planner_mutex() {  // the FFTW planner is not thread safe
  static std::mutex m;
  return m;
}
void set_threads(int nt) {
  static bool ok = [] { return fftw_init_threads != nullptr && fftw_init_threads() != 0; }();
  if (ok && fftw_plan_with_nthreads != nullptr) fftw_plan_with_nthreads(std::max(1, nt));
}
}  // namespace

void fft_r2c_3d(int n, const double* in, std::complex<double>* out, int n_threads) {
  fftw_plan plan;
  {
    std::lock_guard lock(planner_mutex());
    set_threads(n_threads);
    // r2c preserves its input by default (FFTW manual, "Planner Flags").
    plan = fftw_plan_dft_r2c_3d(n, n, n, const_cast<double*>(in),
                                reinterpret_cast<fftw_complex*>(out), FFTW_ESTIMATE);
  }
  if (!plan) throw std::runtime_error("fft_r2c_3d: FFTW planning failed");
  fftw_execute(plan);
  std::lock_guard lock(planner_mutex());
  fftw_destroy_plan(plan);
}

void fft_c2r_3d(int n, std::complex<double>* in, double* out, int n_threads) {
  fftw_plan plan;
  {
    std::lock_guard lock(planner_mutex());
    set_threads(n_threads);
    plan = fftw_plan_dft_c2r_3d(n, n, n, reinterpret_cast<fftw_complex*>(in), out, FFTW_ESTIMATE);
  }
  if (!plan) throw std::runtime_error("fft_c2r_3d: FFTW planning failed");
  fftw_execute(plan);
  std::lock_guard lock(planner_mutex());
  fftw_destroy_plan(plan);
}
}  // namespace detail

Spectrum power_spectrum(const Grid& u, const SpectrumParams& sp) {
  if (u.ncomp != 3) throw std::invalid_argument("power_spectrum: need a 3-component grid");
  const int n = u.n;
  if (n < 2 || n % 2) throw std::invalid_argument("power_spectrum: N_g must be even");
  const int nt = sp.n_threads > 0 ? sp.n_threads : omp_get_max_threads();
  const int nzc = n / 2 + 1;
  const std::size_t ncell = u.cells(), nk = std::size_t(n) * n * nzc;

  std::vector<std::complex<double>> uk[3];
  for (int c = 0; c < 3; ++c) {
    uk[c].resize(nk);
    detail::fft_r2c_3d(n, u.component(c).data(), uk[c].data(), nt);
  }

  const int nshell_all = int(std::ceil(std::sqrt(3.0) * n / 2)) + 2;
  const double norm2 = 1.0 / (double(ncell) * double(ncell));  // |u^d|^2 = |FFT|^2 / N^6
  std::vector<double> sum_all(nshell_all, 0), sum_c(nshell_all, 0), sum_s(nshell_all, 0);
  std::vector<double> cnt(nshell_all, 0), ksum(nshell_all, 0);
#pragma omp parallel num_threads(nt)
  {
    std::vector<double> la(nshell_all, 0), lc(nshell_all, 0), ls(nshell_all, 0), ln(nshell_all, 0),
        lk(nshell_all, 0);
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      const double kx = i <= n / 2 ? i : i - n;
      for (int j = 0; j < n; ++j) {
        const double ky = j <= n / 2 ? j : j - n;
        for (int kz = 0; kz < nzc; ++kz) {
          if (i == 0 && j == 0 && kz == 0) continue;
          const double k2 = kx * kx + ky * ky + double(kz) * kz;
          const double kk = std::sqrt(k2);
          const int b = int(std::lround(kk));
          const double wgt = (kz == 0 || kz == n / 2) ? 1.0 : 2.0;
          const std::size_t q = (std::size_t(i) * n + j) * nzc + kz;
          const std::complex<double> a = uk[0][q], bb = uk[1][q], cc = uk[2][q];
          const double tot = std::norm(a) + std::norm(bb) + std::norm(cc);
          const std::complex<double> div = kx * a + ky * bb + double(kz) * cc;  // k.u
          const std::complex<double> cx = ky * cc - double(kz) * bb, cy = double(kz) * a - kx * cc,
                                     cz = kx * bb - ky * a;  // k x u
          la[b] += wgt * tot * norm2;
          lc[b] += wgt * std::norm(div) / k2 * norm2;
          ls[b] += wgt * (std::norm(cx) + std::norm(cy) + std::norm(cz)) / k2 * norm2;
          ln[b] += wgt;
          lk[b] += wgt * kk;
        }
      }
    }
#pragma omp critical
    for (int b = 0; b < nshell_all; ++b) {
      sum_all[b] += la[b];
      sum_c[b] += lc[b];
      sum_s[b] += ls[b];
      cnt[b] += ln[b];
      ksum[b] += lk[b];
    }
  }

  Spectrum s;
  s.side = u.side;
  s.sigma_v = sp.sigma_v;
  const double L = u.side, two_pi = 2 * std::numbers::pi;
  const double fac = std::pow(L / two_pi, 3) / (L * sp.sigma_v * sp.sigma_v);  // eq. (25)
  for (int b = 0; b < nshell_all; ++b) s.mean_u2 += sum_all[b];
  for (int kr = 1; kr <= n / 2; ++kr) {
    const double k = two_pi * kr / L;
    const double nm = cnt[kr];
    const double P = nm > 0 ? sum_all[kr] / nm : 0;
    const double E = two_pi * k * k * P * fac;
    const double Ec = nm > 0 ? two_pi * k * k * (sum_c[kr] / nm) * fac : 0;
    const double Es = nm > 0 ? two_pi * k * k * (sum_s[kr] / nm) * fac : 0;
    s.k_r.push_back(kr);
    s.k.push_back(k);
    s.k_mean.push_back(nm > 0 ? two_pi * ksum[kr] / (nm * L) : k);
    s.P.push_back(P);
    s.E.push_back(E);
    s.E_c.push_back(Ec);
    s.E_s.push_back(Es);
    s.Psi.push_back(Ec + Es > 0 ? Ec / (Ec + Es) : 0);
    s.n_modes.push_back(uint64_t(nm));
    s.mean_u2_shells += sum_all[kr];
  }
  return s;
}

double kernel_window(kernels::KernelKind kind, double kh) {
  return kernels::with_kernel(kind, [&](auto kern) {
    using K = decltype(kern);
    // W~ = 4 pi int_0^{zeta} (norm f(q)) q^2 sinc(kh q) dq  (h = 1), Simpson rule.
    const int m = 4000;
    const double a = K::zeta, dq = a / m;
    double acc = 0;
    for (int i = 0; i <= m; ++i) {
      const double q = i * dq;
      const double x = kh * q;
      const double sinc = x < 1e-8 ? 1.0 : std::sin(x) / x;
      const double w = (i == 0 || i == m) ? 1 : (i % 2 ? 4 : 2);
      acc += w * K::norm * K::f(q) * q * q * sinc;
    }
    return 4 * std::numbers::pi * acc * dq / 3;
  });
}

}  // namespace isph::analysis
