// Star formation and supernova feedback recipes (src/physics; paper Sect. 2.4 -> KWH 1996, SH03),
// each against an answer that is not the code: truth tables of the criteria, the integrated law
// M_*(t) = M_gas,0 (1 - exp(-c_* t / t_dyn)) for a Monte Carlo of many particles and steps, the
// statistics of the counter-based random numbers, the IMF and DTD integrals against quadrature
// done here, kernel weights against hand values, and bad parameters naming their key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "eos/eos.hpp"
#include "physics/feedback/feedback.hpp"
#include "physics/star_formation/star_formation.hpp"

using namespace isph;
using namespace isph::physics;

namespace {

const char* kBase = R"(
[run]
t_end = 0.2
[ics]
problem = "uniform"
[output]
dir = "out/x"
)";

Config load(const std::string& extra) { return Config::load_string(std::string(kBase) + extra, "sf.toml", run_schema()); }

// The ConfigError message of reading the file with both sections, "" when it loads.
std::string error_of(const std::string& extra) {
  try {
    const auto c = load(extra);
    (void)StarFormationParams::from_config(c);
    (void)FeedbackParams::from_config(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Composite Simpson rule in x = ln m with n (even) intervals: int_a^b f(m) dm.
template <class F>
double simpson_log(F f, double a, double b, int n = 20000) {
  const double la = std::log(a), lb = std::log(b), hx = (lb - la) / n;
  double s = 0;
  for (int i = 0; i <= n; ++i) {
    const double m = std::exp(la + i * hx);
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    s += w * f(m) * m;  // dm = m dx
  }
  return s * hx / 3;
}

double rho_of_nH(double nH) { return nH * cgs::m_p / eos::kHydrogenFraction; }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Criteria (KWH 1996)

TEST(StarFormation, DynamicalTimeHandValue) {
  // 1 / sqrt(4 pi G rho) at rho = 1e-24 g/cm^3: 4 pi 6.6743e-8 1e-24 = 8.3872e-31 s^-2 -> 1.0919e15 s.
  EXPECT_NEAR(dynamical_time_s(1e-24) / 1.0919e15, 1.0, 1e-4);
  // n_H = X rho / m_p: rho = m_p / X is one hydrogen atom per cm^3.
  EXPECT_NEAR(hydrogen_number_density(rho_of_nH(1.0), eos::kHydrogenFraction), 1.0, 1e-14);
  // Omega_b rho_crit,0 with h = 0.7: rho_crit,0 = 1.8785e-29 h^2 g/cm^3 (PDG), a = 0.5 -> x 8.
  EXPECT_NEAR(mean_baryon_density_cgs(0.044, 0.7, 0.5) / (0.044 * 1.8785e-29 * 0.49 * 8), 1.0, 2e-4);
}

TEST(StarFormation, CriteriaTruthTable) {
  StarFormationParams p;  // n_H > 0.1, overdensity > 55.7, t_cool < t_dyn or T < 3e4 K
  int eligible_count = 0;
  for (int bits = 0; bits < 32; ++bits) {
    const bool conv = bits & 1, dense = bits & 2, over = bits & 4, fast = bits & 8, cold = bits & 16;
    StarFormationGas g;
    g.density_cgs = rho_of_nH(dense ? 1.0 : 0.01);
    g.div_v = conv ? -1.0 : 1.0;
    g.comoving = true;
    // overdense: rho / rho_mean = 100 > 55.7, else 30 < 55.7
    g.mean_baryon_density_cgs = g.density_cgs / (over ? 100.0 : 30.0);
    const double tdyn = 1.0 / std::sqrt(4 * M_PI * cgs::G * g.density_cgs);
    g.t_cool_s = fast ? 0.5 * tdyn : 2.0 * tdyn;
    g.temperature_K = cold ? 1e4 : 1e5;
    const auto c = star_formation_criteria(g, p);
    EXPECT_EQ(c.convergent, conv) << bits;
    EXPECT_EQ(c.dense, dense) << bits;
    EXPECT_EQ(c.overdense, over) << bits;
    EXPECT_EQ(c.fast_cooling, fast) << bits;
    EXPECT_EQ(c.cold, cold) << bits;
    EXPECT_EQ(c.eligible(), conv && dense && over && (fast || cold)) << bits;
    eligible_count += c.eligible();
  }
  EXPECT_EQ(eligible_count, 3);

  // Non-comoving runs ignore the overdensity; the ceiling's value; the thermal switch.
  StarFormationGas g;
  g.density_cgs = rho_of_nH(1.0);
  g.div_v = -1;
  g.t_cool_s = 1e30;  // not cooling (gas at the floor of a CIE table)
  g.temperature_K = 2e4;
  EXPECT_TRUE(star_formation_criteria(g, p).overdense);
  EXPECT_TRUE(star_formation_criteria(g, p).eligible());  // cold: 2e4 < 3e4 K
  p.temperature_max = 1.5e4;
  EXPECT_FALSE(star_formation_criteria(g, p).eligible());
  p.temperature_max = 0;  // t_cool < t_dyn only
  g.temperature_K = 10;
  EXPECT_FALSE(star_formation_criteria(g, p).eligible());
  p.tcool_criterion = false;
  EXPECT_TRUE(star_formation_criteria(g, p).eligible());
  // Exactly at the threshold is not above it; div v = 0 is not convergent.
  g.density_cgs = rho_of_nH(0.1) * (1 - 1e-12);
  EXPECT_FALSE(star_formation_criteria(g, p).dense);
  g.density_cgs = rho_of_nH(1.0);
  g.div_v = 0;
  EXPECT_FALSE(star_formation_criteria(g, p).convergent);
  // A comoving state without its mean density is a programming error, not a silent "yes".
  g.comoving = true;
  g.mean_baryon_density_cgs = 0;
  EXPECT_THROW(star_formation_criteria(g, p), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Stochastic realisation (SH03 eq. 39): the Monte Carlo reproduces the integrated law

TEST(StarFormation, MonteCarloReproducesIntegratedLaw) {
  StarFormationParams p;
  p.efficiency = 0.1;
  p.generations = 2;
  p.seed = 777;
  const int N = 20000;
  const double m0 = 1.0, t_dyn = 1.0;
  // Steps of 1/20, 1/4 and 1 t_dyn; checkpoints at t = 1, 2, 3 t_dyn (ticks of 1/20 t_dyn).
  for (int ticks_per_step : {1, 5, 20}) {
    const double dt = ticks_per_step / 20.0;
    std::vector<double> gas(N, m0), star(N, 0.0);
    int tick = 0, spawned = 0, whole = 0;
    for (int checkpoint = 1; checkpoint <= 3; ++checkpoint) {
      while (tick < checkpoint * 20) {
        for (int i = 0; i < N; ++i) {
          if (gas[i] <= 0) continue;
          const double u = counter_uniform(p.seed, static_cast<uint64_t>(i) + 1000, tick, 0);
          const auto d = star_formation_decision(gas[i], m0, dt, t_dyn, p, u);
          ASSERT_FALSE(d.clipped);
          if (!d.spawn) continue;
          ++spawned;
          star[i] += d.star_mass;
          if (d.whole_conversion) {
            ++whole;
            gas[i] = 0;
          } else {
            gas[i] -= d.star_mass;
          }
        }
        tick += ticks_per_step;
      }
      const double t = checkpoint;  // in t_dyn
      const double M_star = std::accumulate(star.begin(), star.end(), 0.0);
      const double M_gas = std::accumulate(gas.begin(), gas.end(), 0.0);
      const double expected = N * m0 * (1 - std::exp(-p.efficiency * t / t_dyn));
      // Poisson (multinomial) error of the sum from the per-particle scatter.
      double mean = M_star / N, var = 0;
      for (double s : star) var += (s - mean) * (s - mean);
      var /= (N - 1);
      const double sigma = std::sqrt(N * var);
      EXPECT_LT(std::abs(M_star - expected), 4 * sigma)
          << "dt = " << dt << " t = " << t << ": M_* = " << M_star << " expected " << expected << " +- " << sigma;
      EXPECT_LT(sigma / expected, 0.03);  // the test can see a 10% error
      // Gas + stars conserve the mass to rounding.
      EXPECT_NEAR(M_star + M_gas, N * m0, 1e-12 * N * m0);
      if (checkpoint == 1) {
        // Early times: ~ c_* M t / t_dyn (the integrated law differs by 1 - c_* t / 2 t_dyn).
        EXPECT_NEAR(M_star / (p.efficiency * N * m0 * t), 1 - 0.5 * p.efficiency * t, 0.05);
        std::printf("dt = %.2f t_dyn: M_*(t_dyn) / M_gas0 = %.5f, law %.5f, sigma %.5f\n", dt, M_star / (N * m0),
                    expected / (N * m0), sigma / (N * m0));
      }
    }
    EXPECT_GT(spawned, 0);
    EXPECT_GT(whole, 0);  // second generations happened and converted the rest
    // Every star is m0 / 2: the first generation nominal, the second the rest.
    for (int i = 0; i < N; ++i) {
      EXPECT_TRUE(star[i] == 0.0 || star[i] == 0.5 || star[i] == 1.0) << star[i];
      if (HasFailure()) break;
    }
  }
}

TEST(StarFormation, DecisionMassesAndProbability) {
  StarFormationParams p;
  p.generations = 3;
  // First generation: m_* = m0 / 3, p = (m_gas / m_*) (1 - exp(-c dt / t_dyn)).
  auto d = star_formation_decision(3.0, 3.0, 0.5, 1.0, p, 0.0);
  EXPECT_FALSE(d.whole_conversion);
  EXPECT_DOUBLE_EQ(d.star_mass, 1.0);
  EXPECT_NEAR(d.probability, 3.0 * (1 - std::exp(-0.05)), 1e-15);
  EXPECT_TRUE(d.spawn);
  EXPECT_FALSE(star_formation_decision(3.0, 3.0, 0.5, 1.0, p, 0.9999).spawn);
  // With 1.4 m_* left the particle converts whole.
  d = star_formation_decision(1.4, 3.0, 0.5, 1.0, p, 0.0);
  EXPECT_TRUE(d.whole_conversion);
  EXPECT_DOUBLE_EQ(d.star_mass, 1.4);
  EXPECT_NEAR(d.probability, 1 - std::exp(-0.05), 1e-15);
  // The step limit for p = 1: exactly there p = 1 (m_gas = 3 m_*: 1 - exp(-c dt) = 1/3), beyond
  // it the decision says it was clipped; a whole conversion has no limit.
  const double dtm = star_formation_max_dt(3.0, 3.0, 1.0, p);
  EXPECT_NEAR(dtm, -std::log(2.0 / 3.0) / 0.1, 1e-12);
  EXPECT_NEAR(star_formation_decision(3.0, 3.0, dtm, 1.0, p, 0.5).probability, 1.0, 1e-12);
  EXPECT_TRUE(star_formation_decision(3.0, 3.0, 1.01 * dtm, 1.0, p, 0.5).clipped);
  EXPECT_FALSE(star_formation_decision(3.0, 3.0, 0.99 * dtm, 1.0, p, 0.5).clipped);
  EXPECT_TRUE(std::isinf(star_formation_max_dt(1.4, 3.0, 1.0, p)));
  // dt = 0: nothing forms, whatever the draw.
  EXPECT_FALSE(star_formation_decision(3.0, 3.0, 0.0, 1.0, p, 0.0).spawn);
  EXPECT_THROW(star_formation_decision(1.0, 1.0, 0.1, 0.0, p, 0.5), std::invalid_argument);
  EXPECT_THROW(star_formation_decision(-1.0, 1.0, 0.1, 1.0, p, 0.5), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Counter-based random numbers

TEST(StarFormation, RandomNumbersReproducibleAndUniform) {
  EXPECT_EQ(counter_uniform(1, 2, 3, 4), counter_uniform(1, 2, 3, 4));
  EXPECT_NE(counter_uniform(1, 2, 3, 4), counter_uniform(1, 2, 3, 5));
  EXPECT_NE(counter_uniform(1, 2, 3, 4), counter_uniform(1, 3, 2, 4));  // words are not interchangeable
  EXPECT_NE(counter_uniform(1, 2, 3, 4), counter_uniform(2, 2, 3, 4));

  // Kolmogorov-Smirnov over consecutive particle ids (one tick) and over consecutive ticks (one id).
  const int n = 100000;
  for (int mode = 0; mode < 2; ++mode) {
    std::vector<double> u(n);
    for (int i = 0; i < n; ++i)
      u[i] = mode == 0 ? counter_uniform(42, i, 12345, 0) : counter_uniform(42, 987, i, 0);
    // Serial correlation of neighbours in the sequence.
    double c = 0;
    for (int i = 0; i + 1 < n; ++i) c += (u[i] - 0.5) * (u[i + 1] - 0.5);
    c /= (n - 1) / 12.0;
    EXPECT_LT(std::abs(c), 4.0 / std::sqrt(n)) << mode;
    std::sort(u.begin(), u.end());
    ASSERT_GE(u.front(), 0.0);
    ASSERT_LT(u.back(), 1.0);
    double D = 0;
    for (int i = 0; i < n; ++i) D = std::max({D, (i + 1.0) / n - u[i], u[i] - double(i) / n});
    EXPECT_LT(D * std::sqrt(n), 1.63) << "KS at 1% level, mode " << mode;  // K_0.99 = 1.628
  }
  // Chi^2 of 64 bins over a 2D walk (id, tick): 63 dof, 99.9% point 103.4.
  std::vector<int> bins(64, 0);
  const int m = 64000;
  for (int i = 0; i < m; ++i) bins[static_cast<int>(64 * counter_uniform(9, i % 400, i / 400, 1))]++;
  double chi2 = 0;
  for (int b : bins) chi2 += (b - m / 64.0) * (b - m / 64.0) / (m / 64.0);
  EXPECT_LT(chi2, 103.4);

  // Independent of call order (and so of threads and storage index): a shuffled pass gives the
  // same number per (id, tick) as the sequential one.
  std::vector<uint64_t> ids(5000);
  std::iota(ids.begin(), ids.end(), 0);
  std::vector<double> seq(ids.size()), shuf(ids.size());
  for (uint64_t id : ids) seq[id] = counter_uniform(5, id, 77, 0);
  std::shuffle(ids.begin(), ids.end(), std::mt19937_64(3));
#pragma omp parallel for
  for (size_t k = 0; k < ids.size(); ++k) shuf[ids[k]] = counter_uniform(5, ids[k], 77, 0);
  EXPECT_EQ(seq, shuf);
}

// ---------------------------------------------------------------------------------------------
// IMF and supernova numbers

TEST(Feedback, ImfNumbersAgainstQuadrature) {
  FeedbackParams p;  // Salpeter 0.1-100, SNII above 8
  const double s = p.imf_slope;
  const double norm = simpson_log([&](double m) { return m * std::pow(m, -s); }, 0.1, 100.0);
  const double nII = simpson_log([&](double m) { return std::pow(m, -s); }, 8.0, 100.0) / norm;
  const double fII = simpson_log([&](double m) { return m * std::pow(m, -s); }, 8.0, 100.0) / norm;
  EXPECT_NEAR(snii_number_per_msun(p) / nII, 1.0, 1e-10);
  EXPECT_NEAR(imf_mass_fraction(p, 8, 100) / fII, 1.0, 1e-10);
  EXPECT_NEAR(snii_number_per_msun(p), 7.42e-3, 0.01e-3);  // hand value, docs/DESIGN.md
  EXPECT_NEAR(imf_mass_fraction(p, 0.1, 100), 1.0, 1e-14);
  EXPECT_NEAR(imf_number_per_msun(p, 0, 1e9), imf_number_per_msun(p, 0.1, 100), 0);  // clipped to the bounds
  std::printf("Salpeter 0.1-100: N_SNII = %.6e per Msun, mass fraction above 8 Msun %.5f, mean mass %.5f Msun\n",
              snii_number_per_msun(p), imf_mass_fraction(p, 8, 100), 1.0 / imf_number_per_msun(p, 0.1, 100));
  // Slope 2 makes the mass integral a logarithm (the other branch of the closed form).
  p.imf_slope = 2.0;
  const double norm2 = simpson_log([](double m) { return 1.0 / m; }, 0.1, 100.0);
  EXPECT_NEAR(snii_number_per_msun(p) * norm2 / simpson_log([](double m) { return 1.0 / (m * m); }, 8.0, 100.0), 1.0, 1e-10);
  // SNII release: energy = N x E_SN x efficiency, metals = (Z R + y (1 - R)) M_*.
  p = FeedbackParams{};
  p.snii_efficiency = 0.5;
  const auto r = snii_release(p, 1e6, 0.01);
  EXPECT_DOUBLE_EQ(r.number, 1e6 * snii_number_per_msun(p));
  EXPECT_NEAR(r.energy_erg, 0.5 * 1e51 * 1e6 * 7.4218e-3, 1e-3 * r.energy_erg);
  EXPECT_DOUBLE_EQ(r.energy_erg, 0.5 * 1e51 * r.number);
  EXPECT_NEAR(r.mass_msun, 1e5, 1e-9);
  EXPECT_NEAR(r.metal_mass_msun, (0.01 * 0.1 + 0.02 * 0.9) * 1e6, 1e-9);
  EXPECT_THROW(snii_release(p, 1.0, -0.1), std::invalid_argument);
}

TEST(Feedback, SniaDelayTimeDistribution) {
  FeedbackParams p;
  // Over [t_min, t_H] the DTD integrates to its normalisation (per Msun formed).
  EXPECT_NEAR(snia_number(p, 1.0, 0.0, 13.7), 1.3e-3, 1e-15);
  EXPECT_NEAR(snia_number(p, 1.0, 0.04, 13.7), 1.3e-3, 1e-15);
  EXPECT_EQ(snia_number(p, 1.0, 0.0, 0.04), 0.0);  // no SNIa before t_min
  // Additivity over sub-intervals.
  const double a = snia_number(p, 2.0, 0.01, 0.3), b = snia_number(p, 2.0, 0.3, 2.0), c = snia_number(p, 2.0, 2.0, 9.0);
  EXPECT_NEAR(a + b + c, snia_number(p, 2.0, 0.01, 9.0), 1e-15);
  // Against quadrature of Psi(t) = A / t with A fixed by the normalisation.
  const double A = 1.3e-3 / std::log(13.7 / 0.04);
  EXPECT_NEAR(snia_number(p, 1.0, 0.5, 3.0) / simpson_log([&](double t) { return A / t; }, 0.5, 3.0), 1.0, 1e-10);
  // Release: 1e51 erg and 1.37 Msun of metals each.
  const auto r = snia_release(p, 1e6, 0.0, 13.7);
  EXPECT_NEAR(r.number, 1300.0, 1e-9);
  EXPECT_NEAR(r.energy_erg, 1.3e54, 1e39);
  EXPECT_NEAR(r.mass_msun, 1300 * 1.37, 1e-9);
  EXPECT_EQ(r.metal_mass_msun, r.mass_msun);
  p.snia = false;
  EXPECT_EQ(snia_release(p, 1e6, 0, 13.7).number, 0.0);
  EXPECT_THROW(snia_number(p, 1.0, 2.0, 1.0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Distribution to the gas neighbours

TEST(Feedback, KernelWeights) {
  using kernels::KernelKind;
  // Six equal neighbours on the axes at r = h (symmetric set): 1/6 each.
  std::vector<double> m(6, 2.0), r(6, 1.0), w(6);
  feedback_weights(KernelKind::M4, m, r, 1.0, w);
  for (double x : w) EXPECT_NEAR(x, 1.0 / 6, 1e-15);
  // M4 hand values: f(0.5) = 1 - 1.5/4 + 0.75/8 = 0.71875, f(1.5) = 0.25 (0.5)^3 = 0.03125, f(2.5) = 0,
  // with masses 1, 2, 5.
  m = {1, 2, 5};
  r = {0.5, 1.5, 2.5};
  w.assign(3, 0);
  feedback_weights(KernelKind::M4, m, r, 1.0, w);
  const double tot = 0.71875 + 2 * 0.03125;
  EXPECT_NEAR(w[0], 0.71875 / tot, 1e-14);
  EXPECT_NEAR(w[1], 0.0625 / tot, 1e-14);
  EXPECT_EQ(w[2], 0.0);
  // Sum to one for every kernel and a random set; mirror pairs get equal weights.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0, 2.2);
  for (auto kind : {KernelKind::M4, KernelKind::WendlandC2, KernelKind::WendlandC4}) {
    m.resize(40);
    r.resize(40);
    w.resize(40);
    for (int j = 0; j < 20; ++j) {
      m[2 * j] = m[2 * j + 1] = 1 + U(rng);
      r[2 * j] = r[2 * j + 1] = U(rng);
    }
    feedback_weights(kind, m, r, 1.1, w);
    EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-14);
    for (int j = 0; j < 20; ++j) EXPECT_EQ(w[2 * j], w[2 * j + 1]);
  }
  // Nobody inside the support: the nearest takes everything.
  m = {1, 1, 1};
  r = {5, 3, 4};
  w.assign(3, -1);
  feedback_weights(KernelKind::M4, m, r, 1.0, w);
  EXPECT_EQ(w, (std::vector<double>{0, 1, 0}));
  std::vector<double> none;
  EXPECT_THROW(feedback_weights(KernelKind::M4, none, none, 1.0, none), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Configuration

TEST(StarFormationConfig, DefaultsAndOverrides) {
  const auto c = load("[star_formation]\nenabled = true\nefficiency = 0.05\ngenerations = 3\n[feedback]\nenabled = true\n");
  const auto sf = StarFormationParams::from_config(c);
  EXPECT_TRUE(sf.enabled);
  EXPECT_DOUBLE_EQ(sf.efficiency, 0.05);
  EXPECT_EQ(sf.generations, 3);
  EXPECT_DOUBLE_EQ(sf.density_threshold, 0.1);
  EXPECT_DOUBLE_EQ(sf.overdensity_threshold, 55.7);
  EXPECT_DOUBLE_EQ(sf.temperature_max, 3e4);
  EXPECT_TRUE(sf.tcool_criterion);
  const auto fb = FeedbackParams::from_config(c);
  EXPECT_TRUE(fb.enabled);
  EXPECT_DOUBLE_EQ(fb.snii_energy_erg, 1e51);
  EXPECT_DOUBLE_EQ(fb.snia_number_per_msun, 1.3e-3);
  EXPECT_NO_THROW(fb.validate());
  // Off by default.
  EXPECT_FALSE(StarFormationParams::from_config(load("")).enabled);
  EXPECT_FALSE(FeedbackParams::from_config(load("")).enabled);
}

TEST(StarFormationConfig, BadInputNamesTheKey) {
  struct Case {
    const char* toml;
    const char* key;
  };
  const Case cases[] = {
      {"[star_formation]\nefficiency = 0.0\n", "star_formation.efficiency"},
      {"[star_formation]\nefficiency = 1.5\n", "star_formation.efficiency"},
      {"[star_formation]\ngenerations = 0\n", "star_formation.generations"},
      {"[star_formation]\ndensity_threshold = -1.0\n", "star_formation.density_threshold"},
      {"[star_formation]\noverdensity_threshold = -3.0\n", "star_formation.overdensity_threshold"},
      {"[star_formation]\nseed = -1\n", "star_formation.seed"},
      {"[star_formation]\nefficency = 0.1\n", "star_formation.efficency"},
      {"[feedback]\nsnii_energy_erg = 0.0\n", "feedback.snii_energy_erg"},
      {"[feedback]\nsnii_efficiency = 2.0\n", "feedback.snii_efficiency"},
      {"[feedback]\nsnii_mass_min = 200.0\n", "feedback.snii_mass_min"},
      {"[feedback]\nimf_mass_max = 0.05\n", "feedback.imf_mass_max"},
      {"[feedback]\nsnii_return_fraction = 0.5\n", "feedback.snii_return_fraction"},
      {"[feedback]\nsnia_delay_min_gyr = 20.0\n", "feedback.snia_delay_min_gyr"},
      {"[feedback]\nsnia_number_per_msun = -1e-3\n", "feedback.snia_number_per_msun"},
      {"[feedback]\nimf_slope = \"salpeter\"\n", "feedback.imf_slope"},
  };
  for (const auto& k : cases) {
    const auto e = error_of(k.toml);
    EXPECT_NE(e.find("sf.toml"), std::string::npos) << k.toml;
    EXPECT_NE(e.find(k.key), std::string::npos) << k.toml << " -> " << e;
  }
  FeedbackParams p;
  p.snii_mass_min = 0.05;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}
