#include "support/state_compare.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/particle_fields.hpp"

namespace isph::testsupport {

namespace {
// "Masses", "gas Metallicity", "star Metallicity": names are unique per owner only.
std::string label(const ParticleField& f) {
  return f.owner == FieldOwner::All ? std::string(f.name) : std::string(field_owner_name(f.owner)) + " " + f.name;
}
}  // namespace

std::string first_difference(const Particles& a, const Particles& b, bool all_fields) {
  if (a.size() != b.size() || a.count != b.count)
    return "sizes " + std::to_string(a.size()) + " != " + std::to_string(b.size()) + " (or the counts per type differ)";
  // Every field of the registry that a snapshot stores (the whole dynamical state), or all.
  Particles& pa = const_cast<Particles&>(a);  // the registry's accessors are non-const; only read
  Particles& pb = const_cast<Particles&>(b);
  for (const ParticleField& f : particle_fields()) {
    if (!f.snapshot && !all_fields) continue;
    std::string d;
    dispatch_kind(f.kind, [&](auto t) {
      using T = decltype(t);
      for (int c = 0; c < f.ncomp && d.empty(); ++c) {
        const auto& u = column_of<T>(f, pa, c);
        const auto& v = column_of<T>(f, pb, c);
        if (u.size() != v.size()) {
          d = label(f) + ": allocated " + std::to_string(u.size()) + " != " + std::to_string(v.size());
          return;
        }
        for (std::size_t i = 0; i < u.size(); ++i)
          if (!(u[i] == v[i]) && !(u[i] != u[i] && v[i] != v[i])) {  // NaN == NaN here
            std::ostringstream o;
            o.precision(17);
            o << label(f) << "[" << i << "]" << (f.ncomp > 1 ? "." + std::to_string(c) : "") << ": "
              << +u[i] << " != " << +v[i];
            d = o.str();
            return;
          }
      }
    });
    if (!d.empty()) return d;
  }
  return {};
}

StateDifference difference_by_id(const Particles& a, const Particles& b) {
  if (a.size() != b.size() || a.count != b.count) throw std::runtime_error("difference_by_id: different particle counts");
  auto by_id = [](const Particles& p) {
    std::vector<std::size_t> o(p.size());
    std::iota(o.begin(), o.end(), std::size_t{0});
    std::sort(o.begin(), o.end(), [&](std::size_t x, std::size_t y) { return p.id[x] < p.id[y]; });
    return o;
  };
  const std::vector<std::size_t> ia = by_id(a), ib = by_id(b);
  StateDifference d;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::size_t i = ia[k], j = ib[k];
    if (a.id[i] != b.id[j]) throw std::runtime_error("difference_by_id: the runs hold different particles");
    d.dx = std::max(d.dx, norm(b.box.separation(a.pos(i), b.pos(j))));
    d.dv = std::max(d.dv, norm(a.vel(i) - b.vel(j)));
    d.v_max = std::max(d.v_max, norm(b.vel(j)));
    if (i < a.n_gas() && j < b.n_gas()) {
      d.entropy = std::max(d.entropy, std::abs(a.gas.entropy[i] / b.gas.entropy[j] - 1));
      d.h = std::max(d.h, std::abs(a.gas.h[i] / b.gas.h[j] - 1));
    }
  }
  return d;
}

}  // namespace isph::testsupport
