#include "analysis/structure_functions.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>

namespace isph::analysis {

namespace {
inline uint64_t splitmix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
struct Hist {
  std::vector<double> w, wr, wr2, ws, wpar, wperp;
  std::vector<uint64_t> n;
  explicit Hist(int nb) : w(nb), wr(nb), wr2(nb), ws(nb), wpar(nb), wperp(nb), n(nb) {}
};
}  // namespace

StructureFunctions structure_functions(const Particles& p, const tree::Octree& tree,
                                       const StructureParams& sp) {
  const std::size_t ng = p.n_gas();
  if (tree.size() != ng) throw std::invalid_argument("structure_functions: tree must cover the gas");
  if (!(sp.r_min > 0) || !(sp.r_max > sp.r_min) || sp.n_bins < 1)
    throw std::invalid_argument("structure_functions: need 0 < r_min < r_max, n_bins >= 1");
  if (sp.r_max > tree.max_radius())
    throw std::invalid_argument("structure_functions: r_max exceeds half the periodic box");
  const int nb = sp.n_bins;
  const int nt = sp.n_threads > 0 ? sp.n_threads : omp_get_max_threads();
  const double lmin = std::log(sp.r_min), dl = (std::log(sp.r_max) - lmin) / nb;
  std::vector<double> edge(nb + 1);
  for (int b = 0; b <= nb; ++b) edge[b] = std::exp(lmin + b * dl);
  edge[nb] = sp.r_max;

  // The sample: gas within sample_radius of the centre (Sect. 4.1: r200).
  std::vector<uint32_t> sample;
  std::vector<uint8_t> in_sample(ng, 0);
  if (sp.sample_radius < 0) throw std::invalid_argument("structure_functions: sample_radius must be >= 0");
  const double rs2 = sp.sample_radius * sp.sample_radius;
  for (std::size_t j = 0; j < ng; ++j) {
    const Vec3 d = p.box.separation(p.pos(j), sp.centre);
    if (sp.sample_radius > 0 && dot(d, d) > rs2) continue;
    sample.push_back(uint32_t(j));
    in_sample[j] = 1;
  }
  const std::size_t nsam = sample.size();
  // Density weighting (sqrt(rho) as for the spectrum, Sect. 4.3) about the sample's mean density,
  // w = sqrt(rho / <rho>): S2 stays in velocity^2, comparable with the unweighted S2 (the paper's
  // Fig. 6 draws both on one axis), and independent of the density unit.
  double rho_ref = 0;
  for (const uint32_t j : sample) rho_ref += p.gas.rho[j];
  rho_ref = nsam > 0 ? rho_ref / double(nsam) : 1.0;
  const double inv_rho_ref = rho_ref > 0 ? 1.0 / rho_ref : 1.0;
  // Positions, weighted velocities and pair volumes interleaved: one cache line per partner
  // (the random partners are random memory accesses).
  struct alignas(64) PV {
    double x, y, z, ux, uy, uz, vol, pad;
  };
  std::vector<PV> pv(ng);
#pragma omp parallel for num_threads(nt) schedule(static)
  for (std::size_t j = 0; j < ng; ++j) {
    const double w = sp.weight == VelocityWeight::SqrtRho ? std::sqrt(p.gas.rho[j] * inv_rho_ref) : 1.0;
    pv[j] = {p.x[j], p.y[j], p.z[j], w * p.vx[j], w * p.vy[j], w * p.vz[j],
             sp.volume_weighted ? p.mass[j] / p.gas.rho[j] : 1.0, 0.0};
  }

  // Seeded subsample of the sample without replacement (partial Fisher-Yates).
  const std::size_t ns = std::min<std::size_t>(nsam, std::size_t(std::llround(sp.fraction * double(nsam))));
  std::vector<uint32_t> perm = sample;
  {
    std::mt19937_64 rng(sp.seed);
    for (std::size_t a = 0; a < ns; ++a) {
      std::uniform_int_distribution<std::size_t> pick(a, nsam - 1);
      std::swap(perm[a], perm[pick(rng)]);
    }
  }

  const double rmin2 = sp.r_min * sp.r_min, rmax2 = sp.r_max * sp.r_max;
  std::vector<Hist> hist(nt, Hist(nb));
#pragma omp parallel num_threads(nt)
  {
    Hist& H = hist[omp_get_thread_num()];
    auto add = [&](uint32_t s, uint32_t i, const Vec3& d, double d2, double w) {
      if (d2 < rmin2 || d2 > rmax2 || i == s) return;
      const double r = std::sqrt(d2);
      int b = int((std::log(r) - lmin) / dl);
      b = std::clamp(b, 0, nb - 1);
      if (r < edge[b]) --b;
      else if (b + 1 < nb && r >= edge[b + 1]) ++b;
      if (b < 0) return;
      const PV& a = pv[i];
      const PV& o = pv[s];
      const Vec3 du{a.ux - o.ux, a.uy - o.uy, a.uz - o.uz};
      const double du2 = dot(du, du);
      const double par = dot(du, d) / r;
      const double par2 = par * par;
      const double pw = w * o.vol * a.vol;
      H.w[b] += pw;
      H.wr[b] += pw * r;
      H.wr2[b] += pw * d2;
      H.ws[b] += pw * du2;
      H.wpar[b] += pw * par2;
      H.wperp[b] += pw * std::max(du2 - par2, 0.0);  // |du x r_hat|^2 = |du|^2 - du_par^2
      ++H.n[b];
    };
#pragma omp for schedule(dynamic, 16)
    for (std::size_t a = 0; a < ns; ++a) {
      const uint32_t s = perm[a];
      const Vec3 xs = p.pos(s);
      if (sp.max_partners == 0) {  // the paper: every pair (s, i), i in the sample
        for (const uint32_t i : sample) {
          const Vec3 d = p.box.separation(Vec3{pv[i].x, pv[i].y, pv[i].z}, xs);
          add(s, i, d, dot(d, d), 1.0);
        }
        continue;
      }
      double r_near = sp.r_max;
      const double nloc = p.gas.rho[s] / p.mass[s];
      const double rn = std::cbrt(3.0 * double(sp.max_partners) / (4 * std::numbers::pi * nloc));
      if (rn < sp.r_max) {
        // Largest bin edge <= rn (0 when below r_min: no exact part).
        r_near = 0;
        for (int b = nb; b >= 0; --b)
          if (edge[b] <= rn) {
            r_near = edge[b];
            break;
          }
      }
      if (r_near > 0) {
        const double rn2 = r_near * r_near;
        tree.for_each_in_radius(xs, r_near, [&](uint32_t i, const Vec3& d, double d2) {
          if (d2 < rn2 && in_sample[i]) add(s, i, d, d2, 1.0);
        });
      }
      if (r_near < sp.r_max) {
        // Random partners from the sample for r_near <= r <= r_max, weight N_sample / M.
        std::mt19937_64 rng(splitmix(sp.seed ^ splitmix(uint64_t(s) + 1)));
        std::uniform_int_distribution<std::size_t> pick(0, nsam - 1);
        const double w = double(nsam) / double(sp.max_partners);
        const double rn2 = r_near * r_near;
        for (std::size_t m = 0; m < sp.max_partners; ++m) {
          const uint32_t i = sample[pick(rng)];
          const Vec3 d = p.box.separation(Vec3{pv[i].x, pv[i].y, pv[i].z}, xs);
          const double d2 = dot(d, d);
          if (d2 >= rn2) add(s, i, d, d2, w);
        }
      }
    }
  }

  StructureFunctions out;
  out.n_sub = ns;
  out.n_sample = nsam;
  Hist tot(nb);
  for (const Hist& H : hist)
    for (int b = 0; b < nb; ++b) {
      tot.w[b] += H.w[b];
      tot.wr[b] += H.wr[b];
      tot.wr2[b] += H.wr2[b];
      tot.ws[b] += H.ws[b];
      tot.wpar[b] += H.wpar[b];
      tot.wperp[b] += H.wperp[b];
      tot.n[b] += H.n[b];
    }
  for (int b = 0; b < nb; ++b) {
    const double w = tot.w[b], iw = w > 0 ? 1.0 / w : 0.0;
    out.r_lo.push_back(edge[b]);
    out.r_hi.push_back(edge[b + 1]);
    out.r_mean.push_back(tot.wr[b] * iw);
    out.r2_mean.push_back(tot.wr2[b] * iw);
    out.S2.push_back(tot.ws[b] * iw);
    out.S2_par.push_back(tot.wpar[b] * iw);
    out.S2_perp.push_back(tot.wperp[b] * iw);
    out.weight.push_back(w);
    out.n_pairs.push_back(tot.n[b]);
  }
  return out;
}

}  // namespace isph::analysis
