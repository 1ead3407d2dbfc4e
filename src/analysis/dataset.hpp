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
//     Velocities/Masses). SmoothingLengths: SWIFT's h for the cubic spline relates to the kernel
//     support H by H = 1.825742 h (Dehnen & Aly 2012); ours is h = H / 2 = 0.912871 h_SWIFT.
//   GADGET SmoothingLength is the support radius H (as in our own snapshots): h = H / 2.
//   Box: physical (comoving BoxSize * a / h for GADGET); periodic when BoxSize > 0; positions
//   wrapped into [0, L) along periodic dimensions.
//
// Gas fields: gas.h and gas.rho where the file has them (flags has_h/has_density), internal
// energy u per gas particle in `internal_energy` ((km/s)^2, or code units), gas.entropy
// A = (gamma-1) u / rho^(gamma-1) where both u and rho are known, `metallicity` (mass fraction)
// from GFM_Metallicity / Metallicity / MetalMassFractions when present. The velocities are also
// copied to gas.vpx/vpy/vpz (the hydro loops read the predicted velocities).
#include <optional>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/units.hpp"

namespace isph::analysis {

// kpc, Msun, km/s (G = 4.30092e-6 kpc (km/s)^2 / Msun), hubble = 1: the analysis output units.
UnitSystem physical_units();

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
  double time = 0;                     // Header Time (a for comoving runs)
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

// ---- cosmology of a Dataset (physical units only) ----
// E(z) = sqrt(Omega_m (1+z)^3 + Omega_L) (paper Sect. 3); 1 when both Omegas are 0 and z = 0.
double hubble_e(const Dataset& d);
// rho_c(z) = 3 H(z)^2 / (8 pi G) in Msun / kpc^3, H0 = 0.1 h km/s/kpc (eq. 24). Throws
// isph::Error for dimensionless datasets or when h is unknown.
double critical_density(const Dataset& d);

}  // namespace isph::analysis
