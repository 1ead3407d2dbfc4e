#!/usr/bin/python3
"""The cluster-sample configuration (workflow/Snakefile): schema, validation, derived settings.

One YAML file describes a sample (Valdarnini 2019, Sect. 3): parent boxes, halo finding, the
cluster selection, zoom ICs, physics variants, epochs, analysis and ensemble settings. `load()`
checks it strictly -- an unknown key, a wrong type, an out-of-range value or a missing required
key raises SampleConfigError naming the key -- and returns the configuration with every default
filled in and the paths made absolute (relative paths are relative to the repository root).

    /usr/bin/python3 scripts/sample_config.py CONFIG            validate, print a summary
    /usr/bin/python3 scripts/sample_config.py CONFIG --out-dir  validate, print the output folder
"""
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class SampleConfigError(ValueError):
    pass


# Physics variants: the --set overrides of the zoom run. The radiative ones are the paper's
# cooling runs (Sect. 2.4): cooling, star formation and SN feedback with the engine's defaults
# (examples/run_zoom_cluster_radiative.toml); `radiative_std` is the paper's "CR STD" (Fig. 13).
_RADIATIVE = ["cooling.enabled=true", "star_formation.enabled=true", "feedback.enabled=true"]
PHYSICS = {
    "adiabatic": ["hydro.gradients=integral"],
    "adiabatic_std": ["hydro.gradients=standard"],
    # The per-particle alpha^C of Price (2008) / Valdarnini (2012) (hydro.conduction_switch) instead
    # of the constant one: the entropy profiles of the two (docs/VALIDATION.md, session 21).
    "adiabatic_acswitch": ["hydro.gradients=integral", "hydro.conduction_switch=price2008"],
    "radiative": ["hydro.gradients=integral"] + _RADIATIVE,
    "radiative_std": ["hydro.gradients=standard"] + _RADIATIVE,
}
REFUSED_PHYSICS = {}
FILTER_METHODS = ("tsc", "th1", "th2", "bspline-delta", "bspline-eta", "bspline-mw", "th-ns")

