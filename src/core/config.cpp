#include "core/config.hpp"

#include <cmath>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "core/error.hpp"

namespace isph {

Schema& Schema::add(ParamSpec spec) {
  specs_.push_back(std::move(spec));
  return *this;
}

const ParamSpec* Schema::find(const std::string& key) const {
  for (const auto& s : specs_)
    if (s.key == key) return &s;
  return nullptr;
}

bool Schema::is_table(const std::string& prefix) const {
  for (const auto& s : specs_)
    if (s.key.size() > prefix.size() && s.key.compare(0, prefix.size(), prefix) == 0 &&
        s.key[prefix.size()] == '.')
      return true;
  return false;
}

namespace {

const char* type_name(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "a boolean";
    case ParamType::Int: return "an integer";
    case ParamType::Float: return "a number";
    case ParamType::String: return "a string";
    case ParamType::Vec3: return "an array of 3 numbers";
    case ParamType::FloatOrVec3: return "a number or an array of 3 numbers";
  }
  return "?";
}

std::string fmt_num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

void check_range(const std::string& file, const ParamSpec& s, double v) {
  if (!std::isfinite(v)) throw ConfigError(file, s.key, "value is not finite");
  if (s.min) {
    if (s.min_exclusive ? !(v > *s.min) : !(v >= *s.min))
      throw ConfigError(file, s.key,
                        "value " + fmt_num(v) + " is out of range (must be " +
                            (s.min_exclusive ? "> " : ">= ") + fmt_num(*s.min) + ")");
  }
  if (s.max && !(v <= *s.max))
    throw ConfigError(file, s.key,
                      "value " + fmt_num(v) + " is out of range (must be <= " + fmt_num(*s.max) + ")");
}

std::optional<double> as_number(const toml::node& n) {
  if (auto i = n.as_integer()) return static_cast<double>(i->get());
  if (auto f = n.as_floating_point()) return f->get();
  return std::nullopt;
}

ParamValue convert(const std::string& file, const ParamSpec& s, const toml::node& n) {
  auto wrong = [&]() -> ConfigError {
    return ConfigError(file, s.key, std::string("wrong type: expected ") + type_name(s.type) +
                                        ", got " + std::string(toml::impl::node_type_friendly_names
                                                                   [static_cast<int>(n.type())]));
  };
  switch (s.type) {
    case ParamType::Bool:
      if (auto b = n.as_boolean()) return b->get();
      throw wrong();
    case ParamType::Int: {
      auto i = n.as_integer();
      if (!i) throw wrong();
      check_range(file, s, static_cast<double>(i->get()));
      return static_cast<int64_t>(i->get());
    }
    case ParamType::Float: {
      auto v = as_number(n);
      if (!v) throw wrong();
      check_range(file, s, *v);
      return *v;
    }
    case ParamType::String: {
      auto str = n.as_string();
      if (!str) throw wrong();
      std::string v = str->get();
      if (!s.choices.empty()) {
        bool ok = false;
        std::string list;
        for (const auto& c : s.choices) {
          ok |= (c == v);
          list += (list.empty() ? "\"" : ", \"") + c + "\"";
        }
        if (!ok) throw ConfigError(file, s.key, "invalid value \"" + v + "\" (expected one of " + list + ")");
      }
      return v;
    }
    case ParamType::Vec3:
    case ParamType::FloatOrVec3: {
      if (s.type == ParamType::FloatOrVec3) {
        if (auto v = as_number(n)) {
          check_range(file, s, *v);
          return *v;
        }
      }
      auto arr = n.as_array();
      if (!arr) throw wrong();
      if (arr->size() != 3)
        throw ConfigError(file, s.key, "expected 3 components, got " + std::to_string(arr->size()));
      Vec3 out;
      for (int k = 0; k < 3; ++k) {
        auto v = as_number(*arr->get(k));
        if (!v) throw wrong();
        check_range(file, s, *v);
        out[k] = *v;
      }
      return out;
    }
  }
  throw wrong();
}

void walk(const std::string& file, const Schema& schema, const toml::table& t,
          const std::string& prefix, std::map<std::string, ParamValue>& out) {
  for (auto&& [k, node] : t) {
    std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (auto sub = node.as_table()) {
      if (!schema.is_table(key)) {
        if (schema.find(key))
          throw ConfigError(file, key, "wrong type: expected a value, got a table");
        throw ConfigError(file, key, "unknown section");
      }
      walk(file, schema, *sub, key, out);
      continue;
    }
    const ParamSpec* s = schema.find(key);
    if (!s) throw ConfigError(file, key, "unknown key");
    out[key] = convert(file, *s, node);
  }
}

void apply_override(const std::string& file, toml::table& root, const std::string& ov) {
  auto eq = ov.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(file, "", "--set '" + ov + "': expected section.key=value");
  std::string key = ov.substr(0, eq), value = ov.substr(eq + 1);
  auto parse_value = [&](const std::string& v) -> std::optional<toml::table> {
    try {
      return toml::parse("v = " + v);
    } catch (const toml::parse_error&) {
      return std::nullopt;
    }
  };
  auto parsed = parse_value(value);
  if (!parsed) parsed = parse_value("\"" + value + "\"");  // bare string
  if (!parsed) throw ConfigError(file, key, "--set: cannot parse value '" + value + "'");
  toml::table* t = &root;
  std::size_t start = 0;
  for (;;) {
    auto dot = key.find('.', start);
    std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw ConfigError(file, key, "--set: malformed key");
    if (dot == std::string::npos) {
      t->insert_or_assign(part, *parsed->get("v"));
      break;
    }
    auto* sub = t->get(part);
    if (!sub) {
      t->insert(part, toml::table{});
      sub = t->get(part);
    }
    if (!sub->is_table()) throw ConfigError(file, key, "--set: '" + part + "' is not a table");
    t = sub->as_table();
    start = dot + 1;
  }
}

Config finish(const std::string& file, const Schema& schema, toml::table& root,
              const std::vector<std::string>& overrides) {
  for (const auto& ov : overrides) apply_override(file, root, ov);
  std::map<std::string, ParamValue> values;
  walk(file, schema, root, "", values);
  for (const auto& s : schema.specs()) {
    if (values.count(s.key)) continue;
    if (s.default_value) values[s.key] = *s.default_value;
    else if (!s.optional) throw ConfigError(file, s.key, "missing required key");
  }
  Config c;
  for (auto& [k, v] : values) c.set(k, v);
  return c;
}

}  // namespace

