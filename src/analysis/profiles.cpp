// Radial profiles of Sect. 5.1.4 / 5.2 (eqs. 40-46) and the particle gradient operator.
// See profiles.hpp for the interpretation choices.
#include "analysis/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "analysis/derived_fields.hpp"
#include "hydro/hydro.hpp"

namespace isph::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Minimum-image separation a - b along periodic dimensions.
inline Vec3 sep(const Box& box, const Vec3& a, const Vec3& b) { return box.separation(a, b); }

}  // namespace

// ---- ParticleGradients ----------------------------------------------------------------------

ParticleGradients::ParticleGradients(const Particles& p, const tree::Octree& gas_tree,
                                     hydro::GradientScheme scheme, kernels::KernelKind kernel,
                                     double cond_max)
    : p_(p), scheme_(scheme), kernel_(kernel) {
  const std::size_t n = p.n_gas();
  if (gas_tree.size() != n) throw std::invalid_argument("ParticleGradients: tree must hold the n_gas gas particles");
  std::vector<double> radius(n);
  const double rmax = gas_tree.max_radius();
  const double zeta = kernels::with_kernel(kernel, [](auto k) { return decltype(k)::zeta; });
  for (std::size_t i = 0; i < n; ++i) radius[i] = std::min(zeta * p.gas.h[i], rmax);
  nl_ = tree::build_gather_lists(gas_tree, radius.data());
  c_.assign(6 * n, 0.0);
  fb_.assign(n, scheme == hydro::GradientScheme::Standard ? 1 : 0);
  if (scheme == hydro::GradientScheme::Standard) return;
  // C = tau^-1 of eq. (9), by the simulation's own inversion (hydro::isph_matrix).
  std::size_t nfb = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : nfb)
  for (std::size_t i = 0; i < n; ++i)
    if (!hydro::isph_matrix(p, i, nl_.of(i), kernel, cond_max, &c_[6 * i])) {
      fb_[i] = 1;
      ++nfb;
    }
  n_fallback_ = nfb;
}

namespace {
template <class K>
Vec3 grad_one(const Particles& p, const tree::NeighbourList& nl, const double* c, uint8_t fb,
              std::size_t i, const double* f) {
  const Vec3 xi = p.pos(i);
  const double h = p.gas.h[i], fi = f[i];
  double sx = 0, sy = 0, sz = 0;
  if (!fb) {
    // ISPH: C_i sum_j V_j (f_j - f_i) Delta W(r, h_i) (eqs. 9-12).
    for (uint32_t j : nl.of(i)) {
      const Vec3 d = p.box.separation(p.pos(j), xi);
      const double w = p.mass[j] / p.gas.rho[j] * (f[j] - fi) * kernels::W<K>(norm(d), h);
      sx += w * d.x; sy += w * d.y; sz += w * d.z;
    }
    return {c[0] * sx + c[1] * sy + c[2] * sz, c[1] * sx + c[3] * sy + c[4] * sz,
            c[2] * sx + c[4] * sy + c[5] * sz};
  }
  // Standard: (1/rho_i) sum_j m_j (f_j - f_i) grad_i W_ij(h_i), grad_i W = (x_i - x_j)/r dW/dr.
  for (uint32_t j : nl.of(i)) {
    const Vec3 d = p.box.separation(xi, p.pos(j));  // x_i - x_j
    const double r = norm(d);
    if (r <= 0) continue;
    const double w = p.mass[j] * (f[j] - fi) * kernels::dW_dr<K>(r, h) / r;
    sx += w * d.x; sy += w * d.y; sz += w * d.z;
  }
  const double ir = 1.0 / p.gas.rho[i];
  return {sx * ir, sy * ir, sz * ir};
}
}  // namespace

void ParticleGradients::gradient(std::span<const double> f, std::vector<double>& gx,
                                 std::vector<double>& gy, std::vector<double>& gz) const {
  const std::size_t n = p_.n_gas();
  if (f.size() < n) throw std::invalid_argument("ParticleGradients::gradient: field too short");
  gx.resize(n); gy.resize(n); gz.resize(n);
  kernels::with_kernel(kernel_, [&](auto k) {
    using K = decltype(k);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 g = grad_one<K>(p_, nl_, &c_[6 * i], fb_[i], i, f.data());
      gx[i] = g.x; gy[i] = g.y; gz[i] = g.z;
    }
  });
}

