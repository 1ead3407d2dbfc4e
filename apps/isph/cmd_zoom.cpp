// `isph zoom CONFIG.toml --halo N --out ICS.hdf5 [--set key=value]...`: zoom-in initial conditions
// of halo N of a parent box (ics/zoom.hpp, paper Sect. 3), GADGET units, centred on the zoom
// region (Header ZoomCentre), open boundaries; boundary shell as PartType2.
#include <cstdio>

#include "apps/isph/commands.hpp"
#include "core/config.hpp"
#include "ics/zoom.hpp"

namespace {

struct ZoomArgs {
  std::string file, out;
  int halo = 0;
  std::vector<std::string> overrides;
};

int run_zoom(const ZoomArgs& a) {
  auto cfg = isph::Config::load_file(a.file, isph::ics::zoom_schema(), a.overrides);
  const auto par = isph::ics::zoom_params_from_config(cfg, a.halo);
  const auto z = isph::ics::make_zoom_ics(par);
  isph::ics::write_cosmological_ics(a.out, z.ics, z.parent.cosmo, z.a, z.parent.gamma, cfg.to_toml(),
                                    {{"ZoomCentre", {z.centre.x, z.centre.y, z.centre.z}}});
  std::printf("isph zoom: %s\n", z.ics.description.c_str());
  std::printf("  traced %zu particles within R200; L_c requested %.6g Mpc/h%s\n", z.traced.size(), z.lc_requested,
              z.enlarged ? ", ENLARGED to enclose them" : "");
  std::printf("  masses (1e10 Msun/h): gas %.6g, DM %.6g, boundary %.6g; zoom centre (%.6g, %.6g, %.6g) kpc/h, a = %.6g\n",
              z.m_gas, z.m_dm, z.m_boundary, z.centre.x, z.centre.y, z.centre.z, z.a);
  std::printf("  wrote %s\n", a.out.c_str());
  return 0;
}

isph::app::Registrar reg([](CLI::App& app) {
  auto args = std::make_shared<ZoomArgs>();
  auto* z = app.add_subcommand("zoom", "Zoom-in initial conditions of one halo of a parent box");
  z->add_option("config", args->file, "zoom parameter file (TOML: [zoom])")->required();
  z->add_option("--halo", args->halo, "halo index in the catalogue (0 = most massive)")->required();
  z->add_option("--out", args->out, "output GADGET-layout HDF5 file")->required();
  z->add_option("--set", args->overrides, "override a parameter: section.key=value (repeatable)");
  isph::app::set_runner(z, [args] { return run_zoom(*args); });
});

}  // namespace
