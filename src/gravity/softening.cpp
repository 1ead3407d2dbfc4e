// The softening rule of Sect. 3 (see softening.hpp).
#include "gravity/softening.hpp"

#include "core/error.hpp"

namespace isph::gravity {

double mass_scaled_softening(double mass_code, const UnitSystem& units) {
  if (units.name == "dimensionless")
    throw Error("gravity.softening = \"mass_scaled\" (eps = 15 kpc (m / 6.2e8 Msun)^(1/3)) needs "
                "physical units (run.units = \"gadget\"), not the dimensionless system");
  if (!(mass_code > 0)) throw Error("mass_scaled_softening: particle mass must be positive");
  const double m_sun = mass_code * units.mass_g / cgs::Msun;
  const double eps_cm = 15.0 * cgs::kpc * std::cbrt(m_sun / 6.2e8);
  return eps_cm / units.length_cm;
}

}  // namespace isph::gravity
