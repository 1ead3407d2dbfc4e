// Velocity gradients: tau matrix and its inverse (eq. 9), div v (eq. 14), curl v (eq. 15), the
// Balsara factor (eq. 20) and the shear norm needed by the Cullen & Dehnen (2010) limiter.
#include <cmath>
#include <stdexcept>

#include "hydro/gradients/integral.hpp"
#include "hydro/gradients/standard.hpp"
#include "hydro/dispatch.hpp"
#include "hydro/hydro.hpp"
#include "hydro/pass.hpp"
#include "hydro/soa_view.hpp"

namespace isph::hydro {
namespace {

struct GradOut {
  double c[6] = {0, 0, 0, 0, 0, 0};
  double fb = 0;
  double D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // D[3a+b] = d v_a / d x_b
  double drift = 0;  // the same trace with the drift velocities u (continuity_divergence)
  double div_acc = 0;  // the same trace with the accelerations (CD10's analytic source)
};

// C = tau^-1 of eq. (9) from tau's six sums t (xx, xy, xz, yy, yz, zz), inverted on tau / h_i^2
// (entries O(1)) by the adjugate; c receives the dimensionless h_i^2 C, the form GasFields::c
// stores (the pair loops multiply by 1/h^2 with the h of the moment: an inactive neighbour's
// matrix follows its drifted h, hydro.isph_inactive_matrices = "scaled"). Returns false
// (fallback) if det <= 0 or the Frobenius condition number ||tau'|| ||tau'^-1|| (>= the 2-norm
// one) exceeds cond_max.
inline bool invert_tau(const double t[6], double hinv, double cond_max, double* c) {
  const double s = hinv * hinv;
  const double a = t[0] * s, b = t[1] * s, cc = t[2] * s, d = t[3] * s, e = t[4] * s, f = t[5] * s;
  const double A00 = d * f - e * e, A01 = cc * e - b * f, A02 = b * e - cc * d;
  const double A11 = a * f - cc * cc, A12 = b * cc - a * e, A22 = a * d - b * b;
  const double det = a * A00 + b * A01 + cc * A02;
  if (!(det > 0)) return false;
  const double id = 1.0 / det;
  const double i0 = A00 * id, i1 = A01 * id, i2 = A02 * id, i3 = A11 * id, i4 = A12 * id,
               i5 = A22 * id;
  const double nt = a * a + d * d + f * f + 2 * (b * b + cc * cc + e * e);
  const double ni = i0 * i0 + i3 * i3 + i5 * i5 + 2 * (i1 * i1 + i2 * i2 + i4 * i4);
  const double cond = std::sqrt(nt * ni);
  if (!(cond <= cond_max)) return false;
  c[0] = i0;
  c[1] = i1;
  c[2] = i2;
  c[3] = i3;
  c[4] = i4;
  c[5] = i5;
  return true;
}

// tau_ab(i) = sum_j (m_j/rho_j) Delta_a Delta_b W(r_ij, h_i), eq. (9), and h_i^2 C = h_i^2 tau^-1.
template <class K>
inline bool tau_inverse(std::size_t i, std::span<const uint32_t> nbrs, const detail::GasView& v,
                        const detail::Wrap& wrap, double cond_max, double* c) {
  const double xi = v.x[i], yi = v.y[i], zi = v.z[i], hinv = 1.0 / v.h[i];
  const uint32_t* nb = nbrs.data();
  const std::size_t n = nbrs.size();
  double txx = 0, txy = 0, txz = 0, tyy = 0, tyz = 0, tzz = 0;
#pragma omp simd reduction(+ : txx, txy, txz, tyy, tyz, tzz)
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t j = nb[k];
    double dx = v.x[j] - xi, dy = v.y[j] - yi, dz = v.z[j] - zi;
    wrap.apply(dx, dy, dz);
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double w = v.m[j] / v.rho[j] * gradients::w_of<K>(r, hinv);
    txx += w * dx * dx;
    txy += w * dx * dy;
    txz += w * dx * dz;
    tyy += w * dy * dy;
    tyz += w * dy * dz;
    tzz += w * dz * dz;
  }
  const double t[6] = {txx, txy, txz, tyy, tyz, tzz};
  return invert_tau(t, hinv, cond_max, c);
}

// The velocities whose traces the gradients pass also takes (gradient_kernel's Drift / Acc).
struct Extra {
  const double *wx = nullptr, *wy = nullptr, *wz = nullptr;  // drift velocities
  const double *ax = nullptr, *ay = nullptr, *az = nullptr;  // accelerations
};
// The velocity gradient of eqs. (14)-(15) in one pass over the neighbours with tau (eq. 9):
// A_b,ij = C_bc Delta_c W_ij is linear in C(i), so D_ab = sum_j V_j u_a A_b = N_ac C_cb with
// N_ac = sum_j V_j (v_j - v_i)_a Delta_c W_ij, accumulated beside tau (the same V_j W_ij) and
// multiplied by C once tau is inverted; the drift and acceleration traces likewise with the
// symmetric parts of their sums (C is symmetric). The drift trace takes the forces' pair vector,
// (1 - w) A + w (A . r^) r^ with the pair's central weight w (Cen = 1), still linear in C:
// its sum is sym((1 - w) q Delta^T + w (q . Delta) Delta Delta^T / r^2) V W. Returns false, with
// out untouched, where tau falls back (the two-pass gradient_kernel then takes the kernel gradient).
// Cen = 2 (hydro.isph_jump_target = "kernel"): the target is the kernel gradient instead, whose
// part of the trace is a scalar sum beside the C-linear ones.
template <class K, bool Drift, bool Acc, int Cen>
inline bool fused_gradient_kernel(std::size_t i, std::span<const uint32_t> nbrs, const detail::GasView& v,
                                  const detail::Wrap& wrap, double cond_max, GradOut& out, const Extra& e,
                                  const gradients::CentralRule& cen) {
  const double *wx = e.wx, *wy = e.wy, *wz = e.wz, *ax = e.ax, *ay = e.ay, *az = e.az;
  const double xi = v.x[i], yi = v.y[i], zi = v.z[i], hinv = 1.0 / v.h[i];
  const double vxi = v.vx[i], vyi = v.vy[i], vzi = v.vz[i];
  const double wxi = Drift ? wx[i] : 0.0, wyi = Drift ? wy[i] : 0.0, wzi = Drift ? wz[i] : 0.0;
  const double axi = Acc ? ax[i] : 0.0, ayi = Acc ? ay[i] : 0.0, azi = Acc ? az[i] : 0.0;
  const uint32_t* nb = nbrs.data();
  const std::size_t n = nbrs.size();
  double txx = 0, txy = 0, txz = 0, tyy = 0, tyz = 0, tzz = 0;
  double nxx = 0, nxy = 0, nxz = 0, nyx = 0, nyy = 0, nyz = 0, nzx = 0, nzy = 0, nzz = 0;
  double dxx = 0, dxy = 0, dxz = 0, dyy = 0, dyz = 0, dzz = 0;  // drift: sym(sum V (w_j - w_i) Delta W)
  double axx = 0, axy = 0, axz = 0, ayy = 0, ayz = 0, azz = 0;  // accelerations, the same
  double dk = 0;  // drift, the kernel target's part (Cen = 2)
#pragma omp simd reduction(+ : txx, txy, txz, tyy, tyz, tzz, nxx, nxy, nxz, nyx, nyy, nyz, nzx, nzy, nzz, \
                           dxx, dxy, dxz, dyy, dyz, dzz, axx, axy, axz, ayy, ayz, azz, dk)
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t j = nb[k];
    double dx = v.x[j] - xi, dy = v.y[j] - yi, dz = v.z[j] - zi;
    wrap.apply(dx, dy, dz);
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double w = v.m[j] / v.rho[j] * gradients::w_of<K>(r, hinv);
    const double wdx = w * dx, wdy = w * dy, wdz = w * dz;
    txx += wdx * dx;
    txy += wdx * dy;
    txz += wdx * dz;
    tyy += wdy * dy;
    tyz += wdy * dz;
    tzz += wdz * dz;
    const double ux = v.vx[j] - vxi, uy = v.vy[j] - vyi, uz = v.vz[j] - vzi;
    nxx += ux * wdx;
    nxy += ux * wdy;
    nxz += ux * wdz;
    nyx += uy * wdx;
    nyy += uy * wdy;
    nyz += uy * wdz;
    nzx += uz * wdx;
    nzy += uz * wdy;
    nzz += uz * wdz;
    if constexpr (Drift) {
      const double qx = wx[j] - wxi, qy = wy[j] - wyi, qz = wz[j] - wzi;
      if constexpr (Cen > 0) {
        const double om = gradients::central_weight(cen, v.psi[i], v.psi[j]), f = 1.0 - om;
        const double rinv = r > 0 ? 1.0 / r : 0.0;
        const double qdw = qx * wdx + qy * wdy + qz * wdz;
        const double qd = (Cen == 2 ? 0.0 : om * qdw * rinv * rinv);
        // kernel target: V_j (q . Delta) kg, a scalar beside the C-linear sums
        if constexpr (Cen == 2)
          dk += om * v.m[j] / v.rho[j] * (qx * dx + qy * dy + qz * dz) * (-gradients::dwdr_of<K>(r, hinv) * rinv);
        dxx += f * qx * wdx + qd * dx * dx;
        dyy += f * qy * wdy + qd * dy * dy;
        dzz += f * qz * wdz + qd * dz * dz;
        dxy += f * (qx * wdy + qy * wdx) + 2.0 * qd * dx * dy;
        dxz += f * (qx * wdz + qz * wdx) + 2.0 * qd * dx * dz;
        dyz += f * (qy * wdz + qz * wdy) + 2.0 * qd * dy * dz;
      } else {
        dxx += qx * wdx;
        dyy += qy * wdy;
        dzz += qz * wdz;
        dxy += qx * wdy + qy * wdx;
        dxz += qx * wdz + qz * wdx;
        dyz += qy * wdz + qz * wdy;
      }
    }
    if constexpr (Acc) {
      const double qx = ax[j] - axi, qy = ay[j] - ayi, qz = az[j] - azi;
      axx += qx * wdx;
      ayy += qy * wdy;
      azz += qz * wdz;
      axy += qx * wdy + qy * wdx;
      axz += qx * wdz + qz * wdx;
      ayz += qy * wdz + qz * wdy;
    }
  }
  const double t[6] = {txx, txy, txz, tyy, tyz, tzz};
  double c[6];
  if (!invert_tau(t, hinv, cond_max, c)) return false;
  for (int a = 0; a < 6; ++a) out.c[a] = c[a];
  out.fb = 0;
  // C = c / h^2 as a full symmetric matrix, rows x, y, z.
  const double s = hinv * hinv;
  const double cxx = c[0] * s, cxy = c[1] * s, cxz = c[2] * s, cyy = c[3] * s, cyz = c[4] * s, czz = c[5] * s;
  out.D[0] = nxx * cxx + nxy * cxy + nxz * cxz;
  out.D[1] = nxx * cxy + nxy * cyy + nxz * cyz;
  out.D[2] = nxx * cxz + nxy * cyz + nxz * czz;
  out.D[3] = nyx * cxx + nyy * cxy + nyz * cxz;
  out.D[4] = nyx * cxy + nyy * cyy + nyz * cyz;
  out.D[5] = nyx * cxz + nyy * cyz + nyz * czz;
  out.D[6] = nzx * cxx + nzy * cxy + nzz * cxz;
  out.D[7] = nzx * cxy + nzy * cyy + nzz * cyz;
  out.D[8] = nzx * cxz + nzy * cyz + nzz * czz;
  // tr(N C) with N's off-diagonal pairs summed (C symmetric).
  out.drift = dxx * cxx + dyy * cyy + dzz * czz + dxy * cxy + dxz * cxz + dyz * cyz + dk;
  out.div_acc = axx * cxx + ayy * cyy + azz * czz + axy * cxy + axz * cxz + ayz * cyz;
  return true;
}

