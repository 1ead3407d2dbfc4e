// `isph halos SNAPSHOT --out DIR [--b 0.2] [--min-members 32] [--link dm|all]
//  [--mean-separation D] [--threads N]`: friends-of-friends groups measured by spherical
// overdensity (eq. 24), a catalogue sorted by M200 in DIR/halos.hdf5 and DIR/halos.csv, and the
// per-particle group ids in DIR/fof_groups.hdf5 (halos/catalogue.hpp). Every isph::Error (missing
// file, no DM particles, no group found, bad option) exits with status 2.
#include <CLI/CLI.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "apps/isph/commands.hpp"
#include "core/error.hpp"
#include "halos/catalogue.hpp"

namespace {

struct Args {
  isph::halos::HalosCommand cmd;
  double b = 0.2;
  std::size_t min_members = 32;
  std::string link = "dm";
  double mean_separation = std::numeric_limits<double>::quiet_NaN();  // NaN: not given
  bool no_potential = false;
};

isph::app::Registrar reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  auto* s = app.add_subcommand("halos", "friends-of-friends halo catalogue with M200/M500 (eq. 24)");
  s->add_option("snapshot", a->cmd.snapshot, "snapshot (ISPH, GADGET-4 or SWIFT HDF5)")->required();
  s->add_option("--out", a->cmd.out, "output directory")->required();
  s->add_option("--b", a->b, "linking length in units of the mean interparticle separation")->capture_default_str();
  s->add_option("--min-members", a->min_members, "smallest FoF group kept")->capture_default_str();
  s->add_option("--link", a->link, "dm (PartType1) | all (every type but PartType2)")->capture_default_str();
  s->add_option("--mean-separation", a->mean_separation,
                "mean interparticle separation of the linked particles [physical kpc] (default: (V/N)^(1/3) in a "
                "periodic box, else from the lightest DM mass)");
  s->add_flag("--no-potential-centre", a->no_potential, "shrinking-sphere centres even when a Potential exists");
  s->add_option("--threads", a->cmd.threads, "OpenMP threads (0: all)");
  isph::app::set_runner(s, [a] {
    auto& o = a->cmd.options;
    o.fof.b = a->b;
    o.fof.min_members = a->min_members;
    if (a->link == "dm") o.fof.link = isph::halos::LinkTypes::DarkMatter;
    else if (a->link == "all") o.fof.link = isph::halos::LinkTypes::All;
    else throw isph::InputError("halos", "--link", "expected dm or all, got '" + a->link + "'");
    if (!std::isnan(a->mean_separation)) o.fof.mean_separation = a->mean_separation;
    o.potential_centre = !a->no_potential;
    isph::halos::run_halos(a->cmd);
    return 0;
  });
});

}  // namespace
