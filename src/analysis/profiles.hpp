#pragma once
// Turbulence-related radial profiles of a cluster (Valdarnini 2019, Sect. 5.1.4 and 5.2,
// eqs. 40-46), plus the particle gradient operator they (and the shock finder, shocks.hpp) use.
//
// Shells: n_bins radial bins in r/r200 (logarithmic or linear); each bin's test radius r_b (the
// geometric mean of the edges for log bins, the midpoint for linear bins) carries a spherical
// shell of n_mu x n_phi = 40 x 40 points x_g, uniform in cos(theta) (bin centres of [-1, 1]) and
// phi (bin centres of [0, 2 pi)) (Sect. 5.1.4). At each x_g a field is SPH-interpolated from the
// gas particles,  f(x_g) = sum_j (m_j/rho_j) f_j W(|x_g - x_j|, h_j)  (standard SPH sum; the
// Shepard-normalised sum is an option), and the shell value is the mean over the 1600 points.
//
// Interpretation choices (each column is documented in profiles.cpp next to its formula):
//  * eps_d(r) = dv(r)^3 / l(r) and Gamma_t(r) = rho_g(r) eps_d(r) from the shell averages dv(r),
//    l(r), rho_g(r) ("Spherical averaged quantities dv(r) and l(r) are then defined by averaging
//    over the grid points"); E_turb = rho_g(r) dv(r)^2 / 2, E_kin = rho_g(r) vbar(r)^2 / 2 with
//    vbar(r) the shell mean of |vbar_i| (the filter's mean velocity, eq. 31, in the cluster frame;
//    without a filter mean, |v_i - v_bulk|), E_th = P(r) / (gamma - 1) (= 3 k_B T rho / 2 mu m_p
//    for gamma = 5/3).
//  * Filter mask (ProfileInputs::filter_masked): see there; without one, dv, l, vbar use the same
//    interpolation as every other field.
//  * Enstrophy eps_i = omega_i^2 / 2 (eq. 40) per particle, then interpolated and averaged.
//  * Filling factor (eq. 41): f_omega = sum f_i V_i / sum V_i over the gas particles whose radius
//    falls in the bin, V_i = m_i / rho_i, f_i = 1 if omega_i > N H_0 (N = 10 eddy turnovers, H_0
//    the Hubble constant in code units: the z = 0 form of omega > N / t_age).
//  * Eq. (43) terms per particle from particle gradients (ParticleGradients, ISPH by default):
//    F_adv = -(eps div u + u . grad eps), F_stretch = omega_a omega_b d_b u_a, F_comp = -eps div u,
//    F_baroc = omega . (grad rho x grad P) / rho^2, F_diss = nu omega . (lap omega + curl G),
//    G_b = (1/rho) d_a rho S_ab with S the traceless strain, nu_i = alpha_i c_i h_i / 10;
//    lap omega and curl G by applying the gradient operator twice. u is the velocity relative to
//    the cluster bulk velocity (only F_adv depends on that choice).
//  * omega_BV (eq. 44) = Omega_K sqrt(alpha_S / gamma), Omega_K = sqrt(G M(<r) / r^3), M(<r) the
//    mass of all particles (all types) within r of the centre, alpha_S = dln S/dln r by centred
//    differences of ln S(r) in ln r (one-sided at the ends) or a fixed value (the paper sets
//    alpha_S = 1.1 for cl = 133). S is the entropic function A = P / rho^gamma (proportional to
//    k_B T / n_e^(2/3)). Where alpha_S <= 0 omega_BV, P_BV and Fr are NaN (no buoyancy).
//  * P_BV = 2 pi / omega_BV, P_stir = 2 pi l / dv (Fig. 16: P_stir = 2 pi / omega_stir,
//    omega_stir = dv / l), Fr = dv / (omega_BV l) (eq. 45; = P_BV / P_stir), t_cool = E_th / Gamma_c
//    (t_cr = (3/2) n k_B T / Q_R), t_ff = sqrt(2 r^3 / (G M(<r))) (the form of Su et al. 2017b the
//    paper compares to) and t_ff_rho = 1 / sqrt(G rho_g(r)) (the paper's "t_ff ~ 1/sqrt(rho)").
//  * Units (ProfileUnits, the ONE place of the conversions): r / r200, velocities / sigma200,
//    densities / rho_c, energy densities / (rho_c sigma200^2), rates per volume /
//    (rho_c sigma200^3 / r200), eps_d / (sigma200^3 / r200), frequencies / (sigma200 / r200),
//    enstrophy / (sigma200 / r200)^2, enstrophy sources / (sigma200 / r200)^3, times /
//    (r200 / sigma200) = t_200, masses / (sigma200^2 r200 / G) (= M200 when sigma200^2 = G M200 / r200),
//    entropy / entropy_unit.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "hydro/params.hpp"
#include "kernels/sph_kernels.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {

