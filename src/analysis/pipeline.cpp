// The `isph analyze` commands as library functions (apps/isph/cmd_analyze.cpp only parses the
// command line): load a snapshot and its cluster frame, derive the fields a command needs, run it
// and write its CSV / HDF5 output with provenance (analysis/outputs.hpp).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "analysis/pipeline.hpp"
#include "analysis/cluster.hpp"
#include "analysis/core_summary.hpp"
#include "physics/cooling/cooling_function.hpp"
#include "analysis/dataset.hpp"
#include "analysis/derived_fields.hpp"
#include "analysis/filters/filters.hpp"
#include "analysis/grid.hpp"
#include "analysis/outputs.hpp"
#include "analysis/power_ratios.hpp"
#include "analysis/profiles.hpp"
#include "analysis/shocks.hpp"
#include "analysis/spectrum.hpp"
#include "analysis/structure_functions.hpp"
#include "core/config.hpp"
#include "core/particle_fields.hpp"
#include "core/error.hpp"
#include "eos/eos.hpp"
#include "core/units.hpp"
#include "external/potentials.hpp"
#include "io/hdf5.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {
namespace {

namespace an = isph::analysis;
using isph::Error;
using isph::Vec3;

using Options = AnalysisOptions;

std::string num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---------------------------------------------------------------------------------------------
// Loaded snapshot + cluster frame.
struct Ctx {
  an::Dataset d;
  an::ClusterFrame fr;
  an::Provenance prov;
  std::string L, V;  // unit names: length, velocity
  int threads = 0;
  std::string cooling_tables;  // --cooling-tables (empty: $ISPH_COOLING_DIR)
  double cold_temperature = 1e5;  // --cold-temperature (K)
  double z_solar = 0.02;          // Z_sun of the cooling tables: the run's cooling.solar_metallicity (ours), else 0.02
  std::optional<an::ShockResult> shocks;  // computed once when needed
  isph::tree::Octree gas_tree;
  bool fields_ready = false;
  std::map<std::string, an::FilterResult> filters;  // computed once per method
  std::optional<Vec3> static_centre;                 // centre of a static external potential
};

// Idealised runs in a static external potential (potential.type != "none" in the snapshot's
// used parameters) hold only gas (and the stars it formed): the potential's mass is added as dark-matter tracer particles
// (type 1) sampling M(<r) of the potential exactly (radii by inverting M(<r) at equal mass steps,
// directions on a spherical Fibonacci spiral), out to max(2 r200, 1.2 r_gas,max). The cluster
// frame (r200, r500, sigma200) and M(<r) of the profiles (omega_BV, t_ff) then include it.
// Also: the snapshot's HubbleParam is taken from run.hubble of gadget-unit runs (rho_c of eq. 24).
void add_static_potential(Ctx& c, bool enabled) {
  if (c.d.format != "isph" || c.d.dimensionless) return;
  std::string text;
  try {
    auto f = isph::h5::File::open_read(c.d.path);
    text = f.root().open_group("Parameters").read_attr_string("used_parameters_toml");
  } catch (const isph::Error&) {
    return;  // no used parameters: nothing known about an external potential
  }
  std::optional<isph::Config> cfg;
  try {
    cfg = isph::Config::load_string(text, c.d.path + ":/Parameters/used_parameters_toml", isph::run_schema());
  } catch (const isph::Error& e) {
    std::fprintf(stderr, "  note: cannot parse the snapshot's used parameters (%s)\n", e.what());
    return;
  }
  if (cfg->get_string("run.units") == "gadget" && c.d.has_hubble) c.d.hubble = cfg->get_float("run.hubble");
  // The run's Z_sun of the tables' [Fe/H] = log10(Z / Z_sun): the analysis reads Z_i as the engine did.
  c.z_solar = cfg->get_float("cooling.solar_metallicity");
  if (!enabled || cfg->get_string("potential.type") == "none") return;
  auto& P = c.d.particles;
  if (P.size() != P.n_gas() + P.n_star()) {
    // Gas and the stars it formed (radiative runs) only: DM or boundary particles would carry the
    // potential's mass twice.
    std::fprintf(stderr, "  note: static potential not added (the snapshot has dark-matter or boundary particles)\n");
    return;
  }
  const auto ucode = isph::UnitSystem::from_name(cfg->get_string("run.units"), cfg->get_float("run.hubble"));
  const auto pot = isph::external::Potential::from_config(*cfg, ucode.G);
  const double lf = ucode.length_cm / c.d.units.length_cm, mf = ucode.mass_g / c.d.units.mass_g;
  double rgas = 0;
  const Vec3 cen = pot.center * lf;
  for (std::size_t i = 0; i < P.n_gas(); ++i) rgas = std::max(rgas, norm(P.pos(i) - cen));
  double r200 = pot.kind == isph::external::PotentialKind::NFW ? pot.scale * pot.concentration * lf : rgas;
  const double r_out = std::max(2 * r200, 1.2 * rgas);
  const auto Mcode = [&](double r_phys) { return pot.enclosed_mass(r_phys / lf); };
  const double Mout = Mcode(r_out);
  const std::size_t nd = std::min<std::size_t>(200000, 4 * P.n_gas());
  const std::size_t ng = P.n_gas();
  // The potential stands for ALL the mass (gas included, which does not self-gravitate in the run):
  // tracers carry (1 - f) of it, f = M_gas+stars(<r200) / M_pot(<r200), so that the total is M_pot at r200.
  double mg = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    if (norm(P.pos(i) - cen) < r200) mg += P.mass[i];
  const double fgas = std::clamp(mg / (Mcode(r200) * mf), 0.0, 0.9);
  auto counts = P.count;
  counts[1] = nd;
  // The tracers go between the gas and the stars (GADGET type order): the star range of every
  // all-particle array moves up by nd, the tracer slots start from zero (star fields, indexed per
  // star, do not move). Without this the tracers overwrote the stars (found with a radiative run).
  const std::size_t o4 = P.offset(4), n4 = P.n_star();
  P.resize(counts, Storage::Analysis);
  for (const isph::ParticleField& f : isph::particle_fields()) {
    if (f.owner != isph::FieldOwner::All) continue;
    isph::dispatch_kind(f.kind, [&](auto t) {
      using T = decltype(t);
      for (int comp = 0; comp < f.ncomp; ++comp) {
        auto& v = isph::column_of<T>(f, P, comp);
        if (v.empty()) continue;  // not allocated (Storage::Analysis)
        for (std::size_t k = n4; k-- > 0;) v[o4 + nd + k] = v[o4 + k];
        std::fill(v.begin() + long(o4), v.begin() + long(o4 + nd), T{});
      }
    });
  }
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
  for (std::size_t k = 0; k < nd; ++k) {
    const double target = (double(k) + 0.5) / double(nd) * Mout;
    double lo = 0, hi = r_out;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (Mcode(mid) < target ? lo : hi) = mid;
    }
    const double r = 0.5 * (lo + hi);
    const double z = 1 - (2 * double(k) + 1) / double(nd), s = std::sqrt(std::max(0.0, 1 - z * z));
    const double ph = golden * double(k);
    const std::size_t j = ng + k;
    P.x[j] = cen.x + r * s * std::cos(ph);
    P.y[j] = cen.y + r * s * std::sin(ph);
    P.z[j] = cen.z + r * z;
    P.mass[j] = (1 - fgas) * Mout * mf / double(nd);
    P.id[j] = uint64_t(1) << 62 | k;
  }
  c.prov.add("static_potential", cfg->get_string("potential.type") + " from the snapshot's used parameters: " +
                                    std::to_string(nd) + " tracer particles (type 1) out to " +
                                    std::to_string(r_out) + " " + c.L + ", carrying (1 - f_gas) of its mass, f_gas = " +
                                    std::to_string(fgas) + "; centre = the potential's centre");
  c.static_centre = cen;
  std::printf("  static %s potential of the run added as %zu mass tracers (M = %.4g Msun within %.4g %s)\n",
              cfg->get_string("potential.type").c_str(), nd, Mout * mf, r_out, c.L.c_str());
}

