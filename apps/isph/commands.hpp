#pragma once
// Subcommand registry: each cmd_*.cpp registers itself with a static Registrar, adding its CLI11
// subcommand and the function that runs it.
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace isph::app {

using Register = std::function<void(CLI::App&)>;
std::vector<Register>& registry();
// Each subcommand stores its runner here; run_selected calls the parsed one.
void set_runner(CLI::App* sub, std::function<int()> fn);
int run_selected(CLI::App& app);

struct Registrar {
  explicit Registrar(Register r) { registry().push_back(std::move(r)); }
};

}  // namespace isph::app
