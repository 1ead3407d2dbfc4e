#pragma once
// Files written by `isph analyze` (one place for the formats).
//
// CSV (one-dimensional results: spectra, structure functions, profiles, power ratios):
//   # isph analyze <command>                       <- provenance block: every line starts with
//   # snapshot = /path/to/snapshot_004.hdf5          '#', one "key = value" per line (snapshot,
//   # centre = 1.0, 2.0, 3.0 kpc                     format, centre, r200, sigma200, method,
//   # r200 = 1024.3 kpc                              grid, ...), written in insertion order
//   k_r [-],k [1/kpc],E [-],...                    <- header: "name [unit]" per column
//   1,0.0061,0.123,...                             <- one row per bin, %.10g, NaN as "nan"
// numpy: np.genfromtxt(path, delimiter=",", names=True, comments="#") (names lose the units);
// pandas: pd.read_csv(path, comment="#").
//
// HDF5 (per-particle results: filters, shocks): datasets at the root, one per field, each with a
// "units" string attribute; "ParticleIDs" (uint64) first; vectors as (N, 3). The provenance items
// are string attributes of the root group, plus "isph_command".
// Both writers are atomic (write path.tmp.<pid>, then rename): a failed run leaves no partial file.
#include <cstdint>
#include <span>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace isph::h5 { class Group; }

namespace isph::analysis {

struct Provenance {
  std::string command;  // e.g. "isph analyze spectrum"
  std::vector<std::pair<std::string, std::string>> items;
  void add(const std::string& key, const std::string& value);
  void add(const std::string& key, double value, const std::string& unit = "");
  void add(const std::string& key, double x, double y, double z, const std::string& unit = "");
};

struct CsvColumn {
  std::string name, unit;  // unit "-" for dimensionless quantities
  std::vector<double> values;
};

// Throws isph::Error when the columns differ in length, a name is empty or has a comma.
void write_csv(const std::string& path, const Provenance& prov, const std::vector<CsvColumn>& cols);

// One per-particle dataset; the arrays are views (the caller keeps them alive until written).
struct H5Field {
  std::string name, unit;
  std::span<const double> values;      // n * ncomp (row-major)
  std::span<const int32_t> ivalues;    // used instead when non-empty (integer fields)
  std::size_t ncomp = 1;
};

void write_particle_hdf5(const std::string& path, const Provenance& prov,
                         const std::vector<uint64_t>& ids, const std::vector<H5Field>& fields);

// Any other HDF5 layout (e.g. the halo catalogue), written atomically like the two above: `fill`
// writes the content through the root group of path.tmp.<pid>, which is then renamed to path.
void write_hdf5_atomic(const std::string& path, const std::function<void(const h5::Group& root)>& fill);

// "x, y, z" with %.10g.
std::string format_vec(double x, double y, double z);

}  // namespace isph::analysis
