#pragma once
// Helpers for tests that run the whole engine: a run configuration from TOML text, a run to
// t_end, and radial / slab profiles of particle fields.
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/particles.hpp"

namespace isph::testsupport {

// A validated run configuration from TOML text plus overrides (output.dir is set to a fresh
// directory under the build tree named after `name`).
Config run_config(const std::string& toml, const std::string& name,
                  std::vector<std::string> overrides = {});
std::string test_output_dir(const std::string& name);

// L1 norm: mean over the selected values of |a_i - b_i|.
double l1(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace isph::testsupport
