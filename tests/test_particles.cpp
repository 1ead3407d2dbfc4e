// Particles' star-formation operations (spawn_star, convert_gas_to_stars, remove_gas): type ranges
// stay contiguous, every registry field of every particle follows it (checked by its ID against
// values derived from the ID), IDs stay unique, mass is conserved, the returned ParticleMoves
// bring a caller's own arrays along, and a permute after them still works.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <type_traits>

#include "core/particle_fields.hpp"
#include "core/particles.hpp"

using namespace isph;

namespace {

constexpr int kStar = 4;

// The value every field of a particle gets from an ID (src: the particle whose common state it
// carries: itself, or the gas parent of a spawned star).
template <class T>
T value_of(std::size_t field, int comp, uint64_t src) {
  if constexpr (std::is_floating_point_v<T>) return static_cast<T>(src) + 1e-3 * field + 1e-5 * comp;
  else if constexpr (sizeof(T) == 1) return static_cast<T>((src * 3 + field + comp) % 100);
  else return static_cast<T>(src * 100 + field * 3 + comp);
}

struct Expected {
  int type;
  uint64_t src;  // ID whose common fields it carries
  double mass;
  double t_form = 0, m_init = 0, z = 0;  // stars
};

// A particle set with every field filled from the IDs, and the expectations per ID.
struct World {
  Particles p;
  std::map<uint64_t, Expected> ex;
  // A caller's own arrays (what a driver keeps outside the registry): here the carried ID.
  std::vector<uint64_t> ext_all, ext_gas, ext_star;

  explicit World(std::array<std::size_t, kNumTypes> counts) {
    p.resize(counts);
    for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = 10 * i + 7;  // not contiguous
    const auto& fields = particle_fields();
    for (std::size_t fi = 0; fi < fields.size(); ++fi) {
      const ParticleField& f = fields[fi];
      if (std::string_view(f.name) == "ParticleIDs") continue;
      dispatch_kind(f.kind, [&](auto t) {
        using T = decltype(t);
        for (int c = 0; c < f.ncomp; ++c) {
          auto& v = column_of<T>(f, p, c);
          for (std::size_t i = 0; i < v.size(); ++i) v[i] = value_of<T>(fi, c, id_at(f, i));
        }
      });
    }
    for (int k = 0; k < kNumTypes; ++k)
      for (std::size_t i = p.offset(k); i < p.offset(k) + p.count[k]; ++i) {
        p.mass[i] = 1 + 0.01 * static_cast<double>(p.id[i]);
        Expected e{k, p.id[i], p.mass[i]};
        if (k == kStar) {
          const std::size_t s = i - p.offset(kStar);
          e.t_form = p.stars.formation_time[s];
          e.m_init = p.stars.initial_mass[s];
          e.z = p.stars.metallicity[s];
        }
        ex[p.id[i]] = e;
      }
    ext_all = p.id;
    ext_gas.assign(p.id.begin(), p.id.begin() + p.n_gas());
    ext_star.assign(p.id.begin() + p.offset(kStar), p.id.begin() + p.offset(kStar) + p.n_star());
  }

  uint64_t id_at(const ParticleField& f, std::size_t i) const {
    return f.owner == FieldOwner::Star ? p.id[p.offset(kStar) + i] : p.id[i];
  }

  void apply(const ParticleMoves& m) {
    m.apply(ext_all);
    m.apply_gas(ext_gas);
    m.apply_star(ext_star);
  }

  double total_mass() const { return std::accumulate(p.mass.begin(), p.mass.end(), 0.0); }

  // Everything consistent: type ranges, every field by ID, unique IDs, the caller's arrays.
  void check(const char* where) const {
    SCOPED_TRACE(where);
    ASSERT_EQ(p.size(), ex.size());
    std::size_t total = 0;
    for (auto c : p.count) total += c;
    ASSERT_EQ(total, p.size());
    std::set<uint64_t> ids(p.id.begin(), p.id.end());
    ASSERT_EQ(ids.size(), p.size()) << "duplicate IDs";
    const auto& fields = particle_fields();
    for (std::size_t fi = 0; fi < fields.size(); ++fi) {
      const ParticleField& f = fields[fi];
      const std::string name = f.name;
      dispatch_kind(f.kind, [&](auto t) {
        using T = decltype(t);
        for (int c = 0; c < f.ncomp; ++c) {
          const auto& v = column_of<T>(f, const_cast<Particles&>(p), c);
          ASSERT_EQ(v.size(), field_length(f, p.count)) << name;
          for (std::size_t i = 0; i < v.size(); ++i) {
            const uint64_t id = id_at(f, i);
            const Expected& e = ex.at(id);
            if (name == "ParticleIDs") continue;
            if constexpr (std::is_floating_point_v<T>) {
              if (name == "Masses") { ASSERT_EQ(v[i], e.mass) << "ID " << id; continue; }
              if (f.owner == FieldOwner::Star) {
                const double want = name == "StellarFormationTime" ? e.t_form : name == "InitialMass" ? e.m_init : e.z;
                ASSERT_EQ(v[i], want) << name << " of star ID " << id;
                continue;
              }
            }
            ASSERT_EQ(v[i], value_of<T>(fi, c, f.owner == FieldOwner::Gas ? id : e.src)) << name << " ID " << id;
          }
        }
      });
    }
    for (int k = 0; k < kNumTypes; ++k)
      for (std::size_t i = p.offset(k); i < p.offset(k) + p.count[k]; ++i)
        ASSERT_EQ(ex.at(p.id[i]).type, k) << "particle " << i << " ID " << p.id[i] << " in the wrong range";
    ASSERT_EQ(ext_gas.size(), p.n_gas());
    ASSERT_EQ(ext_star.size(), p.n_star());
    for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(ext_all[i], ex.at(p.id[i]).src) << "caller array at " << i;
    for (std::size_t i = 0; i < p.n_gas(); ++i) ASSERT_EQ(ext_gas[i], p.id[i]);
    for (std::size_t s = 0; s < p.n_star(); ++s)
      ASSERT_EQ(ext_star[s], p.id[p.offset(kStar) + s]) << "caller star array at " << s;
  }

