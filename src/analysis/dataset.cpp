#include "analysis/dataset.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>

#include "cosmology/background.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "eos/eos.hpp"
#include "io/gadget_files.hpp"
#include "io/hdf5.hpp"
#include "io/snapshot.hpp"
#include "tree/octree.hpp"

namespace isph::analysis {
namespace {

using h5::File;
using h5::Group;

constexpr double kSwiftSupportPerH = 1.825742;  // cubic spline H / h (Dehnen & Aly 2012) where the file does not say
constexpr double kGadgetSupportPerH = 2.0;      // GADGET SmoothingLength = H = 2 h

// Physical output dimensions: L, M, t exponents in cgs -> kpc, Msun, kpc/(km/s).
double cgs_to_physical(double eL, double eM, double et) {
  const double tu = cgs::kpc / cgs::km_s;
  return 1.0 / (std::pow(cgs::kpc, eL) * std::pow(cgs::Msun, eM) * std::pow(tu, et));
}

struct FieldSpec {
  const char* key;     // our field name (used by Dataset::file_name_of)
  const char* gadget;  // dataset name in GADGET files
  const char* swift;   // dataset name in SWIFT files
  bool gas_only;
  int ncomp;
  double eL, eM, et;   // cgs dimensions
  double a_gadget, h_gadget, a_swift;  // default comoving exponents
};

const std::array<FieldSpec, 7>& specs() {
  static const std::array<FieldSpec, 7> s = {{
      {"Coordinates", "Coordinates", "Coordinates", false, 3, 1, 0, 0, 1, -1, 1},
      {"Velocities", "Velocities", "Velocities", false, 3, 1, 0, -1, 0.5, 0, 0},
      {"Masses", "Masses", "Masses", false, 1, 0, 1, 0, 0, -1, 0},
      {"Potential", "Potential", "Potentials", false, 1, 2, 0, -2, -1, 0, -1},
      {"SmoothingLength", "SmoothingLength", "SmoothingLengths", true, 1, 1, 0, 0, 1, -1, 1},
      {"Density", "Density", "Densities", true, 1, -3, 1, 0, -3, 2, -3},
      {"InternalEnergy", "InternalEnergy", "InternalEnergies", true, 1, 2, 0, -2, 0, 0, -2},
  }};
  return s;
}

template <class T>
T attr_or(const Group& g, const std::string& name, T fallback) {
  return g.has_attr(name) ? g.read_attr<T>(name) : fallback;
}

void check_finite_values(const std::string& file, const std::string& what, const std::vector<double>& v,
                         int ncomp) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw InputError(file, what, "particle " + std::to_string(i / ncomp) + " (in this file) has a non-finite value " +
                                       std::to_string(v[i]));
}

// Cosmology and units of a GADGET-like or SWIFT file (read from the first file of a set).
struct FileMeta {
  bool swift = false;
  std::array<uint64_t, kNumTypes> total{};
  std::array<double, kNumTypes> mass_table{};
  int num_files = 1;
  double time = 0, a = 1, z = 0, h = 1;
  bool has_h = false, comoving = false;
  double om = 0, ol = 0, ob = 0;
  std::vector<double> box{0.0};
  double UL = 3.085678e21, UM = 1.989e43, Ut = 3.085678e16;  // cgs code units
  double support_per_h = 2;       // kernel support H per file smoothing length
  std::string kernel_name;
  GasModel gas;
  std::optional<double> gamma;    // adiabatic index stated by the file
};

FileMeta read_meta(const io::ParticleFileSet& fs, const File& f, bool swift, const LoadOptions& opt) {
  FileMeta m;
  m.swift = swift;
  const Group& r = f.root();
  const Group hd = r.open_group("Header");
  m.total = fs.header().total;
  m.mass_table = fs.header().mass_table;
  m.num_files = fs.header().num_files;
  m.time = attr_or<double>(hd, "Time", 0.0);
  m.z = attr_or<double>(hd, "Redshift", 0.0);
  // Our snapshots give rectangular / partly periodic boxes exactly in BoxSize_xyz.
  if (hd.has_attr("BoxSize_xyz")) m.box = hd.read_attr_array<double>("BoxSize_xyz");
  else if (hd.has_attr("BoxSize")) m.box = hd.read_attr_array<double>("BoxSize");
  if (m.box.size() != 1 && m.box.size() != 3) hd.fail("attribute BoxSize", "expected a scalar or a 3-vector");
  if (swift) {
    const Group u = r.open_group("Units");
    m.UL = u.read_attr<double>("Unit length in cgs (U_L)");
    m.UM = u.read_attr<double>("Unit mass in cgs (U_M)");
    m.Ut = u.read_attr<double>("Unit time in cgs (U_t)");
    m.a = attr_or<double>(hd, "Scale-factor", 1.0);
    if (r.has("Cosmology")) {
      const Group c = r.open_group("Cosmology");
      m.comoving = attr_or<int32_t>(c, "Cosmological run", 1) != 0;
      m.om = attr_or<double>(c, "Omega_m", 0.0);
      m.ol = attr_or<double>(c, "Omega_lambda", 0.0);
      m.ob = attr_or<double>(c, "Omega_b", 0.0);
      if (c.has_attr("h")) { m.h = c.read_attr<double>("h"); m.has_h = true; }
      if (c.has_attr("Scale-factor")) m.a = c.read_attr<double>("Scale-factor");
      if (c.has_attr("Redshift")) m.z = c.read_attr<double>("Redshift");
    }
    if (!m.comoving) m.a = 1;
    m.support_per_h = kSwiftSupportPerH;
    if (r.has("HydroScheme")) {
      // SWIFT's SmoothingLengths are h with the kernel support gamma_K h (Dehnen & Aly 2012).
      const Group hs = r.open_group("HydroScheme");
      m.support_per_h = attr_or<double>(hs, "Kernel gamma", kSwiftSupportPerH);
      if (!std::isfinite(m.support_per_h) || !(m.support_per_h > 0))
        hs.fail("attribute Kernel gamma", "must be a positive finite number");
      if (hs.has_attr("Kernel function")) m.kernel_name = hs.read_attr_string("Kernel function");
      m.gas.X = attr_or<double>(hs, "Hydrogen mass fraction", m.gas.X);
      m.gas.T_ionisation = attr_or<double>(hs, "Hydrogen ionization transition temperature", m.gas.T_ionisation);
      if (!(m.gas.X > 0 && m.gas.X <= 1)) hs.fail("attribute Hydrogen mass fraction", "must lie in (0, 1]");
      if (hs.has_attr("Adiabatic index")) m.gamma = hs.read_attr<double>("Adiabatic index");
    }
  } else {
    // GADGET: cosmology in Parameters (GADGET-4) or the Header (GADGET-2 style HDF5).
    m.om = attr_or<double>(hd, "Omega0", 0.0);
    m.ol = attr_or<double>(hd, "OmegaLambda", 0.0);
    if (hd.has_attr("HubbleParam")) { m.h = hd.read_attr<double>("HubbleParam"); m.has_h = true; }
    bool comoving_known = false;
    if (r.has("Parameters")) {
      const Group p = r.open_group("Parameters");
      m.om = attr_or<double>(p, "Omega0", m.om);
      m.ol = attr_or<double>(p, "OmegaLambda", m.ol);
      m.ob = attr_or<double>(p, "OmegaBaryon", 0.0);
      if (p.has_attr("HubbleParam")) { m.h = p.read_attr<double>("HubbleParam"); m.has_h = true; }
      if (p.has_attr("ComovingIntegrationOn")) {
        m.comoving = p.read_attr<int32_t>("ComovingIntegrationOn") != 0;
        comoving_known = true;
      }
      m.UL = attr_or<double>(p, "UnitLength_in_cm", m.UL);
      m.UM = attr_or<double>(p, "UnitMass_in_g", m.UM);
      const double UV = attr_or<double>(p, "UnitVelocity_in_cm_per_s", 1e5);
      m.Ut = m.UL / UV;
    }
    if (!comoving_known) m.comoving = m.om > 0;  // GADGET-2 style: cosmological header
    m.a = m.comoving ? m.time : 1.0;
    if (m.comoving && !(m.a > 0))
      throw InputError(f.root().file(), "Header/Time", "comoving run with scale factor a = " + std::to_string(m.a));
    if (m.comoving && !hd.has_attr("Redshift")) m.z = 1.0 / m.a - 1.0;
  }
  if (opt.comoving) {
    m.comoving = *opt.comoving;
    if (!m.comoving) m.a = 1;
  }
  if (!m.comoving) m.z = 0;
  return m;
}

// Multiplicative conversion of one dataset from the file to physical kpc/Msun/km/s.
// Without dataset attributes (MassTable masses, old files): the format's default conventions.
double conversion(const Group* obj, const FieldSpec& s, const FileMeta& m) {
  const double hh = m.comoving ? m.h : 1.0;
  auto attr = [obj](const char* name, double fallback) {
    return obj && obj->has_attr(name) ? obj->read_attr<double>(name) : fallback;
  };
  if (m.swift) {
    const double eL = attr("U_L exponent", s.eL);
    const double eM = attr("U_M exponent", s.eM);
    const double et = attr("U_t exponent", s.et);
    const double ea = attr("a-scale exponent", s.a_swift);
    const double cgsf = std::pow(m.UL, eL) * std::pow(m.UM, eM) * std::pow(m.Ut, et);
    return cgsf * std::pow(m.a, ea) * cgs_to_physical(s.eL, s.eM, s.et);
  }
  double to_cgs = std::pow(m.UL, s.eL) * std::pow(m.UM, s.eM) * std::pow(m.Ut, s.et);
  if (const double t = attr("to_cgs", 0.0); t > 0) to_cgs = t;
  const double ea = attr("a_scaling", s.a_gadget);
  const double eh = attr("h_scaling", s.h_gadget);
  return to_cgs * std::pow(m.a, ea) * std::pow(hh, eh) * cgs_to_physical(s.eL, s.eM, s.et);
}

void finish_box_and_wrap(Dataset& d, const std::vector<double>& box_phys, const LoadOptions& opt) {
  Particles& p = d.particles;
  const Vec3 L = box_phys.size() == 3 ? Vec3{box_phys[0], box_phys[1], box_phys[2]}
                                      : Vec3{box_phys[0], box_phys[0], box_phys[0]};
  for (int c = 0; c < 3; ++c) {
    p.box.periodic[c] = opt.periodic ? *opt.periodic : L[c] > 0;
    p.box.length[c] = L[c] > 0 ? L[c] : 1.0;
  }
  if (!p.box.any_periodic()) {
    // Open box: the bounding box of the particles (positions unchanged).
    for (int c = 0; c < 3; ++c) {
      const auto& v = c == 0 ? p.x : c == 1 ? p.y : p.z;
      if (v.empty()) continue;
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      if (!(L[c] > 0)) p.box.length[c] = std::max(*hi - std::min(*lo, 0.0), 1e-300);
    }
    return;
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = p.box.wrap(p.x[i], 0);
    p.y[i] = p.box.wrap(p.y[i], 1);
    p.z[i] = p.box.wrap(p.z[i], 2);
  }
}

void fill_gas_derived(Dataset& d) {
  Particles& p = d.particles;
  const std::size_t ng = p.n_gas();
  if (!d.internal_energy.empty() && d.has_density)
    for (std::size_t i = 0; i < ng; ++i) {
      const double rho = p.gas.rho[i];
      p.gas.entropy[i] = rho > 0 ? eos::IdealGas{d.gamma}.entropy_from_u(d.internal_energy[i], rho) : 0.0;
    }
}

// The gas radiative datasets of any GADGET-layout file set where present (ours write them under
// their Header flags): the metal mass fraction (GFM_Metallicity, Metallicity, SWIFT's
// MetalMassFractions / SmoothedMetalMassFractions), the temperature, n_e / n_H.
void read_gas_radiative(const io::ParticleFileSet& fs, Dataset& d, const LoadOptions& opt) {
  if (d.n_gas() == 0) return;
  auto first_of = [&](std::initializer_list<const char*> names, std::vector<double>& out) {
    for (const char* cand : names)
      if (auto v = fs.read<double>(0, cand)) {
        if (opt.check_finite) check_finite_values(d.path, std::string("PartType0/") + cand, *v, 1);
        out = std::move(*v);
        return;
      }
  };
  first_of({"GFM_Metallicity", "Metallicity", "MetalMassFractions", "SmoothedMetalMassFractions"}, d.metallicity);
  first_of({"Temperatures", "Temperature"}, d.temperature_file);
  first_of({"ElectronAbundance"}, d.electron_abundance);
  first_of({"StarFormationRate", "StarFormationRates", "GFM_StarFormationRate"}, d.star_formation_rate);
}

// Star particles (PartType4) of GADGET-4 / SWIFT files: formation time (GADGET
// StellarFormationTime or GFM_StellarFormationTime: the scale factor in comoving runs, the time
// otherwise; SWIFT BirthScaleFactors, or BirthTimes in internal time units), initial mass
// (InitialMass, GFM_InitialMass, SWIFT InitialMasses; converted like Masses) and metal mass
// fraction (Metallicity, GFM_Metallicity, SWIFT MetalMassFractions /
// SmoothedMetalMassFractions). What a file lacks is NaN, with its has_star_* flag false.
void read_star_fields(const io::ParticleFileSet& fs, Dataset& d, const FileMeta& m, const LoadOptions& opt) {
  constexpr int kStar = static_cast<int>(PartType::Star);
  StarFields& st = d.particles.stars;
  const std::size_t n = d.particles.n_star();
  if (n == 0) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto first_of = [&](std::initializer_list<const char*> names, std::vector<double>& out) -> const char* {
    for (const char* cand : names)
      if (auto v = fs.read<double>(kStar, cand)) {
        if (opt.check_finite) check_finite_values(d.path, std::string("PartType4/") + cand, *v, 1);
        out = std::move(*v);
        return cand;
      }
    out.assign(n, nan);
    return nullptr;
  };
  const char* t = first_of({"StellarFormationTime", "GFM_StellarFormationTime", "BirthScaleFactors", "BirthTimes"},
                           st.formation_time);
  d.has_star_formation_time = t != nullptr;
  d.star_time_kind = t == nullptr ? "" : std::string_view(t) == "BirthTimes" ? "time"
                     : std::string_view(t) == "BirthScaleFactors" || m.comoving ? "scale factor" : "time";
  if (const char* mi = first_of({"InitialMass", "GFM_InitialMass", "InitialMasses"}, st.initial_mass)) {
    d.has_star_initial_mass = true;
    const FieldSpec& masses = *std::find_if(specs().begin(), specs().end(),
                                            [](const FieldSpec& f) { return std::string_view(f.key) == "Masses"; });
    double c = 1;
    if (!fs.with_dataset(kStar, mi, [&](const Group& obj) { c = conversion(&obj, masses, m); }))
      c = conversion(nullptr, masses, m);
    for (double& x : st.initial_mass) x *= c;
  }
  d.has_star_metallicity =
      first_of({"Metallicity", "GFM_Metallicity", "MetalMassFractions", "SmoothedMetalMassFractions"}, st.metallicity) != nullptr;
}

Dataset load_gadget_like(const std::string& path, bool swift, const LoadOptions& opt) {
  const io::ParticleFileSet fs(path);
  FileMeta m;
  Dataset d;
  {
    const File f = File::open_read(path);
    m = read_meta(fs, f, swift, opt);
  }
  d.gas_datasets = fs.datasets(0);
  d.path = path;
  d.format = swift ? "swift" : "gadget4";
  d.units = physical_units();
  d.cosmological = m.comoving;
  d.time = m.time;
  d.time_kind = !m.comoving ? "code time" : swift ? "cosmic time" : "scale factor";
  if (swift && m.comoving) d.cosmic_time_gyr = m.time * m.Ut / cgs::Gyr;  // SWIFT: age in internal units
  d.a = m.a;
  d.redshift = m.z;
  d.kernel_support_per_h = swift ? m.support_per_h : kGadgetSupportPerH;
  d.kernel_name = m.kernel_name;
  if (swift && !m.kernel_name.empty()) {
    if (m.kernel_name == "Wendland C2") d.kernel = kernels::KernelKind::WendlandC2;
    else if (m.kernel_name == "Wendland C4") d.kernel = kernels::KernelKind::WendlandC4;
    else d.kernel_exact = m.kernel_name == "Cubic spline (M4)";
  }
  d.gas = m.gas;
  d.hubble = m.h;
  d.has_hubble = m.has_h;
  d.omega_m = m.om;
  d.omega_lambda = m.ol;
  d.omega_b = m.ob;
  d.gamma = m.gamma ? *m.gamma : opt.gamma;
  if (!(d.gamma > 1) || !std::isfinite(d.gamma))
    throw InputError(path, "HydroScheme/Adiabatic index", "must be a finite number > 1");
  Particles& p = d.particles;
  std::array<std::size_t, kNumTypes> counts{};
  for (int k = 0; k < kNumTypes; ++k) counts[k] = m.total[k];
  p.resize(counts, Storage::Analysis);
  p.time = m.time;

  const double hh = m.comoving ? m.h : 1.0;
  bool have_pot = p.size() > 0, ids_given = true;
  for (int k = 0; k < kNumTypes; ++k) {
    const std::size_t n = counts[k], off = p.offset(k);
    if (n == 0) continue;
    const std::string gname = io::type_group(k);
    for (const FieldSpec& s : specs()) {
      if (s.gas_only && k != 0) continue;
      const std::string name = swift ? s.swift : s.gadget;
      const std::string key = s.key;
      std::optional<std::vector<double>> v;
      if (key == "Masses") {
        v = fs.masses(k);  // MassTable entries are in code mass units like a Masses dataset
      } else {
        v = fs.read<double>(k, name, s.ncomp);
        if (!v) {
          if (key == "Coordinates" || key == "Velocities")
            throw InputError(path, gname + "/" + name, "missing dataset (required) in a file of the set");
          if (key == "Potential") have_pot = false;
          continue;
        }
      }
      if (opt.check_finite) check_finite_values(path, gname + "/" + name, *v, s.ncomp);
      double c = 1;
      if (!fs.with_dataset(k, name, [&](const Group& obj) { c = conversion(&obj, s, m); }))
        c = conversion(nullptr, s, m);  // MassTable masses: the convention of a Masses dataset
      // Our h is half the kernel support (all our kernels have zeta = 2): h = H / 2.
      if (key == "SmoothingLength") c *= swift ? m.support_per_h / 2.0 : 1.0 / kGadgetSupportPerH;
      for (double& x : *v) x *= c;
      if (key == "Coordinates" || key == "Velocities") {
        auto& X = key == "Coordinates" ? p.x : p.vx;
        auto& Y = key == "Coordinates" ? p.y : p.vy;
        auto& Z = key == "Coordinates" ? p.z : p.vz;
        for (std::size_t i = 0; i < n; ++i) {
          X[off + i] = (*v)[3 * i];
          Y[off + i] = (*v)[3 * i + 1];
          Z[off + i] = (*v)[3 * i + 2];
        }
      } else if (key == "Masses") {
        std::copy(v->begin(), v->end(), p.mass.begin() + off);
      } else if (key == "Potential") {
        std::copy(v->begin(), v->end(), p.potential.begin() + off);
      } else if (key == "SmoothingLength") {
        std::copy(v->begin(), v->end(), p.gas.h.begin());
        d.has_h = true;
      } else if (key == "Density") {
        std::copy(v->begin(), v->end(), p.gas.rho.begin());
        d.has_density = true;
      } else if (key == "InternalEnergy") {
        d.internal_energy = std::move(*v);
      }
    }
    if (const auto id = fs.read<uint64_t>(k, "ParticleIDs"))
      std::copy(id->begin(), id->end(), p.id.begin() + off);
    else
      ids_given = false;
  }
  read_gas_radiative(fs, d, opt);
  read_star_fields(fs, d, m, opt);
  if (!ids_given)
    for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = i + 1;
  d.has_potential = have_pot;
  // Box: comoving code length -> physical kpc.
  std::vector<double> box = m.box;
  const double box_c = swift ? m.UL * m.a / cgs::kpc : m.UL * m.a / hh / cgs::kpc;
  for (double& b : box) b *= box_c;
  d.code_length = box_c;
  finish_box_and_wrap(d, box, opt);
  fill_gas_derived(d);
  return d;
}

Dataset load_isph(const std::string& path, const LoadOptions& opt) {
  SnapshotMeta meta;
  Dataset d;
  d.particles = read_snapshot(path, &meta, Storage::Analysis);
  {
    const File f = File::open_read(path);
    if (f.root().has("PartType0")) d.gas_datasets = io::list_links(f.root().open_group("PartType0"));
  }
  d.path = path;
  d.format = "isph";
  // The run's kernel (hydro.kernel of the used parameters, validated by the run schema).
  try {
    const Config cfg = Config::load_string(meta.used_parameters, path + ":/Parameters/used_parameters_toml", run_schema());
    d.kernel = kernels::kernel_from_name(cfg.get_string("hydro.kernel"));
    d.kernel_name = kernels::kernel_name(d.kernel);
  } catch (const std::exception&) {
    d.kernel_exact = false;  // no readable used parameters (e.g. ICs): M4 assumed
  }
  d.gamma = meta.gamma;
  d.time = meta.time;
  d.time_kind = meta.comoving ? "scale factor" : "code time";
  d.cosmological = meta.comoving;
  d.a = meta.comoving ? meta.time : 1.0;
  d.redshift = meta.comoving ? meta.redshift : 0.0;
  d.hubble = meta.hubble_param;
  d.has_hubble = meta.units.name != "dimensionless";
  d.omega_m = meta.omega0;
  d.omega_lambda = meta.omega_lambda;
  d.has_h = d.has_density = true;
  d.has_potential = true;
  Particles& p = d.particles;
  const std::size_t ng = p.n_gas();
  // Gas metallicity / n_e where the run wrote them (their Header flags); stars always carry theirs.
  read_gas_radiative(io::ParticleFileSet(path), d, opt);
  if (p.n_star() > 0) {
    d.has_star_formation_time = d.has_star_initial_mass = d.has_star_metallicity = true;
    d.star_time_kind = meta.comoving ? "scale factor" : "time";
  }
  // u from the entropy A in code units, before any conversion (physical u; rho comoving in
  // comoving runs).
  d.internal_energy.resize(ng);
  const eos::IdealGas gas{d.gamma};
  const double a = meta.comoving ? d.a : 1.0;
  for (std::size_t i = 0; i < ng; ++i) d.internal_energy[i] = gas.u_from_entropy(p.gas.entropy[i], p.gas.rho[i], a);
  if (meta.units.name == "dimensionless") {
    d.dimensionless = true;
    d.units = UnitSystem::dimensionless();
  } else {
    d.units = physical_units();
    const double a = d.a;
    const double L = meta.units.length_cm / cgs::kpc * a;
    const double M = meta.units.mass_g / cgs::Msun;
    // read_snapshot returns the integrator state: for comoving runs the canonical velocity
    // w = a^2 dx/dt, so v_pec = a dx/dt = w / a.
    const double V = meta.units.velocity_cm_s / cgs::km_s * (meta.comoving ? 1.0 / a : 1.0);
    const double U = std::pow(meta.units.velocity_cm_s / cgs::km_s, 2);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] *= L; p.y[i] *= L; p.z[i] *= L;
      p.vx[i] *= V; p.vy[i] *= V; p.vz[i] *= V;
      p.mass[i] *= M;
      p.potential[i] *= U / a;
    }
    for (double& m0 : p.stars.initial_mass) m0 *= M;
    for (std::size_t i = 0; i < ng; ++i) {
      p.gas.h[i] *= L;
      p.gas.rho[i] *= M / (L * L * L);
      d.internal_energy[i] *= U;
    }
    p.box.length *= L;
    d.code_length = L;
  }
  fill_gas_derived(d);
  return d;
}

}  // namespace

