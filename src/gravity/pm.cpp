// Particle mesh long-range gravity (see pm.hpp).
#include "gravity/pm.hpp"

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>

#include "core/error.hpp"

namespace isph::gravity {

struct ParticleMesh::Plans {
  std::size_t nr = 0, nc = 0;
  double* real = nullptr;
  fftw_complex* rho_k = nullptr;  // transform of the density
  fftw_complex* work = nullptr;   // one field in k space (destroyed by c2r)
  fftw_plan forward = nullptr, backward = nullptr;
  ~Plans() {
    if (forward) fftw_destroy_plan(forward);
    if (backward) fftw_destroy_plan(backward);
    fftw_free(real);
    fftw_free(rho_k);
    fftw_free(work);
  }
};

ParticleMesh::ParticleMesh(int n, double L, double r_split, double G)
    : n_(n), L_(L), rs_(r_split), G_(G), plans_(std::make_unique<Plans>()) {
  if (n < 4) throw Error("ParticleMesh: mesh size " + std::to_string(n) + " must be at least 4");
  if (!(L > 0) || !(r_split > 0)) throw Error("ParticleMesh: box length and r_s must be positive");
  const std::size_t N = static_cast<std::size_t>(n);
  plans_->nr = N * N * N;
  plans_->nc = N * N * (N / 2 + 1);
  plans_->real = fftw_alloc_real(plans_->nr);
  plans_->rho_k = fftw_alloc_complex(plans_->nc);
  plans_->work = fftw_alloc_complex(plans_->nc);
  if (!plans_->real || !plans_->rho_k || !plans_->work) throw Error("ParticleMesh: out of memory for the mesh");
  // FFTW_ESTIMATE: plan creation does not touch the arrays and the plan is reproducible.
  plans_->forward = fftw_plan_dft_r2c_3d(n, n, n, plans_->real, plans_->rho_k, FFTW_ESTIMATE);
  plans_->backward = fftw_plan_dft_c2r_3d(n, n, n, plans_->work, plans_->real, FFTW_ESTIMATE);
  if (!plans_->forward || !plans_->backward) throw Error("ParticleMesh: FFTW planning failed");
}

ParticleMesh::~ParticleMesh() = default;

namespace {
inline double sinc(double x) { return std::abs(x) < 1e-8 ? 1.0 : std::sin(x) / x; }
}  // namespace

void ParticleMesh::solve(const double* x, const double* y, const double* z, const double* mass,
                         std::size_t n_points) {
  const std::size_t N = static_cast<std::size_t>(n_);
  const double cell = L_ / n_, inv = n_ / L_;
  double* rho = plans_->real;
  std::memset(rho, 0, sizeof(double) * plans_->nr);
  auto wrapi = [&](long i) { return static_cast<std::size_t>(((i % n_) + n_) % n_); };
  // CIC deposit (mesh points at i * cell), serial for reproducibility; density = m / cell^3.
  const double vinv = 1.0 / (cell * cell * cell);
  for (std::size_t p = 0; p < n_points; ++p) {
    const double u[3] = {x[p] * inv, y[p] * inv, z[p] * inv};
    long i0[3];
    double f[3];
    for (int d = 0; d < 3; ++d) {
      const double fl = std::floor(u[d]);
      i0[d] = static_cast<long>(fl);
      f[d] = u[d] - fl;
    }
    const double m = mass[p] * vinv;
    for (int a = 0; a < 2; ++a) {
      const std::size_t ia = wrapi(i0[0] + a);
      const double wa = a ? f[0] : 1 - f[0];
      for (int b = 0; b < 2; ++b) {
        const std::size_t ib = wrapi(i0[1] + b);
        const double wb = wa * (b ? f[1] : 1 - f[1]);
        for (int c = 0; c < 2; ++c) {
          const std::size_t ic = wrapi(i0[2] + c);
          rho[(ia * N + ib) * N + ic] += m * wb * (c ? f[2] : 1 - f[2]);
        }
      }
    }
  }
  fftw_execute(plans_->forward);
  // Green's function of the long-range potential times the double CIC deconvolution; the
  // unnormalised FFT pair contributes 1 / N^3.
  const std::size_t nzc = N / 2 + 1;
  const double kf = 2 * std::numbers::pi / L_, norm = 1.0 / static_cast<double>(plans_->nr);
  const double rs2 = rs_ * rs_;
  auto* rk = reinterpret_cast<std::complex<double>*>(plans_->rho_k);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < N; ++i) {
    const long ii = i <= N / 2 ? long(i) : long(i) - long(N);
    for (std::size_t j = 0; j < N; ++j) {
      const long jj = j <= N / 2 ? long(j) : long(j) - long(N);
      for (std::size_t l = 0; l < nzc; ++l) {
        const double kx = kf * ii, ky = kf * jj, kz = kf * double(l);
        const double k2 = kx * kx + ky * ky + kz * kz;
        const std::size_t idx = (i * N + j) * nzc + l;
        if (k2 == 0) {
          rk[idx] = 0;
          continue;
        }
        const double w = sinc(0.5 * kx * cell) * sinc(0.5 * ky * cell) * sinc(0.5 * kz * cell);
        const double w2 = w * w;  // CIC window W = sinc^2 per dimension; W^2 = w2^2
        const double green = -4 * std::numbers::pi * G_ / k2 * std::exp(-k2 * rs2) / (w2 * w2);
        rk[idx] *= green * norm;  // now Phi(k)
      }
    }
  }
  auto* wk = reinterpret_cast<std::complex<double>*>(plans_->work);
  auto inverse = [&](std::vector<double>& out, int comp) {
    // comp < 0: the potential; else a_comp(k) = -i k_comp Phi(k), zero on the Nyquist plane.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < N; ++i) {
      const long ii = i <= N / 2 ? long(i) : long(i) - long(N);
      for (std::size_t j = 0; j < N; ++j) {
        const long jj = j <= N / 2 ? long(j) : long(j) - long(N);
        for (std::size_t l = 0; l < nzc; ++l) {
          const std::size_t idx = (i * N + j) * nzc + l;
          if (comp < 0) {
            wk[idx] = rk[idx];
            continue;
          }
          const long kk = comp == 0 ? ii : (comp == 1 ? jj : long(l));
          const bool nyq = (comp == 0 && i == N / 2) || (comp == 1 && j == N / 2) || (comp == 2 && l == N / 2);
          wk[idx] = nyq ? std::complex<double>(0) : std::complex<double>(0, -kf * double(kk)) * rk[idx];
        }
      }
    }
    fftw_execute(plans_->backward);
    out.assign(plans_->real, plans_->real + plans_->nr);
  };
  inverse(phi_, -1);
  inverse(ax_, 0);
  inverse(ay_, 1);
  inverse(az_, 2);
}

