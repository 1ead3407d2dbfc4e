#pragma once
// Built-in 3D test problems (ics.problem): sod, sedov, gresho, kelvin_helmholtz, square, noh,
// uniform, and the self-gravity problems plummer and evrard. Each is generated from code on a lattice or a glass (ics.arrangement), with
// ics.resolution particles per unit length (of the reference region named per problem below),
// equal masses wherever the density contrast can be made by the particle spacing, unique IDs
// 1..N, velocities, u = P / ((gamma - 1) rho) and a first-guess h = eta (m / rho)^(1/3) with
// N_nn = (4 pi / 3) (2 eta)^3 (N_nn = hydro.neighbours, default 32).
#include <cstddef>
#include <cstdint>

#include "core/config.hpp"
#include "core/initial_conditions.hpp"

namespace isph::ics {

InitialConditions make_problem(const Config& cfg);

// eta of h = eta (m / rho)^(1/3) for N_nn neighbours.
double smoothing_eta(int n_nn);

// Analytic profiles used by the generators (and by tests and analysis).
// Plummer sphere (Plummer 1911; sampling of Aarseth, Henon & Wielen 1974) with G = M = a = 1:
// n dark-matter particles of mass 1/n, radii from the cumulative mass M(<r) = r^3 (1 + r^2)^-3/2
// truncated at r_max (the mass beyond is dropped and the rest renormalised to M = 1), speeds
// from the isotropic distribution function f(E) ~ (-E)^(7/2) by von Neumann rejection of
// q^2 (1 - q^2)^(7/2), q = v / v_esc; centre of mass and mean velocity removed, then the sphere
// is placed at the centre of the open box [0, 2 r_max)^3. Deterministic for a seed.
InitialConditions plummer_sphere(std::size_t n, uint64_t seed, double r_max = 20.0);

// Evrard (1988) collapse, G = M = R = 1: gas sphere with rho = 1 / (2 pi r), at rest, u = 0.05,
// made from a lattice or glass of `resolution` points per unit length cut to the unit sphere
// and stretched radially r -> r^(3/2) (uniform M(<r) ~ r^3 becomes M(<r) = r^2). Centre of the
// open box [0, 2)^3.
InitialConditions evrard_sphere(const Config& cfg);

namespace gresho {
double v_phi(double r);     // azimuthal velocity at radius r from the vortex centre
double pressure(double r);  // P(r), in hydrostatic balance dP/dr = rho v_phi^2 / r, rho = 1
}  // namespace gresho

namespace kelvin_helmholtz {
// McNally, Lyra & Passy (2012), eqs. (1)-(4): rho1 = 1, rho2 = 2, U1 = 0.5, U2 = -0.5, L = 0.025.
double density(double y);
double velocity_x(double y);
inline constexpr double kPressure = 2.5;
}  // namespace kelvin_helmholtz

namespace square {
// Geometry of the hydrostatic square for a density contrast C and resolution: the inner square
// has n_inner_half particles per 0.5 in x and y and nz_inner layers, the outer region
// n_outer_half per 0.5 and nz_outer layers over the same slab thickness, so that the number
// density ratio (n_inner_half / n_outer_half)^2 (nz_inner / nz_outer) equals (or best
// approximates, see problems.cpp) C with nearly isotropic spacing.
struct Layout {
  std::size_t n_outer_half = 0, n_inner_half = 0, nz_outer = 0, nz_inner = 0;
  double number_density_ratio = 1;  // realised ratio of the spacings
  double inner_mass_factor = 1;     // m_inner / m_outer = C / number_density_ratio (1 if exact)
};
Layout layout(double contrast, int resolution);
}  // namespace square

}  // namespace isph::ics
