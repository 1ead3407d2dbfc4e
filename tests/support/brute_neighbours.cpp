#include "support/brute_neighbours.hpp"

#include <algorithm>

namespace isph::test {
namespace {

inline double dist2(const double* x, const double* y, const double* z, const Box& box,
                    const Vec3& p, std::size_t j) {
  const Vec3 d = box.separation(Vec3{x[j], y[j], z[j]}, p);
  return dot(d, d);
}

template <class Pred>
tree::NeighbourList build(std::size_t n, std::span<const uint32_t> targets, Pred&& pred) {
  tree::NeighbourList nl;
  const std::size_t nt = targets.empty() ? n : targets.size();
  std::vector<std::vector<uint32_t>> lists(nt);
#pragma omp parallel for schedule(dynamic, 16)
  for (std::ptrdiff_t k = 0; k < static_cast<std::ptrdiff_t>(nt); ++k) {
    const std::size_t i = targets.empty() ? std::size_t(k) : targets[k];
    for (std::size_t j = 0; j < n; ++j)
      if (pred(i, j)) lists[k].push_back(static_cast<uint32_t>(j));
  }
  nl.offset.assign(nt + 1, 0);
  for (std::size_t k = 0; k < nt; ++k) nl.offset[k + 1] = nl.offset[k] + lists[k].size();
  nl.index.reserve(nl.offset[nt]);
  for (auto& l : lists) nl.index.insert(nl.index.end(), l.begin(), l.end());
  return nl;
}

}  // namespace

void brute_query(const double* x, const double* y, const double* z, std::size_t n, const Box& box,
                 const Vec3& p, double radius, std::vector<uint32_t>& out) {
  const double r2 = radius * radius;
  for (std::size_t j = 0; j < n; ++j)
    if (dist2(x, y, z, box, p, j) < r2) out.push_back(static_cast<uint32_t>(j));
}

tree::NeighbourList brute_gather_lists(const double* x, const double* y, const double* z,
                                       std::size_t n, const Box& box, const double* radius,
                                       std::span<const uint32_t> targets) {
  return build(n, targets, [&](std::size_t i, std::size_t j) {
    return dist2(x, y, z, box, Vec3{x[i], y[i], z[i]}, j) < radius[i] * radius[i];
  });
}

tree::NeighbourList brute_symmetric_lists(const double* x, const double* y, const double* z,
                                          std::size_t n, const Box& box, const double* radius,
                                          std::span<const uint32_t> targets) {
  return build(n, targets, [&](std::size_t i, std::size_t j) {
    const double r = std::max(radius[i], radius[j]);
    return dist2(x, y, z, box, Vec3{x[i], y[i], z[i]}, j) < r * r;
  });
}

}  // namespace isph::test
