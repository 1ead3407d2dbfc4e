#pragma once
// Zoom-in initial conditions of one halo of a parent box (paper Sect. 3, after V11):
//  1. the parent ICs file gives the parent's box TOML (Parameters/used_parameters_toml: cosmology,
//     seed, box size, n, z_start, lpt), so the zoom cannot differ from its parent;
//  2. the particles within R200 of the halo centre in the parent's z = 0 snapshot (minimum image)
//     are traced by their IDs to their Lagrangian lattice points (ics/cosmological.hpp formula);
//  3. a cube of side L_c = lc_factor (M200 / rho_m)^(1/3) (M200 in Msun/h, rho_m comoving) is
//     centred on their (periodic) Lagrangian centre of mass; it is ENLARGED to 2 r_max + d_parent
//     when that is needed to enclose the traced particles (r_max: their largest Lagrangian
//     distance from the centre; ZoomResult::enlarged says so). The paper gives only L_c ∝
//     M200^(1/3): lc_factor = 1.5 reproduces its gas masses at the massive end (3e9 Msun for
//     1.7e15 Msun/h with N_L = 74);
//  4. the effective full-box grid N_eff = the largest FFT-friendly (2^a 3^b 5^c 7^d, even) size
//     <= N_L L_box / L_c; L_c is then set to N_L L_box / N_eff (>= the target, so the enclosure
//     holds), and the zoom lattice lies on that grid: the hash white noise of the parent is
//     evaluated there, so the parent's modes are reproduced exactly and finer ones added;
//     N_eff < n_parent or memory above max_memory_gb are refused;
//  5. N_L^3 lattice points in the cube, each with a DM particle (at the grid point) and a gas
//     particle (half a cell further, at the cell centre), both kept when the cell centre is
//     inside the sphere of radius L_c / 2; a shell of DM-only boundary particles (PartType2) from a lattice of
//     spacing shell_spacing cells in a cube of side 2 L_c, kept for L_c/2 <= r < L_c;
//     all displaced with the same field (1LPT or 2LPT as the parent);
//  6. masses from the mean density (gas : DM = Omega_b : Omega_m - Omega_b); positions relative
//     to the zoom centre (Header "ZoomCentre", comoving kpc/h in the parent box), BoxSize 0.
// IDs: fine DM 1 + (mx N_L + my) N_L + mz, gas + N_L^3, boundary 2 N_L^3 + 1 + (jx M + jy) M + jz
// (M = 2 N_L / shell_spacing coarse points per side).
//
// Halo catalogue (written by `isph halos`): group "Halos", sorted by M200 descending: "M200"
// [Msun], "R200" [physical kpc], "CenterComoving" (N,3) and "R200Comoving" (N) in the snapshot's
// code units (comoving kpc/h); attributes "Redshift", "HubbleParam", "BoxSize".
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/initial_conditions.hpp"
#include "core/vec3.hpp"
#include "ics/cosmological.hpp"

namespace isph::ics {

struct ZoomParams {
  std::string parent_ics, parent_snapshot, halos;  // file paths
  int halo = 0;                 // index in the catalogue (0 = most massive)
  int n_lattice = 74;           // N_L (even)
  double lc_factor = 1.5;       // L_c / (M200 / rho_m)^(1/3) before the enclosure check
  int shell_spacing = 2;        // boundary lattice spacing in fine cells
  bool gas = true;
  double max_memory_gb = 8;
};

struct ZoomResult {
  InitialConditions ics;        // gas (0), DM (1), boundary (2); GADGET units, centred on the zoom
  BoxParams parent;             // as read from the parent ICs
  double a = 0, growth = 0;
  double m200 = 0;              // Msun/h
  double lc_requested = 0;      // lc_factor (M200/rho_m)^(1/3), Mpc/h
  double lc = 0;                // final L_c, Mpc/h
  bool enlarged = false;        // L_c enlarged to enclose the traced particles
  int n_eff = 0;
  Vec3 centre;                  // zoom centre in the parent box, comoving kpc/h
  std::vector<Vec3> traced;     // Lagrangian positions of the traced particles - centre, kpc/h
  double m_gas = 0, m_dm = 0, m_boundary = 0;  // 1e10 Msun/h
};

ZoomResult make_zoom_ics(const ZoomParams& p);

// Writes GADGET-layout cosmological ICs: Header Time = a, Redshift, Omega0, OmegaLambda,
// HubbleParam, BoxSize (0 when the particles' box is open), Omega_b, plus `extra` attributes;
// the used TOML goes to Parameters/used_parameters_toml.
void write_cosmological_ics(const std::string& path, const InitialConditions& ics, const cosmology::Parameters& c,
                            double a, double gamma, const std::string& used_toml,
                            std::vector<std::pair<std::string, std::vector<double>>> extra = {});

// `isph zoom` parameter file: [zoom] parent_ics, parent_snapshot, halos, n_lattice, lc_factor,
// shell_spacing, gas, max_memory_gb (paths relative to the working directory).
const Schema& zoom_schema();
ZoomParams zoom_params_from_config(const Config& cfg, int halo);

}  // namespace isph::ics