Vec3 ParticleGradients::gradient_at(std::size_t i, std::span<const double> f) const {
  return kernels::with_kernel(kernel_, [&](auto k) {
    using K = decltype(k);
    return grad_one<K>(p_, nl_, &c_[6 * i], fb_[i], i, f.data());
  });
}

// ---- interpolation at points -----------------------------------------------------------------

void interpolate_at_points(const Particles& p, const tree::Octree& gas_tree,
                           std::span<const Vec3> points, std::span<const double* const> fields,
                           kernels::KernelKind kernel, bool normalised, std::vector<double>& out) {
  const std::size_t np = points.size(), nc = fields.size(), n = p.n_gas();
  out.assign(nc * np, 0.0);
  double hmax = 0;
  for (std::size_t j = 0; j < n; ++j) hmax = std::max(hmax, p.gas.h[j]);
  const double R = std::min(2.0 * hmax, gas_tree.max_radius());
  const bool sym = gas_tree.has_radii();
  kernels::with_kernel(kernel, [&](auto k) {
    using K = decltype(k);
#pragma omp parallel
    {
      std::vector<double> acc(nc);
#pragma omp for schedule(dynamic, 64)
      for (std::size_t q = 0; q < np; ++q) {
        std::fill(acc.begin(), acc.end(), 0.0);
        double wsum = 0;
        // f(x) = sum_j (m_j/rho_j) f_j W(|x - x_j|, h_j): gather j with |x - x_j| < zeta h_j.
        auto fn = [&](uint32_t j, const Vec3&, double d2) {
          const double hj = p.gas.h[j];
          if (d2 >= 4.0 * hj * hj) return;
          const double w = p.mass[j] / p.gas.rho[j] * kernels::W<K>(std::sqrt(d2), hj);
          wsum += w;
          for (std::size_t c = 0; c < nc; ++c) acc[c] += w * fields[c][j];
        };
        if (sym) gas_tree.for_each_symmetric(points[q], 0.0, fn);
        else gas_tree.for_each_in_radius(points[q], R, fn);
        const double norm_w = normalised ? (wsum > 0 ? 1.0 / wsum : 0.0) : 1.0;
        for (std::size_t c = 0; c < nc; ++c) out[c * np + q] = acc[c] * norm_w;
      }
    }
  });
}

// ---- shells and the hot-gas entropy -----------------------------------------------------------

void append_shell_points(const Box& box, const Vec3& centre, double r, int n_mu, int n_phi, std::vector<Vec3>& out) {
  for (int a = 0; a < n_mu; ++a) {
    const double mu = -1.0 + (a + 0.5) * 2.0 / n_mu, st = std::sqrt(1 - mu * mu);
    for (int c = 0; c < n_phi; ++c) {
      const double ph = (c + 0.5) * 2.0 * std::numbers::pi / n_phi;
      Vec3 x = centre + r * Vec3{st * std::cos(ph), st * std::sin(ph), mu};
      for (int k = 0; k < 3; ++k) x[k] = box.wrap(x[k], k);
      out.push_back(x);
    }
  }
}

