#!/usr/bin/python3
"""Ensemble statistics of a cluster sample (Valdarnini 2019, Sects. 3 and 5.1).

    sample_ensemble.py CONFIG SELECTION_CSV CLUSTERS_DIR OUT_DIR

Reads each cluster's `isph analyze cluster` folder, CLUSTERS_DIR/<cluster>/<physics>/ana_<zNN>/,
and writes into OUT_DIR:
  classification.csv  Pi3 = log10(P3/P0) (rms over three lines of sight, aperture r500; the
                      power_ratios.csv row los = 3) of every cluster at dynamical_state.epoch, and its
                      state: RX = lowest quantile (25%), PT = highest quantile of the sample's Pi3 (Sect. 3)
  ensemble.csv        per physics, epoch, subsample (all, RX, PT) and quantity: the median and the
                      16th / 84th percentiles (1-sigma band) over clusters on a common grid, with the
                      number of clusters n at each point. Quantities are already in the paper's
                      rescaled units (analysis/profiles.hpp): x = r/r200 for profiles, filter lengths
                      and structure functions, x = k~ = k L_sp / 2 pi for spectra (eq. 25); profiles
                      are interpolated linearly in ln(r/r200) onto the common log grid (ensemble.*).
                      Derived per cluster before the statistics: S/S500 (entropy in units of eq. 39
                      at the cluster's M500 and epoch) and E_turb/E_th.
  results.md          the paper's headline numbers next to ours.
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from figures import read_csv  # noqa: E402  (the one reader of our CSV format)

# cgs constants (as in src/analysis/derived_fields: GasModel X = 0.76, mu = 0.588)
M_P = 1.67262192e-24
MSUN = 1.98847e33
KPC = 3.0856775814913673e21
KEV = 1.602176634e-9
X_H, MU = 0.76, 0.588


class EnsembleError(ValueError):
    pass


# ---------------------------------------------------------------- statistics (unit-tested)
def band(values):
    """Median, 16th and 84th percentiles and count of the finite values along axis 0 (clusters)."""
    v = np.asarray(values, dtype=float)
    finite = np.isfinite(v)
    n = finite.sum(axis=0)
    med, lo, hi = (np.full(v.shape[1:], np.nan) for _ in range(3))
    cols = n > 0
    if np.any(cols):
        with np.errstate(all="ignore"):
            w = np.where(finite, v, np.nan)[:, cols]
            lo[cols], med[cols], hi[cols] = np.nanpercentile(w, [16, 50, 84], axis=0)
    return med, lo, hi, n


def on_grid(x, y, grid):
    """y(x) of one cluster on the common grid: linear in ln x between finite points, NaN outside."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(x) & np.isfinite(y) & (x > 0)
    out = np.full(len(grid), np.nan)
    if m.sum() < 2:
        return out
    lx, yy = np.log(x[m]), y[m]
    order = np.argsort(lx)
    lx, yy = lx[order], yy[order]
    lg = np.log(grid)
    inside = (lg >= lx[0] - 1e-12) & (lg <= lx[-1] + 1e-12)
    out[inside] = np.interp(lg[inside], lx, yy)
    return out


def classify(pi3, quantile):
    """States from Pi3: RX where Pi3 <= the `quantile` quantile of the sample, PT where Pi3 >= the
    1 - quantile quantile (linear-interpolation quantiles), '-' otherwise (Sect. 3)."""
    p = np.asarray(pi3, dtype=float)
    if np.any(np.isnan(p)):
        raise EnsembleError("a cluster has Pi3 = NaN (no X-ray emission in the aperture?)")
    finite = p[np.isfinite(p)]
    lo, hi = np.quantile(finite, quantile), np.quantile(finite, 1 - quantile)
    return ["RX" if v <= lo else ("PT" if v >= hi else "-") for v in p], lo, hi


def s500_keV_cm2(m500_msun, z, h, omega_m, omega_lambda, omega_b):
    """Eq. (39) at Delta = 500: 3070 keV cm^2 (M h / 1e15)^(2/3) (Delta f_b^2)^(-1/3) E(z)^(-2/3) h^(-4/3)."""
    fb = omega_b / omega_m
    ez = math.sqrt(omega_m * (1 + z) ** 3 + omega_lambda)
    return 3070.0 * (m500_msun * h / 1e15) ** (2 / 3) * (500 * fb * fb) ** (-1 / 3) * ez ** (-2 / 3) * h ** (-4 / 3)