void load(Ctx& c, const Options& o, const std::string& command) {
  // The thread count is the caller's (the command line sets OpenMP's default); it also sizes the
  // FFT and structure-function threads below.
  if (o.threads < 0) throw Error("--threads must be >= 0");
  c.threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  c.cooling_tables = o.cooling_tables;
  if (!std::filesystem::exists(o.snapshot)) throw Error(o.snapshot + ": no such snapshot file");
  const auto t0 = Clock::now();
  an::LoadOptions lo;
  lo.morton_order = true;
  if (o.density != "file" && o.density != "recompute")
    throw Error("--density must be file or recompute, not '" + o.density + "'");
  if (!(o.metallicity >= 0 && o.metallicity < 1))
    throw Error("--metallicity must be a metal mass fraction in [0, 1), got " + num(o.metallicity));
  if (!(o.cold_temperature > 0 && std::isfinite(o.cold_temperature)))
    throw Error("--cold-temperature must be a positive temperature in K, got " + num(o.cold_temperature));
  c.d = an::load_dataset(o.snapshot, lo);
  c.d.gas.default_metallicity = o.metallicity;
  c.cold_temperature = o.cold_temperature;
  if (c.d.n_gas() == 0) throw Error(o.snapshot + ": the snapshot has no gas particles (PartType0 empty)");
  c.L = c.d.dimensionless ? "code length" : "kpc";
  c.V = c.d.dimensionless ? "code velocity" : "km/s";
  // One snapshot, one answer: every command uses the same h and rho (the file's where it gives
  // both, else ours, computed once here) and the file's u per particle; the entropy A is rebuilt
  // from u and that rho, so P = (gamma - 1) rho u and T(u) are the file's (ensure_fields keeps them).
  const bool file_density = c.d.has_density && c.d.has_h && o.density == "file";
  std::string density_source;
  if (o.density == "recompute") c.d.has_density = false;
  {
    isph::hydro::HydroParams hp;
    hp.kernel = c.d.kernel;
    an::ensure_density(c.d, hp);
  }
  {
    std::string src;
    if (file_density) {
      char b[256];
      std::snprintf(b, sizeof b, "the file's (PartType0/%s, %s; kernel support = %.7g x file h%s%s)",
                    c.d.file_name_of("Density").c_str(), c.d.file_name_of("SmoothingLength").c_str(),
                    c.d.kernel_support_per_h, c.d.kernel_name.empty() ? "" : ", ", c.d.kernel_name.c_str());
      src = b;
    } else {
      src = std::string("recomputed: SPH summation, ") + isph::kernels::kernel_name(c.d.kernel) + " kernel, 32 neighbours (" +
            (o.density == "recompute" ? "--density recompute" : "the file lacks Density or SmoothingLength") + ")";
    }
    density_source = src;
    if (!c.d.kernel_exact)
      std::fprintf(stderr, "  note: the file's kernel (%s) is not one of ours; the analysis weights with %s over the same support\n",
                   c.d.kernel_name.empty() ? "unknown" : c.d.kernel_name.c_str(), isph::kernels::kernel_name(c.d.kernel));
  }
  add_static_potential(c, o.static_potential);
  an::FrameOptions fo;
  if (!o.center.empty()) fo.centre = an::parse_position(c.d, o.center, "--center");
  else if (c.static_centre) fo.centre = c.static_centre;
  if (!o.r200.empty()) {
    const double r = an::parse_length(c.d, o.r200, "--r200");
    if (!(r > 0)) throw Error("--r200 must be a positive length, got '" + o.r200 + "'");
    fo.r200 = r;
  }
  // A cosmological box: start at the deepest wells, the largest of 4 density peaks. (An open box,
  // e.g. a zoom run: shrinking spheres over the high-resolution particles, cluster.cpp.)
  if (!fo.centre && c.d.particles.box.any_periodic()) {
    fo.start = an::StartMode::DensestGas;
    fo.n_candidates = 4;
  }
  if (c.d.dimensionless && !fo.r200)
    throw Error(o.snapshot + ": r200 not found: the snapshot is in dimensionless units (no critical "
                "density); give --r200 R (and --center x,y,z)");
  if (fo.centre && !c.d.particles.box.any_periodic()) {
    // An open box: a centre outside the particles' bounding box is a wrong unit, not a cluster.
    const auto& P = c.d.particles;
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (std::size_t i = 0; i < P.size(); ++i) {
      lo = {std::min(lo.x, P.x[i]), std::min(lo.y, P.y[i]), std::min(lo.z, P.z[i])};
      hi = {std::max(hi.x, P.x[i]), std::max(hi.y, P.y[i]), std::max(hi.z, P.z[i])};
    }
    const Vec3 x = *fo.centre;
    if (x.x < lo.x || x.y < lo.y || x.z < lo.z || x.x > hi.x || x.y > hi.y || x.z > hi.z)
      throw Error(o.snapshot + ": empty region: --center " + o.center + " = (" + an::format_vec(x.x, x.y, x.z) + ") " +
                  c.L + " lies outside the particles (" + an::format_vec(lo.x, lo.y, lo.z) + ") .. (" +
                  an::format_vec(hi.x, hi.y, hi.z) + ") " + c.L + "; plain numbers are in the file's units (" +
                  an::file_length_unit(c.d) + ")");
  }
  c.fr = an::find_cluster_frame(c.d, fo);
  if (c.fr.n200 == 0)
    throw Error(o.snapshot + ": empty region: no particle within r200 = " + num(c.fr.r200) + " " + c.L +
                " of the centre (" + an::format_vec(c.fr.centre.x, c.fr.centre.y, c.fr.centre.z) + ") " + c.L +
                "; plain lengths are in the file's units (" + an::file_length_unit(c.d) + ")");
  // Velocities in the cluster frame.
  auto& P = c.d.particles;
  for (std::size_t i = 0; i < P.size(); ++i) {
    P.vx[i] -= c.fr.bulk_velocity.x;
    P.vy[i] -= c.fr.bulk_velocity.y;
    P.vz[i] -= c.fr.bulk_velocity.z;
  }
  auto& pv = c.prov;
  pv.command = "isph analyze " + command;
  pv.add("snapshot", std::filesystem::absolute(o.snapshot).string());
  pv.add("format", c.d.format);
  pv.add("density", density_source);
  pv.add("thermodynamics", c.d.internal_energy.empty()
                               ? std::string("none (no InternalEnergy in the file)")
                               : "the file's internal energy u per gas particle (P = (gamma - 1) rho u); gamma = " +
                                     num(c.d.gamma));
  pv.add("metallicity", !c.d.metallicity.empty()
                            ? std::string("the file's per-particle gas metallicity Z_i (cooling rates, X-ray emission)")
                            : "no gas metallicity in the file: Z = " + num(o.metallicity) +
                                  " for every particle (--metallicity; 0 = primordial)");
  pv.add("units", c.d.dimensionless ? std::string("dimensionless (G = 1)") : std::string("physical: kpc, Msun, km/s"));
  pv.add("time", c.d.time, c.d.time_kind + (c.d.format == "swift" && c.d.cosmological ? " (internal units)" : ""));
  if (c.d.cosmological) {
    pv.add("scale_factor", c.d.a);
    pv.add("redshift", c.d.redshift);
    pv.add("cosmic_time", c.d.cosmic_time_gyr, "Gyr");
  } else {
    pv.add("redshift", 0.0);
  }
  pv.add("n_gas", double(c.d.n_gas()));
  pv.add("centre", c.fr.centre.x, c.fr.centre.y, c.fr.centre.z, c.L);
  pv.add("centre_source", !o.center.empty() ? std::string("--center")
                          : c.static_centre ? std::string("static potential centre")
                                            : std::string("shrinking sphere"));
  pv.add("bulk_velocity", c.fr.bulk_velocity.x, c.fr.bulk_velocity.y, c.fr.bulk_velocity.z, c.V);
  pv.add("r200", c.fr.r200, c.L);
  pv.add("r200_source", !o.r200.empty() ? "--r200 " + o.r200 : std::string("spherical overdensity (eq. 24)"));
  pv.add("m200", c.fr.m200, c.d.dimensionless ? "code mass" : "Msun");
  pv.add("r500", c.fr.r500, c.L);
  pv.add("m500", c.fr.m500, c.d.dimensionless ? "code mass" : "Msun");
  pv.add("sigma200", c.fr.sigma200, c.V);
  pv.add("threads", double(c.threads));
  char when[160] = "";
  if (c.d.cosmological)
    std::snprintf(when, sizeof when, "a = %.6g, z = %.4g, cosmic time %.4g Gyr; ", c.d.a, c.d.redshift,
                  c.d.cosmic_time_gyr);
  std::printf("isph analyze %s: %s (%s, %zu gas) loaded in %.1f s; %scentre = (%s) %s, r200 = %.6g %s, "
              "sigma200 = %.6g %s\n",
              command.c_str(), o.snapshot.c_str(), c.d.format.c_str(), c.d.n_gas(), since(t0), when,
              an::format_vec(c.fr.centre.x, c.fr.centre.y, c.fr.centre.z).c_str(), c.L.c_str(),
              c.fr.r200, c.L.c_str(), c.fr.sigma200, c.V.c_str());
  std::fflush(stdout);
}

