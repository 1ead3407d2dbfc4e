// `isph analyze <command> SNAPSHOT [options] --out FILE|DIR`: the ICM-turbulence analysis of
// Valdarnini (2019), Sects. 4-5, on our own, GADGET-4 or SWIFT snapshots (analysis/dataset.hpp).
//
//   spectrum      velocity power spectrum, eqs. (25)-(27) (CSV)    --grid --size --weight --filter
//   structure     second-order structure functions, eq. (28) (CSV) --fraction --bins --weight
//   filter        multi-scale velocity filter, Table 2 (HDF5)     --method
//   shocks        Appendix A shock finder (HDF5: Mach, flag)
//   profiles      radial profiles, eqs. (40)-(46) (CSV)           --filter --bins
//   power-ratios  Pi_3 = log10(P_3 / P_0), Sect. 3 (CSV)          --aperture
//   summary       frame + S0, cool-core flag, stellar / cold fractions (CSV, as frame.csv)
//   cluster       the whole chain into a directory                 --methods --grid --bins
// Common: --center x,y,z and --r200 R override the cluster frame; --density file|recompute;
// --threads N. Lengths (--center, --r200, --size, --aperture) are plain numbers in the file's own
// coordinate units (SWIFT: comoving Mpc; GADGET: comoving kpc/h; ISPH: the run's length unit) or
// carry a unit: kpc, Mpc (physical), ckpc, cMpc (comoving), optionally /h: 500kpc, 0.5Mpc/h,
// "1,2,3cMpc/h" (analysis::parse_length). Outputs are in physical kpc. Output formats: analysis/outputs.hpp. Every isph::Error (bad
// input, missing field, NaN, empty region, r200 not found) exits with status 2.
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "analysis/pipeline.hpp"
#include "apps/isph/commands.hpp"

