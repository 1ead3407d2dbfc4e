#include "io/snapshot.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <regex>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/error.hpp"
#include "core/particle_fields.hpp"
#include "eos/eos.hpp"
#include "io/gadget_files.hpp"
#include "io/hdf5.hpp"

namespace isph {
namespace {

using h5::File;
using h5::Group;

// ---------------------------------------------------------------------------------------------
// Writing and reading iterate the particle field registry (core/particle_fields.hpp): every
// field with `snapshot` set is written and read back, so restarts are exact.
using Dims = FieldDims;
using FieldDef = ParticleField;

constexpr double kSupportPerH = 2.0;  // zeta of the M4 and Wendland kernels (support 2h)

const Dims kInternalEnergyDims{0, 0, 2, 0};

// GADGET-4 unit attributes: physical cgs = value * to_cgs * h^h_scaling * a^a_scaling, with
// to_cgs built from the h-free units (UnitLength_in_cm = code length * h, etc.).
void write_unit_attrs(const Group& g, const std::string& name, const Dims& d,
                      const SnapshotMeta& meta) {
  const Group o = g.open_object(name);
  const double gm = meta.gamma;
  const double l = d.l + d.entropy * (3 * gm - 3), m = d.m + d.entropy * (1 - gm),
               v = d.v + d.entropy * 2;
  const UnitSystem& u = meta.units;
  const double L = u.length_cm * u.hubble, M = u.mass_g * u.hubble, V = u.velocity_cm_s;
  // A = P / rho^gamma is the same number in comoving (P_c = A rho_c^gamma) and physical variables:
  // entropy-like fields take no a-power beyond d.a; d.a_gamma adds gamma * a_gamma (P_c = a^(3 gamma) P).
  const double a = meta.comoving ? d.a + d.a_gamma * gm : 0.0;
  o.write_attr<double>("a_scaling", a);
  o.write_attr<double>("h_scaling", u.hubble == 1 && u.name != "gadget" ? 0.0 : -(l + m));
  o.write_attr<double>("length_scaling", l);
  o.write_attr<double>("mass_scaling", m);
  o.write_attr<double>("velocity_scaling", v);
  o.write_attr<double>("to_cgs", std::pow(L, l) * std::pow(M, m) * std::pow(V, v));
}

// Comoving runs: the exact canonical velocities a^2 dx/dt (code units) beside GADGET's Velocities.
constexpr const char* kCanonicalVelocities = "ISPHCanonicalVelocities";

template <class T>
void write_field(const Group& g, const FieldDef& f, Particles& p, std::size_t off, std::size_t n,
                 const SnapshotMeta& meta) {
  std::vector<T> buf(n * f.ncomp);
  for (int c = 0; c < f.ncomp; ++c) {
    const auto& col = *static_cast<std::vector<T>*>(f.column(p, c));
    for (std::size_t i = 0; i < n; ++i) buf[i * f.ncomp + c] = col[off + i];
  }
  if constexpr (std::is_floating_point_v<T>)
    if (f.scale != 1)
      for (auto& b : buf) b *= f.scale;
  if constexpr (std::is_floating_point_v<T>) {
    if (meta.comoving && std::string_view(f.name) == "Velocities") {
      // Comoving runs hold the canonical momentum per mass w = a^2 dx/dt; the file gets GADGET's
      // u = w / a^(3/2) (= v_pec / sqrt(a), a_scaling 0.5), and w itself, exactly, for restarts.
      g.write_dataset<T>(kCanonicalVelocities, buf, f.ncomp);
      const double s = std::pow(meta.time, -1.5);
      for (auto& b : buf) b *= s;
    }
  }
  g.write_dataset<T>(f.name, buf, f.ncomp);
  // A star's formation time is the scale factor in comoving runs: dimensionless there.
  const bool scale_factor = meta.comoving && std::string_view(f.name) == "StellarFormationTime";
  write_unit_attrs(g, f.name, scale_factor ? Dims{} : f.dims, meta);
}

template <class T>
void read_field(const Group& g, const FieldDef& f, Particles& p, std::size_t off, std::size_t n) {
  if (static_cast<std::vector<T>*>(f.column(p, 0))->empty()) return;  // not allocated: not wanted
  // Restarts of comoving runs read the exact canonical velocities (see write_field).
  const bool canonical = std::string_view(f.name) == "Velocities" && g.has(kCanonicalVelocities);
  const std::vector<T> buf = g.read_dataset<T>(canonical ? kCanonicalVelocities : f.name, n, f.ncomp);
  for (int c = 0; c < f.ncomp; ++c) {
    auto& col = *static_cast<std::vector<T>*>(f.column(p, c));
    for (std::size_t i = 0; i < n; ++i) col[off + i] = buf[i * f.ncomp + c];
    if constexpr (std::is_floating_point_v<T>)
      if (f.scale != 1)
        for (std::size_t i = 0; i < n; ++i) col[off + i] /= f.scale;
  }
}

using io::type_group;

// Whether every component of a double field is 0 (the flagged radiative fields are doubles).
bool all_zero(const FieldDef& f, Particles& p) {
  if (f.kind != FieldKind::F64) return false;
  for (int c = 0; c < f.ncomp; ++c)
    for (double v : *static_cast<std::vector<double>*>(f.column(p, c)))
      if (v != 0) return false;
  return true;
}
using Header = io::GadgetHeader;
const auto read_header = io::read_gadget_header;

// ---------------------------------------------------------------------------------------------
// Validation of the particle data once read.
// v[off + i] is particle id_off + i of the storage (id_off = off for common fields, offset(k)
// for gas and star fields).
void check_finite(const std::string& file, const std::string& what, const std::vector<double>& v,
                  std::size_t off, std::size_t n, const Particles& p, const char* comp = nullptr,
                  std::size_t id_off = SIZE_MAX) {
  if (id_off == SIZE_MAX) id_off = off;
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[off + i]))
      throw InputError(file, what, std::string("particle ") + std::to_string(i) + " (ID " +
                                       std::to_string(p.id[id_off + i]) + ")" +
                                       (comp ? std::string(" component ") + comp : "") +
                                       " is " + std::to_string(v[off + i]) + " (NaN/Inf)");
}

