#pragma once
// Power ratios of the projected X-ray surface brightness (Buote & Tsai 1995, BT95; Valdarnini
// 2019 Sect. 3), the cluster dynamical-state indicator Pi_3 = log10(P_3 / P_0).
//
// Surface brightness. Sigma_X(X, Y) is the projection of the emissivity n_e n_t Lambda(T, Z)
// (Sutherland & Dopita 1993 CIE tables, physics/cooling/cooling_function.hpp, the same Gamma_c as the profiles'
// cooling rate). A gas particle j emits L_j = Gamma_c,j V_j, V_j = m_j / rho_j, so in the plane
// orthogonal to a line of sight Sigma_X = sum_j L_j delta^2(X - X_j): the moment integrals
// over the aperture become sums over the particles inside it (xray_emission() gives the L_j).
//
// Moments (BT95 eqs. 2-4). For each line of sight (the x, y and z axes) the gas particles are
// projected onto the orthogonal plane with right-handed coordinates (X, Y) = (y, z), (z, x),
// (x, y). About an origin O of the plane, inside the circular aperture |X - O| <= R_ap,
//   a_0 = sum_j w_j,   a_m = sum_j w_j R_j^m cos(m phi_j),   b_m = sum_j w_j R_j^m sin(m phi_j),
//   P_0 = [a_0 ln(R_ap)]^2,   P_m = (a_m^2 + b_m^2) / (2 m^2 R_ap^(2m)),  m = 1..4.
// The ln(R_ap) of P_0 depends on the length unit: R_ap is expressed in units of log_length_unit
// (kpc for the physical datasets of the analysis, as in BT95 and the paper's Pi_3 values).
//
// Origin (BT95 Sect. 2; the paper's "centroid"): O is the emission centroid of the particles inside
// the aperture about O itself, found by iterating O <- sum_{|X-O|<=R_ap} w_j X_j / sum w_j from the
// projected cluster centre until |Delta O| <= centroid_tol R_ap. At that origin a_1 = b_1 = 0,
// i.e. P_1 vanishes (to rounding), and P_2.. P_4 measure the asymmetry about the X-ray centroid.
// (centroid = false keeps O at the projected centre.)
//
// The three-axis combination is the rms plane average (Sect. 3): Pbar_m = sqrt(sum_los P_m^2 / 3),
// and Pibar_3 = log10(Pbar_3 / Pbar_0); the paper's aperture is R_ap = r500.
//
// Weights: Custom (the caller's L_j, normally xray_emission()); Bremsstrahlung, w_j = m_j rho_j
// T_j^(1/2) with T ~ P / rho (dimensionless datasets, no tables: Lambda ~ T^(1/2) free-free);
// Mass, w_j = m_j (no thermal data).
#include <array>
#include <span>
#include <vector>

#include "physics/cooling/cooling_function.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace isph::analysis {

struct Dataset;

enum class EmissionWeight { Bremsstrahlung, Mass, Custom };

struct PowerRatioParams {
  Vec3 centre{0, 0, 0};         // cluster centre: start of the centroid iteration
  double R_ap = 1;              // aperture radius (code units; the paper: r500)
  double log_length_unit = 1;   // ln(R_ap / log_length_unit) in P_0
  EmissionWeight weight = EmissionWeight::Bremsstrahlung;
  std::span<const double> custom_weights;  // per gas particle, for EmissionWeight::Custom
  bool centroid = true;         // origin at the aperture's emission centroid (P_1 = 0), BT95
  double centroid_tol = 1e-12;  // |Delta O| <= tol R_ap ends the iteration
  int centroid_max_iterations = 200;
};

struct ProjectedMoments {
  std::array<double, 5> a{}, b{};  // a_m, b_m, m = 0..4 (b_0 = 0)
  std::array<double, 5> P{};       // P_0..P_4
  std::size_t n_in = 0;            // particles inside the aperture
  double X0 = 0, Y0 = 0;           // origin in the plane, relative to the projected centre
  int centroid_iterations = 0;     // 0 when the origin was not iterated
  bool centroid_converged = true;
  double ratio(int m) const { return P[m] / P[0]; }
  double Pi(int m) const;          // log10(P_m / P_0)
};

struct PowerRatios {
  std::array<ProjectedMoments, 3> los;  // line of sight x, y, z
  std::array<double, 5> P_bar{};        // rms over the three lines of sight
  double Pi3_bar = 0;                   // log10(P_bar_3 / P_bar_0)
  double ratio_bar(int m) const { return P_bar[m] / P_bar[0]; }
};

// Moments of point sources (X_j, Y_j, w_j) about the origin (X0, Y0) of the plane.
ProjectedMoments projected_moments(std::span<const double> X, std::span<const double> Y,
                                   std::span<const double> w, double R_ap, double log_length_unit = 1,
                                   double X0 = 0, double Y0 = 0);

// The same with the origin iterated to the emission centroid inside the aperture (see above),
// starting from (X0, Y0).
ProjectedMoments projected_moments_centroid(std::span<const double> X, std::span<const double> Y,
                                            std::span<const double> w, double R_ap, double log_length_unit,
                                            double X0, double Y0, double tol, int max_iterations);

// Gas particles of p (positions minimum-image relative to the centre where periodic).
PowerRatios power_ratios(const Particles& p, const PowerRatioParams& prm);

// X-ray luminosity of each gas particle, L_j = Gamma_c,j m_j / rho_j with Gamma_c = n_e n_t
// Lambda(T, Z) of the Sutherland & Dopita tables (derived_fields.hpp: cooling_rate), in
// erg s^-1 per (code volume / cm^3): only ratios matter. Physical-unit datasets only.
std::vector<double> xray_emission(const Dataset& d, const physics::CoolingFunction& cf);

}  // namespace isph::analysis