void require_thermo(const Ctx& c, const std::string& purpose) {
  c.d.require(!c.d.internal_energy.empty(), "InternalEnergy", purpose,
              "the hydro code's gas output (GADGET/ISPH InternalEnergy, SWIFT InternalEnergies)");
}

an::VelocityWeight weight_of(const std::string& w) {
  if (w == "volume") return an::VelocityWeight::Unit;
  if (w == "density") return an::VelocityWeight::SqrtRho;
  throw Error("--weight must be volume or density, not '" + w + "'");
}

an::FilterMethod method_of(const std::string& m) {
  try {
    return an::filter_method_from_name(m);
  } catch (const std::invalid_argument& e) {
    throw Error(std::string("--method/--filter: ") + e.what());
  }
}

// Pressure, sound speed, Balsara, div/curl recomputed by the hydro code for every gas particle
// (needed by the shock finder and the profiles); alpha = 1 where the snapshot has no
// ViscosityAlpha (GADGET-4, SWIFT: the viscosity term of eq. 43 then uses alpha = 1).
void ensure_fields(Ctx& c) {
  if (c.fields_ready) return;
  require_thermo(c, "pressures and sound speeds (shock finder, profiles)");
  const auto t0 = Clock::now();
  auto& P = c.d.particles;
  // h and rho as loaded (load() chose them once for every command): only P, c and the gradients.
  isph::hydro::HydroParams hp;
  hp.gamma = c.d.gamma;  // the A of the loader: P = A rho^gamma = (gamma - 1) rho u
  hp.kernel = c.d.kernel;
  an::prepare_shock_fields(P, c.gas_tree, hp, /*recompute_density=*/false);
  const auto& ds = c.d.gas_datasets;
  if (std::find(ds.begin(), ds.end(), "ViscosityAlpha") == ds.end()) {
    std::fill(P.gas.alpha.begin(), P.gas.alpha.end(), 1.0);
    c.prov.add("viscosity_alpha", "1 (not in the snapshot)");
  }
  for (std::size_t i = 0; i < P.n_gas(); ++i)
    if (!std::isfinite(P.gas.rho[i]) || !std::isfinite(P.gas.pressure[i]))
      throw Error(c.d.path + ": NaN density/pressure at gas particle " + std::to_string(i) +
                  " after recomputing the SPH fields");
  c.fields_ready = true;
  std::printf("  SPH fields (pressure, sound speed, div/curl v) computed in %.1f s\n", since(t0));
  std::fflush(stdout);
}

const an::ShockResult& shocks(Ctx& c) {
  if (c.shocks) return *c.shocks;
  ensure_fields(c);
  const auto t0 = Clock::now();
  an::ShockParams sp;
  sp.kernel = c.d.kernel;
  c.shocks = an::find_shocks(c.d.particles, c.gas_tree, sp);
  std::printf("  shock finder (Appendix A): %zu shocked particles (M > 0) in %.1f s\n", c.shocks->n_shocks,
              since(t0));
  std::fflush(stdout);
  return *c.shocks;
}

