#pragma once
// Unit systems. Internal quantities are in code units; a UnitSystem says what one code unit is in
// cgs, and gives G in code units. "dimensionless" (G = 1, all units 1) is for test problems;
// "gadget" is GADGET's kpc/h, 1e10 Msun/h, km/s for cosmological runs.
#include <string>

namespace isph {

namespace cgs {
inline constexpr double G = 6.6743e-8;               // cm^3 g^-1 s^-2
inline constexpr double k_B = 1.380649e-16;          // erg/K
inline constexpr double m_p = 1.67262192369e-24;     // g
inline constexpr double Msun = 1.98847e33;           // g
inline constexpr double kpc = 3.0856775814913673e21; // cm
inline constexpr double Mpc = 1e3 * kpc;
inline constexpr double km_s = 1e5;                  // cm/s
inline constexpr double yr = 3.15576e7;              // s
inline constexpr double Gyr = 1e9 * yr;
}  // namespace cgs

struct UnitSystem {
  std::string name = "dimensionless";
  double length_cm = 1;     // one code length in cm (for "gadget": kpc/h, with h = hubble)
  double mass_g = 1;        // one code mass in g
  double velocity_cm_s = 1; // one code velocity in cm/s
  double hubble = 1;        // h used for the /h factors (1 when not cosmological)
  double G = 1;             // Newton's constant in code units

  double time_s() const { return length_cm / velocity_cm_s; }
  double density_g_cm3() const { return mass_g / (length_cm * length_cm * length_cm); }
  double energy_erg() const { return mass_g * velocity_cm_s * velocity_cm_s; }
  double specific_energy_cgs() const { return velocity_cm_s * velocity_cm_s; }

  static UnitSystem dimensionless();
  static UnitSystem gadget(double hubble);  // kpc/h, 1e10 Msun/h, km/s
  static UnitSystem from_name(const std::string& name, double hubble);  // throws on unknown
};

}  // namespace isph