  void spawn(std::size_t i, double fraction, double t) {
    const uint64_t parent = p.id[i];
    const double ms = fraction * p.mass[i];
    const ParticleMoves m = p.spawn_star(i, ms, t);
    apply(m);
    ASSERT_EQ(m.created.size(), 1u);
    const std::size_t s = m.created[0];
    ASSERT_EQ(ext_all[s], parent) << "the caller's arrays start the star as a copy of its gas particle";
    ext_star.back() = p.id[s];  // the new star's slot: the caller fills it
    Expected& g = ex.at(parent);
    g.mass = p.mass[i];
    EXPECT_EQ(p.mass[s], ms);
    Expected e{kStar, ex.at(parent).src, ms, t, ms, value_of<double>(gas_z_field(), 0, parent)};
    ex[p.id[s]] = e;
  }

  void take(std::vector<std::size_t> idx, bool to_stars, double t) {
    std::vector<double> tf(idx.size(), t);
    std::vector<uint64_t> ids;
    for (auto i : idx) ids.push_back(p.id[i]);
    const ParticleMoves m = to_stars ? p.convert_gas_to_stars(idx, tf) : p.remove_gas(idx);
    apply(m);
    for (std::size_t j = 0; j < ids.size(); ++j) {
      if (!to_stars) { ex.erase(ids[j]); continue; }
      Expected& e = ex.at(ids[j]);
      e.type = kStar;
      e.t_form = t;
      e.m_init = e.mass;
      e.z = value_of<double>(gas_z_field(), 0, ids[j]);
      ASSERT_EQ(p.id[m.created[j]], ids[j]);
      ext_star[ext_star.size() - ids.size() + j] = ids[j];  // the created stars' slots: the caller fills them
    }
  }

  static std::size_t gas_z_field() {
    const auto& fields = particle_fields();
    for (std::size_t fi = 0; fi < fields.size(); ++fi)
      if (&fields[fi] == find_particle_field("Metallicity", FieldOwner::Gas)) return fi;
    return SIZE_MAX;
  }
};

}  // namespace

TEST(ParticleFields, NamesUniquePerOwner) {
  std::set<std::pair<int, std::string>> seen;
  for (const ParticleField& f : particle_fields())
    EXPECT_TRUE(seen.insert({static_cast<int>(f.owner), f.name}).second) << f.name;
  ASSERT_NE(find_particle_field("Metallicity", FieldOwner::Gas), nullptr);
  ASSERT_NE(find_particle_field("Metallicity", FieldOwner::Star), nullptr);
  EXPECT_NE(find_particle_field("Metallicity", FieldOwner::Gas), find_particle_field("Metallicity", FieldOwner::Star));
  EXPECT_EQ(find_particle_field("Metallicity", FieldOwner::All), nullptr);
  EXPECT_NE(find_particle_field("StellarFormationTime", FieldOwner::Star), nullptr);
}

TEST(StarFormationOps, SpawnKeepsRangesFieldsAndMass) {
  World w({6, 4, 3, 0, 2, 2});  // with type 5, which must stay after the stars
  w.check("initial");
  const double m0 = w.total_mass();
  w.spawn(2, 0.25, 0.5);
  w.check("spawn 1");
  w.spawn(2, 0.5, 0.625);
  w.check("spawn 2");
  w.spawn(5, 0.125, 0.75);
  w.check("spawn 3");
  EXPECT_EQ(w.p.count, (std::array<std::size_t, kNumTypes>{6, 4, 3, 0, 5, 2}));
  EXPECT_NEAR(w.total_mass(), m0, 1e-13 * m0);
  // New IDs: above every ID there was, consecutive.
  const uint64_t max0 = 10 * 16 + 7;
  for (std::size_t s = 2; s < 5; ++s) EXPECT_EQ(w.p.id[w.p.offset(kStar) + s], max0 + s - 1);
}

