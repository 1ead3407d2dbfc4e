#pragma once
// `isph analyze` as a library call (the Python bindings and batch drivers of later issues call
// this too): one command on one snapshot, outputs with provenance.
#include <string>

namespace isph::analysis {

struct AnalysisOptions {
  // Lengths (center, r200, size, aperture) are text parsed against the snapshot by
  // analysis::parse_length / parse_position: a plain number is in the file's own coordinate
  // units, or a number with a unit (500kpc, 0.5Mpc/h, 2cMpc/h). Empty: not given.
  std::string snapshot, out, center, r200;
  // Gas density and smoothing lengths used by every command: "file" (the snapshot's Density and
  // SmoothingLength where it has both, else recomputed) or "recompute" (SPH summation with our
  // kernel and 32 neighbours for all gas). The thermodynamic variable is always the file's u.
  std::string density = "file";
  int threads = 0;
  // Directory of the Sutherland & Dopita (1993) tables (cooling-rate columns, power ratios' X-ray
  // emission). Empty: $ISPH_COOLING_DIR; neither: those outputs are NaN / an error saying so.
  std::string cooling_tables;
  // Metal mass fraction of the cooling function for snapshots without gas metallicity (0 =
  // primordial); the file's per-particle Z otherwise (derived_fields.hpp).
  double metallicity = 0;
  // Cold gas: T below this (K) or star-forming (core_summary.hpp); not part of S0's hot gas.
  double cold_temperature = 1e5;
  // spectrum
  int grid = 128;
  std::string size;
  std::string weight = "volume";
  std::string filter;  // spectrum of delta v / profiles' filter
  // filter
  std::string method = "th1";
  // structure
  double fraction = 0.1;
  int bins = 20;
  // power ratios
  std::string aperture;
  // cluster
  std::string methods = "th1,tsc";
  bool static_potential = true;
};

// Runs `command` (spectrum | structure | filter | shocks | profiles | power-ratios | summary | cluster) on
// o.snapshot and writes o.out (a file; a directory for "cluster"). Throws isph::Error on bad input.
void run_analysis(const std::string& command, const AnalysisOptions& o);

}  // namespace isph::analysis