def entropy_keV_cm2(A):
    """S = k_B T / n_e^(2/3) from the entropic function A = P / rho^gamma of the profiles (physical
    (km/s)^2 (Msun/kpc^3)^(-2/3)): k_B T = mu m_p P / rho, n_e = rho (X + (1 - X) / 2) / m_p, so
    S = mu m_p^(5/3) A / (X + (1 - X) / 2)^(2/3)."""
    a_cgs = np.asarray(A, float) * 1e10 * (MSUN / KPC**3) ** (-2 / 3)
    return MU * M_P ** (5 / 3) * a_cgs / (X_H + (1 - X_H) / 2) ** (2 / 3) / KEV


# ---------------------------------------------------------------- reading one cluster
def _prov_float(prov, key, path):
    if key not in prov:
        raise EnsembleError(f"{path}: provenance has no '{key}'")
    return float(prov[key].split()[0])


def read_cluster(ana, cfg):
    """Quantities of one analysis folder: {name: (x, y)} plus scalars {Pi3, M200, M500, z}."""
    q, s = {}, {}

    def need(f):
        p = os.path.join(ana, f)
        if not os.path.exists(p):
            raise EnsembleError(f"{p}: missing (the analysis did not write it)")
        return p

    # Central entropy and the cool-core flag (Sect. 5.1: S0 < 60 keV cm^2), from frame.csv.
    c, _, _ = read_csv(need("frame.csv"))
    s["S0"] = float(c["S0"][0]) if "S0" in c else float("nan")
    s["cool_core"] = int(c["cool_core"][0]) if "cool_core" in c else -1
    c, _, prov = read_csv(need("profiles.csv"))
    r = c["r"]
    for k, v in c.items():
        if k != "r":
            q["prof_" + k] = (r, v)
    z = max(0.0, _prov_float(prov, "redshift", ana))
    m500 = _prov_float(prov, "m500", ana)
    co = cfg["cosmology"]
    if "entropy" in c:
        s500 = s500_keV_cm2(m500, z, co["hubble"], co["omega_m"], co["omega_lambda"], co["omega_b"])
        q["prof_S_S500"] = (r, entropy_keV_cm2(c["entropy"]) / s500)
    if "E_turb" in c and "E_th" in c:
        with np.errstate(all="ignore"):
            q["prof_Eturb_Eth"] = (r, c["E_turb"] / c["E_th"])
    s.update(z=z, M500=m500, M200=_prov_float(prov, "m200", ana))
    for m in cfg["analysis"]["methods"]:
        c, _, _ = read_csv(need(f"filter_{m}_radial.csv"))
        q[f"H_{m}"] = (c["r_r200"], c["H_median_r200"])
        q[f"dv_{m}"] = (c["r_r200"], c["dv_median_sigma200"])
    for tag, f in [("v", "spectrum_v.csv"), ("dv", f"spectrum_dv_{cfg['analysis']['methods'][0]}.csv")]:
        c, _, _ = read_csv(need(f))
        for k in ("E", "E_s", "E_c", "Psi"):
            q[f"spec_{tag}_{k}"] = (c["k_r"], c[k])
    # Fig. 6: both weightings (`isph analyze cluster` writes the configured one as structure_v.csv,
    # the other as structure_v_<weight>.csv); sf_S2* without a suffix are the configured weight's.
    w = cfg["analysis"]["weight"]
    for wt in ("volume", "density"):
        c, _, prov = read_csv(need("structure_v.csv" if wt == w else f"structure_v_{wt}.csv"))
        ok = c["n_pairs"] > 0
        s200 = _prov_float(prov, "sigma200", ana)
        for suf in ([f"_{wt}", ""] if wt == w else [f"_{wt}"]):
            q["sf_S2" + suf] = (c["r_r200"][ok], c["S2_sigma200"][ok])
            q["sf_S2_par" + suf] = (c["r_r200"][ok], c["S2_par"][ok] / s200**2)
            q["sf_S2_perp" + suf] = (c["r_r200"][ok], c["S2_perp"][ok] / s200**2)
    c, _, _ = read_csv(need("power_ratios.csv"))
    row = np.where(c["los"] == 3)[0]
    if len(row) != 1:
        raise EnsembleError(f"{ana}/power_ratios.csv: no los = 3 (rms) row")
    s["Pi3"] = float(c["Pi3"][row[0]])
    return q, s


