// `isph params`: prints every key of the run-parameter schema with type, default and meaning.
#include <cstdio>

#include "apps/isph/commands.hpp"
#include "core/config.hpp"

namespace {
const char* tname(isph::ParamType t) {
  switch (t) {
    case isph::ParamType::Bool: return "bool";
    case isph::ParamType::Int: return "int";
    case isph::ParamType::Float: return "float";
    case isph::ParamType::String: return "string";
    case isph::ParamType::Vec3: return "[x,y,z]";
    case isph::ParamType::FloatOrVec3: return "float|[x,y,z]";
  }
  return "?";
}

isph::app::Registrar reg([](CLI::App& app) {
  auto* sub = app.add_subcommand("params", "List every run-parameter key with its type and default");
  isph::app::set_runner(sub, [] {
    for (const auto& s : isph::run_schema().specs()) {
      std::printf("%-34s %-14s %s%s\n", s.key.c_str(), tname(s.type),
                  s.default_value ? "" : (s.optional ? "(optional) " : "(required) "), s.help.c_str());
    }
    return 0;
  });
});
}  // namespace
