#pragma once
// Reading any code's snapshot into one in-memory Dataset in PHYSICAL units (kpc, Msun, km/s;
// no factors of h, no comoving coordinates), or in the dimensionless units of an idealised run.
//
// Formats (detected from the file, `format` in the Dataset):
//   "isph"    ours: has group "ISPH" (io::read_snapshot). Unit system "dimensionless" stays
//             dimensionless (Dataset::dimensionless = true: G = 1, no temperature, no rho_c);
//             any other unit system is converted with its cgs factors (and the GADGET comoving
//             a-exponents when the run was comoving).
//   "gadget4" GADGET-4 HDF5 (Header + PartType*; "Parameters"/"Config" groups): MassTable
//             masses, multi-file sets name.N.hdf5 (pass any one file).
//   "swift"   SWIFT HDF5: a "Units" group ("Unit length in cgs (U_L)", ...), plural dataset
//             names (Coordinates, Velocities, Masses, SmoothingLengths, Densities,
//             InternalEnergies, ParticleIDs), "Cosmology" group, Header "Scale-factor".
//
// Conversions (value_phys = value_file * conversion):
//   GADGET: per dataset, when the attributes are present, to_cgs * a^a_scaling * h^h_scaling
//     (GADGET-4 writes them); otherwise the GADGET conventions with the Parameters units:
//     Coordinates, SmoothingLength: a / h (comoving kpc/h -> kpc); Masses, MassTable: 1 / h
//     (1e10 Msun/h -> Msun, through UnitMass_in_g); Velocities: sqrt(a) (the file holds
//     v_pec / sqrt(a)); Density: a^-3 h^2; InternalEnergy: 1 ((km/s)^2); Potential: 1 / a.
//     ComovingIntegrationOn = 0 (Parameters) means a = 1 and no h factors.
//   SWIFT: h-free; value_cgs = value * U_L^eL U_M^eM U_t^et (the "U_L exponent", ... attributes,
//     or the standard exponents of the dataset) * a^(a-scale exponent) (the dataset attribute,
//     or 1 for Coordinates/SmoothingLengths, -3 for Densities, -2 for InternalEnergies, 0 for
//     Velocities/Masses). SmoothingLengths: SWIFT's h relates to the kernel support H by
//     H = gamma_K h, gamma_K read from the file (HydroScheme "Kernel gamma"; 1.825742 for the
//     cubic spline, Dehnen & Aly 2012, where the file does not say); ours is h = H / 2.
//     Header arrays of seven entries (SWIFT's NumPartTypes = 7) are read (io/gadget_files.hpp).
//   GADGET SmoothingLength is the support radius H (as in our own snapshots): h = H / 2.
//   Box: physical (comoving BoxSize * a / h for GADGET); periodic when BoxSize > 0; positions
//   wrapped into [0, L) along periodic dimensions.
//
// Time: `time` is the Header Time as stored; `time_kind` says what it is ("scale factor" for
//   GADGET/ISPH comoving runs, "cosmic time" for SWIFT, whose Header Time is the age of the
//   universe in internal units, "code time" otherwise); `cosmic_time_gyr` is the age in Gyr for
//   cosmological datasets (SWIFT: from the file; others: cosmology::Background::time_of(a) of the
//   header cosmology), NaN where unknown. A redshift below 1e-10 in magnitude (SWIFT writes
//   1/a - 1 = 2.2e-16 at a = 1) is stored as 0.
// Gas model (`gas`): hydrogen mass fraction and H ionisation temperature from the file where it
//   says (SWIFT HydroScheme "Hydrogen mass fraction", "Hydrogen ionization transition
//   temperature"), else X = 0.76, T_ion = 1e4 K; the file's gas Temperature(s) and
//   ElectronAbundance datasets where present (analysis/derived_fields.hpp uses them for T).
// Gas fields: gas.h and gas.rho where the file has them (flags has_h/has_density), internal
// energy u per gas particle in `internal_energy` ((km/s)^2, or code units), gas.entropy
// A = (gamma-1) u / rho^(gamma-1) where both u and rho are known, `metallicity` (mass fraction)
// from GFM_Metallicity / Metallicity / MetalMassFractions when present (else gas.default_metallicity
// for the cooling function), the sign of the star-formation rate (StarFormationRate(s)) when present. The velocities are also
// copied to gas.vpx/vpy/vpz (the hydro loops read the predicted velocities).
// Stars (PartType4, issue 10): in the particles (their Masses count in every total mass, e.g.
// M200/M500 of analysis/cluster.hpp; no gas field includes them) with particles.stars holding
// the formation time (star_time_kind: "scale factor", or "time" in the units of `time`), the
// initial mass (Msun, or code mass) and the metal mass fraction, from our snapshots, GADGET-4
// (StellarFormationTime, InitialMass, Metallicity; GFM_* names) and SWIFT (BirthScaleFactors or
// BirthTimes, InitialMasses, MetalMassFractions / SmoothedMetalMassFractions); NaN where the
// file lacks one (has_star_* false).
#include <optional>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "eos/eos.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::analysis {