void ParticleMesh::interpolate(const double* x, const double* y, const double* z,
                               std::span<const uint32_t> targets, Vec3* acc, double* pot) const {
  if (phi_.empty()) throw Error("ParticleMesh::interpolate: solve() was not called");
  const std::size_t N = static_cast<std::size_t>(n_);
  const double inv = n_ / L_;
  const int64_t nt = static_cast<int64_t>(targets.size());
  const int n = n_;
#pragma omp parallel for schedule(static)
  for (int64_t k = 0; k < nt; ++k) {
    const uint32_t p = targets[k];
    const double u[3] = {x[p] * inv, y[p] * inv, z[p] * inv};
    long i0[3];
    double f[3];
    for (int d = 0; d < 3; ++d) {
      const double fl = std::floor(u[d]);
      i0[d] = static_cast<long>(fl);
      f[d] = u[d] - fl;
    }
    double s[4] = {0, 0, 0, 0};
    for (int a = 0; a < 2; ++a) {
      const std::size_t ia = static_cast<std::size_t>((((i0[0] + a) % n) + n) % n);
      const double wa = a ? f[0] : 1 - f[0];
      for (int b = 0; b < 2; ++b) {
        const std::size_t ib = static_cast<std::size_t>((((i0[1] + b) % n) + n) % n);
        const double wb = wa * (b ? f[1] : 1 - f[1]);
        for (int c = 0; c < 2; ++c) {
          const std::size_t ic = static_cast<std::size_t>((((i0[2] + c) % n) + n) % n);
          const double wt = wb * (c ? f[2] : 1 - f[2]);
          const std::size_t idx = (ia * N + ib) * N + ic;
          s[0] += wt * phi_[idx];
          s[1] += wt * ax_[idx];
          s[2] += wt * ay_[idx];
          s[3] += wt * az_[idx];
        }
      }
    }
    pot[k] += s[0];
    acc[k].x += s[1];
    acc[k].y += s[2];
    acc[k].z += s[3];
  }
}

}  // namespace isph::gravity