UnitSystem physical_units() {
  UnitSystem u;
  u.name = "physical";
  u.length_cm = cgs::kpc;
  u.mass_g = cgs::Msun;
  u.velocity_cm_s = cgs::km_s;
  u.hubble = 1;
  u.G = cgs::G * u.mass_g / (u.length_cm * u.velocity_cm_s * u.velocity_cm_s);
  return u;
}

std::string detect_format(const std::string& path) {
  const File f = File::open_read(path);
  const Group& r = f.root();
  if (r.has("ISPH")) return "isph";
  if (!r.has("Header")) throw InputError(path, "Header", "missing group: not a GADGET/SWIFT/ISPH snapshot");
  if (r.has("Units")) {
    const Group u = r.open_group("Units");
    if (u.has_attr("Unit length in cgs (U_L)")) return "swift";
  }
  return "gadget4";
}

// Age of the universe at the dataset's a from the header cosmology (flat LCDM through
// cosmology::Background; NaN where the header cosmology is not flat or h is unknown).
double age_gyr(const Dataset& d) {
  if (!d.has_hubble || !(d.hubble > 0) || !(d.a > 0)) return std::numeric_limits<double>::quiet_NaN();
  cosmology::Parameters cp;
  cp.omega_m = d.omega_m;
  cp.omega_lambda = d.omega_lambda;
  cp.omega_b = std::min(d.omega_b, d.omega_m);
  cp.hubble = d.hubble;
  try {
    cp.validate();
  } catch (const Error&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double H0_per_gyr = 100 * d.hubble * cgs::km_s / cgs::Mpc * cgs::Gyr;
  return cosmology::Background(cp, H0_per_gyr, {}).time_of(d.a);
}

// Each type in Morton order: trees over the gas then use the arrays in place (no coordinate
// copies) and neighbour searches touch nearby memory. Results are keyed by ParticleIDs.
void sort_along_morton_curve(Dataset& d) {
  Particles& p = d.particles;
  for (int k = 0; k < kNumTypes; ++k) {
    const std::size_t o = p.offset(k), n = p.count[k];
    if (n < 2) continue;
    const auto perm = tree::morton_order(p.x.data() + o, p.y.data() + o, p.z.data() + o, n, p.box);
    p.permute(o, perm);
    if (k != 0) continue;
    std::vector<double> tmp(n);
    for (auto* v : {&d.internal_energy, &d.metallicity, &d.temperature_file, &d.electron_abundance, &d.star_formation_rate}) {
      if (v->size() != n) continue;
      for (std::size_t i = 0; i < n; ++i) tmp[i] = (*v)[perm[i]];
      v->swap(tmp);
    }
  }
}

Dataset load_dataset(const std::string& path, const LoadOptions& opt) {
  h5::silence_errors();
  const std::string fmt = detect_format(path);
  Dataset d = fmt == "isph" ? load_isph(path, opt) : load_gadget_like(path, fmt == "swift", opt);
  // 1/a - 1 in floating point: SWIFT writes 2.2e-16 at a = 1.
  if (std::abs(d.redshift) < 1e-10) d.redshift = 0;
  d.cosmic_time_gyr = d.cosmological ? (d.cosmic_time_gyr > 0 ? d.cosmic_time_gyr : age_gyr(d))
                                     : std::numeric_limits<double>::quiet_NaN();
  if (opt.morton_order) sort_along_morton_curve(d);
  return d;
}

std::string Dataset::file_name_of(const std::string& field) const {
  if (format == "swift")
    for (const FieldSpec& s : specs())
      if (field == s.key) return s.swift;
  return field;
}

void Dataset::require(bool present, const std::string& field, const std::string& purpose,
                      const std::string& supplied_by) const {
  if (present) return;
  std::string have;
  for (const std::string& s : gas_datasets) have += (have.empty() ? "" : ", ") + s;
  std::string msg = path + ": PartType0/" + file_name_of(field) + " is required for " + purpose +
                    "; the snapshot has only " + (have.empty() ? std::string("no gas datasets") : have);
  if (!supplied_by.empty()) msg += " (" + supplied_by + ")";
  throw Error(msg);
}

namespace {

// Splits "12.5Mpc/h" into the number and the unit text ("" when none); Error naming the option.
std::pair<double, std::string> split_number(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double v = 0;
  const std::string t = [&] {
    const auto b = text.find_first_not_of(" \t"), e = text.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : text.substr(b, e - b + 1);
  }();
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    throw Error(option + ": expected a number with an optional unit (kpc, Mpc, ckpc, cMpc, optionally /h), got '" +
                text + "'");
  }
  std::string unit = t.substr(used);
  unit.erase(0, unit.find_first_not_of(" \t"));
  if (!std::isfinite(v)) throw Error(option + ": '" + text + "' is not finite");
  return {v, unit};
}

// Dataset length units per one `unit` ("" = the file's coordinate unit).
double unit_factor(const Dataset& d, const std::string& unit, const std::string& option, const std::string& text) {
  if (unit.empty()) return d.code_length;
  if (d.dimensionless)
    throw Error(option + ": '" + text + "' has a physical unit, but " + d.path +
                " is in dimensionless units; give the length as a plain number (code length)");
  std::string u = unit;
  bool per_h = false;
  if (u.size() > 2 && u.substr(u.size() - 2) == "/h") {
    per_h = true;
    u = u.substr(0, u.size() - 2);
  }
  double f = 0;
  if (u == "kpc") f = 1;
  else if (u == "Mpc") f = 1e3;
  else if (u == "ckpc") f = d.a;
  else if (u == "cMpc") f = 1e3 * d.a;
  else
    throw Error(option + ": unknown length unit '" + unit + "' in '" + text +
                "' (kpc, Mpc, ckpc, cMpc, optionally /h; a plain number is in the file's units, " + file_length_unit(d) + ")");
  if (per_h) {
    if (!d.has_hubble || !(d.hubble > 0))
      throw Error(option + ": '" + text + "' uses /h but " + d.path + " does not give the Hubble parameter h");
    f /= d.hubble;
  }
  return f;
}

}  // namespace

