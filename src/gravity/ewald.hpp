#pragma once
// Ewald summation (Hernquist, Bouchet & Suto 1991) of the exact periodic Newtonian force and
// potential in a cube of side L: the reference for the TreePM tests (slow, O(T N); tests only).
// Split parameter alpha = 3.5 / L: the real-space sum over the 27 nearest images and the
// k-space sum over |h|^2 <= 36 (h integer) are converged to ~1e-12 relative. The potential has
// the usual zero-mean convention (psi integrates to zero over the cube), including the
// particle's own images: Phi_i = -G [sum_{j != i} m_j psi(x_i - x_j) + m_i psi_self].
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/vec3.hpp"

namespace isph::gravity {

void ewald_summation(const double* x, const double* y, const double* z, const double* mass,
                     std::size_t n, double L, double G, std::span<const uint32_t> targets,
                     Vec3* acc, double* pot);

}  // namespace isph::gravity