# Schema: key -> (type, default or REQUIRED, (min, max) or None, doc). Nested dicts are sections.
REQUIRED = object()
_num = (int, float)
SCHEMA = {
    "sample": {
        "name": (str, REQUIRED, None, "sample name (used in titles)"),
        "out_dir": (str, REQUIRED, None, "output folder (relative to the repository root)"),
        "isph": (str, "build/isph", None, "the isph binary"),
        "threads_per_job": (int, 1, (1, 256), "OpenMP threads of each isph command"),
    },
    "cosmology": {
        "omega_m": (_num, 0.3, (0.01, 1.0), "Omega_m"),
        "omega_lambda": (_num, 0.7, (0.0, 1.0), "Omega_Lambda (flat: 1 - Omega_m)"),
        "omega_b": (_num, 0.0486, (0.0, 0.5), "Omega_b"),
        "hubble": (_num, 0.7, (0.3, 1.2), "h"),
        "sigma8": (_num, 0.9, (0.1, 2.0), "sigma_8"),
        "n_s": (_num, 1.0, (0.5, 1.5), "n_s"),
    },
    "boxes": [{  # a list of parent boxes
        "name": (str, REQUIRED, None, "box name (letters, digits, _)"),
        "size": (_num, REQUIRED, (1.0, 1e5), "comoving side, Mpc/h"),
        "n": (int, REQUIRED, (8, 4096), "DM particles per side"),
        "seed": (int, REQUIRED, (0, 2**31 - 1), "random seed of the Gaussian field"),
        "clusters": (int, 0, (0, 100000), "N_m: clusters taken from this box (top_n; the smallest box under biffi_valdarnini)"),
        "pm_grid": (int, 0, (0, 8192), "TreePM mesh (0: 2 n)"),
        "softening": (_num, 0.0, (0.0, 1e5), "comoving softening, kpc/h (0: size / n / 30)"),
        "dt_max": (_num, 0.025, (1e-4, 1.0), "parent run dt_max in ln a"),
        "lpt": (int, 1, (1, 2), "Zel'dovich (1) or 2LPT (2)"),
    }],
    "z_start": (_num, 49.0, (1.0, 1000.0), "initial redshift of boxes and zooms"),
    "halos": {
        "b": (_num, 0.2, (0.05, 0.5), "FoF linking parameter"),
        "min_members": (int, 32, (8, 10**9), "FoF groups below this are dropped"),
    },
    "selection": {
        "rule": (str, "top_n", None, "top_n | biffi_valdarnini"),
        "max_per_box": (int, 0, (0, 100000), "biffi_valdarnini: cap on N_m of the larger boxes (0: none)"),
    },
    "zoom": {
        "n_lattice": (int, REQUIRED, (4, 1024), "N_L: lattice per side of the zoom cube"),
        "lc_factor": (_num, 1.5, (1.0, 10.0), "zoom.lc_factor of isph zoom"),
        "shell_spacing": (int, 2, (1, 8), "zoom.shell_spacing of isph zoom"),
        "max_memory_gb": (_num, 8.0, (0.1, 4096.0), "zoom.max_memory_gb of isph zoom"),
    },
    "run": {
        "dt_max": (_num, 0.0326, (1e-4, 1.0), "nominal zoom-run dt_max in ln a (shrunk so every epoch is a step)"),
        "theta": (_num, 0.5, (0.1, 1.5), "Barnes-Hut opening angle"),
        "max_snapshots": (int, 12, (2, 1000), "most snapshots a zoom run may write to hit all epochs"),
    },
    "physics": ([str], ["adiabatic"], None, "physics variants: adiabatic, adiabatic_std, adiabatic_acswitch, radiative, radiative_std"),
    "epochs": ([_num], [0.0, 0.12], (0.0, 20.0), "analysis redshifts (0 required)"),
    "analysis": {
        "grid": (int, 128, (8, 2048), "spectrum grid N_g (even)"),
        "methods": ([str], ["th1", "tsc"], None, "filter methods; the first drives dv, profiles"),
        "weight": (str, "density", None, "spectrum / structure-function weight: density | volume"),
        "bins": (int, 20, (4, 1000), "profile / structure-function bins"),
        "fraction": (_num, 0.1, (1e-4, 1.0), "structure-function subsample fraction"),
    },
    "dynamical_state": {
        "epoch": (_num, 0.0, (0.0, 20.0), "redshift at which Pi3 classifies (paper: 0)"),
        "physics": (str, "", None, "variant whose Pi3 classifies (default: the first)"),
        "quantile": (_num, 0.25, (0.01, 0.5), "RX below this quantile of Pi3, PT above 1 - quantile"),
    },
    "ensemble": {
        "n_grid": (int, 24, (4, 1000), "points of the common r/r200 grid"),
        "r_min": (_num, 0.01, (1e-4, 1.0), "common grid r/r200 from"),
        "r_max": (_num, 2.0, (0.01, 100.0), "common grid r/r200 to"),
    },
    # The highly relaxed cool-core cluster of Sect. 5.2 (Figs. 13-16): AD, CR, CR STD and CR HR runs
    # of one cluster (workflow/Snakefile "cool-core cluster"; scripts/sample_coolcore.py).
    "coolcore": {
        "enabled": ((bool, str), "auto", None, "true | false | auto (auto: on when physics has `radiative`)"),
        "epochs": ([_num], [0.0], (0.0, 20.0), "redshifts of its analyses and Figs. 13-16 (each one of epochs)"),
        "hr_factor": (_num, 2.0, (1.3, 8.0), "CR HR particle number / CR's (paper ~2); N_L^HR: nearest even lattice"),
        "s0_max": (_num, 60.0, (1.0, 1000.0), "cool core: S0 of the radiative run at z = 0 below this, keV cm^2 (Sect. 5.1)"),
        "methods": ([str], [], None, "filters of Fig. 15 (default: analysis.methods; paper th1, bspline-delta)"),
    },
    "slurm": {
        "runtime_parent": (int, 120, (1, 100000), "minutes per parent run"),
        "runtime_zoom": (int, 120, (1, 100000), "minutes per zoom run"),
        "mem_mb_parent": (int, 8000, (100, 10**7), "memory per parent run"),
        "mem_mb_zoom": (int, 4000, (100, 10**7), "memory per zoom run"),
    },
}


def _type_ok(v, t):
    if t == (bool, str):  # a switch: true, false or the string "auto"
        return isinstance(v, bool) or v == "auto"
    if t is int:
        return isinstance(v, int) and not isinstance(v, bool)
    if t is _num:
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    return isinstance(v, t)


def _tname(t):
    if t == (bool, str):
        return "true, false or auto"
    return "number" if t is _num else {"int": "integer", "str": "string"}.get(t.__name__, t.__name__)