const an::FilterResult& run_filter(Ctx& c, const std::string& name) {
  const auto m = method_of(name);
  if (auto it = c.filters.find(name); it != c.filters.end()) return it->second;
  an::FilterParams fp;
  fp.method = m;
  fp.r200 = c.fr.r200;
  fp.centre = c.fr.centre;
  int last = -1;
  const auto t0 = Clock::now();
  fp.progress = [&last, &name, t0](double f) {
    const int pct = int(f * 100);
    if (pct / 10 != last / 10) {
      last = pct;
      std::fprintf(stderr, "  filter %s: %3d%% (%.1f s)\n", name.c_str(), pct, since(t0));
    }
  };
  const an::ShockMask* mask = nullptr;
  if (m == an::FilterMethod::TopHatNoShock) mask = &shocks(c).mask;
  auto r = an::run_filter(c.d.particles, fp, mask);
  if (r.size() == 0) throw Error(c.d.path + ": empty region: no gas particle inside the filter cube (6 r200)");
  std::printf("  filter %s: %zu particles, %zu converged, %.1f s\n", name.c_str(), r.size(), r.n_converged(),
              since(t0));
  std::fflush(stdout);
  return c.filters.emplace(name, std::move(r)).first->second;
}

// ---------------------------------------------------------------------------------------------
// Commands (each writes one file).

void write_spectrum(Ctx& c, const Options& o, const std::string& out, const std::string& filter_name) {
  if (o.grid < 4 || o.grid % 2) throw Error("--grid must be an even number >= 4");
  an::GridParams gp;
  gp.kernel = c.d.kernel;
  gp.centre = c.fr.centre;
  gp.side = c.fr.r200;
  if (!o.size.empty()) {
    gp.side = an::parse_length(c.d, o.size, "--size");
    if (!(gp.side > 0)) throw Error("--size must be a positive length, got '" + o.size + "'");
  }
  {
    // A cube without gas particles is an error, not a spectrum of zeros.
    const auto& P = c.d.particles;
    std::size_t inside = 0;
    for (std::size_t i = 0; i < P.n_gas() && inside == 0; ++i) {
      const Vec3 d = P.box.separation(P.pos(i), gp.centre);
      inside += std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)}) < 0.5 * gp.side;
    }
    if (inside == 0)
      throw Error(c.d.path + ": empty region: no gas particle inside the spectrum cube of side " +
                  num(gp.side) + " " + c.L + " about (" +
                  an::format_vec(gp.centre.x, gp.centre.y, gp.centre.z) + ") " + c.L +
                  "; plain lengths are in the file's units (" + an::file_length_unit(c.d) + ")");
  }
  gp.n = o.grid;
  gp.n_threads = c.threads;
  const auto w = weight_of(o.weight);
  auto t0 = Clock::now();
  an::Grid g;
  if (filter_name.empty()) {
    g = an::grid_velocity(c.d.particles, w, gp);
  } else {
    const auto& fr = run_filter(c, filter_name);
    isph::Particles P = c.d.particles;  // delta v = v - vbar (0 outside the filter cube)
    std::vector<uint8_t> done(P.n_gas(), 0);
    for (std::size_t k = 0; k < fr.size(); ++k) {
      const auto i = fr.index[k];
      P.vx[i] -= fr.vmean_x[k];
      P.vy[i] -= fr.vmean_y[k];
      P.vz[i] -= fr.vmean_z[k];
      done[i] = 1;
    }
    for (std::size_t i = 0; i < P.n_gas(); ++i)
      if (!done[i]) P.vx[i] = P.vy[i] = P.vz[i] = 0;
    t0 = Clock::now();
    g = an::grid_velocity(P, w, gp);
  }
  if (g.n_empty == g.cells())
    throw Error(c.d.path + ": empty region: no gas particle reaches the spectrum cube of side " +
                std::to_string(gp.side) + " " + c.L);
  an::SpectrumParams sp;
  sp.sigma_v = c.fr.sigma200;
  sp.n_threads = c.threads;
  const auto s = an::power_spectrum(g, sp);
  std::printf("  spectrum: %d^3 grid of side %.6g %s (%zu empty cells), %.1f s\n", gp.n, gp.side, c.L.c_str(),
              g.n_empty, since(t0));
  for (double v : s.E)
    if (!std::isfinite(v)) throw Error(c.d.path + ": NaN in the velocity spectrum (non-finite velocities?)");
  auto prov = c.prov;
  prov.add("field", filter_name.empty() ? std::string("v (cluster frame)") : "delta v = v - vbar, filter " + filter_name);
  prov.add("grid", double(gp.n));
  prov.add("size", gp.side, c.L);
  prov.add("weight", o.weight == "volume" ? std::string("volume (u_w = u)") : std::string("density (u_w = sqrt(rho) u)"));
  prov.add("normalisation", "E(k) of eq. (25): 2 pi k^2 P(k) (L/2pi)^3 / (L sigma200^2); Psi = E_c / (E_c + E_s)");
  prov.add("empty_cells", double(g.n_empty));
  std::vector<double> kr(s.k_r.begin(), s.k_r.end()), nm(s.n_modes.begin(), s.n_modes.end());
  const std::string P_unit = o.weight == "volume" ? "(" + c.V + ")^2" : "code density (" + c.V + ")^2";
  an::write_csv(out, prov,
                {{"k_r", "-", kr},
                 {"k", "1/" + c.L, s.k},
                 {"k_mean", "1/" + c.L, s.k_mean},
                 {"E", "-", s.E},
                 {"E_s", "-", s.E_s},
                 {"E_c", "-", s.E_c},
                 {"Psi", "-", s.Psi},
                 {"P", P_unit, s.P},
                 {"n_modes", "-", nm}});
  std::printf("  wrote %s\n", out.c_str());
}

void write_structure(Ctx& c, const Options& o, const std::string& out) {
  if (!(o.fraction > 0 && o.fraction <= 1)) throw Error("--fraction must lie in (0, 1]");
  if (o.bins < 1) throw Error("--bins must be >= 1");
  auto& P = c.d.particles;
  isph::tree::Octree t;
  t.build(P.x.data(), P.y.data(), P.z.data(), P.n_gas(), P.box);
  an::StructureParams sp;
  sp.fraction = o.fraction;
  sp.r_min = 0.01 * c.fr.r200;
  sp.r_max = c.fr.r200;
  sp.centre = c.fr.centre;
  sp.sample_radius = c.fr.r200;  // Sect. 4.1: subsample and partners from the gas within r200
  sp.n_bins = o.bins;
  sp.weight = weight_of(o.weight);
  sp.n_threads = c.threads;
  if (P.box.any_periodic() && sp.r_max > t.max_radius())
    throw Error(c.d.path + ": r200 exceeds half the periodic box; structure functions need r_max <= L/2");
  const auto t0 = Clock::now();
  const auto s = an::structure_functions(P, t, sp);
  std::printf("  structure functions: %zu subsample particles of %zu gas within r200, %.1f s\n", s.n_sub, s.n_sample,
              since(t0));
  if (s.n_sub == 0) throw Error(c.d.path + ": empty region: no gas subsample within r200 for the structure functions");
  auto prov = c.prov;
  prov.add("fraction", o.fraction);
  prov.add("r_range", "0.01 r200 .. r200, " + std::to_string(o.bins) + " log bins");
  prov.add("weight", o.weight);
  prov.add("sample", std::to_string(s.n_sample) + " gas particles within r200; subsample " + std::to_string(s.n_sub) +
                         "; all pairs (s, i) with i in the sample and r_si <= r200 (Sect. 4.1)");
  prov.add("max_partners", double(sp.max_partners));
  const double s2 = c.fr.sigma200 * c.fr.sigma200;
  std::vector<double> rn(s.r_mean.size()), n(s.n_pairs.begin(), s.n_pairs.end()), S2n(s.S2.size());
  for (std::size_t b = 0; b < rn.size(); ++b) {
    rn[b] = s.r_mean[b] / c.fr.r200;
    S2n[b] = s.S2[b] / s2;
  }
  const std::string u2 = "(" + c.V + ")^2";
  an::write_csv(out, prov,
                {{"r", c.L, s.r_mean},
                 {"r_r200", "-", rn},
                 {"r_lo", c.L, s.r_lo},
                 {"r_hi", c.L, s.r_hi},
                 {"S2", u2, s.S2},
                 {"S2_par", u2, s.S2_par},
                 {"S2_perp", u2, s.S2_perp},
                 {"S2_sigma200", "-", S2n},
                 {"n_pairs", "-", n}});
  std::printf("  wrote %s\n", out.c_str());
}