ShellEntropy hot_gas_entropy(const Particles& p, const tree::Octree& gas_tree, const Vec3& centre,
                             std::span<const double> radii, std::span<const double> T,
                             std::span<const double> n_e, std::span<const uint8_t> hot,
                             kernels::KernelKind kernel, int n_mu, int n_phi) {
  const std::size_t n = p.n_gas();
  if (T.size() != n || n_e.size() != n || hot.size() != n)
    throw std::invalid_argument("hot_gas_entropy: T, n_e and hot must have one value per gas particle");
  if (n_mu < 1 || n_phi < 1) throw std::invalid_argument("hot_gas_entropy: bad shell points");
  // Fields hot_j T_j, hot_j n_e,j, hot_j: their unnormalised sums, divided by the third, give the
  // hot-normalised interpolation.
  std::vector<double> hT(n), hn(n), h1(n);
  for (std::size_t j = 0; j < n; ++j) {
    h1[j] = hot[j] ? 1.0 : 0.0;
    hT[j] = hot[j] ? T[j] : 0.0;
    hn[j] = hot[j] ? n_e[j] : 0.0;
  }
  const int npts = n_mu * n_phi;
  std::vector<Vec3> pts;
  pts.reserve(radii.size() * std::size_t(npts));
  for (double r : radii) append_shell_points(p.box, centre, r, n_mu, n_phi, pts);
  const double* fields[3] = {hT.data(), hn.data(), h1.data()};
  std::vector<double> v;
  interpolate_at_points(p, gas_tree, pts, std::span<const double* const>(fields, 3), kernel, false, v);
  ShellEntropy out;
  const std::size_t np = pts.size();
  for (std::size_t b = 0; b < radii.size(); ++b) {
    double sT = 0, sn = 0;
    int cnt = 0;
    for (int q = 0; q < npts; ++q) {
      const std::size_t k = b * std::size_t(npts) + std::size_t(q);
      const double w = v[2 * np + k];
      if (!(w > 0)) continue;  // no hot particle reaches this point
      sT += v[k] / w;
      sn += v[np + k] / w;
      ++cnt;
    }
    const double Tm = cnt ? sT / cnt : kNaN, nm = cnt ? sn / cnt : kNaN;
    out.T.push_back(Tm);
    out.n_e.push_back(nm);
    out.K.push_back(cnt && nm > 0 ? entropy_keV_cm2(Tm, nm) : kNaN);
    out.n_points.push_back(cnt);
  }
  return out;
}

// ---- RadialProfiles --------------------------------------------------------------------------

const ProfileColumn& RadialProfiles::column(const std::string& name) const {
  for (const auto& c : columns)
    if (c.name == name) return c;
  throw std::out_of_range("RadialProfiles: no column '" + name + "'");
}

std::string RadialProfiles::csv() const {
  std::ostringstream o;
  o.precision(10);
  for (std::size_t c = 0; c < columns.size(); ++c)
    o << (c ? "," : "") << columns[c].name << " [" << columns[c].unit << "]";
  o << "\n";
  for (std::size_t b = 0; b < n_bins(); ++b) {
    for (std::size_t c = 0; c < columns.size(); ++c) o << (c ? "," : "") << columns[c].values[b];
    o << "\n";
  }
  return o.str();
}

namespace {

// The ONE place of the unit conversions: each column's unit label and its code-unit scale.
struct UnitScale {
  std::string label;
  double scale;
};
UnitScale unit_of(const std::string& kind, const ProfileUnits& u) {
  const double r = u.r200, s = u.sigma200, rc = u.rho_c;
  if (kind == "length") return {"r200", r};
  if (kind == "velocity") return {"sigma200", s};
  if (kind == "density") return {"rho_c", rc};
  if (kind == "energy") return {"rho_c sigma200^2", rc * s * s};
  if (kind == "rate_volume") return {"rho_c sigma200^3/r200", rc * s * s * s / r};
  if (kind == "rate_mass") return {"sigma200^3/r200", s * s * s / r};
  if (kind == "enstrophy") return {"(sigma200/r200)^2", (s / r) * (s / r)};
  if (kind == "enstrophy_rate") return {"(sigma200/r200)^3", (s / r) * (s / r) * (s / r)};
  if (kind == "frequency") return {"sigma200/r200", s / r};
  if (kind == "time") return {"r200/sigma200", r / s};
  if (kind == "mass") return {"sigma200^2 r200/G", s * s * r / u.G};
  if (kind == "entropy") return {"entropy_unit", u.entropy_unit};
  return {"1", 1.0};
}

}  // namespace