# ---------------------------------------------------------------- the ensemble
def grids(cfg):
    e = cfg["ensemble"]
    r = np.geomspace(e["r_min"], e["r_max"], e["n_grid"])
    k = np.arange(1, cfg["analysis"]["grid"] // 2 + 1, dtype=float)
    return r, k


def build(cfg, selection, clusters_dir):
    """classification rows, ensemble rows (dicts)."""
    from sample_config import epoch_tag

    data = {}
    for row in selection:
        for ph in cfg["physics"]:
            for z in cfg["epochs"]:
                ana = os.path.join(clusters_dir, row["cluster"], ph, "ana_" + epoch_tag(z))
                data[(row["cluster"], ph, z)] = read_cluster(ana, cfg)
    ds = cfg["dynamical_state"]
    pi3 = [data[(r["cluster"], ds["physics"], ds["epoch"])][1]["Pi3"] for r in selection]
    states, lo, hi = classify(pi3, ds["quantile"])
    cls = [dict(cluster=r["cluster"], box=r["box"], halo=r["halo"], M200_parent=r["M200"],
                M200=data[(r["cluster"], ds["physics"], ds["epoch"])][1]["M200"], Pi3=p, state=st,
                S0={ph: data[(r["cluster"], ph, ds["epoch"])][1]["S0"] for ph in cfg["physics"]},
                cool_core={ph: data[(r["cluster"], ph, ds["epoch"])][1]["cool_core"] for ph in cfg["physics"]})
           for r, p, st in zip(selection, pi3, states)]
    rgrid, kgrid = grids(cfg)
    out = []
    for ph in cfg["physics"]:
        for z in cfg["epochs"]:
            names = sorted(data[(selection[0]["cluster"], ph, z)][0])
            for sub in ("all", "RX", "PT"):
                members = [c["cluster"] for c in cls if sub == "all" or c["state"] == sub]
                if not members:
                    continue
                for name in names:
                    grid = kgrid if name.startswith("spec_") else rgrid
                    ys = []
                    for m in members:
                        x, y = data[(m, ph, z)][0][name]
                        if name.startswith("spec_"):  # integer k~: same bins for every cluster
                            yy = np.full(len(grid), np.nan)
                            idx = np.rint(x).astype(int) - 1
                            ok = (idx >= 0) & (idx < len(grid))
                            yy[idx[ok]] = y[ok]
                            ys.append(yy)
                        else:
                            ys.append(on_grid(x, y, grid))
                    med, p16, p84, n = band(ys)
                    for i in range(len(grid)):
                        out.append(dict(physics=ph, epoch=z, subsample=sub, quantity=name, x=grid[i],
                                        n=int(n[i]), median=med[i], p16=p16[i], p84=p84[i]))
    return cls, (lo, hi), out


def _fmt(v):
    return "nan" if not np.isfinite(v) else f"{v:.10g}"


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def classification_csv(cls, lohi, cfg):
    s = [f"# sample = {cfg['sample']['name']}",
         f"# dynamical_state = Pi3 at z = {cfg['dynamical_state']['epoch']} of {cfg['dynamical_state']['physics']}; "
         f"RX: Pi3 <= {_fmt(lohi[0])} (quantile {cfg['dynamical_state']['quantile']}), PT: Pi3 >= {_fmt(lohi[1])}",
         f"# S0_<physics> [keV cm^2] and cool_core_<physics> (1: S0 < 60 keV cm^2, 0: not, -1: unknown) at z = "
         f"{cfg['dynamical_state']['epoch']} (frame.csv of each analysis)",
         "cluster,box,halo,M200_parent [Msun],M200 [Msun],Pi3 [-],state"
         + "".join(f",S0_{ph} [keV cm^2],cool_core_{ph}" for ph in cfg["physics"])]
    for c in cls:
        s.append(f"{c['cluster']},{c['box']},{c['halo']},{_fmt(c['M200_parent'])},{_fmt(c['M200'])},{_fmt(c['Pi3'])},{c['state']}"
                 + "".join(f",{_fmt(c['S0'][ph])},{c['cool_core'][ph]}" for ph in cfg["physics"]))
    return "\n".join(s) + "\n"


def ensemble_csv(rows, cfg):
    s = [f"# sample = {cfg['sample']['name']}",
         "# x = r/r200 (prof_*, H_*, dv_*, sf_*) or k~ = k L_sp / 2 pi (spec_*); units of each quantity: "
         "analysis/profiles.hpp (prof_S_S500: S / S500 of eq. 39)",
         "physics,epoch,subsample,quantity,x,n,median,p16,p84"]
    for r in rows:
        s.append(f"{r['physics']},{r['epoch']:.2f},{r['subsample']},{r['quantity']},{_fmt(r['x'])},{r['n']},"
                 f"{_fmt(r['median'])},{_fmt(r['p16'])},{_fmt(r['p84'])}")
    return "\n".join(s) + "\n"


def read_ensemble(path):
    """ensemble.csv back: {(physics, epoch, subsample, quantity): dict of arrays x, n, median, p16, p84}."""
    out = {}
    with open(path) as f:
        lines = [l.strip() for l in f if l.strip() and not l.startswith("#")]
    for l in lines[1:]:
        ph, ep, sub, qn, x, n, med, lo, hi = l.split(",")
        d = out.setdefault((ph, float(ep), sub, qn), {k: [] for k in ("x", "n", "median", "p16", "p84")})
        for k, v in zip(("x", "n", "median", "p16", "p84"), (x, n, med, lo, hi)):
            d[k].append(float(v))
    return {k: {kk: np.array(vv) for kk, vv in v.items()} for k, v in out.items()}


# ---------------------------------------------------------------- headline numbers
def _at(d, x0):
    """Median of an ensemble curve at x0 (linear in ln x); beyond the finite range, the end value
    if that end is within a factor 1.5 of x0 (the profiles' first log-bin centre lies above 0.01
    r200), else NaN."""
    m = np.isfinite(d["median"])
    if m.sum() < 2:
        return float("nan")
    x, y = d["x"][m], d["median"][m]
    if x0 < x[0]:
        return float(y[0]) if x[0] <= 1.5 * x0 else float("nan")
    if x0 > x[-1]:
        return float(y[-1]) if x[-1] >= x0 / 1.5 else float("nan")
    return float(np.interp(np.log(x0), np.log(x), y))


def headline(ens, cls, cfg, n_clusters):
    ph = cfg["physics"][0]
    m0 = cfg["analysis"]["methods"][0]
    w = cfg["analysis"]["weight"]
    rows = []

    def get(sub, q, z=0.0, phys=ph):
        return ens.get((phys, z, sub, q))

    def add(what, paper, ours, note=""):
        rows.append((what, paper, ours, note))

    for phys in cfg["physics"]:  # the spectra of every variant (the paper compares ISPH with standard SPH)
        for tag, lab in (("dv", f"delta v ({m0})"), ("v", "v (unfiltered)")):
            d = get("all", f"spec_{tag}_E", phys=phys)
            if d is None:
                continue
            m = np.isfinite(d["median"]) & (d["median"] > 0)
            k, e = d["x"][m], d["median"][m]
            ipk = int(np.argmax(e))
            add(f"peak k~ of the {w}-weighted spectrum of {lab}, {phys}, all clusters", "~10-20 (Fig. 3)",
                f"{k[ipk]:.0f}", f"N_g = {cfg['analysis']['grid']}: k~ <= {cfg['analysis']['grid'] // 2}")
            sel = k >= max(k[ipk], 2)
            if sel.sum() >= 3:
                slope = np.polyfit(np.log(k[sel]), np.log(e[sel]), 1)[0]
                add(f"slope alpha of E(k~) above the peak, {lab}, {phys}", "~ -2 (Fig. 3)", f"{slope:.2f}",
                    f"fit over k~ = {k[sel][0]:.0f}..{k[sel][-1]:.0f}")
            p = get("all", f"spec_{tag}_Psi", phys=phys)
            kk = p["x"] > 10
            val = np.nanmean(p["median"][kk]) if kk.any() else float("nan")
            add(f"Psi = E_c / E at k~ > 10, {lab}, {phys}", "~0.3-0.4 (Figs. 3, 5)", _fmt3(val),
                "" if kk.any() else f"no k~ > 10 on N_g = {cfg['analysis']['grid']}")
    for sub in ("RX", "PT"):
        d = get(sub, "prof_Eturb_Eth")
        if d is not None:
            m = d["x"] <= 1.0
            add(f"max over r <= r200 of median E_turb/E_th, {sub}", "<~ 1% (Fig. 9)", _fmt3(np.nanmax(d["median"][m])))
    for sub in ("RX", "PT"):
        d = get(sub, "prof_eps_d")
        if d is not None:
            add(f"eps_d(H_th1) at 0.01 r200 / r200, {sub} [sigma200^3/r200]",
                "RX ~8e-3 / ~2e-3 (Fig. 7)" if sub == "RX" else "~const (Fig. 7)",
                f"{_fmt3(_at(d, 0.01))} / {_fmt3(_at(d, 1.0))}", f"filter {m0}")
    d = get("RX", "prof_f_omega")
    if d is not None:
        add("f_omega at 0.5 r200 / r200, RX", ">~95% / ~80% (Fig. 10, cooling runs)",
            f"{_fmt3(_at(d, 0.5))} / {_fmt3(_at(d, 1.0))}")
    par, perp = get("all", "sf_S2_par"), get("all", "sf_S2_perp")
    if par is not None:
        with np.errstate(all="ignore"):
            ratio = np.nanmedian(perp["median"] / par["median"])
        add("S2_perp / S2_par (median over r)", "~2 (Fig. 6)", _fmt3(ratio))
    for st, paper in (("RX", "[-9.4, -8]"), ("PT", "[-6, -4]")):
        p = [c["Pi3"] for c in cls if c["state"] == st]
        add(f"Pi3(r500) range of {st} ({len(p)} clusters)", paper,
            f"[{min(p):.2f}, {max(p):.2f}]" if p else "none")
    for phys in cfg["physics"]:  # the cool-core count of Sect. 5.1 (cooling runs of the RX subsample)
        rx = [c for c in cls if c["state"] == "RX"]
        known = [c for c in rx if c["cool_core"][phys] >= 0]
        n_cc = sum(c["cool_core"][phys] == 1 for c in known)
        s0 = [c["S0"][phys] for c in known if np.isfinite(c["S0"][phys])]
        add(f"RX clusters with S0 < 60 keV cm^2 (cool cores), {phys}",
            "~46 of ~50 (Sect. 5.1, cooling runs)" if "radiative" in phys else "none expected (adiabatic)",
            f"{n_cc} of {len(known)}" + (f"; median S0 {np.median(s0):.3g} keV cm^2" if s0 else ""),
            f"{len(rx) - len(known)} RX without S0" if len(known) < len(rx) else "")
    m = [c["M200"] * cfg["cosmology"]["hubble"] for c in cls]
    add("M200 range at z = 0 [h^-1 Msun]", "1.8e13 .. 1.7e15 (191 clusters)", f"{min(m):.2g} .. {max(m):.2g}")
    lines = [f"# Results of the sample `{cfg['sample']['name']}`", "",
             f"{n_clusters} clusters ({sum(c['state'] == 'RX' for c in cls)} RX, "
             f"{sum(c['state'] == 'PT' for c in cls)} PT), zoom lattice {cfg['zoom']['n_lattice']}^3 "
             f"(paper: 191 clusters, 74^3), physics {', '.join(cfg['physics'])}, spectrum grid "
             f"{cfg['analysis']['grid']}^3 (paper 128^3), {w}-weighted; values are ensemble medians at z = 0 "
             f"of `{ph}` unless said. Generated by scripts/sample_ensemble.py from ensemble.csv.", "",
             "| quantity | paper (Valdarnini 2019) | ours | note |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(lines) + "\n"


def _fmt3(v):
    return "nan" if not np.isfinite(v) else f"{v:.3g}"


def main(argv):
    if len(argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    import sample_config
    from sample_select import read_selection

    cfg = sample_config.load(argv[1])
    selection = read_selection(argv[2])
    if not selection:
        print(f"sample_ensemble: {argv[2]}: no clusters", file=sys.stderr)
        return 2
    out = argv[4]
    os.makedirs(out, exist_ok=True)
    try:
        cls, lohi, rows = build(cfg, selection, argv[3])
    except EnsembleError as err:
        print(f"sample_ensemble: {err}", file=sys.stderr)
        return 2
    write_atomic(os.path.join(out, "classification.csv"), classification_csv(cls, lohi, cfg))
    write_atomic(os.path.join(out, "ensemble.csv"), ensemble_csv(rows, cfg))
    ens = read_ensemble(os.path.join(out, "ensemble.csv"))
    write_atomic(os.path.join(out, "results.md"), headline(ens, cls, cfg, len(selection)))
    n_rx = sum(c["state"] == "RX" for c in cls)
    n_pt = sum(c["state"] == "PT" for c in cls)
    print(f"sample_ensemble: {len(selection)} clusters ({n_rx} RX, {n_pt} PT; Pi3 quartiles {lohi[0]:.3f}, "
          f"{lohi[1]:.3f}); wrote {out}/classification.csv, ensemble.csv, results.md")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
