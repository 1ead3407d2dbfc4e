// The one static/comoving parameterisation of the integrator: the scale factor and Hubble rate
// along the timeline (a = 1, H = 0 in static runs, where the timeline runs in t; comoving runs
// run it in ln a) and the kick/drift integrals int dt / a^p (Springel 2005, GADGET-2
// conventions; just dt in static runs). Every stage of the step uses these, so static and
// comoving runs take the same code path; with a = 1 and H = 0 the comoving formulas reduce to
// the static ones exactly (multiplications by 1, subtractions of 0).
#include <cmath>

#include "integrate/simulation.hpp"

namespace isph::integrate {

double Simulation::time() const { return cosmo_ ? std::exp(tau()) : tau(); }

double Simulation::a_at(double ti) const {
  return cosmo_ ? std::exp(timeline_.t_begin + ti * timeline_.tick()) : 1.0;
}

double Simulation::hubble_at(double a) const { return cosmo_ ? cosmo_->H(a) : 0.0; }

hydro::Expansion Simulation::expansion() const {
  const double a = a_at(static_cast<double>(ti_current_));
  return {a, hubble_at(a)};
}

double Simulation::comoving_divergence(double div_v, int64_t ti) const {
  const double a = a_at(static_cast<double>(ti));
  return a * a * (div_v - 3.0 * hubble_at(a));
}

double Simulation::time_integral(double ti0, double ti1, double power) const {
  if (!cosmo_) return (ti1 - ti0) * timeline_.tick();
  return ti1 == ti0 ? 0.0 : cosmo_->dt_integral(a_at(ti0), a_at(ti1), power);
}

}  // namespace isph::integrate