RadialProfiles radial_profiles(const Particles& p, const tree::Octree& gas_tree,
                               const ProfileInputs& in, const ProfileParams& par) {
  const std::size_t n = p.n_gas();
  if (gas_tree.size() != n) throw std::invalid_argument("radial_profiles: tree must hold the n_gas gas particles");
  if (in.dv.size() != n || in.l.size() != n)
    throw std::invalid_argument("radial_profiles: dv and l must have one value per gas particle");
  const bool has_vmean = !in.vmean_x.empty();
  if (has_vmean && (in.vmean_x.size() != n || in.vmean_y.size() != n || in.vmean_z.size() != n))
    throw std::invalid_argument("radial_profiles: vmean_* must have one value per gas particle");
  if (!in.cooling_rate.empty() && in.cooling_rate.size() != n)
    throw std::invalid_argument("radial_profiles: cooling_rate must have one value per gas particle");
  const bool masked = !in.filter_masked.empty();
  if (masked && in.filter_masked.size() != n)
    throw std::invalid_argument("radial_profiles: filter_masked must have one value per gas particle");
  if (par.n_bins < 1 || !(par.r_max_r200 > par.r_min_r200) || (par.log_bins && !(par.r_min_r200 > 0)))
    throw std::invalid_argument("radial_profiles: bad radial bins");
  const double gamma = par.gamma;
  const ProfileUnits& U = par.units;

  // ---- per-particle fields ----
  std::vector<double> ux(n), uy(n), uz(n);
  for (std::size_t i = 0; i < n; ++i) {
    ux[i] = p.vx[i] - in.bulk_velocity.x;
    uy[i] = p.vy[i] - in.bulk_velocity.y;
    uz[i] = p.vz[i] - in.bulk_velocity.z;
  }
  const ParticleGradients G(p, gas_tree, par.gradients, par.kernel);
  std::vector<double> D[9];  // D[3a+b] = d u_a / d x_b
  G.gradient(ux, D[0], D[1], D[2]);
  G.gradient(uy, D[3], D[4], D[5]);
  G.gradient(uz, D[6], D[7], D[8]);
  std::vector<double> wx(n), wy(n), wz(n), divu(n), ens(n);
  for (std::size_t i = 0; i < n; ++i) {
    wx[i] = D[7][i] - D[5][i];  // omega = curl u (eq. 15 with the chosen gradient estimator)
    wy[i] = D[2][i] - D[6][i];
    wz[i] = D[3][i] - D[1][i];
    divu[i] = D[0][i] + D[4][i] + D[8][i];
    ens[i] = 0.5 * (wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i]);  // eq. (40)
  }
  std::vector<double> gex, gey, gez, grx, gry, grz, gpx, gpy, gpz;
  G.gradient(ens, gex, gey, gez);
  G.gradient(p.gas.rho, grx, gry, grz);
  G.gradient(p.gas.pressure, gpx, gpy, gpz);
  // G_b = (1/rho) d_a rho S_ab, S_ab = (D_ab + D_ba)/2 - delta_ab div u / 3 (Porter et al. 2015).
  std::vector<double> Gv[3];
  for (auto& g : Gv) g.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double gr[3] = {grx[i], gry[i], grz[i]};
    for (int b = 0; b < 3; ++b) {
      double s = 0;
      for (int a = 0; a < 3; ++a) {
        const double Sab = 0.5 * (D[3 * a + b][i] + D[3 * b + a][i]) - (a == b ? divu[i] / 3.0 : 0.0);
        s += gr[a] * Sab;
      }
      Gv[b][i] = s / p.gas.rho[i];
    }
  }
  std::vector<double> dG[9];  // dG[3a+b] = d G_a / d x_b
  for (int a = 0; a < 3; ++a) G.gradient(Gv[a], dG[3 * a], dG[3 * a + 1], dG[3 * a + 2]);
  // lap omega_a = sum_b d_b (d_b omega_a): the gradient operator applied twice.
  const std::vector<double>* wc[3] = {&wx, &wy, &wz};
  std::vector<double> lapw[3];
  for (int a = 0; a < 3; ++a) {
    lapw[a].assign(n, 0.0);
    std::vector<double> g[3];
    G.gradient(*wc[a], g[0], g[1], g[2]);
    for (int b = 0; b < 3; ++b) {
      std::vector<double> h[3];
      G.gradient(g[b], h[0], h[1], h[2]);
      for (std::size_t i = 0; i < n; ++i) lapw[a][i] += h[b][i];
    }
  }
  // Eq. (43) per particle.
  std::vector<double> Fadv(n), Fstr(n), Fcomp(n), Fbar(n), Fdiss(n), vbar(n), cool(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w[3] = {wx[i], wy[i], wz[i]};
    const double e = ens[i];
    Fadv[i] = -(e * divu[i] + ux[i] * gex[i] + uy[i] * gey[i] + uz[i] * gez[i]);
    double st = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) st += w[a] * w[b] * D[3 * a + b][i];
    Fstr[i] = st;
    Fcomp[i] = -e * divu[i];
    const Vec3 bc = cross(Vec3{grx[i], gry[i], grz[i]}, Vec3{gpx[i], gpy[i], gpz[i]});
    Fbar[i] = (w[0] * bc.x + w[1] * bc.y + w[2] * bc.z) / (p.gas.rho[i] * p.gas.rho[i]);
    const double curlG[3] = {dG[7][i] - dG[5][i], dG[2][i] - dG[6][i], dG[3][i] - dG[1][i]};
    const double nu = par.viscosity_factor * p.gas.alpha[i] * p.gas.sound_speed[i] * p.gas.h[i];
    double d = 0;
    for (int a = 0; a < 3; ++a) d += w[a] * (lapw[a][i] + curlG[a]);
    Fdiss[i] = nu * d;
    if (has_vmean) {
      const double ax = in.vmean_x[i] - in.bulk_velocity.x, ay = in.vmean_y[i] - in.bulk_velocity.y,
                   az = in.vmean_z[i] - in.bulk_velocity.z;
      vbar[i] = std::sqrt(ax * ax + ay * ay + az * az);
    } else {
      vbar[i] = std::sqrt(ux[i] * ux[i] + uy[i] * uy[i] + uz[i] * uz[i]);
    }
    if (!in.cooling_rate.empty()) cool[i] = in.cooling_rate[i];
  }

  // ---- bins and shells ----
  const int nb = par.n_bins;
  RadialProfiles out;
  std::vector<double> rb(nb);
  for (int b = 0; b < nb; ++b) {
    double lo, hi;
    if (par.log_bins) {
      const double l0 = std::log(par.r_min_r200), l1 = std::log(par.r_max_r200);
      lo = std::exp(l0 + (l1 - l0) * b / nb);
      hi = std::exp(l0 + (l1 - l0) * (b + 1) / nb);
      rb[b] = std::sqrt(lo * hi) * U.r200;
    } else {
      lo = par.r_min_r200 + (par.r_max_r200 - par.r_min_r200) * b / nb;
      hi = par.r_min_r200 + (par.r_max_r200 - par.r_min_r200) * (b + 1) / nb;
      rb[b] = 0.5 * (lo + hi) * U.r200;
    }
    out.r_lo.push_back(lo * U.r200);
    out.r_hi.push_back(hi * U.r200);
  }
  const int npts = par.n_mu * par.n_phi;
  std::vector<Vec3> pts;
  pts.reserve(std::size_t(nb) * npts);
  for (int b = 0; b < nb; ++b) append_shell_points(p.box, in.centre, rb[b], par.n_mu, par.n_phi, pts);
  // Filter fields: with a mask, multiplied by the unmasked indicator u_j, and u_j interpolated too
  // (the normalisation of the unmasked sum, see ProfileInputs::filter_masked).
  std::vector<double> unm, dvm, lm, vbm;
  const double *f_dv = in.dv.data(), *f_l = in.l.data(), *f_vb = vbar.data(), *f_u = nullptr;
  if (masked) {
    unm.resize(n);
    dvm.resize(n);
    lm.resize(n);
    vbm.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      unm[i] = in.filter_masked[i] ? 0.0 : 1.0;
      dvm[i] = unm[i] * in.dv[i];
      lm[i] = unm[i] * in.l[i];
      vbm[i] = unm[i] * vbar[i];
    }
    f_dv = dvm.data();
    f_l = lm.data();
    f_vb = vbm.data();
    f_u = unm.data();
  }
  enum F { Rho, Pr, Dv, L, Vb, Ent, Cool, Ens, Fa, Fs, Fc, Fb, Fd, Unm, NF };
  const double* fields[NF] = {p.gas.rho.data(), p.gas.pressure.data(), f_dv, f_l,
                              f_vb, p.gas.entropy.data(), cool.data(), ens.data(),
                              Fadv.data(), Fstr.data(), Fcomp.data(), Fbar.data(), Fdiss.data(), f_u};
  const int nf_used = masked ? NF : Unm;
  std::vector<double> vals;
  interpolate_at_points(p, gas_tree, pts, std::span<const double* const>(fields, nf_used), par.kernel,
                        par.normalised, vals);
  auto val = [&](int f, int b, int q) { return vals[std::size_t(f) * pts.size() + std::size_t(b) * npts + q]; };
  std::vector<double> mean[NF];
  for (int f = 0; f < Unm; ++f) {
    mean[f].assign(nb, 0.0);
    const bool filter_field = f == Dv || f == L || f == Vb;
    for (int b = 0; b < nb; ++b) {
      double s = 0;
      int cnt = 0;
      for (int q = 0; q < npts; ++q) {
        if (masked && filter_field) {
          const double u = val(Unm, b, q);
          if (!(u > 0)) continue;  // no unmasked particle reaches this point
          s += val(f, b, q) / u;
        } else {
          s += val(f, b, q);
        }
        ++cnt;
      }
      mean[f][b] = cnt > 0 ? s / cnt : kNaN;
    }
  }

  // ---- particle sums: eq. (41) filling factor per bin, M(<r) of all particles ----
  std::vector<double> fw_num(nb, 0.0), fw_den(nb, 0.0);
  const double w_thr = par.n_turnover * par.hubble_H0;
  auto bin_of = [&](double r) -> int {
    const double lo = out.r_lo.front(), hi = out.r_hi.back();
    if (r < lo || r >= hi) return -1;
    int b = par.log_bins ? int(nb * std::log(r / lo) / std::log(hi / lo)) : int(nb * (r - lo) / (hi - lo));
    return std::clamp(b, 0, nb - 1);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const int b = bin_of(norm(sep(p.box, p.pos(i), in.centre)));
    if (b < 0) continue;
    const double V = p.mass[i] / p.gas.rho[i];
    fw_den[b] += V;
    if (std::sqrt(2.0 * ens[i]) > w_thr) fw_num[b] += V;  // omega_i > N H_0
  }
  std::vector<std::pair<double, double>> rm(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) rm[i] = {norm(sep(p.box, p.pos(i), in.centre)), p.mass[i]};
  std::sort(rm.begin(), rm.end());
  std::vector<double> cum(rm.size() + 1, 0.0);
  for (std::size_t i = 0; i < rm.size(); ++i) cum[i + 1] = cum[i] + rm[i].second;
  auto mass_within = [&](double r) {
    const auto it = std::lower_bound(rm.begin(), rm.end(), std::pair<double, double>{r, -1e300});
    return cum[std::size_t(it - rm.begin())];
  };

  // ---- derived columns (code units) ----
  const double tpi = 2.0 * std::numbers::pi;
  std::vector<double> eps_d(nb), Gt(nb), Eth(nb), Ekin(nb), Etur(nb), fw(nb), M(nb), OK(nb), aS(nb),
      wBV(nb), PBV(nb), Pst(nb), tc(nb), tff(nb), tffr(nb), Fr(nb);
  for (int b = 0; b < nb; ++b) {
    const double rho = mean[Rho][b], dv = mean[Dv][b], l = mean[L][b];
    eps_d[b] = l > 0 ? dv * dv * dv / l : kNaN;                // eps_d ~ dv^3 / l
    Gt[b] = rho * eps_d[b];                                     // Gamma_t ~ rho_g eps_d
    Eth[b] = mean[Pr][b] / (gamma - 1);                         // 3 k_B T rho / (2 mu m_p)
    Ekin[b] = 0.5 * rho * mean[Vb][b] * mean[Vb][b];            // rho_g vbar^2 / 2
    Etur[b] = 0.5 * rho * dv * dv;                              // rho_g dv^2 / 2
    fw[b] = fw_den[b] > 0 ? fw_num[b] / fw_den[b] : kNaN;       // eq. (41)
    M[b] = mass_within(rb[b]);
    OK[b] = std::sqrt(U.G * M[b] / (rb[b] * rb[b] * rb[b]));    // Omega_K = sqrt(G M / r^3)
    tff[b] = M[b] > 0 ? std::sqrt(2 * rb[b] * rb[b] * rb[b] / (U.G * M[b])) : kNaN;
    tffr[b] = rho > 0 ? 1.0 / std::sqrt(U.G * rho) : kNaN;
    Pst[b] = dv > 0 ? tpi * l / dv : kNaN;                      // 2 pi / omega_stir, omega_stir = dv / l
    tc[b] = mean[Cool][b] > 0 ? Eth[b] / mean[Cool][b] : kNaN;  // t_cr = (3/2) n k_B T / Q_R
  }
  for (int b = 0; b < nb; ++b) {
    if (par.fixed_alpha_S > 0) {
      aS[b] = par.fixed_alpha_S;
    } else if (nb < 2) {
      aS[b] = kNaN;
    } else {
      const int b0 = std::max(0, b - 1), b1 = std::min(nb - 1, b + 1);
      const double s0 = mean[Ent][b0], s1 = mean[Ent][b1];
      aS[b] = (s0 > 0 && s1 > 0) ? std::log(s1 / s0) / std::log(rb[b1] / rb[b0]) : kNaN;
    }
    wBV[b] = aS[b] > 0 ? OK[b] * std::sqrt(aS[b] / gamma) : kNaN;  // eq. (44)
    PBV[b] = tpi / wBV[b];
    Fr[b] = mean[Dv][b] / (wBV[b] * mean[L][b]);  // eq. (45)
  }

  // ---- columns in the paper's units ----
  auto add = [&](const std::string& name, const std::string& kind, const std::vector<double>& v) {
    const UnitScale us = unit_of(kind, U);
    ProfileColumn c{name, us.label, v};
    for (auto& x : c.values) x /= us.scale;
    out.columns.push_back(std::move(c));
  };
  add("r", "length", rb);
  add("rho", "density", mean[Rho]);
  add("dv", "velocity", mean[Dv]);
  add("l", "length", mean[L]);
  add("vbar", "velocity", mean[Vb]);
  add("eps_d", "rate_mass", eps_d);
  add("Gamma_t", "rate_volume", Gt);
  add("Gamma_c", "rate_volume", mean[Cool]);
  add("E_th", "energy", Eth);
  add("E_kin", "energy", Ekin);
  add("E_turb", "energy", Etur);
  add("enstrophy", "enstrophy", mean[Ens]);
  add("f_omega", "1", fw);
  add("entropy", "entropy", mean[Ent]);
  add("F_adv", "enstrophy_rate", mean[Fa]);
  add("F_stretch", "enstrophy_rate", mean[Fs]);
  add("F_comp", "enstrophy_rate", mean[Fc]);
  add("F_baroc", "enstrophy_rate", mean[Fb]);
  add("F_diss", "enstrophy_rate", mean[Fd]);
  add("M", "mass", M);
  add("alpha_S", "1", aS);
  add("Omega_K", "frequency", OK);
  add("omega_BV", "frequency", wBV);
  add("P_BV", "time", PBV);
  add("P_stir", "time", Pst);
  add("t_cool", "time", tc);
  add("t_ff", "time", tff);
  add("t_ff_rho", "time", tffr);
  add("Fr", "1", Fr);
  // Physical companions: Gamma_c in erg cm^-3 s^-1 (Fig. 8), t_cool in Gyr (Fig. 16), and the
  // hot-gas entropy K(r) = k_B T / n_e^(2/3) in keV cm^2 (Fig. 1; the S0 of core_summary.hpp).
  if (U.rate_volume_cgs > 0) {
    std::vector<double> g = mean[Cool];
    for (double& x : g) x *= U.rate_volume_cgs;
    out.columns.push_back({"Gamma_c_cgs", "erg cm^-3 s^-1", g});
  }
  if (U.time_gyr > 0) {
    std::vector<double> t = tc;
    for (double& x : t) x *= U.time_gyr;
    out.columns.push_back({"t_cool_Gyr", "Gyr", t});
  }
  if (!in.temperature.empty()) {
    const auto S = hot_gas_entropy(p, gas_tree, in.centre, rb, in.temperature, in.electron_density, in.hot,
                                   par.kernel, par.n_mu, par.n_phi);
    out.columns.push_back({"S", "keV cm^2", S.K});
  }
  return out;
}

}  // namespace isph::analysis
