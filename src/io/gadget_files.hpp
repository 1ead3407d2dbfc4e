#pragma once
// Reading GADGET-layout HDF5 particle files (ours, GADGET-2/4, SWIFT) in the file's own units:
// the Header, multi-file sets (NumFilesPerSnapshot > 1, files name.0.hdf5, name.1.hdf5, ...; any
// one of them may be given), and datasets of one particle type concatenated over the files in
// file order. The one implementation behind the engine's ICs reader (io/snapshot.cpp) and the
// analysis loader (analysis/dataset.cpp), which add their own conversions and requirements.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "io/hdf5.hpp"

namespace isph::io {

using h5::File;
using h5::Group;

std::string type_group(int k);  // "PartType<k>"

struct GadgetHeader {
  std::array<uint64_t, kNumTypes> this_file{}, total{};  // total includes NumPart_Total_HighWord
  std::array<double, kNumTypes> mass_table{};
  double time = 0, redshift = 0;
  bool has_redshift = false;
  std::vector<double> box_size{0.0};  // BoxSize_xyz (ours) or BoxSize: 1 or 3 entries, >= 0
  int num_files = 1;
  double omega0 = 0, omega_lambda = 0, hubble_param = 1;
  bool has_hubble_param = false;
};

// Validates what it reads (entry counts, finite non-negative MassTable and BoxSize); errors are
// InputErrors naming the file and attribute. NumPart_ThisFile is optional when NumPart_Total is
// there (SWIFT single files), and vice versa.
GadgetHeader read_gadget_header(const File& f);

// The names of the links (datasets, groups) of a group, sorted by name.
std::vector<std::string> list_links(const Group& g);

class ParticleFileSet {
 public:
  // Opens `path`, resolves the files of its set and checks that NumPart_ThisFile over the files
  // adds up to NumPart_Total for every type.
  explicit ParticleFileSet(const std::string& path);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& files() const { return files_; }
  const GadgetHeader& header() const { return header_; }  // of the first file
  uint64_t total(int k) const { return header_.total[k]; }

  // The dataset `name` (n x ncomp values, row-major) of every particle of type k, in file order;
  // nullopt when some file holding type-k particles lacks it. Missing PartType group where the
  // header counts particles: InputError.
  template <class T>
  std::optional<std::vector<T>> read(int k, const std::string& name, int ncomp = 1) const;
  // Whether every file holding type-k particles has the dataset.
  bool has(int k, const std::string& name) const;
  // The dataset names of PartType<k> in the first file that holds type-k particles (empty if none).
  std::vector<std::string> datasets(int k) const;
  // Opens the dataset object in the first file holding type-k particles (for unit attributes);
  // `fn` is called with it. Returns false when absent.
  template <class Fn>
  bool with_dataset(int k, const std::string& name, Fn&& fn) const;
  // Masses of type k in file units: the Masses dataset, else Header MassTable[k] of each file
  // (InputError naming the file when neither is given).
  std::vector<double> masses(int k) const;

 private:
  std::string path_;
  std::vector<std::string> files_;
  GadgetHeader header_;
  std::vector<std::array<uint64_t, kNumTypes>> per_file_;  // NumPart_ThisFile per file
  std::vector<std::array<double, kNumTypes>> mass_tables_;
  int first_file_with(int k) const;
};

template <class T>
std::optional<std::vector<T>> ParticleFileSet::read(int k, const std::string& name, int ncomp) const {
  std::vector<T> out;
  out.reserve(static_cast<std::size_t>(header_.total[k]) * ncomp);
  for (std::size_t fi = 0; fi < files_.size(); ++fi) {
    const std::size_t n = per_file_[fi][k];
    if (n == 0) continue;
    const File f = File::open_read(files_[fi]);
    const Group g = f.root().open_group(type_group(k));
    if (!g.has(name)) return std::nullopt;
    const std::vector<T> v = g.read_dataset<T>(name, n, static_cast<std::size_t>(ncomp));
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

template <class Fn>
bool ParticleFileSet::with_dataset(int k, const std::string& name, Fn&& fn) const {
  const int fi = first_file_with(k);
  if (fi < 0) return false;
  const File f = File::open_read(files_[fi]);
  const Group g = f.root().open_group(type_group(k));
  if (!g.has(name)) return false;
  fn(g.open_object(name));
  return true;
}

}  // namespace isph::io