void write_filter(Ctx& c, const std::string& method, const std::string& out, const std::string& radial_csv = "") {
  const auto& r = run_filter(c, method);
  const auto& P = c.d.particles;
  const std::size_t n = r.size();
  std::vector<double> vm(3 * n), rr(n), mach;
  std::vector<int32_t> conv(n), lim(n), msk(n);
  for (std::size_t k = 0; k < n; ++k) {
    vm[3 * k] = r.vmean_x[k];
    vm[3 * k + 1] = r.vmean_y[k];
    vm[3 * k + 2] = r.vmean_z[k];
    const auto i = r.index[k];
    const Vec3 d = P.box.separation(P.pos(i), c.fr.centre);
    rr[k] = norm(d) / c.fr.r200;
    conv[k] = r.converged[k];
    lim[k] = r.shock_limited.empty() ? 0 : r.shock_limited[k];
    msk[k] = r.masked.empty() ? 0 : r.masked[k];
  }
  auto prov = c.prov;
  prov.add("method", method);
  prov.add("eps", 0.05);
  prov.add("cube_side", "6 r200");
  prov.add("H0", r.H0, c.L);
  prov.add("n_filtered", double(n));
  prov.add("n_converged", double(r.n_converged()));
  prov.add("n_masked", double(std::count(msk.begin(), msk.end(), 1)));
  prov.add("iteration", "eq. (33) tested at every n (the paper's iteration)");
  std::vector<an::H5Field> f{{"H", c.L, r.H, {}, 1},
                             {"dv", c.V, r.dv, {}, 1},
                             {"vmean", c.V, vm, {}, 3},
                             {"iterations", "-", {}, r.iterations, 1},
                             {"converged", "-", {}, conv, 1},
                             {"shock_limited", "-", {}, lim, 1},
                             {"masked", "-", {}, msk, 1},
                             {"r_r200", "-", rr, {}, 1}};
  if (c.shocks) {
    mach.resize(n);
    for (std::size_t k = 0; k < n; ++k) mach[k] = c.shocks->mask.mach[r.index[k]];
    f.push_back({"Mach", "-", mach, {}, 1});
  }
  an::write_particle_hdf5(out, prov, r.id, f);
  std::printf("  wrote %s\n", out.c_str());
  if (radial_csv.empty()) return;
  // Radial statistics of H and dv (Figs. 4-5): 20 log bins in r/r200 over [0.01, 3].
  const int nb = 20;
  const double lo = 0.01, hi = 3.0;
  std::vector<std::vector<double>> Hs(nb), dvs(nb);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(rr[k] >= lo && rr[k] < hi) || msk[k]) continue;  // masked (th-ns removed): no filter value
    const int b = std::min(nb - 1, int(std::log(rr[k] / lo) / std::log(hi / lo) * nb));
    Hs[b].push_back(r.H[k] / c.fr.r200);
    dvs[b].push_back(r.dv[k] / c.fr.sigma200);
  }
  auto q = [](std::vector<double> v, double f) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(f * double(v.size())))];
  };
  std::vector<double> rc(nb), h25(nb), h50(nb), h75(nb), d50(nb), dmean(nb), cnt(nb);
  for (int b = 0; b < nb; ++b) {
    rc[b] = lo * std::pow(hi / lo, (b + 0.5) / nb);
    h25[b] = q(Hs[b], 0.25);
    h50[b] = q(Hs[b], 0.5);
    h75[b] = q(Hs[b], 0.75);
    d50[b] = q(dvs[b], 0.5);
    double s = 0;
    for (double v : dvs[b]) s += v;
    dmean[b] = dvs[b].empty() ? std::nan("") : s / double(dvs[b].size());
    cnt[b] = double(Hs[b].size());
  }
  an::write_csv(radial_csv, prov,
                {{"r_r200", "-", rc},
                 {"H_q25_r200", "-", h25},
                 {"H_median_r200", "-", h50},
                 {"H_q75_r200", "-", h75},
                 {"dv_median_sigma200", "-", d50},
                 {"dv_mean_sigma200", "-", dmean},
                 {"n", "-", cnt}});
  std::printf("  wrote %s\n", radial_csv.c_str());
}

void write_shocks(Ctx& c, const std::string& out, const std::string& hist_csv = "") {
  const auto& s = shocks(c);
  const auto& P = c.d.particles;
  const std::size_t n = P.n_gas();
  std::vector<uint64_t> ids(P.id.begin(), P.id.begin() + long(n));
  std::vector<double> nrm(3 * n), rr(n);
  for (std::size_t i = 0; i < n; ++i) {
    nrm[3 * i] = s.nx[i];
    nrm[3 * i + 1] = s.ny[i];
    nrm[3 * i + 2] = s.nz[i];
    rr[i] = norm(P.box.separation(P.pos(i), c.fr.centre)) / c.fr.r200;
  }
  auto prov = c.prov;
  prov.add("method", "Appendix A (eqs. A1-A10), Mach in the upstream frame");
  prov.add("threshold", s.mask.threshold);
  prov.add("n_shocks", double(s.n_shocks));
  prov.add("flag_codes", "0 shock, 1 no normal, 2 one-sided, 3 jump, 4 diverging, 5 shear, 6 negative Mach");
  an::write_particle_hdf5(out, prov, ids,
                          {{"Mach", "-", s.mask.mach, {}, 1},
                           {"flag", "-", {}, std::vector<int32_t>(s.flag.begin(), s.flag.end()), 1},
                           {"normal", "-", nrm, {}, 3},
                           {"v_shock", c.V, s.v_sh, {}, 1},
                           {"r_r200", "-", rr, {}, 1}});
  std::printf("  wrote %s\n", out.c_str());
  if (hist_csv.empty()) return;
  // Mach-number distribution of the shocked particles (log bins 1..100) and where they sit.
  const int nb = 20;
  std::vector<double> m(nb), cnt(nb), rmed(nb);
  std::vector<std::vector<double>> rs(nb);
  for (std::size_t i = 0; i < n; ++i) {
    const double M = s.mask.mach[i];
    if (!(M > 1)) continue;
    const double lb = std::log10(M) / 2.0 * nb;  // (M = inf, a cold upstream: the last bin)
    const int b = lb >= nb - 1 ? nb - 1 : int(lb);
    cnt[b] += 1;
    rs[b].push_back(rr[i]);
  }
  for (int b = 0; b < nb; ++b) {
    m[b] = std::pow(10.0, 2.0 * (b + 0.5) / nb);
    std::sort(rs[b].begin(), rs[b].end());
    rmed[b] = rs[b].empty() ? std::nan("") : rs[b][rs[b].size() / 2];
  }
  an::write_csv(hist_csv, prov, {{"Mach", "-", m}, {"n", "-", cnt}, {"r_median_r200", "-", rmed}});
  std::printf("  wrote %s\n", hist_csv.c_str());
}