def _check_section(d, schema, where, out):
    if not isinstance(d, dict):
        raise SampleConfigError(f"{where}: must be a mapping (section), got {type(d).__name__}")
    for k in d:
        if k not in schema:
            raise SampleConfigError(f"{where + '.' if where else ''}{k}: unknown key (allowed: {', '.join(schema)})")
    for k, spec in schema.items():
        key = f"{where}.{k}" if where else k
        if isinstance(spec, dict):
            out[k] = {}
            _check_section(d.get(k, {}), spec, key, out[k])
            continue
        if isinstance(spec, list):
            if k not in d:
                raise SampleConfigError(f"{key}: required list is missing")
            if not isinstance(d[k], list) or not d[k]:
                raise SampleConfigError(f"{key}: must be a non-empty list")
            out[k] = []
            for i, item in enumerate(d[k]):
                o = {}
                _check_section(item, spec[0], f"{key}[{i}]", o)
                out[k].append(o)
            continue
        t, default, rng, _ = spec
        if k not in d:
            if default is REQUIRED:
                raise SampleConfigError(f"{key}: required key is missing")
            out[k] = list(default) if isinstance(default, list) else default
            continue
        v = d[k]
        if isinstance(t, list):
            if not isinstance(v, list) or not v:
                raise SampleConfigError(f"{key}: must be a non-empty list of {_tname(t[0])}")
            for x in v:
                if not _type_ok(x, t[0]):
                    raise SampleConfigError(f"{key}: element {x!r} is not of type {_tname(t[0])}")
                if rng and not (rng[0] <= x <= rng[1]):
                    raise SampleConfigError(f"{key}: element {x} out of range [{rng[0]}, {rng[1]}]")
            out[k] = list(v)
            continue
        if not _type_ok(v, t):
            raise SampleConfigError(f"{key}: must be of type {_tname(t)}, got {v!r}")
        if rng and not (rng[0] <= v <= rng[1]):
            raise SampleConfigError(f"{key}: {v} out of range [{rng[0]}, {rng[1]}]")
        out[k] = float(v) if t is _num else v


def epoch_tag(z):
    """File-name tag of a redshift: z0.00, z0.12."""
    return f"z{z:.2f}"


def zoom_timeline(z_start, epochs, dt_nominal, max_snapshots, tol_z=2e-4):
    """dt_max and snapshot interval (both in ln a) of a zoom run from z_start to min(epochs) such
    that every epoch is a snapshot time: the engine shrinks dt_max so that ln(a_end / a_start) is a
    whole number n0 of bin-0 steps and writes snapshots every k bin-0 steps (integrate/simulation.cpp),
    so each epoch's ln a offset must be (close to) a multiple of k dt_max. Search n0 upwards from the
    nominal step count for the first n0 where every epoch lies within tol_z of a step and the common
    step k (gcd of the epochs' step counts; t_end is always written) gives at most max_snapshots snapshots."""
    z_end = min(epochs)
    span = math.log((1.0 + z_start) / (1.0 + z_end))
    n_nom = math.ceil(span / dt_nominal - 1e-9)
    others = [z for z in epochs if z != z_end]
    offsets = [math.log((1.0 + z_start) / (1.0 + z)) for z in others]  # ln a(z) - ln a_start
    for n0 in range(n_nom, 4 * n_nom + 1):
        dt = span / n0
        ks, ok = [], True
        for z, x in zip(others, offsets):
            k = round(x / dt)
            z_hit = (1.0 + z_start) / math.exp(k * dt) - 1.0
            if k <= 0 or k >= n0 or abs(z_hit - z) > tol_z:
                ok = False
                break
            ks.append(k)
        if not ok:
            continue
        step = 0
        for k in ks:
            step = math.gcd(step, k)
        if ks and n0 // step + 2 > max_snapshots:  # multiples of step, the start and t_end
            continue
        return {"dt_max": dt, "snapshot_interval": step * dt if ks else 0.0, "n_steps0": n0,
                "t_end": 1.0 / (1.0 + z_end)}
    raise SampleConfigError(f"epochs: no dt_max within 4x of run.dt_max = {dt_nominal} puts every epoch "
                            f"{epochs} within {tol_z} in z of a step with <= run.max_snapshots = "
                            f"{max_snapshots} snapshots; choose fewer or rounder epochs")