TEST(StarFormationOps, ConvertAndRemoveKeepRangesFieldsAndMass) {
  World w({8, 4, 3, 0, 3, 2});
  const double m0 = w.total_mass();
  w.take({0, 3, 7}, true, 0.4);  // includes the last gas particle
  w.check("convert");
  EXPECT_EQ(w.p.count, (std::array<std::size_t, kNumTypes>{5, 4, 3, 0, 6, 2}));
  EXPECT_NEAR(w.total_mass(), m0, 1e-13 * m0);
  const double removed = w.p.mass[1];
  w.take({1}, false, 0);
  w.check("remove");
  EXPECT_NEAR(w.total_mass(), m0 - removed, 1e-13 * m0);
  EXPECT_EQ(w.p.count, (std::array<std::size_t, kNumTypes>{4, 4, 3, 0, 6, 2}));
  // More removed than a later range holds (boundary has 3): the cascade moves whole ranges.
  World v({9, 2, 1, 0, 1, 0});
  v.take({0, 1, 2, 4, 8}, true, 0.1);
  v.check("convert 5 with short ranges after the gas");
  v.take({0, 1, 2, 3}, false, 0);
  v.check("remove all gas");
  EXPECT_EQ(v.p.n_gas(), 0u);
  EXPECT_THROW(v.p.remove_gas(std::vector<std::size_t>{0}), std::logic_error);
  World u({5, 0, 0, 0, 0, 0});
  EXPECT_THROW(u.p.convert_gas_to_stars(std::vector<std::size_t>{3, 1}, std::vector<double>{0, 0}), std::logic_error);
  EXPECT_THROW(u.p.spawn_star(1, 2 * u.p.mass[1], 0), std::logic_error);  // more than the gas mass
}

TEST(StarFormationOps, RandomSequencesStayConsistent) {
  std::mt19937_64 rng(11);
  World w({120, 30, 10, 0, 5, 3});
  const double m0 = w.total_mass();
  double removed = 0;
  for (int step = 0; step < 60; ++step) {
    const int op = static_cast<int>(rng() % 3);
    const std::size_t ng = w.p.n_gas();
    if (ng < 10) break;
    if (op == 0) {
      w.spawn(rng() % ng, 0.3, 0.01 * step);
    } else {
      std::set<std::size_t> s;
      const std::size_t k = 1 + rng() % 6;
      while (s.size() < k) s.insert(rng() % ng);
      std::vector<std::size_t> idx(s.begin(), s.end());
      if (op == 2)
        for (auto i : idx) removed += w.p.mass[i];
      w.take(idx, op == 1, 0.01 * step);
    }
    w.check(("step " + std::to_string(step)).c_str());
    if (HasFatalFailure()) return;
  }
  EXPECT_NEAR(w.total_mass(), m0 - removed, 1e-12 * m0);
}

TEST(StarFormationOps, PermuteAfterSpawnAndIdsAfterRemoval) {
  World w({5, 2, 0, 0, 1, 0});
  w.spawn(0, 0.5, 0.2);
  w.spawn(4, 0.5, 0.3);
  const std::size_t o = w.p.offset(kStar), ns = w.p.n_star();
  std::vector<uint32_t> rev(ns);
  for (std::size_t k = 0; k < ns; ++k) rev[k] = static_cast<uint32_t>(ns - 1 - k);
  w.p.permute(o, rev);
  std::vector<uint64_t> ea(w.ext_all.begin() + o, w.ext_all.end()), es = w.ext_star;
  for (std::size_t k = 0; k < ns; ++k) {
    w.ext_all[o + k] = ea[rev[k]];
    w.ext_star[k] = es[rev[k]];
  }
  w.check("star permute");
  EXPECT_THROW(w.p.permute(o - 1, std::vector<uint32_t>{0, 1}), std::logic_error);  // crosses DM | stars
  // The largest ID leaves (removed gas): a new ID still never repeats it.
  World v({3, 0, 0, 0, 0, 0});
  const uint64_t top = v.p.id[2];
  v.spawn(0, 0.5, 0);  // next_id = top + 1
  v.take({2}, false, 0);
  const ParticleMoves m = v.p.spawn_star(0, 0.1, 0);
  EXPECT_EQ(v.p.id[m.created[0]], top + 2);
}

TEST(StarFormationOps, MissingInitialMassesAreTheMasses) {
  Particles p;
  p.resize({3, 1, 0, 0, 2, 0});
  for (std::size_t i = 0; i < p.size(); ++i) p.mass[i] = 1.0 + i;
  p.gas.initial_mass[1] = 7;
  p.set_missing_initial_masses();
  EXPECT_EQ(p.gas.initial_mass, (std::vector<double>{1, 7, 3}));
  EXPECT_EQ(p.stars.initial_mass, (std::vector<double>{5, 6}));
}