// Gradients of per-gas-particle fields at the gas particles. Neighbours: j with
// |x_ij| < zeta h_i (gather), from a tree over the n_gas gas positions.
//  Integral (ISPH, eqs. 9-12):  grad f_i = C_i sum_j (m_j/rho_j) (f_j - f_i) (x_j - x_i) W(r_ij, h_i),
//      C_i = tau_i^-1 (eq. 9, the A_ij(h_i) operator of hydro/gradients/integral.hpp): exact for
//      linear fields; where tau is ill-conditioned (cond > cond_max) the standard form is used.
//  Standard (Price 2012, eq. A1 form):  grad f_i = (1/rho_i) sum_j m_j (f_j - f_i) grad_i W_ij(h_i).
class ParticleGradients {
 public:
  ParticleGradients(const Particles& p, const tree::Octree& gas_tree, hydro::GradientScheme scheme,
                    kernels::KernelKind kernel, double cond_max = 1e8);
  // Gradient of f (size n_gas) at every gas particle.
  void gradient(std::span<const double> f, std::vector<double>& gx, std::vector<double>& gy,
                std::vector<double>& gz) const;
  // Gradient at one particle.
  Vec3 gradient_at(std::size_t i, std::span<const double> f) const;
  const tree::NeighbourList& neighbours() const { return nl_; }
  std::size_t n_fallback() const { return n_fallback_; }
  hydro::GradientScheme scheme() const { return scheme_; }

 private:
  const Particles& p_;
  hydro::GradientScheme scheme_;
  kernels::KernelKind kernel_;
  tree::NeighbourList nl_;
  std::vector<double> c_;       // 6 per particle (xx xy xz yy yz zz); zeros: standard fallback
  std::vector<uint8_t> fb_;     // 1: standard gradient for this particle
  std::size_t n_fallback_ = 0;
};

struct ProfileUnits {
  double r200 = 1, sigma200 = 1, rho_c = 1;
  double G = 1;                 // gravitational constant in code units
  double entropy_unit = 1;      // entropy column = A / entropy_unit
  // Physical companions (0: not written): erg cm^-3 s^-1 per code rate per volume (column
  // Gamma_c_cgs, the cooling rate of Fig. 8 in cgs) and Gyr per code time (t_cool_Gyr, Fig. 16).
  double rate_volume_cgs = 0, time_gyr = 0;
};

struct ProfileInputs {
  std::span<const double> dv;   // small-scale velocity |v_i - vbar_i| per gas particle (eq. 32)
  std::span<const double> l;    // filtering length H_i per gas particle
  // Optional (empty: see header): filter mean velocity vbar_i (eq. 31), cooling rate per unit
  // volume Gamma_c,i = n_e n_I Lambda(T) (code units).
  std::span<const double> vmean_x, vmean_y, vmean_z;
  std::span<const double> cooling_rate;
  // Optional (empty: no S column): per gas particle T (K), n_e (cm^-3) and the hot-gas flag of
  // hot_gas_entropy; they give the column S = k_B T(r) / n_e(r)^(2/3) of the hot gas in keV cm^2.
  std::span<const double> temperature, electron_density;
  std::span<const uint8_t> hot;
  // Optional filter mask (one per gas particle, 1 = masked): particles without a filter value
  // (th-ns removed particles, gas outside the filter cube). When given, the filter fields dv, l
  // and vbar are interpolated from the unmasked particles only, normalised by their own weights,
  //   f(x_g) = sum_{j unmasked} V_j f_j W_j / sum_{j unmasked} V_j W_j,
  // and shell points that no unmasked particle reaches are left out of the shell mean (masked
  // particles do not enter as zeros).
  std::span<const uint8_t> filter_masked;
  Vec3 centre{0, 0, 0};
  Vec3 bulk_velocity{0, 0, 0};
};

