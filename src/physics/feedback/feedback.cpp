#include "physics/feedback/feedback.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/error.hpp"

namespace isph::physics {

namespace {
// int_a^b m^q dm in closed form (q = -1: the logarithm).
double power_integral(double q, double a, double b) {
  if (std::abs(q + 1.0) < 1e-12) return std::log(b / a);
  return (std::pow(b, q + 1.0) - std::pow(a, q + 1.0)) / (q + 1.0);
}
// A of phi(m) = A m^-s with int m phi dm = 1 over the IMF bounds (one solar mass formed).
double imf_norm(const FeedbackParams& p) {
  return 1.0 / power_integral(1.0 - p.imf_slope, p.imf_mass_min, p.imf_mass_max);
}
}  // namespace

double imf_number_per_msun(const FeedbackParams& p, double m1, double m2) {
  const double a = std::max(m1, p.imf_mass_min), b = std::min(m2, p.imf_mass_max);
  if (!(b > a)) return 0.0;
  return imf_norm(p) * power_integral(-p.imf_slope, a, b);
}

double imf_mass_fraction(const FeedbackParams& p, double m1, double m2) {
  const double a = std::max(m1, p.imf_mass_min), b = std::min(m2, p.imf_mass_max);
  if (!(b > a)) return 0.0;
  return imf_norm(p) * power_integral(1.0 - p.imf_slope, a, b);
}

double snii_number_per_msun(const FeedbackParams& p) { return imf_number_per_msun(p, p.snii_mass_min, p.imf_mass_max); }

void FeedbackParams::validate() const {
  if (!(imf_mass_min < snii_mass_min && snii_mass_min < imf_mass_max))
    throw std::invalid_argument("feedback: needs imf_mass_min < snii_mass_min < imf_mass_max");
  if (snii_return_fraction > imf_mass_fraction(*this, snii_mass_min, imf_mass_max))
    throw std::invalid_argument("feedback: snii_return_fraction exceeds the IMF's mass fraction in SNII progenitors");
  if (snii_metal_yield * (1.0 - snii_return_fraction) > snii_return_fraction)
    throw std::invalid_argument("feedback: the SNII metals y (1 - R) exceed the returned mass R");
  if (!(snia_delay_min_gyr < snia_hubble_time_gyr))
    throw std::invalid_argument("feedback: needs snia_delay_min_gyr < snia_hubble_time_gyr");
}

FeedbackParams FeedbackParams::from_config(const Config& cfg) {
  FeedbackParams p;
  p.enabled = cfg.get_bool("feedback.enabled");
  p.snii_energy_erg = cfg.get_float("feedback.snii_energy_erg");
  p.snii_efficiency = cfg.get_float("feedback.snii_efficiency");
  p.imf_slope = cfg.get_float("feedback.imf_slope");
  p.imf_mass_min = cfg.get_float("feedback.imf_mass_min");
  p.imf_mass_max = cfg.get_float("feedback.imf_mass_max");
  p.snii_mass_min = cfg.get_float("feedback.snii_mass_min");
  p.snii_return_fraction = cfg.get_float("feedback.snii_return_fraction");
  p.snii_metal_yield = cfg.get_float("feedback.snii_metal_yield");
  p.snia = cfg.get_bool("feedback.snia");
  p.snia_number_per_msun = cfg.get_float("feedback.snia_number_per_msun");
  p.snia_delay_min_gyr = cfg.get_float("feedback.snia_delay_min_gyr");
  p.snia_hubble_time_gyr = cfg.get_float("feedback.snia_hubble_time_gyr");
  p.snia_energy_erg = cfg.get_float("feedback.snia_energy_erg");
  p.snia_ejecta_msun = cfg.get_float("feedback.snia_ejecta_msun");
  // Cross-key checks, each naming the key to change.
  if (!(p.imf_mass_min < p.imf_mass_max))
    cfg.fail("feedback.imf_mass_max", "must exceed imf_mass_min = " + std::to_string(p.imf_mass_min));
  if (!(p.snii_mass_min > p.imf_mass_min && p.snii_mass_min < p.imf_mass_max))
    cfg.fail("feedback.snii_mass_min", "must lie between imf_mass_min and imf_mass_max");
  const double beta = imf_mass_fraction(p, p.snii_mass_min, p.imf_mass_max);
  if (p.snii_return_fraction > beta)
    cfg.fail("feedback.snii_return_fraction", "R = " + std::to_string(p.snii_return_fraction) +
                                                  " exceeds the IMF's mass fraction in stars above snii_mass_min, " +
                                                  std::to_string(beta));
  if (p.snii_metal_yield * (1.0 - p.snii_return_fraction) > p.snii_return_fraction)
    cfg.fail("feedback.snii_metal_yield", "the metals y (1 - R) would exceed the returned mass R");
  if (!(p.snia_delay_min_gyr < p.snia_hubble_time_gyr))
    cfg.fail("feedback.snia_delay_min_gyr", "must be below snia_hubble_time_gyr = " + std::to_string(p.snia_hubble_time_gyr));
  return p;
}

SupernovaRelease snii_release(const FeedbackParams& p, double star_mass_msun, double Z) {
  if (!(star_mass_msun >= 0) || !(Z >= 0 && Z <= 1))
    throw std::invalid_argument("snii_release: needs star mass >= 0 and 0 <= Z <= 1");
  SupernovaRelease r;
  r.number = snii_number_per_msun(p) * star_mass_msun;
  r.energy_erg = p.snii_efficiency * p.snii_energy_erg * r.number;
  const double R = p.snii_return_fraction;
  r.mass_msun = R * star_mass_msun;
  // The returned gas carries its own metals (Z R M_*) and the newly made ones, y per unit mass
  // locked in long-lived stars (SH03 Sect. 5: y (1 - beta) M_*).
  r.metal_mass_msun = (Z * R + p.snii_metal_yield * (1.0 - R)) * star_mass_msun;
  return r;
}

double snia_number(const FeedbackParams& p, double M, double age0, double age1) {
  if (!(M >= 0) || !(age0 >= 0) || !(age1 >= age0))
    throw std::invalid_argument("snia_number: needs M >= 0 and 0 <= age0 <= age1");
  const double tmin = p.snia_delay_min_gyr;
  const double A = p.snia_number_per_msun / std::log(p.snia_hubble_time_gyr / tmin);
  const double a = std::max(age0, tmin), b = std::max(age1, tmin);
  return M * A * std::log(b / a);
}

SupernovaRelease snia_release(const FeedbackParams& p, double M, double age0, double age1) {
  SupernovaRelease r;
  if (!p.snia) return r;
  r.number = snia_number(p, M, age0, age1);
  r.energy_erg = p.snia_energy_erg * r.number;
  r.mass_msun = p.snia_ejecta_msun * r.number;
  r.metal_mass_msun = r.mass_msun;  // W7 ejecta are C-O burning products: no H or He
  return r;
}

void feedback_weights(kernels::KernelKind kind, std::span<const double> m, std::span<const double> r, double h,
                      std::span<double> w) {
  if (m.empty() || m.size() != r.size() || w.size() != m.size() || !(h > 0))
    throw std::invalid_argument("feedback_weights: needs a non-empty neighbour set, equal sizes and h > 0");
  double sum = 0;
  kernels::with_kernel(kind, [&](auto K) {
    using Kern = decltype(K);
    for (size_t j = 0; j < m.size(); ++j) {
      w[j] = m[j] * kernels::W<Kern>(r[j], h);
      sum += w[j];
    }
  });
  if (sum > 0) {
    for (double& x : w) x /= sum;
    return;
  }
  // No neighbour inside the kernel support: all goes to the nearest one.
  const size_t nearest = static_cast<size_t>(std::min_element(r.begin(), r.end()) - r.begin());
  std::fill(w.begin(), w.end(), 0.0);
  w[nearest] = 1.0;
}

}  // namespace isph::physics