std::string file_length_unit(const Dataset& d) {
  if (d.dimensionless) return "code length";
  char b[160];
  std::snprintf(b, sizeof b, "1 = %.8g physical kpc", d.code_length);
  return b;
}

double parse_length(const Dataset& d, const std::string& text, const std::string& option) {
  const auto [v, unit] = split_number(text, option);
  return v * unit_factor(d, unit, option, text);
}

Vec3 parse_position(const Dataset& d, const std::string& text, const std::string& option) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto k = text.find(',', start);
    parts.push_back(text.substr(start, k == std::string::npos ? std::string::npos : k - start));
    if (k == std::string::npos) break;
    start = k + 1;
  }
  if (parts.size() != 3) throw Error(option + " expects three numbers x,y,z (one optional unit at the end); got '" + text + "'");
  const auto last = split_number(parts[2], option);
  const double f = unit_factor(d, last.second, option, text);
  Vec3 x;
  for (int c = 0; c < 3; ++c) {
    const auto [v, unit] = c == 2 ? last : split_number(parts[c], option);
    if (!unit.empty() && c < 2)
      throw Error(option + ": '" + text + "': give the unit once, after the last number (e.g. 1,2,3Mpc)");
    (c == 0 ? x.x : c == 1 ? x.y : x.z) = v * f;
  }
  return x;
}

double hubble_e(const Dataset& d) {
  if (d.omega_m + d.omega_lambda <= 0) {
    if (d.redshift != 0)
      throw Error(d.path + ": E(z) needs Omega_m and Omega_Lambda, which the snapshot does not give (z = " +
                  std::to_string(d.redshift) + ")");
    return 1.0;
  }
  return cosmology::expansion_rate(d.omega_m, d.omega_lambda, 1 / (1 + d.redshift));
}

double critical_density(const Dataset& d) {
  if (d.dimensionless)
    throw Error(d.path + ": rho_c(z) is undefined in dimensionless (G = 1) units; give r200 explicitly");
  if (!d.has_hubble || !(d.hubble > 0))
    throw Error(d.path + ": rho_c(z) needs the Hubble parameter h, which the snapshot does not give");
  const double H = 0.1 * d.hubble * hubble_e(d);  // km/s/kpc
  return 3 * H * H / (8 * std::numbers::pi * d.units.G);
}

}  // namespace isph::analysis
