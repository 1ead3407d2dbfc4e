#pragma once
// Power ratios of the projected X-ray surface brightness (Buote & Tsai 1995; Valdarnini 2019
// Sect. 3), the cluster dynamical-state indicator Pi_3 = log10(P_3 / P_0).
//
// For each line of sight (the x, y and z axes) the gas particles are projected onto the plane
// orthogonal to it, with right-handed plane coordinates (X, Y) = (y, z), (z, x), (x, y) about the
// centre. Inside the circular aperture R <= R_ap the moments of Sigma_X are
//   a_0 = sum_j w_j,   a_m = sum_j w_j R_j^m cos(m phi_j),   b_m = sum_j w_j R_j^m sin(m phi_j),
// (the integrals of Sigma_X R^m {cos, sin}(m phi) over the aperture, Sigma_X a sum of point
// sources), and
//   P_0 = [a_0 ln(R_ap)]^2,   P_m = (a_m^2 + b_m^2) / (2 m^2 R_ap^(2m)),  m = 1..4.
// The ln(R_ap) of P_0 depends on the length unit: R_ap is expressed in units of log_length_unit
// (code length by default; Buote & Tsai use kpc or arcsec). Choose it so that R_ap != 1.
// Emission weight w_j (Lambda(T) ~ T^(1/2), bremsstrahlung):  Sigma_X ~ sum_j rho_j^2 Lambda(T_j)
// V_j  =>  w_j = m_j rho_j T_j^(1/2), with T_j ~ P_j / rho_j (mu m_p / k_B absorbed: ratios are
// unaffected); Weight::Mass uses w_j = m_j; Weight::Custom uses the caller's weights.
// The three-axis combination is the rms plane average (Sect. 3): Pbar_m = sqrt(sum_los P_m^2 / 3),
// and Pibar_3 = log10(Pbar_3 / Pbar_0).
#include <array>
#include <span>

#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace isph::analysis {

enum class EmissionWeight { Bremsstrahlung, Mass, Custom };

struct PowerRatioParams {
  Vec3 centre{0, 0, 0};
  double R_ap = 1;              // aperture radius (code units; the paper: r500)
  double log_length_unit = 1;   // ln(R_ap / log_length_unit) in P_0
  EmissionWeight weight = EmissionWeight::Bremsstrahlung;
  std::span<const double> custom_weights;  // per gas particle, for EmissionWeight::Custom
};

struct ProjectedMoments {
  std::array<double, 5> a{}, b{};  // a_m, b_m, m = 0..4 (b_0 = 0)
  std::array<double, 5> P{};       // P_0..P_4
  std::size_t n_in = 0;            // particles inside the aperture
  double ratio(int m) const { return P[m] / P[0]; }
  double Pi(int m) const;          // log10(P_m / P_0)
};

struct PowerRatios {
  std::array<ProjectedMoments, 3> los;  // line of sight x, y, z
  std::array<double, 5> P_bar{};        // rms over the three lines of sight
  double Pi3_bar = 0;                   // log10(P_bar_3 / P_bar_0)
  double ratio_bar(int m) const { return P_bar[m] / P_bar[0]; }
};

// Moments of point sources (X_j, Y_j, w_j) relative to the origin of the plane.
ProjectedMoments projected_moments(std::span<const double> X, std::span<const double> Y,
                                   std::span<const double> w, double R_ap, double log_length_unit = 1);

// Gas particles of p (positions minimum-image relative to the centre where periodic).
PowerRatios power_ratios(const Particles& p, const PowerRatioParams& prm);

}  // namespace isph::analysis