// D_ab(i) = sum_j V_j (v_j - v_i)_a A_b,ij(h_i): the full velocity gradient with the scheme's
// A_ij (eqs. 11, 14, 15). V_j = scheme volume element.
// Drift = true: also the trace with the drift velocities u (the continuity form's D_1, see
// continuity_divergence), in the same pass. Acc = true: also the trace with the accelerations
// ax/ay/az of the last force evaluation (div a of CD10's analytic D theta/Dt). ISPH takes the
// one-pass kernel above; the loop below serves standard SPH and ISPH's fallback particles.
template <class K, class S, bool Drift = false, bool Acc = false>
inline void gradient_kernel(std::size_t i, std::span<const uint32_t> nbrs,
                            const detail::GasView& v, const detail::Wrap& wrap, double cond_max,
                            GradOut& out, const Extra& e = {}, const gradients::CentralRule& cen = {}) {
  const double *wx = e.wx, *wy = e.wy, *wz = e.wz, *ax = e.ax, *ay = e.ay, *az = e.az;
  if constexpr (S::needs_matrix) {
    const bool fused =
        !(Drift && cen.any()) ? fused_gradient_kernel<K, Drift, Acc, 0>(i, nbrs, v, wrap, cond_max, out, e, cen)
        : cen.kernel > 0      ? fused_gradient_kernel<K, Drift, Acc, 2>(i, nbrs, v, wrap, cond_max, out, e, cen)
                              : fused_gradient_kernel<K, Drift, Acc, 1>(i, nbrs, v, wrap, cond_max, out, e, cen);
    if (fused) return;
    // tau is ill-conditioned (the one-pass kernel found it so): the kernel gradient, C = 0.
    for (double& c : out.c) c = 0;
    out.fb = 1;
  }
  const double c0 = out.c[0], c1 = out.c[1], c2 = out.c[2], c3 = out.c[3], c4 = out.c[4],
               c5 = out.c[5], fb = out.fb;
  const double xi = v.x[i], yi = v.y[i], zi = v.z[i], hinv = 1.0 / v.h[i], rhoi = v.rho[i];
  const double vxi = v.vx[i], vyi = v.vy[i], vzi = v.vz[i];
  const uint32_t* nb = nbrs.data();
  const std::size_t n = nbrs.size();
  double dxx = 0, dxy = 0, dxz = 0, dyx = 0, dyy = 0, dyz = 0, dzx = 0, dzy = 0, dzz = 0, dd = 0, da = 0;
  const double wxi = Drift ? wx[i] : 0.0, wyi = Drift ? wy[i] : 0.0, wzi = Drift ? wz[i] : 0.0;
  const double axi = Acc ? ax[i] : 0.0, ayi = Acc ? ay[i] : 0.0, azi = Acc ? az[i] : 0.0;
#pragma omp simd reduction(+ : dxx, dxy, dxz, dyx, dyy, dyz, dzx, dzy, dzz, dd, da)
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t j = nb[k];
    double dx = v.x[j] - xi, dy = v.y[j] - yi, dz = v.z[j] - zi;
    wrap.apply(dx, dy, dz);
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double rinv = r > 0 ? 1.0 / r : 0.0;
    const gradients::G3 g = S::template A<K>(c0, c1, c2, c3, c4, c5, fb, dx, dy, dz, r, rinv, hinv);
    const double V = S::volume(v.m[j], rhoi, v.rho[j]);
    const double ux = V * (v.vx[j] - vxi), uy = V * (v.vy[j] - vyi), uz = V * (v.vz[j] - vzi);
    dxx += ux * g.x;
    dxy += ux * g.y;
    dxz += ux * g.z;
    dyx += uy * g.x;
    dyy += uy * g.y;
    dyz += uy * g.z;
    dzx += uz * g.x;
    dzy += uz * g.y;
    dzz += uz * g.z;
    if constexpr (Drift) {
      // The forces' pair vector (hydro.isph_pair_terms), with the same weight as theirs.
      const gradients::G3 gc =
          gradients::central_part(g, gradients::central_weight(cen, v.psi[i], v.psi[j]), cen.kernel,
                                  -gradients::dwdr_of<K>(r, hinv) * rinv, dx, dy, dz, rinv);
      dd += V * ((wx[j] - wxi) * gc.x + (wy[j] - wyi) * gc.y + (wz[j] - wzi) * gc.z);
    }
    if constexpr (Acc) da += V * ((ax[j] - axi) * g.x + (ay[j] - ayi) * g.y + (az[j] - azi) * g.z);
  }
  out.drift = dd;
  out.div_acc = da;
  out.D[0] = dxx; out.D[1] = dxy; out.D[2] = dxz;
  out.D[3] = dyx; out.D[4] = dyy; out.D[5] = dyz;
  out.D[6] = dzx; out.D[7] = dzy; out.D[8] = dzz;
}

