#include "support/engine_runs.hpp"

#include <cmath>
#include <filesystem>

namespace isph::testsupport {

std::string test_output_dir(const std::string& name) {
  const std::string dir = std::string(ISPH_TEST_BINARY_DIR) + "/test-output/" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

Config run_config(const std::string& toml, const std::string& name,
                  std::vector<std::string> overrides) {
  overrides.push_back("output.dir=\"" + test_output_dir(name) + "\"");
  return Config::load_string(toml, name + ".toml", run_schema(), overrides);
}

double l1(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
  return a.empty() ? 0 : s / static_cast<double>(a.size());
}

}  // namespace isph::testsupport
