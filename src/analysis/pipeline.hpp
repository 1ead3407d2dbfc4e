#pragma once
// `isph analyze` as a library call (the Python bindings and batch drivers of later issues call
// this too): one command on one snapshot, outputs with provenance.
#include <string>

namespace isph::analysis {

struct AnalysisOptions {
  std::string snapshot, out, center;
  double r200 = 0;
  int threads = 0;
  // spectrum
  int grid = 128;
  double size = 0;
  std::string weight = "volume";
  std::string filter;  // spectrum of delta v / profiles' filter
  // filter
  std::string method = "th1";
  // structure
  double fraction = 0.1;
  int bins = 20;
  // power ratios
  double aperture = 0;
  // cluster
  std::string methods = "th1,tsc";
  bool static_potential = true;
};

// Runs `command` (spectrum | structure | filter | shocks | profiles | power-ratios | cluster) on
// o.snapshot and writes o.out (a file; a directory for "cluster"). Throws isph::Error on bad input.
void run_analysis(const std::string& command, const AnalysisOptions& o);

}  // namespace isph::analysis