Config Config::load_file(const std::string& path, const Schema& schema,
                         const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream o;
    o << "TOML syntax error at line " << e.source().begin.line << ", column "
      << e.source().begin.column << ": " << e.description();
    if (!e.source().path) throw ConfigError(path, "", "cannot read file");
    throw ConfigError(path, "", o.str());
  }
  Config c = finish(path, schema, root, overrides);
  c.source_ = path;
  return c;
}

Config Config::load_string(const std::string& text, const std::string& name, const Schema& schema,
                           const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream o;
    o << "TOML syntax error at line " << e.source().begin.line << ": " << e.description();
    throw ConfigError(name, "", o.str());
  }
  Config r = finish(name, schema, root, overrides);
  r.source_ = name;
  return r;
}

void Config::fail(const std::string& key, const std::string& reason) const {
  throw ConfigError(source_, key, reason);
}

namespace {
template <class T>
const T& get_as(const std::map<std::string, ParamValue>& m, const std::string& key,
                const std::string& src) {
  auto it = m.find(key);
  if (it == m.end()) throw ConfigError(src, key, "missing required key");
  if (auto p = std::get_if<T>(&it->second)) return *p;
  throw ConfigError(src, key, "internal: parameter read with the wrong type");
}
}  // namespace

bool Config::get_bool(const std::string& k) const { return get_as<bool>(values_, k, source_); }
int64_t Config::get_int(const std::string& k) const { return get_as<int64_t>(values_, k, source_); }
double Config::get_float(const std::string& k) const {
  auto it = values_.find(k);
  if (it != values_.end())
    if (auto p = std::get_if<int64_t>(&it->second)) return static_cast<double>(*p);
  return get_as<double>(values_, k, source_);
}
std::string Config::get_string(const std::string& k) const {
  return get_as<std::string>(values_, k, source_);
}
Vec3 Config::get_vec3(const std::string& k) const {
  auto it = values_.find(k);
  if (it != values_.end())
    if (auto p = std::get_if<double>(&it->second)) return {*p, *p, *p};
  return get_as<Vec3>(values_, k, source_);
}
bool Config::is_scalar(const std::string& k) const {
  auto it = values_.find(k);
  return it != values_.end() && std::holds_alternative<double>(it->second);
}

std::string Config::to_toml() const {
  toml::table root;
  for (const auto& [key, v] : values_) {
    toml::table* t = &root;
    std::size_t start = 0;
    for (;;) {
      auto dot = key.find('.', start);
      if (dot == std::string::npos) break;
      std::string part = key.substr(start, dot - start);
      if (!t->get(part)) t->insert(part, toml::table{});
      t = t->get(part)->as_table();
      start = dot + 1;
    }
    std::string leaf = key.substr(start);
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, Vec3>)
            t->insert_or_assign(leaf, toml::array{x.x, x.y, x.z});
          else
            t->insert_or_assign(leaf, x);
        },
        v);
  }
  std::ostringstream o;
  o << root << "\n";
  return o.str();
}

ParamSpec param_spec(std::string key, ParamType t, std::optional<ParamValue> v, std::string help, std::optional<double> lo,
                     std::optional<double> hi, bool lo_exclusive) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = t;
  s.default_value = std::move(v);
  s.help = std::move(help);
  s.min = lo;
  s.max = hi;
  s.min_exclusive = lo_exclusive;
  return s;
}

}  // namespace isph
