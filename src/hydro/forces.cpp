// Hydro accelerations and entropy sources: momentum eq. (13), artificial viscosity eqs. (16)-(19)
// with the Balsara factor (20), entropy equation (21) with the AV heating and the artificial
// conduction of eqs. (22)-(23); signal velocities and the Cullen & Dehnen (2010) limiter xi_i.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "eos/eos.hpp"
#include "hydro/gradients/integral.hpp"
#include "hydro/gradients/standard.hpp"
#include "hydro/dispatch.hpp"
#include "hydro/hydro.hpp"
#include "hydro/soa_view.hpp"

namespace isph::hydro {
namespace {

struct ForceOut {
  double ax, ay, az;
  double q_av;   // (1/2) sum_j m_j Pi_ij v_ij . A-bar_ij   (du/dt from AV)
  double du_ac;  // eq. (22)
  double v_sig;  // max_j v_ij^AV, eq. (19)
  double R;      // CD10: sum_j sign(theta_j) m_j W_ij(h_i)
  double w_corr; // sum_j m_j v_ij . (A_ij(h_i) - grad_i W_ij(h_i)) (ISPH energy consistency)
  double lap_u;  // sum_j (m_j/rho_j) (u_i - u_j) W'(r_ij, h_i) / r_ij: half of Brookshaw's lap u (Lim only)
};

struct ForceConsts {
  double balsara_w;  // 1: f_ij = (f_i + f_j)/2; 0: f_ij = 1
  double alpha_c;    // alpha^C of eq. (22), 0 when conduction is off
  double visc_limit; // 1 / alpha_max with hydro.conduction_limiter = "viscosity", else 0
  double mach_limit; // 1 with hydro.conduction_limiter = "mach", else 0
  gradients::CentralRule central;  // hydro.isph_pair_terms (ISPH): the pairs' central weight
  double gm1_inv;    // 1 / (gamma - 1)
  bool energy_corr;  // hydro.isph_momentum = *_entropy_corrected
  bool volume_form;  // ISPH volume*: P_i/(rho_i rho_j); else P_i/(Omega_i rho_i^2) with the grad-h
                     // factor 1/Omega_i (standard SPH, ISPH eq13*) (force_loop)
  // Comoving runs (Expansion; all 1 or 0 in static coordinates): 1/a, H a^2 (Hubble part of
  // v_ij . r_ij in comoving units), H a, and a^(3 - 3 gamma) for the pressure term of dw/dt.
  double ainv, hub_a2, hub_a, pfac;
  // hydro.conduction_switch = "price2008": the pair's alpha^C is alpha_c (1) times sw_a (alpha^C_i +
  // alpha^C_j) / 2 + sw_b, with sw_a = 1, sw_b = 0; without the switch sw_a = 0, sw_b = 1 (the
  // constant alpha^C, exactly). Taken in the limiter's kernel (Lim), as a limiter factor; that
  // kernel also sums the switch's lap u (ForceOut::lap_u), so the switch needs no pass of its own.
  double sw_a, sw_b;
};

// All pair terms use Delta = r_j - r_i, A_i = A_ij(h_i), A_j = A~_ij(h_j) and
// A-bar = (A_i + A_j)/2 (eq. 17); exchanging i and j flips the sign of A_i, A_j, A-bar and of
// every pair force below, so sum_i m_i a_i = 0 to rounding over symmetric lists.
// Corr: accumulate w_corr (hydro.isph_momentum = *_entropy_corrected only; a template flag so
// the other forms do not pay for its kernel derivative in the vector loop).
// Vf: the volume forms' P_i/(rho_i rho_j) (else P_i/(Omega_i rho_i^2)); a template flag because
// GCC 12 does not vectorise a select on a loop-invariant bool.
// Ce: hydro.isph_pair_terms = "central" (gradients::central_part on A_i, A_j); Lim: a
// hydro.conduction_limiter is set (its division per pair cost 0.5 us per particle-step at 64^3).
template <class K, class S, bool Corr, bool Vf, bool Ce, bool Lim>
inline void force_kernel(std::size_t i, std::span<const uint32_t> nbrs, const detail::GasView v,
                         const detail::Wrap& wrap, const ForceConsts& fc, ForceOut& out) {
  const double xi = v.x[i], yi = v.y[i], zi = v.z[i];
  const double vxi = v.vx[i], vyi = v.vy[i], vzi = v.vz[i];
  const double hinv_i = 1.0 / v.h[i], rhoi = v.rho[i], psi_i = Ce ? v.psi[i] : 0.0;
  const double pfac = fc.pfac, ainv = fc.ainv, hub_a2 = fc.hub_a2, hub_a = fc.hub_a;
  // Pressure term P_i/(Omega_i rho_i^2) of eq. (13); the volume forms drop 1/Omega (see
  // force_loop and docs/DESIGN.md): A_ij is already exact for linear fields.
  constexpr bool om = !Vf, vf = Vf;
  const double qi = pfac * v.P[i] / ((om ? v.omega[i] : 1.0) * rhoi);  // times 1/rho_i or 1/rho_j
  const double oi_rhoi = v.omega[i] * rhoi;  // volume form: its work over the adiabatic factor, times rho_j
  const double ci = v.cs[i], alphai = v.alpha[i], fi = v.balsara[i];
  const double ui = v.P[i] / rhoi * fc.gm1_inv;  // u = A rho^(gamma-1)/(gamma-1) = P/((gamma-1) rho)
  // GasFields::c holds h^2 C: C(i) = c / h_i^2; C(j) likewise with j's h of the moment (cs below).
  const double si = hinv_i * hinv_i;
  const double c0 = v.c0[i] * si, c1 = v.c1[i] * si, c2 = v.c2[i] * si, c3 = v.c3[i] * si, c4 = v.c4[i] * si,
               c5 = v.c5[i] * si, fbi = v.fb[i];
  const double bw = fc.balsara_w, ac = fc.alpha_c, gm1_inv = fc.gm1_inv;
  const double aci = Lim ? v.alpha_c[i] : 0.0;
  const uint32_t* nb = nbrs.data();
  const std::size_t n = nbrs.size();
  double ax = 0, ay = 0, az = 0, qav = 0, duac = 0, vsig = 0, R = 0, wc = 0, lap = 0;
  constexpr bool kCorr = S::needs_matrix && Corr;
#pragma omp simd reduction(+ : ax, ay, az, qav, duac, R, wc, lap) reduction(max : vsig)
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t j = nb[k];
    double dx = v.x[j] - xi, dy = v.y[j] - yi, dz = v.z[j] - zi;
    wrap.apply(dx, dy, dz);
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double rinv = r > 0 ? 1.0 / r : 0.0;
    const double hinv_j = 1.0 / v.h[j], rhoj = v.rho[j], mj = v.m[j];
    // eqs. (11)-(12)
    gradients::G3 Ai = S::template A<K>(c0, c1, c2, c3, c4, c5, fbi, dx, dy, dz, r, rinv, hinv_i);
    // j's fallback flag from its C: a fallback has C = 0, any other C is the inverse of a
    // positive-definite tau (C_xx > 0). (Reading isph_fallback, bytes, would stop vectorisation.)
    const double c0j = v.c0[j];
    const double fbj = c0j == 0.0 ? 1.0 : 0.0;
    gradients::G3 Aj = S::template A<K>(c0j, v.c1[j], v.c2[j], v.c3[j], v.c4[j], v.c5[j], fbj, dx, dy, dz, r, rinv,
                                        hinv_j, hinv_j * hinv_j);
    if constexpr (Ce) {
      const double w = gradients::central_weight(fc.central, psi_i, v.psi[j]);
      const double km = fc.central.kernel;
      Ai = gradients::central_part(Ai, w, km, -gradients::dwdr_of<K>(r, hinv_i) * rinv, dx, dy, dz, rinv);
      Aj = gradients::central_part(Aj, w, km, -gradients::dwdr_of<K>(r, hinv_j) * rinv, dx, dy, dz, rinv);
    }
    const double omj = v.omega[j];  // loaded unconditionally: a conditional load stops vectorisation
    const double qj = pfac * v.P[j] / ((om ? omj : 1.0) * rhoj);
    const double pi_i = qi / (vf ? rhoj : rhoi), pi_j = qj / (vf ? rhoi : rhoj);
    // AV, eqs. (17)-(19): v_ij = v_i - v_j, r_ij = r_i - r_j = -Delta. Comoving: with the
    // physical v_ij = w_ij / a - H a Delta and r_ij = -a Delta, v_ij . r_ij = vr + H a^2 r^2 and
    // mu = min(v_ij . r_ij, 0) / (a r): the Hubble flow separates pairs (no AV in pure
    // expansion); Pi below is the physical one times a^-3 (comoving rho), so that -m Pi A-bar
    // is its share of dw/dt directly.
    const double vijx = vxi - v.vx[j], vijy = vyi - v.vy[j], vijz = vzi - v.vz[j];
    const double vr = -(vijx * dx + vijy * dy + vijz * dz);  // w_ij . r_ij (comoving)
    const double mu = std::min(vr + hub_a2 * r * r, 0.0) * rinv * ainv;
    const double vs = ci + v.cs[j] - 3.0 * mu;
    const double rho_ij = 0.5 * (rhoi + rhoj);
    const double f_ij = 1.0 + bw * (0.5 * (fi + v.balsara[j]) - 1.0);
    const double Pi = -0.5 * (alphai + v.alpha[j]) * 0.5 * vs * mu / rho_ij * f_ij;  // eq. (18), >= 0
    const double abx = 0.5 * (Ai.x + Aj.x), aby = 0.5 * (Ai.y + Aj.y), abz = 0.5 * (Ai.z + Aj.z);
    // eq. (13) + eq. (16)
    ax -= mj * (pi_i * Ai.x + pi_j * Aj.x + Pi * abx);
    ay -= mj * (pi_i * Ai.y + pi_j * Aj.y + Pi * aby);
    az -= mj * (pi_i * Ai.z + pi_j * Aj.z + Pi * abz);
    const double dab = dx * abx + dy * aby + dz * abz;  // Delta . A-bar
    // AV heating with the physical v_ij . A-bar (a times the physical du/dt when comoving).
    qav += 0.5 * mj * Pi * (ainv * (vijx * abx + vijy * aby + vijz * abz) - hub_a * dab);
    // eqs. (22)-(23): Delta^{ij} . A-bar = -(Delta . A-bar); v^AC = |v_ij . r_ij| / r_ij with
    // the peculiar velocity (a uniform Hubble flow must not conduct heat).
    const double uj = v.P[j] / rhoj * gm1_inv;
    const double vac = std::abs(vr) * rinv * ainv;
    // hydro.conduction_limiter = "viscosity" (SPHENIX, Borrow et al. 2022, as in SWIFT):
    // alpha^C_ij = alpha^C max(0, 1 - max(alpha_i, alpha_j) / alpha_max), conduction off where the
    // AV is fully on (shocks); the pair max keeps the exchange symmetric (energy conserved).
    // hydro.conduction_limiter = "mach": times max(0, 1 - v^AC / min(c_i, c_j)), off where the
    // pair moves supersonically for its colder member (shock fronts and the gas ahead of them).
    // Both factors are exactly 1 when their limiter is off (results unchanged).
    if constexpr (Lim) {
      const double cmin = std::max(std::min(ci, v.cs[j]), 1e-300);
      const double lim = std::max(0.0, 1.0 - std::max(alphai, v.alpha[j]) * fc.visc_limit) *
                         std::max(0.0, 1.0 - fc.mach_limit * vac / cmin) *
                         (fc.sw_b + fc.sw_a * 0.5 * (aci + v.alpha_c[j]));
      duac -= mj * vac / rho_ij * ac * lim * (ui - uj) * dab * rinv;
      // The conduction switch's lap u (Brookshaw 1985), in the same pass over the pairs.
      lap += mj / rhoj * (ui - uj) * gradients::dwdr_of<K>(r, hinv_i) * rinv;
    } else {
      duac -= mj * vac / rho_ij * ac * (ui - uj) * dab * rinv;
    }
    vsig = std::max(vsig, vs);
    const double dvj = v.div_v[j];
    const double sgn = dvj > 0 ? 1.0 : (dvj < 0 ? -1.0 : 0.0);
    R += sgn * mj * gradients::w_of<K>(r, hinv_i);
    if constexpr (kCorr) {
      // v_ij . grad_i W_ij(h_i) = W'(r) (v_ij . r_ij) / r: the rate the summation density (1)
      // implies; the ISPH momentum equation does work with A_ij instead.
      const double dw = gradients::dwdr_of<K>(r, hinv_i);
      // Peculiar velocities (comoving): the Hubble flow's adiabatic cooling is exact in A.
      const double sw = dw * vr * rinv * ainv;
      // Work of i's pressure term per P_i/(Omega_i rho_i^2): 1 (eq13), Omega_i rho_i / rho_j (volume).
      const double s_w = vf ? oi_rhoi / rhoj : 1.0;
      const double d = ainv * s_w * (vijx * Ai.x + vijy * Ai.y + vijz * Ai.z) - sw;
      wc += mj * d;
    }
  }
  out = {ax, ay, az, qav, duac, vsig, R, wc, lap};
}

template <class K, class S>
void force_loop(Particles& p, const tree::NeighbourList& nl, std::span<const uint32_t> active,
                const HydroParams& hp, HydroStats& stats, const Expansion& ex) {
  const detail::GasView v(p);
  const detail::Wrap wrap(p.box);
  const double a = ex.a, gamma = hp.gamma;
  const bool comoving = a != 1.0 || ex.hubble != 0.0;
  // Energy budget of one evaluation (static coordinates, symmetric lists, pair antisymmetry
  // A~_ji(h_i) = -A_ij(h_i)), with p_i the pressure factor of eq. (13) and eq. (21) adiabatic:
  //   dE_kin/dt = -sum_i m_i p_i sum_j m_j v_ij . A_ij(h_i),
  //   dE_th/dt  =  sum_i m_i (P_i/rho_i^2) drho_i/dt,  drho_i/dt = (1/Omega_i) sum_j m_j v_ij . grad_i W_ij(h_i)
  // (the summation density (1) with h_i(rho_i), eq. 2). eq13: p_i = P_i/(Omega_i rho_i^2); for a
  // uniform compression its work is P_i/(Omega_i rho_i^2) 3 rho_i against P_i/rho_i^2 3 rho_i, a
  // first-order (1/Omega_i - 1) error. volume: p_i = P_i/(rho_i rho_j), work
  // (P_i/rho_i) sum_j (m_j/rho_j) v_ij . A_ij = -(P_i/rho_i) (div v)_ISPH, exact for linear v
  // (C tau = 1, tau with the same m_j/rho_j), so the bracket vanishes to first order. Neither is
  // exact: the force is not the gradient of the summation-density energy, and particle-scale
  // motions on a glass gain energy with both (docs/VALIDATION.md, issue 9); the *_entropy_corrected
  // forms put the residual into dA/dt, which closes the budget to rounding.
  const bool isph = S::needs_matrix;
  // Continuity: the volume force; rho_i is then the continuity-equation density (the
  // integrator's), for which the bracket above vanishes identically.
  const bool volume = hp.isph_momentum == IsphMomentum::Volume ||
                      hp.isph_momentum == IsphMomentum::VolumeEntropyCorrected ||
                      hp.isph_momentum == IsphMomentum::Continuity;
  const bool sw = hp.conduction && hp.conduction_switch == ConductionSwitch::Price2008;
  const ForceConsts fc{hp.balsara ? 1.0 : 0.0, hp.conduction ? (sw ? 1.0 : hp.conduction_alpha) : 0.0,
                       hp.conduction_limiter == ConductionLimiter::Viscosity ? 1.0 / hp.alpha_max : 0.0,
                       hp.conduction_limiter == ConductionLimiter::Mach ? 1.0 : 0.0,
                       hp.central_rule(),
                       1.0 / (gamma - 1.0),
                       isph && (hp.isph_momentum == IsphMomentum::Eq13EntropyCorrected ||
                                hp.isph_momentum == IsphMomentum::VolumeEntropyCorrected),
                       isph && volume,
                       1.0 / a, ex.hubble * a * a, ex.hubble * a,
                       comoving ? std::pow(a, 3.0 - 3.0 * gamma) : 1.0,
                       sw ? 1.0 : 0.0, sw ? 0.0 : 1.0};
  // Comoving entropy rate: dA/dt = (gamma-1) rho_c^(1-gamma) a^(3 gamma - 3) du/dt with the
  // physical du/dt = q_av / a + a^(2 - 3 gamma) (du_ac + pi_c corr) (pi_c from P_c, rho_c).
  const double e_av = comoving ? std::pow(a, 3.0 * gamma - 4.0) : 1.0, e_cond = 1.0 / a;
  const double u_cond = comoving ? std::pow(a, 2.0 - 3.0 * gamma) : 1.0;
  const double s_fac = std::pow(a, -1.0 + 1.5 * (1.0 - gamma));
  auto& g = p.gas;
  const std::ptrdiff_t na = static_cast<std::ptrdiff_t>(active.size());
  std::size_t pairs = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : pairs)
  for (std::ptrdiff_t k = 0; k < na; ++k) {
    const uint32_t i = active[k];
    const auto nbrs = nl.of(static_cast<std::size_t>(k));
    ForceOut o;
    // Template flags for the default paths (continuity / volume ISPH, standard SPH) so that they
    // pay for neither the central projection nor the conduction limiter when those are off; the
    // comparison forms take the limiter's general arithmetic (exactly 1 when no limiter is set).
    const bool ce = fc.central.any(), lim = fc.visc_limit > 0 || fc.mach_limit > 0 || fc.sw_a > 0;
    if constexpr (S::needs_matrix) {
      if (fc.volume_form && !fc.energy_corr) {
        if (ce)
          lim ? force_kernel<K, S, false, true, true, true>(i, nbrs, v, wrap, fc, o)
              : force_kernel<K, S, false, true, true, false>(i, nbrs, v, wrap, fc, o);
        else
          lim ? force_kernel<K, S, false, true, false, true>(i, nbrs, v, wrap, fc, o)
              : force_kernel<K, S, false, true, false, false>(i, nbrs, v, wrap, fc, o);
      } else if (fc.volume_form) {
        ce ? force_kernel<K, S, true, true, true, true>(i, nbrs, v, wrap, fc, o)
           : force_kernel<K, S, true, true, false, true>(i, nbrs, v, wrap, fc, o);
      } else if (fc.energy_corr) {
        ce ? force_kernel<K, S, true, false, true, true>(i, nbrs, v, wrap, fc, o)
           : force_kernel<K, S, true, false, false, true>(i, nbrs, v, wrap, fc, o);
      } else {
        ce ? force_kernel<K, S, false, false, true, true>(i, nbrs, v, wrap, fc, o)
           : force_kernel<K, S, false, false, false, true>(i, nbrs, v, wrap, fc, o);
      }
    } else {
      lim ? force_kernel<K, S, false, false, false, true>(i, nbrs, v, wrap, fc, o)
          : force_kernel<K, S, false, false, false, false>(i, nbrs, v, wrap, fc, o);
    }
    pairs += nbrs.size();
    p.ax[i] = o.ax;
    p.ay[i] = o.ay;
    p.az[i] = o.az;
    const double rho = g.rho[i];
    g.du_dt_cond[i] = u_cond * o.du_ac;
    if (sw) {
      // The switch's source S_i = h |lap u| / sqrt(u), physical (Price 2008; hydro.hpp): comoving,
      // u = P_c / ((gamma - 1) rho_c) is a^(3 gamma - 3) times the physical one and lengths are
      // comoving, so S = a^-1 a^((3 - 3 gamma) / 2) h |lap_x u| / sqrt(u).
      const double ui = eos::IdealGas{gamma}.u_from_pressure(g.pressure[i], rho);
      g.alpha_c_source[i] = ui > 0 ? s_fac * g.h[i] * std::abs(2.0 * o.lap_u) / std::sqrt(ui) : 0.0;
    }
    // eq. (21). With hydro.isph_momentum = *_entropy_corrected the entropy also receives the difference between
    // the work of the ISPH pressure force, P/(Omega rho^2) sum m v_ij . A_ij (the energy equation
    // of Garcia-Senz et al. 2012), and the adiabatic rate implied by the summation density,
    // P/(Omega rho^2) sum m v_ij . grad W_ij: total energy is then conserved as in standard SPH.
    // The term vanishes where A_ij = grad W_ij (the continuum limit, and the standard scheme).
    // No bound on the term: an earlier clamp to sum_j m_j |v_ij . grad W_ij| bound in the Evrard
    // collapse (A_ij differs from grad W_ij by more than |grad W_ij| on the stretched lattice)
    // and cost 3.7% of the energy there (0.18% without); a negative A it could cause is prevented
    // by the integrator's limit on the entropy decrease per step (simulation.cpp, open_kick).
    const double corr = o.w_corr;
    const double pi_i = g.pressure[i] / (g.omega[i] * rho * rho);
    g.dentropy_dt[i] = (gamma - 1.0) / std::pow(rho, gamma - 1.0) *
                       (e_av * o.q_av + e_cond * (o.du_ac + pi_i * corr));
    g.v_sig[i] = o.v_sig;
    // CD10 eq. (18): xi = |2(1-R)^4 theta|^2 / (|2(1-R)^4 theta|^2 + tr(S S^T)); the shear norm
    // was left in alpha_loc by compute_gradients.
    const double R = o.R / rho, omr = 1.0 - R;
    const double t = 2.0 * omr * omr * omr * omr * g.div_v[i];
    const double num = t * t, den = num + g.alpha_loc[i];
    // No divergence and no shear (gas at rest ahead of a shock): nothing to limit, xi = 1, so
    // that the analytic source (div a of the arriving shock) can raise alpha in time.
    g.alpha_loc[i] = den > 0 ? num / den : 1.0;
  }
  stats.pairs_forces += pairs;
}

}  // namespace

void compute_forces(Particles& p, const tree::NeighbourList& nl, std::span<const uint32_t> active,
                    const HydroParams& hp, HydroStats& stats, const Expansion& ex) {
  if (nl.size() != active.size())
    throw std::invalid_argument("compute_forces: one neighbour list per active particle");
  with_kernel_and_scheme(hp, [&](auto k, auto s) {
    force_loop<decltype(k), decltype(s)>(p, nl, active, hp, stats, ex);
  });
}

}  // namespace isph::hydro