// Every value of a per-particle dataset satisfies `ok` (which must also reject NaN), else an
// InputError naming the dataset, the particle and `rule`.
template <class Ok>
void check_values(const std::string& file, const std::string& what, const std::vector<double>& v,
                  const Particles& p, std::size_t id_off, Ok&& ok, const std::string& rule) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!ok(v[i]))
      throw InputError(file, what, "particle " + std::to_string(i) + " (ID " + std::to_string(p.id[id_off + i]) +
                                       ") has " + std::to_string(v[i]) + " (must be " + rule + ")");
}
bool is_metal_fraction(double z) { return std::isfinite(z) && z >= 0 && z < 1; }
bool is_positive_mass(double m) { return std::isfinite(m) && m > 0; }

// An optional dataset of type k of a file set: nullopt when no file has it; InputError when only
// some files holding type-k particles have it (mixing would leave part of the values unset).
std::optional<std::vector<double>> optional_dataset(const io::ParticleFileSet& fs, int k, const std::string& name) {
  if (auto v = fs.read<double>(k, name)) return v;
  for (const std::string& fname : fs.files()) {
    const File f = File::open_read(fname);
    if (f.root().has(type_group(k)) && f.root().open_group(type_group(k)).has(name))
      throw InputError(fs.path(), type_group(k) + "/" + name, "present in some files of the set only");
  }
  return std::nullopt;
}