template <class K, class S>
void gradient_loop(Particles& p, const tree::NeighbourList& nl, std::span<const uint32_t> active,
                   const HydroParams& hp, HydroStats& stats, const Expansion& ex, std::span<double> drift) {
  const bool with_drift = !drift.empty(), with_acc = hp.cd10_analytic && hp.viscosity == ViscosityScheme::CD10 &&
                                                p.ax.size() >= p.n_gas();  // analysis storage has none
  Extra extra;
  if (with_drift) extra.wx = p.vx.data(), extra.wy = p.vy.data(), extra.wz = p.vz.data();
  if (with_acc) extra.ax = p.ax.data(), extra.ay = p.ay.data(), extra.az = p.az.data();
  const detail::GasView v(p);
  const detail::Wrap wrap(p.box);
  auto& g = p.gas;
  const std::ptrdiff_t na = static_cast<std::ptrdiff_t>(active.size());
  std::size_t nfb = 0, pairs = 0;
  // Comoving runs: D = dw/dx from canonical velocities and comoving positions; the physical
  // gradient of v = w/a + H a x is dv/dr = D / a^2 + H 1 (the Hubble flow adds only to the trace).
  const double a2inv = 1.0 / (ex.a * ex.a), hub = ex.hubble, ainv = 1.0 / ex.a;
  // CD10's analytic source, D theta/Dt = div a - tr(D D) (Cullen & Dehnen 2010), physical: the stored
  // ax = a dw/dt (force_assembly.cpp), so div_x(ax) / a^3 is the peculiar div a; D includes the
  // Hubble flow, whose own acceleration adds 3 (d^2a/dt^2)/a (Lagrangian derivative of the
  // physical theta, Hubble part included, as the finite difference measures it).
  const double a3inv = a2inv * ainv, hubble_acc = 3.0 * ex.addot_over_a;
  const gradients::CentralRule cen = hp.central_rule();
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : nfb, pairs)
  for (std::ptrdiff_t k = 0; k < na; ++k) {
    const uint32_t i = active[k];
    const auto nbrs = nl.of(static_cast<std::size_t>(k));
    GradOut o;
    if (with_drift && with_acc) gradient_kernel<K, S, true, true>(i, nbrs, v, wrap, hp.isph_condition_max, o, extra, cen);
    else if (with_drift) gradient_kernel<K, S, true>(i, nbrs, v, wrap, hp.isph_condition_max, o, extra, cen);
    else if (with_acc) gradient_kernel<K, S, false, true>(i, nbrs, v, wrap, hp.isph_condition_max, o, extra);
    else gradient_kernel<K, S>(i, nbrs, v, wrap, hp.isph_condition_max, o);
    if (with_drift) drift[static_cast<std::size_t>(k)] = o.drift;
    pairs += nbrs.size() * (S::needs_matrix ? 2 : 1);
    for (int a = 0; a < 6; ++a) g.c[a][i] = o.c[a];
    g.isph_fallback[i] = o.fb > 0 ? 1 : 0;
    nfb += o.fb > 0;
    double* D = o.D;
    for (int c = 0; c < 9; ++c) D[c] *= a2inv;
    D[0] += hub;
    D[4] += hub;
    D[8] += hub;
    const double div = D[0] + D[4] + D[8];                       // eq. (14)
    const double cx = D[7] - D[5], cy = D[2] - D[6], cz = D[3] - D[1];  // eq. (15)
    g.div_v[i] = div;
    g.curl_x[i] = cx;
    g.curl_y[i] = cy;
    g.curl_z[i] = cz;
    const double curl = std::sqrt(cx * cx + cy * cy + cz * cz);
    const double eps = hp.balsara_epsilon * g.sound_speed[i] / g.h[i] * ainv;
    const double den = std::abs(div) + curl + eps;
    g.balsara[i] = den > 0 ? std::abs(div) / den : 1.0;  // eq. (20)
    // CD10 shear: S = sym(D) - (div/3) 1, tr(S S^T) (scratch in alpha_loc, see hydro.hpp).
    const double t = div / 3.0;
    const double sxx = D[0] - t, syy = D[4] - t, szz = D[8] - t;
    const double sxy = 0.5 * (D[1] + D[3]), sxz = 0.5 * (D[2] + D[6]), syz = 0.5 * (D[5] + D[7]);
    g.alpha_loc[i] = sxx * sxx + syy * syy + szz * szz + 2 * (sxy * sxy + sxz * sxz + syz * syz);
    if (with_acc) {
      const double trDD = D[0] * D[0] + D[4] * D[4] + D[8] * D[8] + 2 * (D[1] * D[3] + D[2] * D[6] + D[5] * D[7]);
      g.div_v_dt[i] = o.div_acc * a3inv - trDD + hubble_acc;
    }
  }
  stats.isph_fallbacks += nfb;
  stats.pairs_gradients += pairs;
}

}  // namespace

