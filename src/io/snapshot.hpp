#pragma once
// HDF5 snapshots in the GADGET-4 layout (Header, Parameters, PartType<k> groups with
// GADGET-4-style unit attributes), plus an "ISPH" group with the integrator state, so that a
// snapshot is also an exact restart file. Readers validate everything they read and throw
// isph::InputError naming the file, the dataset and the reason.
//
// Layout written (datasets per PartType<k> with count > 0):
//   Coordinates, Velocities, Acceleration (N,3); Masses, Potential, Softening (N); ParticleIDs
//   (uint64); TimeBin (int8); TiBegin, TiEnd (int64); PartType0 also Density, SmoothingLength,
//   InternalEnergy, Entropy, ViscosityAlpha, VelocityDivergence, VelocityCurl (N,3), Omega,
//   EntropyRate, Pressure, SoundSpeed, VelocityDivergenceOld, BalsaraFactor, SignalVelocity,
//   ViscosityAlphaLocal, ISPHNormalisedInverseTau (N,6: h^2 tau^-1, xx xy xz yy yz zz), ISPHFallback (uint8),
//   ConductionRate, and under their Header flags (SnapshotMeta::flag_*; also without the flag
//   when not all 0): Metallicity (Flag_Metals), StarFormationRate and InitialMass (Flag_Sfr),
//   ElectronAbundance (Flag_Cooling); PartType4 also StellarFormationTime, InitialMass, Metallicity (always; and
//   Header Flag_StellarAge = 1 when there are stars). The list is the field registry
//   (core/particle_fields.cpp).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/initial_conditions.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"

namespace isph {

inline constexpr const char* kCodeVersion = "ISPH 0.1.0";

struct SnapshotMeta {
  double time = 0, redshift = 0, omega0 = 0, omega_lambda = 0, hubble_param = 1;
  UnitSystem units;
  std::string used_parameters;  // TOML text
  int64_t step = 0;
  // The step of the last Morton reorder of the particles (integrate/propagator.cpp: the next one
  // is due 64 steps later, at a synchronisation point). Snapshots before session 18 lack it: it
  // reads as `step` then.
  int64_t last_reorder_step = 0;
  int64_t ti_current = 0;
  double dt_max = 0;
  int max_bins = 0;
  double t_begin = 0;
  bool comoving = false;
  double gamma = 5.0 / 3.0;  // adiabatic index: InternalEnergy = A rho^(gamma-1) / (gamma-1)
  // GADGET Header flags, written as Flag_Cooling, Flag_Sfr, Flag_Metals, Flag_Feedback. Each also
  // puts the gas fields tied to it (ParticleField::header_flag) in the file (which otherwise holds
  // them only when not all 0): a run sets flag_cooling with cooling on (ElectronAbundance),
  // flag_sfr with star formation (StarFormationRate, gas InitialMass), flag_metals whenever the
  // gas metallicity is used (cooling with Z, or metal enrichment). read_snapshot returns the
  // file's flags.
  bool flag_cooling = false, flag_sfr = false, flag_metals = false, flag_feedback = false;
  bool header_flag(std::string_view name) const;  // "Flag_Cooling" etc.; false for other names
  // Cumulative budgets of the radiative source terms (physics/source_terms.hpp: SourceBudget),
  // ISPH group attributes, so that a restart continues energy.csv's columns.
  double radiated_energy = 0, feedback_energy = 0, metals_produced = 0, stellar_mass_formed = 0, stars_formed = 0;
  double thermal_to_stars = 0;
  // Additional Header attributes (name -> doubles), e.g. "ZoomCentre" of zoom-in ICs, "Omega_b".
  std::vector<std::pair<std::string, std::vector<double>>> extra_header;
};

// Atomic: writes path + ".tmp.<pid>", flushes and closes it, then renames it onto `path`
// (creating missing parent directories).
// On failure the temporary is removed and an existing `path` is left untouched.
void write_snapshot(const std::string& path, const Particles& p, const SnapshotMeta& meta);

// Restart: restores every field write_snapshot wrote, bit for bit (velocities predicted =
// velocities, entropy_pred = entropy). Requires the ISPH group. `meta` may be null.
// Storage::Analysis reads only the fields that storage holds (see core/particles.hpp).
Particles read_snapshot(const std::string& path, SnapshotMeta* meta, Storage storage = Storage::Simulation);

struct ReadOptions {
  std::optional<Vec3> box_size;  // overrides Header BoxSize
  std::optional<bool> periodic;  // overrides "periodic = BoxSize > 0" (all three dimensions)
};

// GADGET-layout HDF5 initial conditions from any tool (`ics.file`): Coordinates, Velocities
// required; Masses or a non-zero MassTable entry; gas needs InternalEnergy; SmoothingLength and
// ParticleIDs optional. Types 3 and 5 must be empty. Optional radiative fields:
// PartType0/Metallicity (finite, 0 <= Z < 1; InitialConditions::has_metallicity says whether the
// file gave it, otherwise it is 0 and the caller fills it, e.g. with cooling.metallicity) and
// PartType0/InitialMass (> 0; default Masses). Stars (PartType4) are accepted with their
// StellarFormationTime (finite, <= Header Time; default 0: older than anything formed in the
// run), InitialMass (> 0, default Masses) and Metallicity (0 <= Z < 1, default 0). Multi-file sets (NumFilesPerSnapshot > 1,
// files name.0.hdf5, name.1.hdf5, ...; pass any one of them) are read in file order.
InitialConditions read_initial_conditions(const std::string& path, const ReadOptions& options = {});

}  // namespace isph
