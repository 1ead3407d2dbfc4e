#pragma once
// Friends-of-friends groups (Davis, Efstathiou, Frenk & White 1985): two particles are friends when
// closer than the linking length l = b d, d the mean interparticle separation of the linked
// particles; a group is a connected set of friends (the transitive closure).
//
// Algorithm: the linked points are put in Morton order, one tree::Octree over them, and every
// point walks the tree's nodes for its neighbours within l (minimum image along periodic
// dimensions; the same set as Octree::for_each_in_radius) and unites the two sets in a lock-free
// union-find (parent pointers always to the smaller index, so the forest has no cycles whatever
// the thread interleaving; path halving). Two exact shortcuts: a node smaller than l (diagonal)
// is united once up front, and such a node lying wholly within l of the point costs one union.
// The partition is unique, so the groups do not depend on the thread count; numbering is
// deterministic: by descending size, ties by the lowest member index.
//
// Linking length (Dataset level, find_fof_groups), in this order:
//   1. mean_separation given explicitly (dataset length units: physical kpc);
//   2. a box periodic in x, y and z without boundary particles (PartType2): d = (V / N)^(1/3),
//      V the box volume, N the number of linked particles;
//   3. otherwise (open boundaries, or a zoom with a PartType2 shell), dark-matter linking of a
//      cosmological dataset: the high-resolution particles' separation from the lightest linked
//      mass, d = (m_min / rho_dm)^(1/3), rho_dm = Omega_dm rho_c0 (1+z)^3 (physical), Omega_dm =
//      Omega_m - Omega_b when the dataset has gas, Omega_m otherwise;
//   anything else throws isph::InputError asking for the separation explicitly.
// Linked particles: dark matter (PartType1) by default; LinkTypes::All links every type except
// the boundary particles (PartType2, the low-resolution zoom shell), which never link.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "analysis/dataset.hpp"
#include "core/box.hpp"

namespace isph::halos {

// Groups of >= min_members points among n points (periodic dims: coordinates in [0, L) or they
// are wrapped). Group g's member indices (0..n-1) ascending; group 0 is the largest.
std::vector<std::vector<uint32_t>> fof_groups(const double* x, const double* y, const double* z,
                                              std::size_t n, const Box& box, double linking_length,
                                              std::size_t min_members);

enum class LinkTypes { DarkMatter, All };

struct FofOptions {
  double b = 0.2;                          // linking parameter: l = b d
  std::size_t min_members = 32;            // smallest group kept
  LinkTypes link = LinkTypes::DarkMatter;
  std::optional<double> mean_separation;   // d (dataset length units); default: see above
  // Throws isph::InputError naming the option (b <= 0 or >= 1, min_members < 2, d <= 0).
  void validate() const;
};

struct FofResult {
  std::vector<std::vector<uint32_t>> groups;  // dataset particle indices, ascending; 0 = largest
  std::size_t n_linked = 0;                   // particles that could link
  double mean_separation = 0, linking_length = 0;  // dataset length units
  std::string separation_source;              // how d was obtained (for the provenance)
};

// Throws isph::InputError when there is nothing to link (no dark matter: "use --link all") or
// the separation cannot be determined.
FofResult find_fof_groups(const analysis::Dataset& d, const FofOptions& o = {});

}  // namespace isph::halos