void continuity_divergence(const Particles& p, const tree::NeighbourList& nl,
                           std::span<const uint32_t> active, const HydroParams& hp, const double* ux,
                           const double* uy, const double* uz, std::span<double> out) {
  if (nl.size() != active.size() || out.size() != active.size())
    throw std::invalid_argument("continuity_divergence: one neighbour list and one output per active particle");
  with_kernel_and_scheme(hp, [&](auto kk, auto ss) {
    using K = decltype(kk);
    using S = decltype(ss);
    const detail::GasView v(p);
    const detail::Wrap wrap(p.box);
    const auto& g = p.gas;
    const gradients::CentralRule cen = hp.central_rule();
    const std::ptrdiff_t na = static_cast<std::ptrdiff_t>(active.size());
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t k = 0; k < na; ++k) {
      const uint32_t i = active[static_cast<std::size_t>(k)];
      const auto nbrs = nl.of(static_cast<std::size_t>(k));
      const double xi = v.x[i], yi = v.y[i], zi = v.z[i], hinv = 1.0 / v.h[i], rhoi = v.rho[i];
      const double s = hinv * hinv;  // GasFields::c holds h^2 C
      const double c0 = S::needs_matrix ? g.c[0][i] * s : 0, c1 = S::needs_matrix ? g.c[1][i] * s : 0,
                   c2 = S::needs_matrix ? g.c[2][i] * s : 0, c3 = S::needs_matrix ? g.c[3][i] * s : 0,
                   c4 = S::needs_matrix ? g.c[4][i] * s : 0, c5 = S::needs_matrix ? g.c[5][i] * s : 0;
      const double fb = S::needs_matrix ? double(g.isph_fallback[i]) : 0.0;
      const double psi_i = v.psi[i];
      const double uxi = ux[i], uyi = uy[i], uzi = uz[i];
      const uint32_t* nb = nbrs.data();
      const std::size_t n = nbrs.size();
      double d = 0;
#pragma omp simd reduction(+ : d)
      for (std::size_t q = 0; q < n; ++q) {
        const uint32_t j = nb[q];
        double dx = v.x[j] - xi, dy = v.y[j] - yi, dz = v.z[j] - zi;
        wrap.apply(dx, dy, dz);
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double rinv = r > 0 ? 1.0 / r : 0.0;
        const gradients::G3 a = gradients::central_part(
            S::template A<K>(c0, c1, c2, c3, c4, c5, fb, dx, dy, dz, r, rinv, hinv),
            gradients::central_weight(cen, psi_i, v.psi[j]), cen.kernel,
            -gradients::dwdr_of<K>(r, hinv) * rinv, dx, dy, dz, rinv);
        const double V = S::volume(v.m[j], rhoi, v.rho[j]);
        d += V * ((ux[j] - uxi) * a.x + (uy[j] - uyi) * a.y + (uz[j] - uzi) * a.z);
      }
      out[static_cast<std::size_t>(k)] = d;
    }
  });
}

