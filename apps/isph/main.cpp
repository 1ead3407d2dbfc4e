// `isph`: one binary, one file per subcommand (apps/isph/cmd_*.cpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "apps/isph/commands.hpp"
#include "core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ISPH: integral SPH simulations of galaxy clusters and ICM turbulence analysis"};
  app.require_subcommand(1);
  for (auto& reg : isph::app::registry()) reg(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return isph::app::run_selected(app);
  } catch (const isph::Error& e) {
    std::fprintf(stderr, "isph: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "isph: internal error: %s\n", e.what());
    return 3;
  }
}