void validate(const std::string& file, const Particles& p, bool check_h) {
  static const char* axis[3] = {"x", "y", "z"};
  for (int k = 0; k < kNumTypes; ++k) {
    const std::size_t off = p.offset(k), n = p.count[k];
    if (n == 0) continue;
    const std::string g = type_group(k) + "/";
    for (int c = 0; c < 3; ++c) {
      const auto& x = c == 0 ? p.x : c == 1 ? p.y : p.z;
      check_finite(file, g + "Coordinates", x, off, n, p, axis[c]);
      check_finite(file, g + "Velocities", c == 0 ? p.vx : c == 1 ? p.vy : p.vz, off, n, p, axis[c]);
      if (!p.box.periodic[c]) continue;
      const double L = p.box.length[c];
      for (std::size_t i = 0; i < n; ++i)
        if (!(x[off + i] >= 0 && x[off + i] < L))
          throw InputError(file, g + "Coordinates",
                           "particle " + std::to_string(i) + " (ID " + std::to_string(p.id[off + i]) +
                               ") has " + axis[c] + " = " + std::to_string(x[off + i]) +
                               ", outside the periodic box [0, " + std::to_string(L) + ")");
    }
    for (std::size_t i = 0; i < n; ++i)
      if (!(p.mass[off + i] > 0) || !std::isfinite(p.mass[off + i]))
        throw InputError(file, g + "Masses",
                         "particle " + std::to_string(i) + " (ID " + std::to_string(p.id[off + i]) +
                             ") has mass " + std::to_string(p.mass[off + i]) + " (must be > 0 and finite)");
  }
  if (check_h)
    for (std::size_t i = 0; i < p.n_gas(); ++i)
      if (!(p.gas.h[i] > 0) || !std::isfinite(p.gas.h[i]))
        throw InputError(file, "PartType0/SmoothingLength",
                         "particle " + std::to_string(i) + " (ID " + std::to_string(p.id[i]) +
                             ") has h = " + std::to_string(p.gas.h[i]) + " (must be > 0 and finite)");
  std::vector<std::pair<uint64_t, std::size_t>> ids(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) ids[i] = {p.id[i], i};
  std::sort(ids.begin(), ids.end());
  for (std::size_t i = 1; i < ids.size(); ++i)
    if (ids[i].first == ids[i - 1].first) {
      int k = 0;
      while (k + 1 < kNumTypes && ids[i].second >= p.offset(k + 1)) ++k;
      throw InputError(file, type_group(k) + "/ParticleIDs",
                       "duplicate particle ID " + std::to_string(ids[i].first) +
                           " (particles " + std::to_string(ids[i - 1].second) + " and " +
                           std::to_string(ids[i].second) + " in storage order)");
    }
}

void apply_box(const std::string& file, const Header& hd, const ReadOptions& opt, Box& box) {
  for (int c = 0; c < 3; ++c) {
    const double bs = hd.box_size.size() == 3 ? hd.box_size[c] : hd.box_size[0];
    if (bs > 0) box.length[c] = bs;
    box.periodic[c] = bs > 0;
  }
  if (opt.box_size) box.length = *opt.box_size;
  if (opt.periodic) box.periodic = {*opt.periodic, *opt.periodic, *opt.periodic};
  for (int c = 0; c < 3; ++c) {
    const double bs = hd.box_size.size() == 3 ? hd.box_size[c] : hd.box_size[0];
    if (box.periodic[c] && !(bs > 0) && !opt.box_size)
      throw InputError(file, "Header/BoxSize",
                       "a periodic box was requested but BoxSize is 0 and no box size was given");
    if (!(box.length[c] > 0) || !std::isfinite(box.length[c]))
      throw InputError(file, "Header/BoxSize", "box lengths must be positive and finite");
  }
}

}  // namespace

bool SnapshotMeta::header_flag(std::string_view name) const {
  if (name == "Flag_Cooling") return flag_cooling;
  if (name == "Flag_Sfr") return flag_sfr;
  if (name == "Flag_Metals") return flag_metals;
  if (name == "Flag_Feedback") return flag_feedback;
  return false;
}