bool isph_matrix(const Particles& p, std::size_t i, std::span<const uint32_t> nbrs, kernels::KernelKind kernel,
                 double cond_max, double c[6]) {
  const detail::GasView v(p);
  const detail::Wrap wrap(p.box);
  const bool ok = kernels::with_kernel(kernel, [&](auto k) { return tau_inverse<decltype(k)>(i, nbrs, v, wrap, cond_max, c); });
  if (ok) {
    const double s = 1.0 / (p.gas.h[i] * p.gas.h[i]);
    for (int a = 0; a < 6; ++a) c[a] *= s;
  }
  return ok;
}

void compute_matrices(Particles& p, const tree::NeighbourList& nl, std::span<const uint32_t> idx,
                      const HydroParams& hp) {
  if (hp.gradients != GradientScheme::Integral || idx.empty()) return;
  if (nl.size() != idx.size()) throw std::invalid_argument("compute_matrices: one neighbour list per particle");
  p.gas.ensure_gradient_fields();
  kernels::with_kernel(hp.kernel, [&](auto kk) {
    using K = decltype(kk);
    const detail::GasView v(p);
    const detail::Wrap wrap(p.box);
    auto& g = p.gas;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(idx.size());
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
      const uint32_t i = idx[static_cast<std::size_t>(k)];
      double c[6];
      const bool ok = tau_inverse<K>(i, nl.of(static_cast<std::size_t>(k)), v, wrap, hp.isph_condition_max, c);
      for (int a = 0; a < 6; ++a) g.c[a][i] = ok ? c[a] : 0.0;
      g.isph_fallback[i] = ok ? 0 : 1;
    }
  });
}

