#pragma once
// Radiative cooling from the Sutherland & Dopita (1993) collisional-ionisation-equilibrium tables
// (paper Sect. 2.4: Q_R = -Gamma_c(rho, T) / rho; Fig. 8: Gamma_c = n_e n_I Lambda(T)).
//
// Table files (<dir>/mzero.cie, m-30.cie ... m+05.cie; README.rst there): tab-separated rows
//   log T | ne nH nt | log Lambda_net | log Lambda_norm | log U | log taucool | P12 | rho24 | Ci | mubar
// with Lambda_norm = Lambda_net / (n_e n_t) in erg cm^3 s^-1 (n_t = total ion density) and
// taucool = N_r U / Lambda_net = (3/2) k T / Lambda_norm, N_r = n_e n_t / (n_e + n_t). We use
// Lambda_norm, so that
//   Gamma_c = n_e n_t Lambda_norm(T, Z)  [erg cm^-3 s^-1],   t_cool = (3/2) (n_e + n_t) k T / Gamma_c.
// Interpolation: linear in log Lambda_norm vs log T (0.05 dex grid). Below the first row
// (10^4 K; 10^4.1 K for m+05) there is no CIE cooling: Lambda = 0 below 10^4 K, and the m+05
// table is held at its first row between 10^4 and 10^4.1 K. Above 10^8.5 K: free-free,
// Lambda ∝ T^(1/2) from the last row (the README's advice).
// Metallicity: [Fe/H] = log10(Z / Z_sun) (Z mass fraction, Z_sun = 0.02 by default). Tables at
// [Fe/H] = -3, -2, -1.5, -1, -0.5, 0, +0.5: log Lambda interpolated linearly in [Fe/H]; between
// Z = 0 (mzero) and [Fe/H] = -3 linear in Z of Lambda. Z < 0 or NaN is an isph::Error naming the
// value. Above the top table (Z > z_max() = Z_sun 10^0.5, the m+05 file) Lambda is CLAMPED to the
// top table; within_table(Z) says whether Z needs the clamp, so the engine can count and log the
// clamped particles and the ICs reader can refuse such Z (policy: ICs above z_max() are an error,
// metallicity grown above it during a run is clamped and counted).
// Ionisation: the primordial table's n_e / n_e(fully ionised) (electron_fraction). The H/He
// composition is the code's X, not the tables' (their He/H differs from table to table), so the
// electron and ion abundances per hydrogen nucleus are (cooling.hpp)
//   x_e = n_e / n_H = (1 + (1 - X) / (2 X)) electron_fraction(T),  y_t = n_t / n_H = 1 + (1 - X) / (4 X).
#include <cstddef>
#include <string>
#include <vector>

namespace isph::physics {

struct CieTable {
  std::string file;
  double fe_h = 0;                 // [Fe/H]; -infinity for mzero
  std::vector<double> log_t;       // ascending
  std::vector<double> ne, nh, nt;  // table number densities (cm^-3)
  std::vector<double> log_lambda_net, log_lambda_norm, log_taucool;
  std::vector<double> ne_nh;       // ne / nH per row
  // Lambda_norm(T) (erg cm^3 s^-1) with the conventions above (0 below 10^4 K).
  double lambda_norm(double T) const;
  // log10 Lambda_norm at lt = log10 T >= 4 (held at the first row below it, free-free above the last).
  double log_lambda_norm_at(double lt) const;
};

// Reads one .cie file; throws isph::InputError (file, row, reason) on malformed rows.
CieTable read_cie_table(const std::string& path, double fe_h);

// How Lambda(T, Z) combines the tables for one Z: computed once per particle update
// (CoolingFunction::metal_weights) so that every Lambda evaluation of an implicit solve reuses it.
struct MetalWeights {
  enum class Mode { Primordial, LinearInZ, LogBetween, Top } mode = Mode::Primordial;
  std::size_t k = 0;  // LogBetween: tables k and k + 1; LinearInZ: mzero and table 0
  double w = 0;       // weight of the upper table
};

class CoolingFunction {
 public:
  // Reads mzero.cie and every m*.cie present in `dir` (mzero.cie is required).
  explicit CoolingFunction(const std::string& dir, double z_solar = 0.02);
  // Lambda_norm(T, Z) in erg cm^3 s^-1 (Z: metal mass fraction; 0 = primordial).
  // Throws isph::Error for Z < 0 or NaN (naming the value); clamps above z_max().
  double lambda_norm(double T, double Z = 0) const { return lambda_norm(T, metal_weights(Z)); }
  double lambda_norm(double T, const MetalWeights& mw) const;
  // The same from lt = log10(T) (the cooling solver has it from its T(u) solve).
  double lambda_norm_lt(double lt, const MetalWeights& mw) const;
  MetalWeights metal_weights(double Z) const;
  // Z inside the tables: 0 <= Z <= z_max() (Z = 0 only when no metal table was found).
  bool within_table(double Z) const;
  // The top table's metallicity, Z_sun 10^0.5 with all tables present (0 with mzero alone).
  double z_max() const;
  // Ionisation: n_e / n_e(fully ionised) from the primordial table (1 above ~10^5 K).
  double electron_fraction(double T) const;
  double electron_fraction_lt(double lt) const;  // from lt = log10(T)
  const CieTable& primordial() const { return zero_; }
  const std::vector<CieTable>& metal_tables() const { return metal_; }
  double z_solar() const { return z_solar_; }

 private:
  CieTable zero_;
  std::vector<CieTable> metal_;  // ascending [Fe/H]
  double z_solar_;
};

// Directory of the tables: `given` if not empty, else $ISPH_COOLING_DIR. No path is compiled in:
// throws isph::Error saying how to give one when neither is set.
std::string cooling_tables_dir(const std::string& given = {});

}  // namespace isph::physics