struct ProfileParams {
  ProfileUnits units;
  int n_bins = 20;
  double r_min_r200 = 0.01, r_max_r200 = 2.0;  // bin edges span [r_min, r_max] r200
  bool log_bins = true;
  int n_mu = 40, n_phi = 40;                   // shell points in cos(theta) and phi
  bool normalised = false;                      // Shepard-normalised interpolation instead of the SPH sum
  kernels::KernelKind kernel = kernels::KernelKind::M4;
  hydro::GradientScheme gradients = hydro::GradientScheme::Integral;
  double gamma = 5.0 / 3.0;
  double hubble_H0 = 0;        // H_0 in code units (1/time) for eq. (41); 0: every omega > 0 counts
  double n_turnover = 10;      // N of eq. (41)
  double fixed_alpha_S = 0;    // > 0: alpha_S = dlnS/dlnr fixed (paper: 1.1); 0: from the profile
  double viscosity_factor = 0.1;  // nu_i = factor alpha_i c_i h_i
};

struct ProfileColumn {
  std::string name, unit;
  std::vector<double> values;
};

struct RadialProfiles {
  std::vector<double> r_lo, r_hi;      // bin edges in code units
  std::vector<ProfileColumn> columns;  // first column: "r" (test radius / r200)
  const ProfileColumn& column(const std::string& name) const;  // throws if unknown
  std::size_t n_bins() const { return r_lo.size(); }
  std::string csv() const;  // header "name [unit],..." then one row per bin
};

// Needs gas rho, h, pressure, sound_speed, alpha, entropy (A), velocities and a tree over the
// n_gas gas positions (tree.size() == n_gas; radii zeta*h set via set_radii speed up the
// interpolation but are not required). M(<r) uses all particles of p.
RadialProfiles radial_profiles(const Particles& p, const tree::Octree& gas_tree,
                               const ProfileInputs& in, const ProfileParams& par);

// The n_mu x n_phi points of one spherical shell of radius r about `centre` (Sect. 5.1.4: uniform in
// cos(theta) and phi, bin centres), wrapped into periodic boxes; appended to `out`.
void append_shell_points(const Box& box, const Vec3& centre, double r, int n_mu, int n_phi, std::vector<Vec3>& out);

// The entropy K(r) = k_B T(r) / n_e(r)^(2/3) (keV cm^2, the paper's S, Sect. 5.1 before eq. 39) of the
// HOT gas on spherical shells: at each shell point T and n_e are the SPH interpolations normalised
// over the hot particles only, f(x) = sum_{j hot} V_j f_j W_j / sum_{j hot} V_j W_j (V_j = m_j/rho_j),
// T(r) and n_e(r) are their means over the shell points that some hot particle reaches, and K follows
// from those means (the observers' K from deprojected T and n_e profiles). hot[j] = 0 leaves
// particle j out (cold or star-forming gas: analysis/core_summary.hpp). T in K, n_e in cm^-3, one
// per gas particle. NaN where no hot particle reaches the shell (n_points = 0).
struct ShellEntropy {
  std::vector<double> K, T, n_e;  // keV cm^2, K, cm^-3
  std::vector<int> n_points;      // shell points reached by hot gas
};
ShellEntropy hot_gas_entropy(const Particles& p, const tree::Octree& gas_tree, const Vec3& centre,
                             std::span<const double> radii, std::span<const double> T,
                             std::span<const double> n_e, std::span<const uint8_t> hot,
                             kernels::KernelKind kernel, int n_mu = 40, int n_phi = 40);

// SPH interpolation at arbitrary points of per-gas fields (fields[c][j]); out[c*npts + k].
// Standard: sum_j (m_j/rho_j) f_j W(|x - x_j|, h_j); normalised: divided by sum_j (m_j/rho_j) W.
void interpolate_at_points(const Particles& p, const tree::Octree& gas_tree,
                           std::span<const Vec3> points, std::span<const double* const> fields,
                           kernels::KernelKind kernel, bool normalised, std::vector<double>& out);

}  // namespace isph::analysis