namespace {

using Options = isph::analysis::AnalysisOptions;

// ---------------------------------------------------------------------------------------------
void add_common(CLI::App* s, Options& o, bool dir_out = false) {
  s->add_option("snapshot", o.snapshot, "snapshot (ISPH, GADGET-4 or SWIFT HDF5)")->required();
  s->add_option("--out", o.out, dir_out ? "output directory" : "output file")->required();
  s->add_option("--center", o.center,
                "cluster centre x,y,z in the file's coordinate units, or with one unit after the last number "
                "(kpc, Mpc, ckpc, cMpc, optionally /h: 1,2,3Mpc/h); overrides the search");
  s->add_option("--r200", o.r200,
                "r200 in the file's length units, or with a unit (500kpc, 0.7Mpc/h); overrides the spherical overdensity");
  s->add_option("--density", o.density,
                "gas h and rho for every command: file (the snapshot's where it has both, else recomputed) | "
                "recompute (SPH summation, 32 neighbours); u is always the file's")
      ->capture_default_str();
  s->add_option("--threads", o.threads, "OpenMP threads (0: all)");
  s->add_option("--cooling-tables", o.cooling_tables,
                "directory of the Sutherland & Dopita (1993) CIE tables, for cooling rates and the power ratios' "
                "X-ray emission (default: $ISPH_COOLING_DIR)");
  s->add_option("--metallicity", o.metallicity,
                "metal mass fraction Z of the cooling function where the snapshot has no gas metallicity "
                "(0 = primordial; the file's per-particle Z otherwise)")
      ->capture_default_str();
  s->add_option("--cold-temperature", o.cold_temperature,
                "cold gas below this T (K), or star-forming: left out of S0, counted in f_cold_500")
      ->capture_default_str();
  s->add_flag("!--no-static-potential", o.static_potential,
              "do not add the run's static external potential as mass tracers (ISPH snapshots)");
}

isph::app::Registrar reg([](CLI::App& app) {
  auto* an_cmd = app.add_subcommand("analyze", "ICM turbulence analysis of a snapshot (Sects. 4-5)");
  an_cmd->require_subcommand(1);
  auto o = std::make_shared<Options>();
  auto runner = [o](const std::string& name) {
    return [o, name] {
      isph::app::apply_threads(o->threads, "--threads");
      isph::analysis::run_analysis(name, *o);
      return 0;
    };
  };
  {
    auto* s = an_cmd->add_subcommand("spectrum", "velocity power spectrum E(k), E_s, E_c, Psi (eqs. 25-27)");
    add_common(s, *o);
    s->add_option("--grid", o->grid, "grid points per side N_g (even)")->capture_default_str();
    s->add_option("--size", o->size, "cube side L_sp, file length units or with a unit like --r200 (default r200)");
    s->add_option("--weight", o->weight, "volume | density (sqrt(rho) weighting)")->capture_default_str();
    s->add_option("--filter", o->filter, "spectrum of delta v = v - vbar of this filter method");
    isph::app::set_runner(s, runner("spectrum"));
  }
  {
    auto* s = an_cmd->add_subcommand("structure", "second-order velocity structure functions (eq. 28)");
    add_common(s, *o);
    s->add_option("--fraction", o->fraction, "subsample fraction N_s / N_gas")->capture_default_str();
    s->add_option("--bins", o->bins, "logarithmic bins over [0.01, 1] r200")->capture_default_str();
    s->add_option("--weight", o->weight, "volume | density")->capture_default_str();
    isph::app::set_runner(s, runner("structure"));
  }
  {
    auto* s = an_cmd->add_subcommand("filter", "multi-scale velocity filter (Table 2): per-particle HDF5");
    add_common(s, *o);
    s->add_option("--method", o->method, "tsc | th1 | th2 | bspline-delta | bspline-eta | bspline-mw | th-ns")
        ->capture_default_str();
    isph::app::set_runner(s, runner("filter"));
  }
  {
    auto* s = an_cmd->add_subcommand("shocks", "shock finder of Appendix A: per-particle Mach numbers (HDF5)");
    add_common(s, *o);
    isph::app::set_runner(s, runner("shocks"));
  }
  {
    auto* s = an_cmd->add_subcommand("profiles", "radial turbulence profiles (eqs. 40-46)");
    add_common(s, *o);
    s->add_option("--filter", o->filter, "filter giving dv and l (default th1)");
    s->add_option("--bins", o->bins, "log bins over [0.01, 2] r200")->capture_default_str();
    isph::app::set_runner(s, runner("profiles"));
  }
  {
    auto* s = an_cmd->add_subcommand("power-ratios", "X-ray power ratios P_m/P_0 and Pi_3 (Sect. 3)");
    add_common(s, *o);
    s->add_option("--aperture", o->aperture, "aperture radius, file length units or with a unit (default r500)");
    isph::app::set_runner(s, runner("power-ratios"));
  }
  {
    auto* s = an_cmd->add_subcommand("summary", "cluster frame, central entropy S0, cool-core flag, M_star / cold-gas "
                                                "fractions within r500 (the frame.csv of `cluster`)");
    add_common(s, *o);
    isph::app::set_runner(s, runner("summary"));
  }
  {
    auto* s = an_cmd->add_subcommand("cluster", "the whole per-cluster chain into --out DIR");
    add_common(s, *o, true);
    s->add_option("--methods", o->methods, "comma-separated filter methods; the first drives dv spectra and profiles")
        ->capture_default_str();
    s->add_option("--grid", o->grid, "spectrum grid N_g")->capture_default_str();
    s->add_option("--size", o->size, "spectrum cube side, file length units or with a unit (default r200)");
    s->add_option("--weight", o->weight, "volume | density")->capture_default_str();
    s->add_option("--fraction", o->fraction, "structure-function subsample fraction")->capture_default_str();
    s->add_option("--bins", o->bins, "profile / structure-function bins")->capture_default_str();
    isph::app::set_runner(s, runner("cluster"));
  }
  isph::app::set_runner(an_cmd, [an_cmd] { return isph::app::run_selected(*an_cmd); });
});

}  // namespace
