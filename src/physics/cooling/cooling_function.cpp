#include "physics/cooling/cooling_function.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace isph::physics {
namespace {

// Index k with x[k] <= v < x[k+1] (clamped to [0, n-2]).
std::size_t bracket(const std::vector<double>& x, double v) {
  const auto it = std::upper_bound(x.begin(), x.end(), v);
  std::size_t k = it == x.begin() ? 0 : static_cast<std::size_t>(it - x.begin()) - 1;
  return std::min(k, x.size() - 2);
}

double interp(const std::vector<double>& x, const std::vector<double>& y, double v) {
  const std::size_t k = bracket(x, v);
  const double t = (v - x[k]) / (x[k + 1] - x[k]);
  return y[k] + t * (y[k + 1] - y[k]);
}

}  // namespace

CieTable read_cie_table(const std::string& path, double fe_h) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open cooling table");
  CieTable t;
  t.file = path;
  t.fe_h = fe_h;
  std::string line;
  bool header = false;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!header) {
      if (line.rfind("log(T)", 0) == 0) header = true;
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ss(line);
    double v[12];
    int n = 0;
    while (n < 12 && ss >> v[n]) ++n;
    if (n != 12)
      throw InputError(path, "line " + std::to_string(lineno), "expected 12 numeric columns, read " + std::to_string(n));
    if (!t.log_t.empty() && !(v[0] > t.log_t.back()))
      throw InputError(path, "line " + std::to_string(lineno), "log(T) not increasing");
    t.log_t.push_back(v[0]);
    t.ne.push_back(v[1]);
    t.nh.push_back(v[2]);
    t.nt.push_back(v[3]);
    t.log_lambda_net.push_back(v[4]);
    t.log_lambda_norm.push_back(v[5]);
    t.log_taucool.push_back(v[7]);
    if (!(v[1] >= 0 && v[2] > 0 && v[3] > 0))
      throw InputError(path, "line " + std::to_string(lineno), "number densities ne, nH, nt must be ne >= 0, nH > 0, nt > 0");
    t.ne_nh.push_back(v[1] / v[2]);
  }
  if (!header) throw InputError(path, "", "no 'log(T)' header line: not a Sutherland & Dopita .cie table");
  if (t.log_t.size() < 2) throw InputError(path, "", "fewer than 2 table rows");
  return t;
}

double CieTable::log_lambda_norm_at(double lt) const {
  if (lt <= log_t.front()) return log_lambda_norm.front();
  if (lt >= log_t.back()) return log_lambda_norm.back() + 0.5 * (lt - log_t.back());
  return interp(log_t, log_lambda_norm, lt);
}

double CieTable::lambda_norm(double T) const {
  if (!(T > 0)) return 0.0;
  const double lt = std::log10(T);
  if (lt < 4.0) return 0.0;  // no CIE cooling below 10^4 K
  return std::pow(10.0, log_lambda_norm_at(lt));
}

CoolingFunction::CoolingFunction(const std::string& dir, double z_solar) : z_solar_(z_solar) {
  namespace fs = std::filesystem;
  if (!(z_solar > 0 && z_solar < 1))
    throw Error("cooling tables: the solar metallicity must lie in (0, 1), got " + std::to_string(z_solar));
  if (!fs::is_directory(dir))
    throw InputError(dir, "", "cooling-table directory does not exist (Sutherland & Dopita 1993 CIE tables)");
  const std::string zero = (fs::path(dir) / "mzero.cie").string();
  if (!fs::exists(zero))
    throw InputError(zero, "", "missing primordial cooling table (Sutherland & Dopita 1993 mzero.cie)");
  zero_ = read_cie_table(zero, -std::numeric_limits<double>::infinity());
  const std::pair<const char*, double> files[] = {{"m-30.cie", -3.0}, {"m-20.cie", -2.0}, {"m-15.cie", -1.5},
                                                  {"m-10.cie", -1.0}, {"m-05.cie", -0.5}, {"m-00.cie", 0.0},
                                                  {"m+05.cie", 0.5}};
  for (const auto& [name, feh] : files) {
    const std::string f = (fs::path(dir) / name).string();
    if (fs::exists(f)) metal_.push_back(read_cie_table(f, feh));
  }
}

