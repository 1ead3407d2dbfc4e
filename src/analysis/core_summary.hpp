#pragma once
// The per-cluster summary of a radiative snapshot (issue 10): central entropy S0 and the cool-core
// flag of Sect. 5.1, the stellar, gas and cold-gas masses within r500. Written into frame.csv by
// `isph analyze cluster` and `isph analyze summary` (analysis/pipeline.cpp).
//
// Definitions (each a choice, documented in docs/DESIGN.md "Radiative cluster summary"):
//  * S0: the entropy K = k_B T / n_e^(2/3) (keV cm^2; n_e = (X + (1 - X)/2) rho / m_p, fully ionised,
//    as the paper's S of Sect. 5.1) at r = 0.01 r500, the central entropy of Rasia et al. (2015),
//    whose CC criterion S0 < 60 keV cm^2 (Cavagnolo et al. 2009) the paper adopts (Sect. 5.1).
//    K is that of the HOT gas (profiles.hpp: hot_gas_entropy: T and n_e interpolated over the hot
//    particles on a 40 x 40 shell, K from the shell means), since the X-ray K of observers is the
//    hot phase's: cold or star-forming particles (below) are left out. The value is the
//    kernel-smoothed one: at 0.01 r500 the SPH smoothing length of low-resolution runs can exceed
//    r, and S0 is then the entropy of the resolved core.
//  * cool_core: 1 when S0 < 60 keV cm^2, 0 when S0 >= 60, -1 when S0 is unknown (no r500, no
//    thermal data, or no hot gas reaching the shell).
//  * cold gas: T_i < cold_temperature (1e5 K by default: below the 1e5-1e7 K of the X-ray-emitting
//    phase, above the 1e4 K floor of the cooling tables) or star-forming (the file's star-formation
//    rate > 0: SH03-type multiphase particles carry an effective T above the cold phase's).
//  * Masses within r500 (r < r500 about the frame's centre, minimum image in periodic boxes):
//    m_gas_500 (PartType0), m_star_500 (PartType4), m_cold_500 (cold gas); f_star_500 =
//    m_star_500 / M500 and f_gas_500 = m_gas_500 / M500 (M500 of the frame: all particle types),
//    f_cold_500 = m_cold_500 / m_gas_500 (the cold share of the gas).
#include <cstddef>
#include <string>

#include "analysis/cluster.hpp"
#include "analysis/dataset.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::analysis {

struct CoreSummaryParams {
  double s0_radius_r500 = 0.01;    // S0 = K(r = this x r500) (Rasia et al. 2015)
  double cool_core_s0 = 60;        // keV cm^2, CC when S0 < this (Sect. 5.1; Cavagnolo et al. 2009)
  double cold_temperature = 1e5;   // K
  int n_mu = 40, n_phi = 40;       // shell points (as the profiles, Sect. 5.1.4)
  kernels::KernelKind kernel = kernels::KernelKind::M4;
};

struct CoreSummary {
  bool thermal = false;        // T known (physical units and InternalEnergy): S0 and the cold gas
  double r_s0 = 0;             // kpc (NaN without r500)
  double S0 = 0, T_s0 = 0, n_e_s0 = 0;  // keV cm^2, K, cm^-3 (NaN when unknown)
  int n_s0_points = 0;         // shell points reached by hot gas
  int cool_core = -1;          // 1 CC, 0 NCC, -1 unknown
  double m_gas_500 = 0, m_star_500 = 0, m_cold_500 = 0;  // dataset mass units (Msun)
  std::size_t n_gas_500 = 0, n_star_500 = 0, n_cold_500 = 0;
  double f_star_500 = 0, f_gas_500 = 0, f_cold_500 = 0;  // NaN when the denominator is unknown / 0
  std::string note;            // why S0 or f_cold is NaN ("" when everything is known)
};

// The gas hot-flag of S0 (1 = hot: T_i >= cold_temperature and not star-forming) for the given
// per-particle temperatures T (K).
std::vector<uint8_t> hot_gas_flags(const Dataset& d, const std::vector<double>& T, double cold_temperature);

// Needs the gas density (ensure_density) when thermal; `fr` from find_cluster_frame.
CoreSummary core_summary(const Dataset& d, const ClusterFrame& fr, const CoreSummaryParams& par = {});

}  // namespace isph::analysis