def hr_lattice(n_lattice, factor):
    """N_L of the CR HR zoom (Sect. 5.2: "about twice the number of particles"): the even lattice
    (isph zoom needs an even N_L) above n_lattice whose particle ratio (N_L / n_lattice)^3 is
    closest to `factor` in log: 12 -> 16 (2.37x), 24 -> 30 (1.95x), 74 -> 94 (2.05x) for factor 2."""
    cands = range(n_lattice + (2 if n_lattice % 2 == 0 else 1), 4 * n_lattice + 2, 2)
    return min(cands, key=lambda n: (abs(3 * math.log(n / n_lattice) - math.log(factor)), n))


# The four runs of the cool-core cluster (Figs. 13-16): label -> run variant (the folder under
# clusters/<cluster>/). `radiative_hr` is `radiative` on the HR zoom ICs (ics_hr.hdf5).
COOLCORE_RUNS = {"AD": "adiabatic", "CR": "radiative", "CR STD": "radiative_std", "CR HR": "radiative_hr"}


def variant_physics(variant):
    """The physics variant of a run variant (radiative_hr -> radiative) and whether it is the HR one."""
    if variant.endswith("_hr"):
        return variant[:-3], True
    return variant, False


def _check_coolcore(c):
    cc = c["coolcore"]
    has_cr = "radiative" in c["physics"]
    if cc["enabled"] == "auto":
        cc["enabled"] = has_cr
    elif cc["enabled"] and not has_cr:
        raise SampleConfigError("coolcore.enabled: the cool-core cluster needs `radiative` in physics (the "
                                "cool cores are picked by S0 of every cluster's radiative run at z = 0, "
                                "Sect. 5.2); add it or set coolcore.enabled = false (or auto)")
    for z in cc["epochs"]:
        if z not in c["epochs"]:
            raise SampleConfigError(f"coolcore.epochs: {z} is not one of epochs {c['epochs']}")
    if len(set(cc["epochs"])) != len(cc["epochs"]):
        raise SampleConfigError("coolcore.epochs: an epoch is listed twice")
    cc["epochs"] = sorted(cc["epochs"], reverse=True)
    if not cc["methods"]:
        cc["methods"] = list(c["analysis"]["methods"])
    for m in cc["methods"]:
        if m not in FILTER_METHODS:
            raise SampleConfigError(f"coolcore.methods: {m!r} is not one of {', '.join(FILTER_METHODS)}")
    if len(set(cc["methods"])) != len(cc["methods"]):
        raise SampleConfigError("coolcore.methods: a method is listed twice")
    # CR HR: a new zoom of the same halo at the finer lattice; particle masses scale as
    # (N_L / N_L^HR)^3 and with them, in the run itself, the softening (gravity.softening =
    # mass_scaled, eps = 15 kpc (m / 6.2e8 Msun)^(1/3), Sect. 3), the smoothing lengths (fixed
    # neighbour number) and the individual time steps (Courant / acceleration criteria). Set here
    # and kept equal to CR's: the boundary shell (lc_factor, shell_spacing), dt_max and the
    # snapshot timeline (every epoch a bin-0 step), theta, and the physics (star formation: N_g = 2
    # stars per gas particle, feedback per unit stellar mass: resolution-independent).
    cc["n_lattice_hr"] = hr_lattice(c["zoom"]["n_lattice"], cc["hr_factor"])
    cc["runs"] = dict(COOLCORE_RUNS)