// =============================================================================================
void write_snapshot(const std::string& path, const Particles& pc, const SnapshotMeta& meta) {
  Particles& p = const_cast<Particles&>(pc);  // the table's accessors are non-const; only read
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  if (const auto dir = std::filesystem::path(path).parent_path(); !dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);  // `--out out/box/ics.hdf5` on a fresh checkout
    if (ec) throw InputError(path, "", "cannot create the directory " + dir.string() + ": " + ec.message());
  }
  try {
    File f = File::create(tmp);
    const Group& root = f.root();

    const Group h = root.create_group("Header");
    std::array<uint64_t, kNumTypes> counts{};
    for (int k = 0; k < kNumTypes; ++k) counts[k] = p.count[k];
    const std::array<uint32_t, kNumTypes> zeros32{};
    const std::array<double, kNumTypes> zerosd{};
    h.write_attr_array<uint64_t>("NumPart_ThisFile", counts);
    h.write_attr_array<uint64_t>("NumPart_Total", counts);
    h.write_attr_array<uint32_t>("NumPart_Total_HighWord", zeros32);
    h.write_attr_array<double>("MassTable", zerosd);
    h.write_attr<double>("Time", meta.time);
    h.write_attr<double>("Redshift", meta.redshift);
    // BoxSize is a scalar, as GADGET-4 writes it and yt requires (yt 4.1.4 fails on a
    // 3-vector): the largest periodic side. Rectangular or partly periodic boxes are given
    // exactly by BoxSize_xyz (side per dimension, 0 where open), which our readers prefer.
    const Box& b = p.box;
    double bmax = 0;
    std::array<double, 3> lxyz{};
    for (int c = 0; c < 3; ++c) {
      lxyz[c] = b.periodic[c] ? b.length[c] : 0.0;
      bmax = std::max(bmax, lxyz[c]);
    }
    h.write_attr<double>("BoxSize", bmax);
    const bool cubic = b.periodic[0] && b.periodic[1] && b.periodic[2] && b.length[0] == b.length[1] &&
                       b.length[1] == b.length[2];
    if (!cubic && b.any_periodic()) h.write_attr_array<double>("BoxSize_xyz", lxyz);
    h.write_attr<int32_t>("NumFilesPerSnapshot", 1);
    h.write_attr<double>("Omega0", meta.omega0);
    h.write_attr<double>("OmegaLambda", meta.omega_lambda);
    h.write_attr<double>("HubbleParam", meta.hubble_param);
    for (const char* flag : {"Flag_Sfr", "Flag_Cooling", "Flag_Metals", "Flag_Feedback"})
      h.write_attr<int32_t>(flag, meta.header_flag(flag) ? 1 : 0);
    h.write_attr<int32_t>("Flag_StellarAge", p.n_star() > 0 ? 1 : 0);
    h.write_attr<int32_t>("Flag_DoublePrecision", 1);
    // SWIFT's ICs reader (single_io.c, read_ic_single) requires Flag_Entropy_ICs (0: the gas
    // carries InternalEnergy, not entropy) besides BoxSize and NumPart_Total(_HighWord), checks
    // Dimension when present, and converts from the "Units" group (h-free cgs units; the h
    // factors are removed by SWIFT's InitialConditions:cleanup_h_factors, GADGET's sqrt(a) of
    // the velocities by cleanup_velocity_factors). It reads SmoothingLength as its h (ours is the
    // support 2h: a first guess that SWIFT's density loop replaces).
    const std::array<int32_t, kNumTypes> no_entropy{};
    h.write_attr_array<int32_t>("Flag_Entropy_ICs", no_entropy);
    h.write_attr<int32_t>("Dimension", 3);
    h.write_attr_string("Code", kCodeVersion);
    for (const auto& [name, v] : meta.extra_header) h.write_attr_array<double>(name, v);

    const UnitSystem& u = meta.units;
    {
      // SWIFT's unit system of the file (h-free cgs, as GADGET-4's Parameters below).
      const Group un = root.create_group("Units");
      un.write_attr<double>("Unit length in cgs (U_L)", u.length_cm * u.hubble);
      un.write_attr<double>("Unit mass in cgs (U_M)", u.mass_g * u.hubble);
      un.write_attr<double>("Unit time in cgs (U_t)", u.length_cm * u.hubble / u.velocity_cm_s);
      un.write_attr<double>("Unit current in cgs (U_I)", 1.0);
      un.write_attr<double>("Unit temperature in cgs (U_T)", 1.0);
    }
    // GADGET-4 keeps the unit system in "Parameters" (h-free: lengths are UnitLength_in_cm / h).
    const Group par = root.create_group("Parameters");
    par.write_attr<double>("UnitLength_in_cm", u.length_cm * u.hubble);
    par.write_attr<double>("UnitMass_in_g", u.mass_g * u.hubble);
    par.write_attr<double>("UnitVelocity_in_cm_per_s", u.velocity_cm_s);
    par.write_attr<int32_t>("ComovingIntegrationOn", meta.comoving ? 1 : 0);
    par.write_attr<double>("HubbleParam", meta.hubble_param);
    par.write_attr<double>("Omega0", meta.omega0);
    par.write_attr<double>("OmegaLambda", meta.omega_lambda);
    // Attributes live in the object header (64 KiB limit): long text goes to a uint8 dataset.
    if (meta.used_parameters.size() < 32768) {
      par.write_attr_string("used_parameters_toml", meta.used_parameters);
    } else {
      const auto* c = reinterpret_cast<const uint8_t*>(meta.used_parameters.data());
      par.write_dataset<uint8_t>("used_parameters_toml", {c, meta.used_parameters.size()});
    }

    const Group is = root.create_group("ISPH");
    is.write_attr_string("code_version", kCodeVersion);
    is.write_attr<int64_t>("step", meta.step);
    is.write_attr<int64_t>("last_reorder_step", meta.last_reorder_step);
    is.write_attr<int64_t>("ti_current", meta.ti_current);
    is.write_attr<double>("dt_max", meta.dt_max);
    is.write_attr<int32_t>("max_bins", meta.max_bins);
    is.write_attr<double>("t_begin", meta.t_begin);
    is.write_attr<int32_t>("comoving", meta.comoving ? 1 : 0);
    is.write_attr<double>("gamma", meta.gamma);
    is.write_attr<double>("particles_time", p.time);
    is.write_attr<uint64_t>("next_particle_id", p.next_id);
    is.write_attr<double>("radiated_energy", meta.radiated_energy);
    is.write_attr<double>("feedback_energy", meta.feedback_energy);
    is.write_attr<double>("metals_produced", meta.metals_produced);
    is.write_attr<double>("stellar_mass_formed", meta.stellar_mass_formed);
    is.write_attr<double>("stars_formed", meta.stars_formed);
    is.write_attr<double>("thermal_to_stars", meta.thermal_to_stars);
    is.write_attr_string("unit_system", u.name);
    is.write_attr<double>("unit_length_cm", u.length_cm);
    is.write_attr<double>("unit_mass_g", u.mass_g);
    is.write_attr<double>("unit_velocity_cm_s", u.velocity_cm_s);
    is.write_attr<double>("unit_hubble", u.hubble);
    is.write_attr<double>("unit_G", u.G);
    const std::array<int32_t, 3> per{b.periodic[0], b.periodic[1], b.periodic[2]};
    const std::array<double, 3> len{b.length[0], b.length[1], b.length[2]};
    is.write_attr_array<int32_t>("periodic", per);
    is.write_attr_array<double>("box_length", len);

    for (int k = 0; k < kNumTypes; ++k) {
      const std::size_t n = p.count[k];
      if (n == 0) continue;
      const Group g = root.create_group(type_group(k));
      for (const FieldDef& fd : particle_fields()) {
        if (!field_in_type(fd, k) || !fd.snapshot) continue;
        // A flagged field without its flag only when it holds something (restarts stay exact).
        if (fd.header_flag && !meta.header_flag(fd.header_flag) && all_zero(fd, p)) continue;
        const std::size_t o = field_index_of_type(fd, p, k);
        dispatch_kind(fd.kind, [&](auto tag) { write_field<decltype(tag)>(g, fd, p, o, n, meta); });
      }
      if (k == 0) {
        // GADGET convention: the physical u = A rho^(gamma-1) / (gamma-1) with rho = rho_c / a^3
        // in comoving runs (a_scaling 0).
        std::vector<double> u_int(n);
        const eos::IdealGas gas{meta.gamma};
        const double a = meta.comoving ? meta.time : 1.0;
        for (std::size_t i = 0; i < n; ++i) u_int[i] = gas.u_from_entropy(p.gas.entropy[i], p.gas.rho[i], a);
        g.write_dataset<double>("InternalEnergy", u_int);
        write_unit_attrs(g, "InternalEnergy", kInternalEnergyDims, meta);
      }
    }
    f.close();
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw InputError(path, "", "cannot rename " + tmp + " onto it: " + ec.message());
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

// =============================================================================================
Particles read_snapshot(const std::string& path, SnapshotMeta* meta_out, Storage storage) {
  const File f = File::open_read(path);
  const Header hd = read_header(f);
  if (hd.num_files != 1)
    throw InputError(path, "Header/NumFilesPerSnapshot", "restart snapshots must be single files");
  if (!f.root().has("ISPH"))
    throw InputError(path, "ISPH", "missing group: not an ISPH snapshot (use ics.file for other codes' files)");
  const Group is = f.root().open_group("ISPH");
  SnapshotMeta meta;
  meta.time = hd.time;
  meta.redshift = hd.redshift;
  meta.omega0 = hd.omega0;
  meta.omega_lambda = hd.omega_lambda;
  meta.hubble_param = hd.hubble_param;
  meta.step = is.read_attr<int64_t>("step");
  meta.last_reorder_step = is.has_attr("last_reorder_step") ? is.read_attr<int64_t>("last_reorder_step") : meta.step;
  meta.ti_current = is.read_attr<int64_t>("ti_current");
  meta.dt_max = is.read_attr<double>("dt_max");
  meta.max_bins = is.read_attr<int32_t>("max_bins");
  meta.t_begin = is.read_attr<double>("t_begin");
  meta.comoving = is.read_attr<int32_t>("comoving") != 0;
  meta.gamma = is.read_attr<double>("gamma");
  meta.units.name = is.read_attr_string("unit_system");
  meta.units.length_cm = is.read_attr<double>("unit_length_cm");
  meta.units.mass_g = is.read_attr<double>("unit_mass_g");
  meta.units.velocity_cm_s = is.read_attr<double>("unit_velocity_cm_s");
  meta.units.hubble = is.read_attr<double>("unit_hubble");
  meta.units.G = is.read_attr<double>("unit_G");
  {
    const Group hg = f.root().open_group("Header");
    auto flag = [&](const char* name) { return hg.has_attr(name) && hg.read_attr<int32_t>(name) != 0; };
    meta.flag_cooling = flag("Flag_Cooling");
    meta.flag_sfr = flag("Flag_Sfr");
    meta.flag_metals = flag("Flag_Metals");
    meta.flag_feedback = flag("Flag_Feedback");
  }
  const Group par = f.root().open_group("Parameters");
  if (par.has_attr("used_parameters_toml")) {
    meta.used_parameters = par.read_attr_string("used_parameters_toml");
  } else {
    const auto bytes = par.read_dataset<uint8_t>("used_parameters_toml", SIZE_MAX);
    meta.used_parameters.assign(bytes.begin(), bytes.end());
  }

  Particles p;
  std::array<std::size_t, kNumTypes> counts{};
  for (int k = 0; k < kNumTypes; ++k) counts[k] = hd.this_file[k];
  p.resize(counts, storage);
  p.time = is.read_attr<double>("particles_time");
  if (is.has_attr("next_particle_id")) p.next_id = is.read_attr<uint64_t>("next_particle_id");
  auto budget = [&](const char* name, double& v) {
    if (is.has_attr(name)) v = is.read_attr<double>(name);
  };
  budget("radiated_energy", meta.radiated_energy);
  budget("feedback_energy", meta.feedback_energy);
  budget("metals_produced", meta.metals_produced);
  budget("stellar_mass_formed", meta.stellar_mass_formed);
  budget("stars_formed", meta.stars_formed);
  budget("thermal_to_stars", meta.thermal_to_stars);
  const auto per = is.read_attr_array<int32_t>("periodic");
  const auto len = is.read_attr_array<double>("box_length");
  if (per.size() != 3 || len.size() != 3) is.fail("attribute periodic", "periodic/box_length must have 3 entries");
  for (int c = 0; c < 3; ++c) {
    p.box.periodic[c] = per[c] != 0;
    p.box.length[c] = len[c];
  }
  for (int k = 0; k < kNumTypes; ++k) {
    const std::size_t n = counts[k], off = p.offset(k);
    if (n == 0) continue;
    const Group g = f.root().open_group(type_group(k));
    for (const FieldDef& fd : particle_fields()) {
      if (!field_in_type(fd, k) || !fd.snapshot) continue;
      if (fd.header_flag && !g.has(fd.name)) continue;  // not written (all 0): stays 0
      const std::size_t o = field_index_of_type(fd, p, k);
      dispatch_kind(fd.kind, [&](auto tag) { read_field<decltype(tag)>(g, fd, p, o, n); });
      if (fd.kind == FieldKind::F64 && !static_cast<std::vector<double>*>(fd.column(p, 0))->empty())
        for (int c = 0; c < fd.ncomp; ++c)
          check_finite(path, g.child_path(fd.name).substr(1),
                       *static_cast<std::vector<double>*>(fd.column(p, c)), o, n, p, nullptr, off);
    }
  }
  if (storage == Storage::Simulation) {
    p.gas.vpx.assign(p.vx.begin(), p.vx.begin() + p.n_gas());
    p.gas.vpy.assign(p.vy.begin(), p.vy.begin() + p.n_gas());
    p.gas.vpz.assign(p.vz.begin(), p.vz.begin() + p.n_gas());
    p.gas.entropy_pred = p.gas.entropy;
  }
  validate(path, p, true);
  if (p.next_id != 0)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] >= p.next_id)
        throw InputError(path, "ISPH/next_particle_id",
                         std::to_string(p.next_id) + " is not above the particle ID " + std::to_string(p.id[i]) +
                             " (new star IDs would repeat it)");
  if (meta_out) *meta_out = std::move(meta);
  return p;
}