MetalWeights CoolingFunction::metal_weights(double Z) const {
  if (std::isnan(Z) || Z < 0)
    throw Error("cooling: metallicity Z = " + std::to_string(Z) +
                " is not a mass fraction (negative or NaN); the cooling function needs 0 <= Z");
  MetalWeights mw;
  if (Z == 0 || metal_.empty()) return mw;  // primordial
  const double feh = std::log10(Z / z_solar_);
  if (feh <= metal_.front().fe_h) {  // linear in Z between primordial and the most metal-poor table
    mw.mode = MetalWeights::Mode::LinearInZ;
    mw.w = Z / (z_solar_ * std::pow(10.0, metal_.front().fe_h));
    return mw;
  }
  if (feh >= metal_.back().fe_h) {
    mw.mode = MetalWeights::Mode::Top;
    mw.k = metal_.size() - 1;
    return mw;
  }
  std::size_t k = 0;
  while (k + 2 < metal_.size() && metal_[k + 1].fe_h <= feh) ++k;
  mw.mode = MetalWeights::Mode::LogBetween;
  mw.k = k;
  mw.w = (feh - metal_[k].fe_h) / (metal_[k + 1].fe_h - metal_[k].fe_h);
  return mw;
}

double CoolingFunction::lambda_norm(double T, const MetalWeights& mw) const {
  if (!(T > 0)) return 0.0;
  return lambda_norm_lt(std::log10(T), mw);
}

double CoolingFunction::lambda_norm_lt(double lt, const MetalWeights& mw) const {
  if (!(lt >= 4.0)) return 0.0;  // no CIE cooling below 10^4 K
  switch (mw.mode) {
    case MetalWeights::Mode::Primordial: return std::pow(10.0, zero_.log_lambda_norm_at(lt));
    case MetalWeights::Mode::Top: return std::pow(10.0, metal_[mw.k].log_lambda_norm_at(lt));
    case MetalWeights::Mode::LinearInZ:
      return (1 - mw.w) * std::pow(10.0, zero_.log_lambda_norm_at(lt)) + mw.w * std::pow(10.0, metal_[0].log_lambda_norm_at(lt));
    case MetalWeights::Mode::LogBetween:
      return std::pow(10.0, (1 - mw.w) * metal_[mw.k].log_lambda_norm_at(lt) + mw.w * metal_[mw.k + 1].log_lambda_norm_at(lt));
  }
  return 0.0;
}

bool CoolingFunction::within_table(double Z) const {
  if (std::isnan(Z) || Z < 0) return false;
  return Z <= z_max() * (1 + 1e-12);
}

double CoolingFunction::z_max() const { return metal_.empty() ? 0.0 : z_solar_ * std::pow(10.0, metal_.back().fe_h); }

double CoolingFunction::electron_fraction(double T) const { return electron_fraction_lt(std::log10(std::max(T, 1e-300))); }

double CoolingFunction::electron_fraction_lt(double lt) const {
  return interp(zero_.log_t, zero_.ne_nh, std::clamp(lt, zero_.log_t.front(), zero_.log_t.back())) / zero_.ne_nh.back();
}

std::string cooling_tables_dir(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* e = std::getenv("ISPH_COOLING_DIR"); e && *e) return e;
  throw Error("no cooling tables given: pass --cooling-tables DIR or set ISPH_COOLING_DIR to the directory of the "
              "Sutherland & Dopita (1993) CIE tables (e.g. shared/data/cooling/sutherland-dopita-1993)");
}

}  // namespace isph::physics
