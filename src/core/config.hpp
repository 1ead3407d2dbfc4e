#pragma once
// Validated run configuration. A TOML file (plus command-line --set overrides) is checked against
// one schema (parameters.cpp): unknown keys, wrong types, out-of-range values and missing
// required keys are ConfigErrors naming file, key and reason. Modules read the result into their
// own parameter structs; nothing is global.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/vec3.hpp"

namespace isph {

enum class ParamType { Bool, Int, Float, String, Vec3, FloatOrVec3 };

using ParamValue = std::variant<bool, int64_t, double, std::string, Vec3>;

struct ParamSpec {
  std::string key;  // dotted path, e.g. "hydro.neighbours"
  ParamType type;
  std::optional<ParamValue> default_value;  // none: required (unless `optional`)
  bool optional = false;                    // may be absent without default
  std::optional<double> min, max;           // inclusive numeric range (per component for Vec3)
  bool min_exclusive = false;
  std::vector<std::string> choices;         // allowed strings
  std::string help;
};

// A schema entry with a default value (none: required) and an optional numeric range (the common
// case of the tools' own schemas: `isph ics cluster`, `isph ics box`, `isph zoom`).
ParamSpec param_spec(std::string key, ParamType t, std::optional<ParamValue> v, std::string help, std::optional<double> lo = {},
                     std::optional<double> hi = {}, bool lo_exclusive = false);

class Schema {
 public:
  Schema& add(ParamSpec spec);
  const ParamSpec* find(const std::string& key) const;
  const std::vector<ParamSpec>& specs() const { return specs_; }
  // Key prefixes (tables) that exist in the schema, e.g. "ics", "ics.sod".
  bool is_table(const std::string& prefix) const;

 private:
  std::vector<ParamSpec> specs_;
};

class Config {
 public:
  // Parses and validates. `overrides` are "section.key=value" with value in TOML syntax
  // (strings may be given bare). Throws ConfigError.
  static Config load_file(const std::string& path, const Schema& schema,
                          const std::vector<std::string>& overrides = {});
  static Config load_string(const std::string& toml_text, const std::string& name,
                            const Schema& schema, const std::vector<std::string>& overrides = {});

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  bool get_bool(const std::string& key) const;
  int64_t get_int(const std::string& key) const;
  double get_float(const std::string& key) const;
  std::string get_string(const std::string& key) const;
  Vec3 get_vec3(const std::string& key) const;  // a FloatOrVec3 scalar s reads as (s, s, s)
  bool is_scalar(const std::string& key) const;  // FloatOrVec3 given as a scalar

  // Raises a ConfigError for `key` of this file (for cross-key checks done by modules).
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;
  const std::string& source() const { return source_; }

  // All values (defaults included) as a TOML document: output.dir/used_parameters.toml.
  std::string to_toml() const;
  void set(const std::string& key, ParamValue v) { values_[key] = std::move(v); }

 private:
  std::string source_;
  std::map<std::string, ParamValue> values_;
};

// The schema of `isph run` parameter files (parameters.cpp).
const Schema& run_schema();

}  // namespace isph