void write_profiles(Ctx& c, const Options& o, const std::string& out, const an::FilterResult* given = nullptr) {
  if (o.bins < 2) throw Error("--bins must be >= 2");
  ensure_fields(c);
  const std::string fname = o.filter.empty() ? std::string("th1") : o.filter;
  if (!given) given = &run_filter(c, fname);
  auto& P = c.d.particles;
  const std::size_t ng = P.n_gas();
  std::vector<double> dv(ng, 0.0), l(ng, 0.0), vx(ng, 0.0), vy(ng, 0.0), vz(ng, 0.0);
  // Masked: outside the filter cube or removed by the th-ns shock mask (left out of the shell means).
  std::vector<uint8_t> masked(ng, 1);
  for (std::size_t k = 0; k < given->size(); ++k) {
    const auto i = given->index[k];
    masked[i] = given->masked.empty() ? 0 : given->masked[k];
    dv[i] = given->dv[k];
    l[i] = given->H[k];
    vx[i] = given->vmean_x[k];
    vy[i] = given->vmean_y[k];
    vz[i] = given->vmean_z[k];
  }
  std::vector<double> cool, T, ne;
  std::vector<uint8_t> hot;
  double rate_cgs = 0;
  auto prov = c.prov;
  if (!c.d.dimensionless) {
    // Per-particle T_i, n_e,i and the hot-gas flag: the S column (hot-gas K(r), core_summary.hpp).
    T = an::temperature(c.d);
    ne = an::electron_density(c.d);
    hot = an::hot_gas_flags(c.d, T, c.cold_temperature);
    try {
      const std::string dir = isph::physics::cooling_tables_dir(c.cooling_tables);
      const isph::physics::CoolingFunction cf(dir, c.z_solar);
      // Gamma_c,i = n_e n_I Lambda(T_i, Z_i) of each particle (Sect. 5.1.3, Fig. 8).
      cool = an::cooling_rate(c.d, cf);
      // erg cm^-3 s^-1 -> Msun (km/s)^2 kpc^-3 per (kpc / (km/s))
      const auto& u = c.d.units;
      const double code = u.energy_erg() / (u.length_cm * u.length_cm * u.length_cm) / u.time_s();
      for (double& x : cool) x /= code;
      rate_cgs = code;
      prov.add("cooling", "Sutherland & Dopita (1993) CIE, " + dir + ", Z_sun = " + num(c.z_solar) +
                              "; Gamma_c = shell mean of the SPH interpolation of n_e,i n_I,i Lambda(T_i, Z_i)");
    } catch (const isph::Error& e) {
      std::fprintf(stderr, "  profiles: no cooling rates (%s); t_cool columns are NaN\n", e.what());
      prov.add("cooling", "none");
    }
  }
  an::ProfileInputs in;
  in.dv = dv;
  in.l = l;
  in.vmean_x = vx;
  in.vmean_y = vy;
  in.vmean_z = vz;
  if (!cool.empty()) in.cooling_rate = cool;
  if (!T.empty()) {
    in.temperature = T;
    in.electron_density = ne;
    in.hot = hot;
  }
  in.filter_masked = masked;
  in.centre = c.fr.centre;
  in.bulk_velocity = Vec3{0, 0, 0};  // velocities are already in the cluster frame
  an::ProfileParams pp;
  pp.kernel = c.d.kernel;
  pp.units.r200 = c.fr.r200;
  pp.units.sigma200 = c.fr.sigma200;
  pp.units.rho_c = std::isfinite(c.fr.rho_crit) && c.fr.rho_crit > 0
                       ? c.fr.rho_crit
                       : c.fr.m200 / (4.0 / 3.0 * std::numbers::pi * std::pow(c.fr.r200, 3)) / 200.0;
  pp.units.G = c.d.units.G;
  if (!c.d.dimensionless) {
    pp.units.rate_volume_cgs = rate_cgs;  // 0 without the tables: no Gamma_c_cgs column
    pp.units.time_gyr = rate_cgs > 0 ? c.d.units.time_s() / isph::cgs::Gyr : 0;
  }
  pp.n_bins = o.bins;
  pp.gamma = c.d.gamma;
  if (!c.d.dimensionless && c.d.has_hubble) pp.hubble_H0 = 0.1 * c.d.hubble;  // km/s/kpc
  const auto t0 = Clock::now();
  const auto R = an::radial_profiles(P, c.gas_tree, in, pp);
  std::printf("  radial profiles: %zu bins, %zu columns, %.1f s\n", R.n_bins(), R.columns.size(), since(t0));
  prov.add("filter", fname);
  prov.add("filter_mask", std::to_string(std::count(masked.begin(), masked.end(), uint8_t{1})) +
                              " masked gas particles (th-ns removed or outside the filter cube) left out of "
                              "the dv, l, vbar shell means; those use the unmasked-normalised SPH sum");
  prov.add("bins", std::to_string(o.bins) + " log bins in r/r200 over [0.01, 2]");
  prov.add("profile_units", "r/r200; velocities/sigma200; densities/rho_c; energy densities/(rho_c sigma200^2); "
                            "rates/(rho_c sigma200^3/r200); times/(r200/sigma200); see analysis/profiles.hpp");
  prov.add("rho_c", pp.units.rho_c, c.d.dimensionless ? "code density" : "Msun/kpc^3");
  if (!T.empty())
    prov.add("S", "hot-gas entropy k_B T(r) / n_e(r)^(2/3) in keV cm^2: T, n_e interpolated over the gas with T >= " +
                      num(c.cold_temperature) + " K and no star formation (analysis/core_summary.hpp)");
  std::vector<an::CsvColumn> cols;
  for (const auto& col : R.columns) cols.push_back({col.name, col.unit.empty() ? "-" : col.unit, col.values});
  an::write_csv(out, prov, cols);
  std::printf("  wrote %s\n", out.c_str());
}

