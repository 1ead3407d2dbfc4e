#include "core/units.hpp"

#include "core/error.hpp"

namespace isph {

UnitSystem UnitSystem::dimensionless() { return UnitSystem{}; }

UnitSystem UnitSystem::gadget(double h) {
  UnitSystem u;
  u.name = "gadget";
  u.hubble = h;
  u.length_cm = cgs::kpc / h;
  u.mass_g = 1e10 * cgs::Msun / h;
  u.velocity_cm_s = cgs::km_s;
  u.G = cgs::G * u.mass_g / (u.length_cm * u.velocity_cm_s * u.velocity_cm_s);
  return u;
}

UnitSystem UnitSystem::from_name(const std::string& name, double hubble) {
  if (name == "dimensionless") return dimensionless();
  if (name == "gadget") return gadget(hubble);
  throw Error("unknown unit system '" + name + "' (expected \"dimensionless\" or \"gadget\")");
}

}  // namespace isph