// =============================================================================================
InitialConditions read_initial_conditions(const std::string& path, const ReadOptions& opt) {
  Header hd;
  {
    const File f = File::open_read(path);
    hd = read_header(f);
  }
  for (int k : {3, 5})
    if (hd.total[k] != 0)
      throw InputError(path, type_group(k),
                       std::to_string(hd.total[k]) + " particles of type " + std::to_string(k) +
                           ": ISPH has no particle type " + std::to_string(k) + " (only 0 gas, 1 DM, 2 boundary, 4 stars)");
  const io::ParticleFileSet fs(path);
  InitialConditions ics;
  Particles& p = ics.particles;
  std::array<std::size_t, kNumTypes> counts{};
  for (int k = 0; k < kNumTypes; ++k) counts[k] = hd.total[k];
  p.resize(counts);
  ics.internal_energy.assign(counts[0], 0.0);
  p.time = hd.time;
  apply_box(path, hd, opt, p.box);

  bool ids_given = true;
  for (int k = 0; k < kNumTypes; ++k) {
    const std::size_t n = counts[k], off = p.offset(k);
    if (n == 0) continue;
    const std::string gname = type_group(k);
    for (const char* name : {"Coordinates", "Velocities"}) {
      const auto v = fs.read<double>(k, name, 3);
      if (!v) throw InputError(path, gname + "/" + name, "missing dataset (required) in a file of the set");
      const bool pos = name[0] == 'C';
      auto& X = pos ? p.x : p.vx;
      auto& Y = pos ? p.y : p.vy;
      auto& Z = pos ? p.z : p.vz;
      for (std::size_t i = 0; i < n; ++i) {
        X[off + i] = (*v)[3 * i]; Y[off + i] = (*v)[3 * i + 1]; Z[off + i] = (*v)[3 * i + 2];
      }
    }
    const auto m = fs.masses(k);
    std::copy(m.begin(), m.end(), p.mass.begin() + off);
    if (const auto id = fs.read<uint64_t>(k, "ParticleIDs"))
      std::copy(id->begin(), id->end(), p.id.begin() + off);
    else
      ids_given = false;
    if (k != 0) continue;
    const auto u = fs.read<double>(0, "InternalEnergy");
    if (!u) throw InputError(path, "PartType0/InternalEnergy", "missing dataset (required for gas ICs) in a file of the set");
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite((*u)[i]) || (*u)[i] < 0)
        throw InputError(path, "PartType0/InternalEnergy",
                         "particle " + std::to_string(i) + " has u = " + std::to_string((*u)[i]) +
                             " (must be >= 0 and finite)");
      ics.internal_energy[i] = (*u)[i];
    }
    // GADGET convention: SmoothingLength is the kernel support radius; our h is half of it (a
    // first guess). All files of the set must have it, or none (as every optional dataset).
    if (const auto h = optional_dataset(fs, 0, "SmoothingLength")) {
      for (std::size_t i = 0; i < n; ++i) p.gas.h[i] = (*h)[i] / kSupportPerH;
      ics.has_smoothing_length = true;
    }
    // Density (optional): the starting density of hydro.continuity_initial_density = "ics".
    // ICs writers often fill it with zeros: all zeros reads as absent.
    const auto rho = optional_dataset(fs, 0, "Density");
    if (rho && std::any_of(rho->begin(), rho->end(), [](double r) { return r != 0.0; })) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite((*rho)[i]) || (*rho)[i] <= 0)
          throw InputError(path, "PartType0/Density",
                           "particle " + std::to_string(i) + " has rho = " + std::to_string((*rho)[i]) +
                               " (must be > 0 and finite)");
        p.gas.rho[i] = (*rho)[i];
      }
      ics.has_density = true;
    }
  }
  if (!ids_given)  // sequential IDs when any file lacks them (mixing would risk duplicates)
    for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = i + 1;
  // Optional radiative fields of gas and stars (issue 10), validated where the IDs are known.
  constexpr int kStar = static_cast<int>(PartType::Star);
  const std::string zrule = "finite, 0 <= Z < 1";
  const double t_now = hd.time;
  if (counts[0] > 0) {
    if (auto z = optional_dataset(fs, 0, "Metallicity")) {
      check_values(path, "PartType0/Metallicity", *z, p, 0, is_metal_fraction, zrule);
      p.gas.metallicity = std::move(*z);
      ics.has_metallicity = true;
    }
    if (auto m0 = optional_dataset(fs, 0, "InitialMass")) {
      check_values(path, "PartType0/InitialMass", *m0, p, 0, is_positive_mass, "finite, > 0");
      p.gas.initial_mass = std::move(*m0);
    }
  }
  if (counts[kStar] > 0) {
    const std::size_t o4 = p.offset(kStar);
    if (auto t = optional_dataset(fs, kStar, "StellarFormationTime")) {
      check_values(path, "PartType4/StellarFormationTime", *t, p, o4,
                   [&](double v) { return std::isfinite(v) && v <= t_now; },
                   "finite, <= the Header Time " + std::to_string(t_now));
      p.stars.formation_time = std::move(*t);
    }
    if (auto m0 = optional_dataset(fs, kStar, "InitialMass")) {
      check_values(path, "PartType4/InitialMass", *m0, p, o4, is_positive_mass, "finite, > 0");
      p.stars.initial_mass = std::move(*m0);
    }
    if (auto z = optional_dataset(fs, kStar, "Metallicity")) {
      check_values(path, "PartType4/Metallicity", *z, p, o4, is_metal_fraction, zrule);
      p.stars.metallicity = std::move(*z);
    }
  }
  p.set_missing_initial_masses();
  validate(path, p, ics.has_smoothing_length);
  ics.description = path;
  return ics;
}

}  // namespace isph