// kpc, Msun, km/s (G = 4.30092e-6 kpc (km/s)^2 / Msun), hubble = 1: the analysis output units.
UnitSystem physical_units();

// Primordial gas of hydrogen mass fraction X (the rest helium): mean molecular weights
// mu_neutral = 4 / (1 + 3 X) (1.2195 for X = 0.76) and mu_ionised = 4 / (3 + 5 X) (0.5882), as
// SWIFT's hydro_properties.c and our eos/eos.hpp define them; T_ionisation is where the gas
// switches between them.
struct GasModel {
  double X = 0.76;              // hydrogen mass fraction
  double T_ionisation = 1e4;    // K, H ionisation transition temperature
  // Metal mass fraction Z of the cooling function where the file has no gas metallicity
  // (Dataset::metallicity empty): 0 = primordial, as the engine's cooling.metallicity default;
  // `isph analyze --metallicity Z` sets it.
  double default_metallicity = 0;
  double mu_neutral() const { return eos::mu_neutral(X); }
  double mu_ionised() const { return eos::mu_ionised(X); }
};

struct LoadOptions {
  std::optional<bool> comoving;        // override the detected comoving flag (GADGET w/o Parameters)
  std::optional<bool> periodic;        // override "periodic = BoxSize > 0"
  double gamma = 5.0 / 3.0;            // adiabatic index where the file does not say
  bool check_finite = true;            // NaN/inf in a read dataset -> InputError
  // Reorder each particle type along the Morton curve after reading (file order otherwise):
  // trees then need no coordinate copies (28 bytes per particle less) and searches are local.
  // The analyze commands set it; per-particle outputs carry ParticleIDs.
  bool morton_order = false;
};

struct Dataset {
  Particles particles;                 // gas first (GADGET type order), box physical
  UnitSystem units;                    // of every array: physical_units() or dimensionless
  bool dimensionless = false;          // G = 1 code units: no temperature, no rho_c(z)
  bool cosmological = false;           // comoving run: a, z, Omega meaningful
  double time = 0;                     // Header Time as stored (see time_kind)
  std::string time_kind = "code time"; // "scale factor", "cosmic time" (SWIFT) or "code time"
  double cosmic_time_gyr = 0;          // age of the universe at the snapshot (NaN where unknown)
  double a = 1, redshift = 0;
  double hubble = 1;                   // h (H0 = 100 h km/s/Mpc); 1 where unknown
  bool has_hubble = false;             // h read from the file (needed for rho_c)
  double omega_m = 0, omega_lambda = 0, omega_b = 0;
  double gamma = 5.0 / 3.0;
  std::string path, format;            // format: "isph", "gadget4", "swift"
  // Physical length (kpc) per length unit of the file's Coordinates (GADGET: a / h x UnitLength in
  // kpc; SWIFT: a U_L; ours: a x length unit; 1 when dimensionless): file value = physical / this.
  double code_length = 1;