void write_power_ratios(Ctx& c, const Options& o, const std::string& out) {
  an::PowerRatioParams pr;
  pr.centre = c.fr.centre;
  std::string ap_src = "--aperture " + o.aperture;
  if (!o.aperture.empty()) {
    pr.R_ap = an::parse_length(c.d, o.aperture, "--aperture");
    if (!(pr.R_ap > 0)) throw Error("--aperture must be a positive length, got '" + o.aperture + "'");
  } else if (std::isfinite(c.fr.r500) && c.fr.r500 > 0) {
    pr.R_ap = c.fr.r500;
    ap_src = "r500";
  } else {
    pr.R_ap = c.fr.r200;
    ap_src = "r200 (r500 unknown)";
  }
  pr.log_length_unit = 1;  // kpc for physical datasets
  const bool thermo = !c.d.internal_energy.empty();
  auto& P = c.d.particles;
  std::vector<double> emission;
  std::string weight_note;
  if (thermo && !c.d.dimensionless) {
    // Sigma_X from n_e n_t Lambda(T, Z) (Sutherland & Dopita tables), Sect. 3.
    std::string dir;
    try {
      dir = isph::physics::cooling_tables_dir(c.cooling_tables);
      const isph::physics::CoolingFunction cf(dir, c.z_solar);
      emission = an::xray_emission(c.d, cf);
    } catch (const isph::Error& e) {
      throw Error(std::string("power ratios need the Sutherland & Dopita cooling tables") +
                  (dir.empty() ? "" : " (" + dir + ")") + ": " + e.what());
    }
    // X-ray maps show the hot phase: cold or star-forming gas (core_summary.hpp, the gas left out
    // of S0) emits no X-rays here. In a radiative run its 1e4-1e5 K dense gas would otherwise
    // dominate Sigma_X (bolometric CIE Lambda peaks near 2e4 K).
    const auto hot = an::hot_gas_flags(c.d, an::temperature(c.d), c.cold_temperature);
    std::size_t n_cold = 0;
    for (std::size_t i = 0; i < emission.size(); ++i)
      if (!hot[i]) {
        emission[i] = 0;
        ++n_cold;
      }
    pr.weight = an::EmissionWeight::Custom;
    pr.custom_weights = emission;
    weight_note = "X-ray emission n_e n_t Lambda(T,Z) m/rho of the hot gas (T >= " + num(c.cold_temperature) +
                  " K, not star-forming; " + std::to_string(n_cold) + " gas particles left out), Sutherland & Dopita (1993) CIE, " +
                  dir + ", Z_sun = " + num(c.z_solar);
  } else if (thermo) {
    if (P.gas.pressure.size() < P.n_gas() || !(P.gas.pressure[0] > 0)) {
      P.gas.pressure.resize(P.n_gas());
      for (std::size_t i = 0; i < P.n_gas(); ++i)
        P.gas.pressure[i] = eos::IdealGas{c.d.gamma}.pressure_from_u(c.d.internal_energy[i], P.gas.rho[i]);
    }
    pr.weight = an::EmissionWeight::Bremsstrahlung;
    weight_note = "bremsstrahlung m rho T^1/2 (dimensionless snapshot: no cooling tables)";
  } else {
    pr.weight = an::EmissionWeight::Mass;
    weight_note = "mass (no InternalEnergy)";
  }
  const auto R = an::power_ratios(P, pr);
  if (R.los[0].n_in == 0) throw Error(c.d.path + ": empty region: no gas inside the power-ratio aperture");
  for (const auto& m : R.los)
    if (!m.centroid_converged)
      std::fprintf(stderr, "  power ratios: the centroid iteration did not converge in %d steps (origin kept)\n",
                   m.centroid_iterations);
  auto prov = c.prov;
  prov.add("aperture", pr.R_ap, c.L);
  prov.add("aperture_source", ap_src);
  prov.add("weight", weight_note);
  prov.add("origin", "emission centroid inside the aperture (P1 = 0, Buote & Tsai 1995), per line of sight; "
                     "origin_X, origin_Y: its offset from the cluster centre in the plane (y,z), (z,x), (x,y)");
  prov.add("log_length_unit", c.L);
  prov.add("rows", "los = 0, 1, 2: lines of sight x, y, z; los = 3: rms over the three (Sect. 3)");
  std::vector<double> los{0, 1, 2, 3}, nin(4), P0(4), r1(4), r2(4), r3(4), r4(4), pi3(4), ox(4), oy(4), nit(4);
  for (int k = 0; k < 3; ++k) {
    const auto& m = R.los[k];
    nin[k] = double(m.n_in);
    P0[k] = m.P[0];
    r1[k] = m.ratio(1);
    r2[k] = m.ratio(2);
    r3[k] = m.ratio(3);
    r4[k] = m.ratio(4);
    pi3[k] = m.Pi(3);
    ox[k] = m.X0;
    oy[k] = m.Y0;
    nit[k] = m.centroid_iterations;
  }
  nin[3] = nin[0];
  P0[3] = R.P_bar[0];
  r1[3] = R.ratio_bar(1);
  r2[3] = R.ratio_bar(2);
  r3[3] = R.ratio_bar(3);
  r4[3] = R.ratio_bar(4);
  pi3[3] = R.Pi3_bar;
  ox[3] = oy[3] = nit[3] = std::nan("");
  an::write_csv(out, prov,
                {{"los", "-", los}, {"n_in", "-", nin}, {"P0", "arbitrary", P0}, {"P1_P0", "-", r1},
                 {"P2_P0", "-", r2}, {"P3_P0", "-", r3}, {"P4_P0", "-", r4}, {"Pi3", "-", pi3},
                 {"origin_X", c.L, ox}, {"origin_Y", c.L, oy}, {"centroid_iterations", "-", nit}});
  std::printf("  power ratios: Pi3_bar = %.4f (aperture %.6g %s); wrote %s\n", R.Pi3_bar, pr.R_ap, c.L.c_str(),
              out.c_str());
}

// The per-cluster summary (core_summary.hpp): S0, the cool-core flag, stellar / gas / cold-gas
// masses within r500; printed once.
an::CoreSummary summary_of(Ctx& c) {
  an::CoreSummaryParams sp;
  sp.cold_temperature = c.cold_temperature;
  sp.kernel = c.d.kernel;
  const auto s = an::core_summary(c.d, c.fr, sp);
  const char* M = c.d.dimensionless ? "code mass" : "Msun";
  std::printf("  summary: S0 = K(%.3g r500 = %.4g %s) = %.4g keV cm^2 -> %s; within r500: M_star = %.4g %s "
              "(f_star = M_star/M500 = %.4g), M_gas = %.4g %s (f_gas = %.4g), cold gas (T < %.3g K or SFR > 0) "
              "%.4g of the gas%s%s\n",
              sp.s0_radius_r500, s.r_s0, c.L.c_str(), s.S0,
              s.cool_core == 1 ? "cool core (S0 < 60 keV cm^2)" : s.cool_core == 0 ? "non-cool core" : "cool core unknown",
              s.m_star_500, M, s.f_star_500, s.m_gas_500, M, s.f_gas_500, sp.cold_temperature, s.f_cold_500,
              s.note.empty() ? "" : "; ", s.note.c_str());
  std::fflush(stdout);
  return s;
}

