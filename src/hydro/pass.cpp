#include "hydro/pass.hpp"

#include <numeric>

#include "core/error.hpp"
#include "hydro/hydro.hpp"
#include "kernels/sph_kernels.hpp"

namespace isph::hydro {

double kernel_support(const HydroParams& hp) {
  return kernels::with_kernel(hp.kernel, [](auto k) { return decltype(k)::zeta; });
}

namespace {
// radii[i] = zeta h_i for every gas particle (the support of eq. 1's kernel). A tree that drifts
// on demand (tree::Octree::enable_lazy) keeps the radii of the points it drifts current itself:
// then only the targets' change here, and the tree learns of them alone (no O(N) pass).
void support_radii(const tree::Octree& gas_tree, const Particles& p, const HydroParams& hp,
                   std::span<const uint32_t> active, std::vector<double>& radii) {
  const std::size_t ng = p.n_gas();
  const double zeta = kernel_support(hp);
  if (gas_tree.lazy()) {
    if (radii.size() != ng || gas_tree.radii() != radii.data())
      throw Error("hydro pass: a tree that drifts on demand must hold these radii (set_radii)");
    for (uint32_t i : active) radii[i] = zeta * p.gas.h[i];
    return;
  }
  radii.resize(ng);
  for (std::size_t i = 0; i < ng; ++i) radii[i] = zeta * p.gas.h[i];
}
void set_radii(tree::Octree& gas_tree, std::span<const uint32_t> active, std::vector<double>& radii) {
  if (gas_tree.lazy()) gas_tree.update_radii(active);
  else gas_tree.set_radii(radii.data());
}
}  // namespace

tree::NeighbourList symmetric_neighbour_lists(tree::Octree& gas_tree, const Particles& p,
                                              std::span<const uint32_t> active, const HydroParams& hp,
                                              std::vector<double>& radii) {
  support_radii(gas_tree, p, hp, active, radii);
  set_radii(gas_tree, active, radii);
  return tree::build_symmetric_lists(gas_tree, radii.data(), active);
}

void candidate_lists(tree::Octree& gas_tree, const Particles& p, std::span<const uint32_t> active,
                     const HydroParams& hp, std::vector<double>& radii, tree::NeighbourList& out) {
  support_radii(gas_tree, p, hp, active, radii);
  for (uint32_t i : active) radii[i] = density_query_radius(p.gas.h[i], p.box, hp);
  set_radii(gas_tree, active, radii);
  tree::build_symmetric_lists(gas_tree, radii.data(), active, out);
}

void symmetric_lists_from_candidates(tree::Octree& gas_tree, const Particles& p, std::span<const uint32_t> active,
                                     const HydroParams& hp, std::vector<double>& radii,
                                     const tree::NeighbourList& candidates, bool complete,
                                     tree::NeighbourList& out) {
  support_radii(gas_tree, p, hp, active, radii);
  set_radii(gas_tree, active, radii);
  if (complete) tree::restrict_symmetric_lists(gas_tree, candidates, radii.data(), active, out);
  else tree::build_symmetric_lists(gas_tree, radii.data(), active, out);
}

tree::NeighbourList gas_pass_to_gradients(Particles& p, tree::Octree& gas_tree, const HydroParams& hp,
                                          HydroStats& stats, bool density) {
  const std::size_t n = p.n_gas();
  auto& g = p.gas;
  g.entropy_pred = g.entropy;
  g.vpx.assign(p.vx.begin(), p.vx.begin() + n);
  g.vpy.assign(p.vy.begin(), p.vy.begin() + n);
  g.vpz.assign(p.vz.begin(), p.vz.begin() + n);
  gas_tree.build(p.x.data(), p.y.data(), p.z.data(), n, p.box);
  std::vector<uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  if (density) compute_density(p, gas_tree, all, hp, stats);
  std::vector<double> radii;
  tree::NeighbourList nl = symmetric_neighbour_lists(gas_tree, p, all, hp, radii);
  compute_gradients(p, nl, all, hp, stats);
  gas_tree.set_radii(nullptr);  // the radii are local to this call
  return nl;
}

}  // namespace isph::hydro