  std::vector<double> internal_energy; // per gas particle; empty when absent
  std::vector<double> metallicity;     // per gas particle, mass fraction Z; empty when absent
  // Star fields of the file (particles.stars; NaN where absent).
  bool has_star_formation_time = false, has_star_initial_mass = false, has_star_metallicity = false;
  std::string star_time_kind;          // "scale factor" or "time" (units of `time`); "" without stars
  std::vector<double> temperature_file;    // the file's gas Temperature(s) in K; empty when absent
  std::vector<double> electron_abundance;  // the file's n_e / n_H (GADGET ElectronAbundance); empty when absent
  // The file's gas star-formation rate (StarFormationRate, SWIFT StarFormationRates; file units,
  // only its sign is used: > 0 = star-forming, analysis/core_summary.hpp); empty when absent.
  std::vector<double> star_formation_rate;
  GasModel gas;                        // X and T_ionisation of the file (defaults where it does not say)
  // Kernel of the file's smoothing lengths: support H per file h (SWIFT "Kernel gamma"; 2 for
  // GADGET and ours, whose SmoothingLength is H) and the file's kernel name (SWIFT "Kernel function").
  double kernel_support_per_h = 2;
  std::string kernel_name;
  // Our kernel of the same shape, used by every analysis loop that weights with W (gradients,
  // gridding, shocks, profiles): SWIFT "Wendland C2" / "Wendland C4", ISPH hydro.kernel of the used
  // parameters; M4 otherwise (SWIFT's M5/M6/C6: M4 over the same support, kernel_exact = false).
  kernels::KernelKind kernel = kernels::KernelKind::M4;
  bool kernel_exact = true;
  bool has_h = false, has_density = false, has_potential = false;
  std::vector<std::string> gas_datasets;  // names of the datasets in PartType0 of the file

  std::size_t n_gas() const { return particles.n_gas(); }
  // The file's name for a gas field ("InternalEnergy" vs SWIFT's "InternalEnergies").
  std::string file_name_of(const std::string& field) const;
  // Throws isph::Error: "<path>: PartType0/<name> is required for <purpose>; the snapshot has
  // only A, B, ..." (or the dimensionless-units reason) unless `present`.
  void require(bool present, const std::string& field, const std::string& purpose,
               const std::string& supplied_by = "") const;
};

// Detects the format and reads every particle type; throws isph::InputError naming the file,
// dataset and reason (missing group, inconsistent counts, NaN when check_finite, ...).
Dataset load_dataset(const std::string& path, const LoadOptions& options = {});

// "isph", "gadget4" or "swift" (throws InputError for anything else).
std::string detect_format(const std::string& path);

// ---- lengths given by a user (command-line options) ----
// A length: a number in the file's own coordinate units (what its Coordinates dataset holds:
// comoving Mpc for SWIFT, comoving kpc/h for GADGET, the run's length unit for ISPH files; the
// code length of dimensionless runs), or a number followed by a unit: kpc, Mpc (physical), ckpc,
// cMpc (comoving), each optionally with /h (e.g. "500kpc", "0.5Mpc/h", "2.5cMpc/h"). Returns it
// in the Dataset's length unit (physical kpc, or code length when dimensionless). isph::Error
// naming `option` for anything else, a unit on a dimensionless dataset, /h without a known h.
double parse_length(const Dataset& d, const std::string& text, const std::string& option);
// A position "x,y,z" in the same units, one optional unit after the last number ("1,2,3Mpc");
// without a unit, the file's coordinates. Returns Dataset coordinates.
Vec3 parse_position(const Dataset& d, const std::string& text, const std::string& option);
// "1 = 1000 kpc (physical kpc per file length unit)": what a bare number means, for messages.
std::string file_length_unit(const Dataset& d);

// ---- cosmology of a Dataset (physical units only) ----
// E(z) = sqrt(Omega_m (1+z)^3 + Omega_L) (paper Sect. 3); 1 when both Omegas are 0 and z = 0.
double hubble_e(const Dataset& d);
// rho_c(z) = 3 H(z)^2 / (8 pi G) in Msun / kpc^3, H0 = 0.1 h km/s/kpc (eq. 24). Throws
// isph::Error for dimensionless datasets or when h is unknown.
double critical_density(const Dataset& d);

}  // namespace isph::analysis