void compute_jump_weights(Particles& p, const tree::NeighbourList& nl, std::span<const uint32_t> idx,
                          const HydroParams& hp) {
  if (!hp.central_rule().use_psi || idx.empty()) return;
  if (nl.size() != idx.size()) throw std::invalid_argument("compute_jump_weights: one neighbour list per particle");
  p.gas.ensure_gradient_fields();
  const double zeta = kernel_support(hp);
  const bool grad = hp.jump_gradient;
  const detail::GasView v(p);
  const detail::Wrap wrap(p.box);
  auto& g = p.gas;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(idx.size());
  kernels::with_kernel(hp.kernel, [&](auto kk) {
    using K = decltype(kk);
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
      const uint32_t i = idx[static_cast<std::size_t>(k)];
      const double xi = v.x[i], yi = v.y[i], zi = v.z[i], r2 = zeta * zeta * v.h[i] * v.h[i];
      const double hinv = 1.0 / v.h[i], vi = v.m[i] / v.rho[i];
      double vmax = vi, vmin = vi, pmax = v.P[i], pmin = pmax;
      // tau (eq. 9) and b = sum_j V_j W_ij d_ij Delta_ij with d_ij = 2 (V_j - V_i) / (V_j + V_i), the
      // symmetric relative difference (ln(V_j / V_i) to second order, without a log per pair).
      // One vector loop, masked to r_ij < zeta h_i (the lists reach max(h_i, h_j)).
      double t0 = 0, t1 = 0, t2 = 0, t3 = 0, t4 = 0, t5 = 0, b0 = 0, b1 = 0, b2 = 0;
      const auto nbrs = nl.of(static_cast<std::size_t>(k));
      const uint32_t* nb = nbrs.data();
      const std::size_t nn = nbrs.size();
#pragma omp simd reduction(max : vmax, pmax) reduction(min : vmin, pmin) \
    reduction(+ : t0, t1, t2, t3, t4, t5, b0, b1, b2)
      for (std::size_t q = 0; q < nn; ++q) {
        const uint32_t j = nb[q];
        double dx = v.x[j] - xi, dy = v.y[j] - yi, dz = v.z[j] - zi;
        wrap.apply(dx, dy, dz);
        const double d2 = dx * dx + dy * dy + dz * dz;
        const bool in = d2 < r2;
        const double vj = v.m[j] / v.rho[j], pj = v.P[j];
        vmax = std::max(vmax, in ? vj : vi);
        vmin = std::min(vmin, in ? vj : vi);
        pmax = std::max(pmax, in ? pj : v.P[i]);
        pmin = std::min(pmin, in ? pj : v.P[i]);
        if (grad) {
          const double w = in ? vj * gradients::w_of<K>(std::sqrt(d2), hinv) : 0.0;
          t0 += w * dx * dx, t1 += w * dx * dy, t2 += w * dx * dz;
          t3 += w * dy * dy, t4 += w * dy * dz, t5 += w * dz * dz;
          const double f = w * 2.0 * (vj - vi) / (vj + vi);
          b0 += f * dx, b1 += f * dy, b2 += f * dz;
        }
      }
      const double t[6] = {t0, t1, t2, t3, t4, t5}, b[3] = {b0, b1, b2};
      double on = 0;
      if (grad) {
        // h |C b| = |(h^2 C) b| / h: the ISPH gradient (eqs. 8-10) of ln V, dimensionless; 0 where
        // tau is singular.
        double c[6];
        if (invert_tau(t, hinv, hp.isph_condition_max, c)) {
          const double gx = c[0] * b[0] + c[1] * b[1] + c[2] * b[2];
          const double gy = c[1] * b[0] + c[3] * b[1] + c[4] * b[2];
          const double gz = c[2] * b[0] + c[4] * b[1] + c[5] * b[2];
          const double q = hinv * std::sqrt(gx * gx + gy * gy + gz * gz);  // c = h^2 C
          on = gradients::ramp(q, hp.jump_gradient_lo, hp.jump_gradient_hi);
        }
      } else {
        on = gradients::jump_weight_of(vmax, vmin, hp.jump_ratio_lo, hp.jump_ratio_hi);
      }
      // A contact (pressure continuous), not a shock (pressure jumps): withdrawn where P varies by
      // more than a factor jump_pressure_lo -> hi over the kernel (with it across shocks, the 32^3
      // Sedov glass heated the gas ahead and the lattice blast's radius fell to -5.5%).
      const double off = gradients::jump_weight_of(pmax, pmin, hp.jump_pressure_lo, hp.jump_pressure_hi);
      g.jump_weight[i] = on * (1.0 - off);
    }
  });
}

void compute_gradients(Particles& p, const tree::NeighbourList& nl,
                       std::span<const uint32_t> active, const HydroParams& hp,
                       HydroStats& stats, const Expansion& ex, std::span<double> drift_divergence) {
  if (nl.size() != active.size())
    throw std::invalid_argument("compute_gradients: one neighbour list per active particle");
  if (!drift_divergence.empty() && drift_divergence.size() != active.size())
    throw std::invalid_argument("compute_gradients: one drift divergence per active particle");
  p.gas.ensure_density_fields();  // reads P and c
  p.gas.ensure_gradient_fields();
  with_kernel_and_scheme(hp, [&](auto k, auto s) {
    gradient_loop<decltype(k), decltype(s)>(p, nl, active, hp, stats, ex, drift_divergence);
  });
}

}  // namespace isph::hydro