def validate(raw):
    """Checked configuration with defaults (dict), or SampleConfigError naming the key."""
    if not isinstance(raw, dict) or not raw:
        raise SampleConfigError("the sample configuration is empty or not a mapping")
    c = {}
    _check_section(raw, SCHEMA, "", c)
    names = [b["name"] for b in c["boxes"]]
    for i, b in enumerate(c["boxes"]):
        if not b["name"].replace("_", "").isalnum():
            raise SampleConfigError(f"boxes[{i}].name: {b['name']!r} must be letters, digits and _")
        if names.count(b["name"]) > 1:
            raise SampleConfigError(f"boxes[{i}].name: {b['name']!r} is used twice")
        if b["pm_grid"] == 0:
            b["pm_grid"] = 2 * b["n"]
        if b["softening"] == 0:
            b["softening"] = b["size"] * 1000.0 / b["n"] / 30.0
    rule = c["selection"]["rule"]
    if rule not in ("top_n", "biffi_valdarnini"):
        raise SampleConfigError(f"selection.rule: {rule!r} is not one of top_n, biffi_valdarnini")
    if rule == "top_n":
        for i, b in enumerate(c["boxes"]):
            if b["clusters"] < 1:
                raise SampleConfigError(f"boxes[{i}].clusters: top_n needs N_m >= 1 clusters per box")
    else:
        smallest = min(range(len(c["boxes"])), key=lambda i: c["boxes"][i]["size"])
        if c["boxes"][smallest]["clusters"] < 1:
            raise SampleConfigError(f"boxes[{smallest}].clusters: biffi_valdarnini needs N_m >= 1 for the "
                                    f"smallest box (the larger boxes' N_m follow from the rule)")
        sizes = sorted(b["size"] for b in c["boxes"])
        if len(set(sizes)) != len(sizes):
            raise SampleConfigError("boxes: biffi_valdarnini needs boxes of different sizes")
    for p in c["physics"]:
        if p in REFUSED_PHYSICS:
            raise SampleConfigError(f"physics: {p!r} {REFUSED_PHYSICS[p]}")
        if p not in PHYSICS:
            raise SampleConfigError(f"physics: {p!r} is not one of {', '.join(PHYSICS)}")
    if len(set(c["physics"])) != len(c["physics"]):
        raise SampleConfigError("physics: a variant is listed twice")
    ep = c["epochs"]
    if 0.0 not in ep:
        raise SampleConfigError("epochs: must contain 0 (the final epoch, where halos are selected)")
    if len({epoch_tag(z) for z in ep}) != len(ep):
        raise SampleConfigError("epochs: two epochs share the same 2-decimal tag")
    if max(ep) >= c["z_start"]:
        raise SampleConfigError(f"epochs: {max(ep)} is not below z_start = {c['z_start']}")
    c["epochs"] = sorted(ep, reverse=True)
    a = c["analysis"]
    if a["grid"] % 2:
        raise SampleConfigError(f"analysis.grid: {a['grid']} must be even")
    for m in a["methods"]:
        if m not in FILTER_METHODS:
            raise SampleConfigError(f"analysis.methods: {m!r} is not one of {', '.join(FILTER_METHODS)}")
    if a["weight"] not in ("density", "volume"):
        raise SampleConfigError(f"analysis.weight: {a['weight']!r} is not density or volume")
    ds = c["dynamical_state"]
    if ds["epoch"] not in ep:
        raise SampleConfigError(f"dynamical_state.epoch: {ds['epoch']} is not one of epochs {ep}")
    if ds["physics"] == "":
        ds["physics"] = c["physics"][0]
    elif ds["physics"] not in c["physics"]:
        raise SampleConfigError(f"dynamical_state.physics: {ds['physics']!r} is not one of physics {c['physics']}")
    e = c["ensemble"]
    if not e["r_min"] < e["r_max"]:
        raise SampleConfigError("ensemble.r_min: must be below ensemble.r_max")
    _check_coolcore(c)
    s = c["sample"]
    for k in ("out_dir", "isph"):
        if not os.path.isabs(s[k]):
            s[k] = os.path.normpath(os.path.join(REPO, s[k]))
    c["timeline"] = zoom_timeline(c["z_start"], ep, c["run"]["dt_max"], c["run"]["max_snapshots"])
    return c


def load(path):
    import yaml
    try:
        with open(path) as f:
            raw = yaml.safe_load(f)
    except OSError as err:
        raise SampleConfigError(f"{path}: cannot read ({err.strerror})")
    except yaml.YAMLError as err:
        raise SampleConfigError(f"{path}: not valid YAML ({err})")
    try:
        return validate(raw)
    except SampleConfigError as err:
        raise SampleConfigError(f"{path}: {err}") from None


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        c = load(argv[1])
    except SampleConfigError as err:
        print(f"sample configuration error: {err}", file=sys.stderr)
        return 2
    if "--out-dir" in argv:
        print(c["sample"]["out_dir"])
        return 0
    t = c["timeline"]
    print(f"{c['sample']['name']}: {len(c['boxes'])} boxes, selection {c['selection']['rule']}, "
          f"physics {c['physics']}, epochs {c['epochs']}, zoom {c['zoom']['n_lattice']}^3; "
          f"zoom dt_max = {t['dt_max']:.6g} ({t['n_steps0']} bin-0 steps), snapshot interval "
          f"{t['snapshot_interval']:.6g} in ln a; cool-core cluster (Sect. 5.2): "
          + (f"on, CR HR at {c['coolcore']['n_lattice_hr']}^3" if c["coolcore"]["enabled"] else "off")
          + f"; output in {c['sample']['out_dir']}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