void write_frame(Ctx& c, const std::string& out) {
  const auto& f = c.fr;
  const auto s = summary_of(c);
  double s500 = std::nan("");
  if (!c.d.dimensionless && std::isfinite(f.m500) && f.m500 > 0) {
    try {
      s500 = an::s500_keV_cm2(c.d, f.m500);
    } catch (const isph::Error&) {
      // no Omega_b or h in the file: S0/S500 stays NaN
    }
  }
  auto prov = c.prov;
  prov.add("S0", "central entropy K = k_B T / n_e^(2/3) of the hot gas at r = 0.01 r500 (Rasia et al. 2015), "
                 "T, n_e interpolated over gas with T >= " + num(c.cold_temperature) +
                     " K and no star formation on a 40 x 40 shell (analysis/core_summary.hpp)");
  prov.add("cool_core", "1 when S0 < 60 keV cm^2 (Sect. 5.1; Cavagnolo et al. 2009), 0 otherwise, -1 unknown");
  prov.add("fractions", "within r500: f_star_500 = M_star / M500, f_gas_500 = M_gas / M500 (M500: all types), "
                        "f_cold_500 = M_cold / M_gas, cold = T < " + num(c.cold_temperature) + " K or SFR > 0");
  if (!s.note.empty()) prov.add("summary_note", s.note);
  const std::string M = c.d.dimensionless ? "code mass" : "Msun";
  an::write_csv(out, prov,
                {{"r200", c.L, {f.r200}},
                 {"m200", c.d.dimensionless ? "code mass" : "Msun", {f.m200}},
                 {"r500", c.L, {f.r500}},
                 {"m500", c.d.dimensionless ? "code mass" : "Msun", {f.m500}},
                 {"sigma200", c.V, {f.sigma200}},
                 {"t200", c.d.dimensionless ? "code time" : "kpc/(km/s)", {f.r200 / f.sigma200}},
                 {"centre_x", c.L, {f.centre.x}},
                 {"centre_y", c.L, {f.centre.y}},
                 {"centre_z", c.L, {f.centre.z}},
                 {"n200", "-", {double(f.n200)}},
                 {"n_gas", "-", {double(c.d.n_gas())}},
                 {"time", c.d.time_kind == "cosmic time" ? "file time: cosmic time in internal units"
                          : c.d.dimensionless ? "code time" : "file time (" + c.d.time_kind + ")", {c.d.time}},
                 {"scale_factor", "-", {c.d.a}},
                 {"redshift", "-", {c.d.redshift}},
                 {"cosmic_time", "Gyr", {c.d.cosmic_time_gyr}},
                 {"S0", "keV cm^2", {s.S0}},
                 {"S0_radius", c.L, {s.r_s0}},
                 {"T_S0", "K", {s.T_s0}},
                 {"n_e_S0", "cm^-3", {s.n_e_s0}},
                 {"S500", "keV cm^2", {s500}},
                 {"S0_S500", "-", {s.S0 / s500}},
                 {"cool_core", "-", {double(s.cool_core)}},
                 {"m_gas_500", M, {s.m_gas_500}},
                 {"m_star_500", M, {s.m_star_500}},
                 {"m_cold_500", M, {s.m_cold_500}},
                 {"f_gas_500", "-", {s.f_gas_500}},
                 {"f_star_500", "-", {s.f_star_500}},
                 {"f_cold_500", "-", {s.f_cold_500}},
                 {"n_star_500", "-", {double(s.n_star_500)}},
                 {"n_cold_500", "-", {double(s.n_cold_500)}}});
  std::printf("  wrote %s\n", out.c_str());
}

int run_cluster(Ctx& c, const Options& o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec || !fs::is_directory(o.out)) throw Error(o.out + ": cannot create the output directory");
  std::vector<std::string> methods;
  {
    std::stringstream ss(o.methods);
    std::string m;
    while (std::getline(ss, m, ','))
      if (!m.empty()) {
        method_of(m);  // validate all names before any work
        methods.push_back(m);
      }
  }
  if (methods.empty()) throw Error("--methods needs at least one filter method");
  require_thermo(c, "the cluster chain (shocks, profiles)");
  const auto t0 = Clock::now();
  auto p = [&](const std::string& f) { return (fs::path(o.out) / f).string(); };
  const int n_steps = 6;
  int step = 0;
  auto stage = [&](const char* what) {
    std::printf("[%d/%d] %s (%.0f s elapsed)\n", ++step, n_steps, what, since(t0));
    std::fflush(stdout);
  };
  write_frame(c, p("frame.csv"));
  stage("shock finder");
  write_shocks(c, p("shocks.hdf5"), p("mach_histogram.csv"));
  stage("velocity filters");
  for (const auto& m : methods) {
    write_filter(c, m, p("filter_" + m + ".hdf5"), p("filter_" + m + "_radial.csv"));
  }
  stage("velocity spectra (v and delta v)");
  write_spectrum(c, o, p("spectrum_v.csv"), "");
  write_spectrum(c, o, p("spectrum_dv_" + methods[0] + ".csv"), methods[0]);
  stage("structure functions (volume and density weights)");
  write_structure(c, o, p("structure_v.csv"));
  {
    // Fig. 6 shows both weightings: the other one goes beside structure_v.csv.
    Options so = o;
    so.weight = o.weight == "density" ? "volume" : "density";
    write_structure(c, so, p("structure_v_" + so.weight + ".csv"));
  }
  stage("radial profiles");
  {
    Options po = o;
    po.filter = methods[0];
    write_profiles(c, po, p("profiles.csv"));
  }
  stage("power ratios");
  write_power_ratios(c, o, p("power_ratios.csv"));
  std::printf("isph analyze cluster: done in %.1f s; outputs in %s\n", since(t0), o.out.c_str());
  return 0;
}

}  // namespace

void run_analysis(const std::string& command, const AnalysisOptions& o) {
  if (command == "filter") method_of(o.method);
  if (command == "profiles" && !o.filter.empty()) method_of(o.filter);
  Ctx c;
  load(c, o, command);
  if (command == "spectrum") write_spectrum(c, o, o.out, o.filter);
  else if (command == "structure") write_structure(c, o, o.out);
  else if (command == "filter") write_filter(c, o.method, o.out);
  else if (command == "shocks") write_shocks(c, o.out);
  else if (command == "profiles") write_profiles(c, o, o.out);
  else if (command == "power-ratios") write_power_ratios(c, o, o.out);
  else if (command == "summary") write_frame(c, o.out);
  else if (command == "cluster") run_cluster(c, o);
  else throw Error("unknown analysis command '" + command + "'");
}

}  // namespace isph::analysis
