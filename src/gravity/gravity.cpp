// Gravity solver facade: parameters, softening rules, tree / TreePM evaluation (gravity.hpp).
#include "gravity/gravity.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"
#include "gravity/softening.hpp"

namespace isph::gravity {

GravityParams GravityParams::from_config(const Config& cfg) {
  GravityParams p;
  p.enabled = cfg.get_bool("gravity.enabled");
  const std::string op = cfg.get_string("gravity.opening");
  p.tree.opening = op == "geometric" ? Opening::Geometric : Opening::Relative;
  p.tree.alpha = cfg.get_float("gravity.alpha");
  p.tree.theta = cfg.get_float("gravity.theta");
  p.tree.theta_accept = cfg.get_float("gravity.theta_accept");
  p.tree.quadrupole = cfg.get_bool("gravity.quadrupole");
  p.tree.single_precision = cfg.get_bool("gravity.single_precision");
  const std::string soft = cfg.get_string("gravity.softening");
  p.softening = soft == "mass_scaled" ? SofteningRule::MassScaled
                : soft == "ics"       ? SofteningRule::Ics
                                      : SofteningRule::Fixed;
  p.softening_length = cfg.get_float("gravity.softening_length");
  if (p.enabled && p.softening == SofteningRule::Fixed && !(p.softening_length > 0))
    cfg.fail("gravity.softening_length", "must be positive with gravity.softening = \"fixed\"");
  p.pm_grid = static_cast<int>(cfg.get_int("gravity.pm_grid"));
  p.asmth = cfg.get_float("gravity.asmth");
  p.rcut = cfg.get_float("gravity.rcut");
  p.timestep_eta = cfg.get_float("gravity.timestep_eta");
  return p;
}

void assign_softening(const GravityParams& par, const UnitSystem& units, Particles& p) {
  const std::size_t n = p.size();
  switch (par.softening) {
    case SofteningRule::Fixed:
      if (!(par.softening_length > 0)) throw Error("gravity.softening_length must be positive");
      for (std::size_t i = 0; i < n; ++i) p.softening[i] = par.softening_length;
      return;
    case SofteningRule::MassScaled:
      for (std::size_t i = 0; i < n; ++i) p.softening[i] = mass_scaled_softening(p.mass[i], units);
      return;
    case SofteningRule::Ics:
      for (std::size_t i = 0; i < n; ++i)
        if (!(p.softening[i] > 0))
          throw Error("gravity.softening = \"ics\": particle " + std::to_string(i) + " (ID " +
                      std::to_string(p.id[i]) + ") has no positive Softening in the initial conditions");
      return;
  }
}

Solver::Solver(const GravityParams& par, double G, const Box& box) : par_(par), G_(G), box_(box) {
  par_.tree.G = G;
  if (box.any_periodic()) {
    const bool cube = box.periodic[0] && box.periodic[1] && box.periodic[2] &&
                      box.length.x == box.length.y && box.length.x == box.length.z;
    if (!cube)
      throw Error("gravity: periodic boxes must be periodic cubes in all three dimensions (TreePM); "
                  "this box is not");
    if (par.pm_grid <= 0)
      throw Error("gravity.pm_grid: a periodic box needs TreePM, set gravity.pm_grid > 0 (e.g. 64)");
    rs_ = par.asmth * box.length.x / par.pm_grid;
    if (par.rcut * rs_ >= 0.5 * box.length.x)
      throw Error("gravity.rcut: r_cut = rcut * asmth * L / pm_grid must be below L / 2 (increase "
                  "gravity.pm_grid)");
    par_.tree.r_split = rs_;
    par_.tree.r_cut = par.rcut * rs_;
    pm_ = std::make_unique<ParticleMesh>(par.pm_grid, box.length.x, rs_, G);
  } else if (par.pm_grid > 0) {
    throw Error("gravity.pm_grid > 0 needs a periodic cube (TreePM); use pm_grid = 0 (pure tree) "
                "for open boundaries");
  }
}

Solver::~Solver() = default;

void Solver::compute(const double* x, const double* y, const double* z, const double* mass,
                     const double* softening, std::size_t n, std::span<const uint32_t> targets,
                     const double* a_old, Vec3* acc, double* pot, bool reuse_tree) {
  if (reuse_tree) {
    const bool same = kept_ && tree_.size() == n && tree_.x() == x && tree_.y() == y && tree_.z() == z;
    if (same && targets_since_build_ < n / 10) {
      tree_.refit();
    } else {
      tree_.build(x, y, z, n, box_, par_.leaf_size);
      kept_ = true;
      targets_since_build_ = 0;
    }
    targets_since_build_ += targets.size();
    walk_.set_sources(tree_, mass, softening);
    stats_.interactions = walk_.evaluate(targets, a_old, par_.tree, acc, pot);
  } else {
    tree::Octree t;
    TreeGravity w;
    t.build(x, y, z, n, box_, par_.leaf_size);
    w.set_sources(t, mass, softening);
    stats_.interactions = w.evaluate(targets, a_old, par_.tree, acc, pot);
  }
  stats_.targets = targets.size();
  if (pm_) {
    pm_->solve(x, y, z, mass, n);
    pm_->interpolate(x, y, z, targets, acc, pot);
    // Ewald convention for the potential: the tree's short-range sum lacks the mean of
    // erfc(r / 2 r_s) / r over the box (4 pi r_s^2 M / V) and the self term
    // lim (erfc(r / 2 r_s) - 1) / r = -1 / (r_s sqrt(pi)).
    double mtot = 0;
    for (std::size_t i = 0; i < n; ++i) mtot += mass[i];
    const double V = box_.length.x * box_.length.y * box_.length.z;
    const double mean = G_ * 4 * std::numbers::pi * rs_ * rs_ * mtot / V;
    const double self = G_ / (rs_ * std::sqrt(std::numbers::pi));
    for (std::size_t k = 0; k < targets.size(); ++k) pot[k] += mean + self * mass[targets[k]];
  }
}

double Solver::timestep(double eps, double acc_mag) const {
  if (!(acc_mag > 0) || !(eps > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(2 * par_.timestep_eta * eps / acc_mag);
}

}  // namespace isph::gravity
