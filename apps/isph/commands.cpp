#include "apps/isph/commands.hpp"

#include <map>

namespace isph::app {

std::vector<Register>& registry() {
  static std::vector<Register> r;
  return r;
}

namespace {
std::map<CLI::App*, std::function<int()>>& runners() {
  static std::map<CLI::App*, std::function<int()>> m;
  return m;
}
}  // namespace

void set_runner(CLI::App* sub, std::function<int()> fn) { runners()[sub] = std::move(fn); }

int run_selected(CLI::App& app) {
  for (auto* sub : app.get_subcommands()) {
    auto it = runners().find(sub);
    if (it != runners().end()) return it->second();
  }
  return 1;
}

}  // namespace isph::app
