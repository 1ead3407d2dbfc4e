#!/usr/bin/python3
"""The highly relaxed cool-core cluster of a sample (Valdarnini 2019, Sect. 5.2, Figs. 13-16).

    sample_coolcore.py select CONFIG CLASSIFICATION_CSV CLUSTERS_DIR OUT_CSV
    sample_coolcore.py report CONFIG SELECTION_CSV CLUSTERS_DIR OUT_DIR

select: the cool cores are the clusters whose radiative run has S0 < coolcore.s0_max (60 keV cm^2,
  Sect. 5.1) at z = 0 (frame.csv of CLUSTERS_DIR/<cl>/radiative/ana_z0.00); the chosen one has the
  lowest Pi3(r500) of its radiative run among them ("the lowest subsample value of Pi3", Sect. 5.2).
  No cool core (coarse zooms: the core is a few kernels wide, no star forms): the lowest Pi3 of the
  sample's classification (ensemble/classification.csv, dynamical_state.physics), flagged
  `fallback` in OUT_CSV and in results.md. OUT_CSV: every cluster's S0, Pi3 and the choice.
report: for the chosen cluster and each coolcore epoch, its four runs AD, CR, CR STD, CR HR
  (CLUSTERS_DIR/<cl>/<variant>/ana_<z>/ of `isph analyze cluster`, cc_<z>/ of the stage's extra
  profiles and structure functions) -> OUT_DIR/figures/fig13..16_<z>.png, OUT_DIR/coolcore.csv (the
  plotted curves) and OUT_DIR/results.md (the Sect. 5.2 conclusions, paper vs ours).
"""
import math
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from figures import read_csv  # noqa: E402  (the one reader of our CSV format)
from sample_ensemble import write_atomic  # noqa: E402

CR_VARIANT = "radiative"
COL = {"AD": "C0", "CR": "C3", "CR STD": "C2", "CR HR": "m"}  # the colours of Fig. 13's caption
LS = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 3)), (0, (8, 2)))
# Hitomi (H16) line-of-sight dispersion in the Perseus core, 164 km/s at 30-60 kpc, in units of
# Perseus's sigma200 ~ 1300 km/s at r / r200 ~ 45 kpc / 1.8 Mpc (Sect. 5.2, the dot of Fig. 15).
HITOMI = (45.0 / 1800.0, 164.0 / 1300.0)
KPC_KMS_GYR = 0.977792  # 1 kpc / (km/s) in Gyr


class CoolCoreError(ValueError):
    pass


# ---------------------------------------------------------------- the selection rule (unit-tested)
def choose(rows, s0_max=60.0):
    """rows: dicts with cluster, Pi3_class (the classification's Pi3), Pi3_cr and S0_cr (the
    radiative run's Pi3 and S0 at z = 0). Returns (row, rule, note): rule `cool_core` (the lowest
    Pi3_cr among S0_cr < s0_max) or `fallback` (no cool core: the lowest Pi3_class)."""
    if not rows:
        raise CoolCoreError("no clusters to choose from")
    s0 = np.array([float(r.get("S0_cr", float("nan"))) for r in rows])
    if not np.isfinite(s0).any():
        raise CoolCoreError(f"no cluster has an S0 of its `{CR_VARIANT}` run (the cool-core criterion, "
                            f"Sect. 5.2, needs the radiative runs of the sample)")
    cc = [r for r, s in zip(rows, s0) if np.isfinite(s) and s < s0_max]
    unknown = int((~np.isfinite(s0)).sum())
    if cc:
        pick = [r for r in cc if np.isfinite(float(r["Pi3_cr"]))]
        if not pick:
            raise CoolCoreError("the cool cores have no finite Pi3 of their radiative run")
        best = min(pick, key=lambda r: (float(r["Pi3_cr"]), r["cluster"]))
        note = (f"{len(cc)} cool core(s) (S0 < {s0_max:g} keV cm^2 in the radiative run at z = 0) of "
                f"{len(rows)} clusters; the lowest Pi3(r500) of the radiative run among them")
        rule = "cool_core"
    else:
        pick = [r for r in rows if np.isfinite(float(r["Pi3_class"]))]
        if not pick:
            raise CoolCoreError("no cluster has a finite Pi3 of the classification")
        best = min(pick, key=lambda r: (float(r["Pi3_class"]), r["cluster"]))
        fin = s0[np.isfinite(s0)]
        note = (f"FALLBACK: no cool core -- no cluster's radiative run has S0 < {s0_max:g} keV cm^2 at z = 0 "
                f"(S0 from {fin.min():.3g} to {fin.max():.3g} keV cm^2); chosen instead: the lowest Pi3(r500) "
                f"of the sample's classification (the most relaxed cluster), not a cool core")
        rule = "fallback"
    if unknown:
        note += f"; {unknown} cluster(s) without an S0 counted as no cool core"
    return best, rule, note


def read_table(path):
    """A CSV of ours with text columns (classification.csv, selection.csv): rows of str dicts
    keyed by the column name without its unit, and the comment lines."""
    comments, header, rows = [], None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("#"):
                comments.append(line[2:])
            elif header is None:
                header = [h.split(" [")[0] for h in line.split(",")]
            elif line:
                rows.append(dict(zip(header, line.split(","))))
    if header is None:
        raise CoolCoreError(f"{path}: no header line")
    return rows, comments


def _pi3(ana):
    c, _, _ = read_csv(os.path.join(ana, "power_ratios.csv"))
    row = np.where(c["los"] == 3)[0]
    if len(row) != 1:
        raise CoolCoreError(f"{ana}/power_ratios.csv: no los = 3 (rms) row")
    return float(c["Pi3"][row[0]])


def selection_rows(cfg, classification, clusters_dir):
    """The choose() table: the classification's rows plus the radiative runs' S0 and Pi3 at z = 0."""
    cls, _ = read_table(classification)
    out = []
    for r in cls:
        ana = os.path.join(clusters_dir, r["cluster"], CR_VARIANT, "ana_z0.00")
        if not os.path.isdir(ana):
            raise CoolCoreError(f"{ana}: missing (the sample's radiative analysis at z = 0)")
        fr, _, _ = read_csv(os.path.join(ana, "frame.csv"))
        out.append(dict(cluster=r["cluster"], box=r["box"], halo=r["halo"], state=r["state"],
                        Pi3_class=float(r["Pi3"]), Pi3_cr=_pi3(ana), S0_cr=float(fr["S0"][0]),
                        M200_cr=float(fr["m200"][0])))
    return out


def selection_csv(cfg, rows, best, rule, note):
    ds = cfg["dynamical_state"]
    s = [f"# sample = {cfg['sample']['name']}",
         f"# criterion = the lowest Pi3(r500) of the {CR_VARIANT} run at z = 0 among the cool cores "
         f"(S0 < {cfg['coolcore']['s0_max']:g} keV cm^2 in that run at z = 0; Valdarnini 2019 Sect. 5.2); "
         f"none: the lowest Pi3 of the classification ({ds['physics']} at z = {ds['epoch']:g}), flagged fallback",
         f"# rule = {rule}", f"# chosen = {best['cluster']}", f"# note = {note}",
         f"cluster,box,halo,state,Pi3_class [-],Pi3_{CR_VARIANT} [-],S0_{CR_VARIANT} [keV cm^2],"
         f"M200_{CR_VARIANT} [Msun],cool_core,chosen"]
    for r in rows:
        cc = int(np.isfinite(r["S0_cr"]) and r["S0_cr"] < cfg["coolcore"]["s0_max"])
        s.append(f"{r['cluster']},{r['box']},{r['halo']},{r['state']},{r['Pi3_class']:.10g},{r['Pi3_cr']:.10g},"
                 f"{r['S0_cr']:.10g},{r['M200_cr']:.10g},{cc},{int(r['cluster'] == best['cluster'])}")
    return "\n".join(s) + "\n"


def read_choice(path):
    """The chosen row of a selection.csv, with `rule` and `note` from its header."""
    rows, comments = read_table(path)
    meta = dict(c.split(" = ", 1) for c in comments if " = " in c)
    chosen = [r for r in rows if r.get("chosen") == "1"]
    if len(chosen) != 1 or "rule" not in meta:
        raise CoolCoreError(f"{path}: not a coolcore selection (one chosen row and a rule)")
    return dict(chosen[0], rule=meta["rule"], note=meta.get("note", ""))


# ---------------------------------------------------------------- the four runs
def value_at(x, y, x0):
    """y at x0, linear in ln x over the finite points; beyond them the end value if that end lies
    within a factor 1.5 of x0 (the first log bin's centre is 0.0114 r200), else NaN."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(x) & np.isfinite(y) & (x > 0)
    if m.sum() < 2:
        return float("nan")
    x, y = x[m], y[m]
    o = np.argsort(x)
    x, y = x[o], y[o]
    if x0 < x[0]:
        return float(y[0]) if x[0] <= 1.5 * x0 else float("nan")
    if x0 > x[-1]:
        return float(y[-1]) if x[-1] >= x0 / 1.5 else float("nan")
    return float(np.interp(np.log(x0), np.log(x), y))


def _prov_num(prov, key):
    return float(prov[key].split()[0])


def read_run(cfg, ana, cc):
    """One run's curves (x, y) in the paper's units and its scalars."""
    a = cfg["analysis"]
    m0 = a["methods"][0]
    w2 = "volume" if a["weight"] == "density" else "density"
    q, s = {}, {}
    p, _, prov = read_csv(os.path.join(ana, "profiles.csv"))
    r = p["r"]
    for k in ("enstrophy", "f_omega", "eps_d", "dv", "l", "P_BV", "P_stir", "t_cool", "t_ff", "t_ff_rho", "Fr",
              "alpha_S", "Omega_K"):
        q[k] = (r, p[k])
    g = re.search(r"gamma = ([0-9.eE+-]+)", prov.get("thermodynamics", ""))
    gamma = float(g.group(1)) if g else 5.0 / 3.0
    # Fig. 16 as the paper draws it: omega_BV = Omega_K sqrt(alpha_S / gamma) with alpha_S = 1.1
    # (eq. 44), up to the radius where the local dlnS/dlnr is still > 0 (r_max(S)).
    pos = np.isfinite(p["alpha_S"]) & (p["alpha_S"] > 0)
    first_neg = int(np.argmin(pos)) if not pos.all() else len(r)  # the first bin with alpha_S <= 0
    s["r_max_S"] = float(r[first_neg - 1]) if first_neg > 0 else float("nan")
    inside = np.arange(len(r)) < first_neg
    with np.errstate(all="ignore"):
        wbv = np.where(inside & (p["Omega_K"] > 0), p["Omega_K"] * math.sqrt(1.1 / gamma), np.nan)
        q["P_BV_a11"] = (r, 2 * math.pi / wbv)
        q["Fr_a11"] = (r, p["dv"] / (wbv * p["l"]))
    s["r200_kpc"], s["sigma200"] = _prov_num(prov, "r200"), _prov_num(prov, "sigma200")
    s["t200_Gyr"] = s["r200_kpc"] / s["sigma200"] * KPC_KMS_GYR
    s["m200"] = _prov_num(prov, "m200")
    prof = {m0: p}
    for m in cfg["coolcore"]["methods"]:
        if m != m0:
            prof[m], _, _ = read_csv(os.path.join(cc, f"profiles_{m}.csv"))
    for m in cfg["coolcore"]["methods"]:
        q[f"eps_d_{m}"] = (prof[m]["r"], prof[m]["eps_d"])
        q[f"dv_{m}"] = (prof[m]["r"], prof[m]["dv"])
    # Both weightings are in velocity^2 (`isph analyze` weights by sqrt(rho / <rho>), <rho> over
    # the gas within r200), so one sigma200^2 puts them on Fig. 13's axis.
    for tag, f in ((a["weight"], os.path.join(ana, "structure_v.csv")),
                   (w2, os.path.join(ana, f"structure_v_{w2}.csv"))):
        c, _, sp = read_csv(f)
        ok = c["n_pairs"] > 0
        s2 = _prov_num(sp, "sigma200") ** 2
        q[f"S2_par_{tag}"] = (c["r_r200"][ok], c["S2_par"][ok] / s2)
        q[f"S2_perp_{tag}"] = (c["r_r200"][ok], c["S2_perp"][ok] / s2)
    for tag, f in (("v", "spectrum_v.csv"), ("dv", f"spectrum_dv_{m0}.csv")):
        c, _, _ = read_csv(os.path.join(ana, f))
        for k in ("E", "E_s", "E_c", "Psi"):
            q[f"spec_{tag}_{k}"] = (c["k_r"], c[k])
    fr, _, _ = read_csv(os.path.join(ana, "frame.csv"))
    s.update(S0=float(fr["S0"][0]), n200=int(fr["n200"][0]), n_gas=int(fr["n_gas"][0]),
             n_star_500=int(fr["n_star_500"][0]) if "n_star_500" in fr else -1)
    s["Pi3"] = _pi3(ana)
    return q, s


# ---------------------------------------------------------------- figures (style of sample_figures.py)
def _line(ax, xy, color, label, ls="-", lw=1.5, logy=True):
    x, y = np.asarray(xy[0], float), np.asarray(xy[1], float)
    m = np.isfinite(x) & np.isfinite(y) & (x > 0)
    if logy:
        m &= y > 0
    if m.any():
        ax.plot(x[m], y[m], linestyle=ls, color=color, lw=lw, label=label)


def _finish(fig, axs, path, linear=()):
    for ax in np.ravel(axs):
        ax.set_xscale("log")
        if ax.has_data() and ax not in linear:
            ax.set_yscale("log")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def _save(fig, axs, xlabel, fig_title, path, made, linear=()):
    """Labels and titles the panels, writes the figure (atomically) and records its path."""
    for ax in np.ravel(axs):
        ax.set_xlabel(xlabel)
        ax.set_title(fig_title)
    _finish(fig, axs, path, linear)
    import matplotlib.pyplot as plt
    plt.close(fig)
    made.append(path)


def figures(cfg, runs, cl, tag, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = cfg["analysis"]
    w, methods = a["weight"], cfg["coolcore"]["methods"]
    w2 = "volume" if w == "density" else "density"
    made = []
    title = f"{cl}, z = {tag[1:]}"

    # Fig. 13: enstrophy (eq. 40) of the four runs; S2_par / S2_perp (eq. 28), thick: the sample's
    # weighting (all runs), thin: the other one (AD and CR, transverse only, as the paper).
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for lab, (q, _) in runs.items():
        _line(axs[0], q["enstrophy"], COL[lab], lab)
        _line(axs[1], q[f"S2_perp_{w}"], COL[lab], f"S2_perp {lab} ({w})", lw=2.5)
        _line(axs[1], q[f"S2_par_{w}"], COL[lab], f"S2_par {lab} ({w})", ls="--", lw=2.5)
        if lab in ("AD", "CR"):
            _line(axs[1], q[f"S2_perp_{w2}"], COL[lab], f"S2_perp {lab} ({w2})", lw=0.8)
    axs[0].set_ylabel("enstrophy [(sigma200 / r200)^2]")
    axs[1].set_ylabel("S2 / sigma200^2")
    _save(fig, axs, "r / r200", f"Fig. 13: {title}", os.path.join(out, f"fig13_enstrophy_structure_{tag}.png"), made)

    # Fig. 14: solenoidal spectra E_s(k~) of v (the sample's weighting) and Psi = E_c / (E_c + E_s).
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for lab, (q, _) in runs.items():
        _line(axs[0], q["spec_v_E_s"], COL[lab], lab)
        _line(axs[1], q["spec_v_Psi"], COL[lab], lab, logy=False)
    axs[1].axhline(0.1, color="k", lw=0.6, ls=":")
    axs[0].set_ylabel(f"E_s(k~), {w}-weighted (eq. 25)")
    axs[1].set_ylabel("Psi = E_c / (E_c + E_s)")
    _save(fig, axs, "k~ = k L_sp / 2 pi", f"Fig. 14: {title}", os.path.join(out, f"fig14_solenoidal_spectra_{tag}.png"),
          made, linear=(axs[1],))

    # Fig. 15: eps_d = dv^3 / l and dv per filter (line style) and run (colour).
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for lab, (q, _) in runs.items():
        for i, m in enumerate(methods):
            _line(axs[0], q[f"eps_d_{m}"], COL[lab], f"{lab}, H ({m})", ls=LS[i % len(LS)])
            _line(axs[1], q[f"dv_{m}"], COL[lab], f"{lab}, H ({m})", ls=LS[i % len(LS)])
    axs[1].plot([HITOMI[0]], [HITOMI[1]], "ko", label="Hitomi, Perseus (rescaled)")
    axs[0].set_ylabel("eps_d [sigma200^3 / r200]")
    axs[1].set_ylabel("dv / sigma200")
    _save(fig, axs, "r / r200", f"Fig. 15: {title}", os.path.join(out, f"fig15_eps_dv_{tag}.png"), made)

    # Fig. 16: CR's timescales (Gyr) as in the paper; P_BV, P_stir of all runs; Fr (eq. 45).
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.2))
    q, s = runs["CR"]
    t = s["t200_Gyr"]
    sc = lambda xy: (xy[0], xy[1] * t)  # noqa: E731
    _line(axs[0], sc(q["P_BV"]), "C3", "P_BV (local alpha_S)")
    _line(axs[0], sc(q["P_BV_a11"]), "C3", "P_BV (alpha_S = 1.1, r < r_max(S))", ls="--")
    _line(axs[0], sc(q["P_stir"]), "k", "P_stir = 2 pi l / dv")
    _line(axs[0], sc(q["t_cool"]), "C2", "t_cool")
    _line(axs[0], sc(q["t_ff_rho"]), "C0", "t_ff = 1 / sqrt(G rho)", ls="--")
    axs[0].set_ylabel("time [Gyr]")
    axs[0].set_title(f"Fig. 16: CR, {title}")
    for lab, (qq, ss) in runs.items():
        tt = ss["t200_Gyr"]
        _line(axs[1], (qq["P_BV"][0], qq["P_BV"][1] * tt), COL[lab], f"P_BV {lab}")
        _line(axs[1], (qq["P_stir"][0], qq["P_stir"][1] * tt), COL[lab], f"P_stir {lab}", ls="--")
        _line(axs[2], qq["Fr"], COL[lab], f"Fr {lab} (local alpha_S)")
    _line(axs[2], q["Fr_a11"], COL["CR"], "Fr CR (alpha_S = 1.1)", ls="--")
    axs[2].axhline(0.1, color="k", lw=0.6, ls=":")
    axs[2].axhline(1.0, color="k", lw=0.6)
    axs[1].set_ylabel("time [Gyr]")
    axs[1].set_title("P_BV (solid), P_stir (dashed)")
    axs[2].set_ylabel("Fr = dv / (omega_BV l)")
    axs[2].set_title("Froude number (eq. 45)")
    for ax in axs:
        ax.set_xlabel("r / r200")
    p = os.path.join(out, f"fig16_timescales_{tag}.png")
    _finish(fig, axs, p)
    plt.close(fig)
    made.append(p)
    return made


# ---------------------------------------------------------------- results.md rows (Sect. 5.2)
def _f(v):
    return "nan" if not np.isfinite(v) else f"{v:.3g}"


def _ratio(qa, qb, x0):
    va, vb = value_at(*qa, x0), value_at(*qb, x0)
    return va / vb if np.isfinite(va) and np.isfinite(vb) and vb != 0 else float("nan")


def conclusions(cfg, runs, z, res):
    """(quantity, paper, ours, resolution) rows of the paper's Sect. 5.2 conclusions at epoch z."""
    m0 = cfg["analysis"]["methods"][0]
    q = {lab: r[0] for lab, r in runs.items()}
    rows = []
    for x0 in (0.01, 0.1):
        rows.append((f"enstrophy eps^HR / eps^CR at {x0:g} r200, z = {z:g}", "~1 at all radii (Fig. 13)",
                     _f(_ratio(q["CR HR"]["enstrophy"], q["CR"]["enstrophy"], x0)), res["hr"]))
    rows.append((f"enstrophy eps^STD / eps^CR at 0.01 r200, z = {z:g}",
                 "almost an order of magnitude below 1 (Fig. 13)",
                 _f(_ratio(q["CR STD"]["enstrophy"], q["CR"]["enstrophy"], 0.01)), res["cr"]))
    rows.append((f"enstrophy eps^STD / eps^CR at 0.1 r200, z = {z:g}", "begins to deviate (Fig. 13)",
                 _f(_ratio(q["CR STD"]["enstrophy"], q["CR"]["enstrophy"], 0.1)), res["cr"]))
    rows.append((f"eps_d^HR / eps_d^CR (H {m0}) at 0.01 / 0.1 r200, z = {z:g}", "very similar (Fig. 15)",
                 f"{_f(_ratio(q['CR HR']['eps_d'], q['CR']['eps_d'], 0.01))} / "
                 f"{_f(_ratio(q['CR HR']['eps_d'], q['CR']['eps_d'], 0.1))}", res["hr"]))
    for lab in ("CR", "CR HR"):
        k, psi = q[lab]["spec_v_Psi"]
        sel = (k >= 10) & np.isfinite(psi)
        val = float(np.mean(psi[sel])) if sel.any() else float("nan")
        rows.append((f"Psi(k~ >= 10) of v, {lab}, z = {z:g} (mean over k~ = 10..{int(k.max())})",
                     "~0.1 (Fig. 14; sample average ~0.3)", _f(val),
                     f"{res['hr'] if lab == 'CR HR' else res['cr']}; N_g = {cfg['analysis']['grid']}"))
    r, fr = q["CR"]["Fr"]
    sel = (r <= 0.1) & np.isfinite(fr)
    rows.append((f"max Fr (local alpha_S) inside 0.1 r200, CR, z = {z:g}", "<~ 0.1 (Fig. 16)",
                 _f(float(np.max(fr[sel]))) if sel.any() else "nan (alpha_S <= 0 everywhere inside 0.1 r200)",
                 res["cr"] + f"; {int(sel.sum())} of {int((r <= 0.1).sum())} bins with alpha_S > 0"))
    rmax = runs["CR"][1]["r_max_S"]
    r, fr = q["CR"]["Fr_a11"]
    lim = min(0.1, rmax) if np.isfinite(rmax) else float("nan")
    sel = (r <= lim) & np.isfinite(fr) if np.isfinite(lim) else np.zeros(len(r), bool)
    rows.append((f"max Fr (alpha_S = 1.1, the paper's choice) inside min(0.1 r200, r_max(S)), CR, z = {z:g}",
                 "<~ 0.1 (Fig. 16; r_max(S) ~ 0.08 r200)",
                 _f(float(np.max(fr[sel]))) if sel.any() else "nan (dlnS/dlnr <= 0 at the first bin)",
                 res["cr"] + f"; r_max(S) = {_f(rmax)} r200"))
    # eq. (46): t_ff < P_BV <~ t_cool < P_stir over the probed range 0.01-0.05 r200 (Fornax, Fig. 16)
    r = q["CR"]["P_BV"][0]
    sel = (r >= 0.01 / 1.5) & (r <= 0.05)
    tff, pbv, tc, pst = (q["CR"][k][1][sel] for k in ("t_ff_rho", "P_BV_a11", "t_cool", "P_stir"))
    ok = np.isfinite(tff) & np.isfinite(pbv) & np.isfinite(tc) & np.isfinite(pst)
    holds = (tff < pbv) & (pbv < tc * 1.5) & (tc < pst)
    rows.append((f"t_ff < P_BV <~ t_cool < P_stir (eq. 46), CR, bins in 0.01-0.05 r200, z = {z:g}",
                 "holds (Fig. 16)", f"{int((holds & ok).sum())} of {int(sel.sum())} bins"
                 + (f" ({int((~ok).sum())} with a NaN)" if (~ok).any() else ""),
                 res["cr"] + "; P_BV with alpha_S = 1.1, '<~' taken as < 1.5x"))
    d = value_at(*q["CR"][f"dv_{m0}"], HITOMI[0])
    rows.append((f"dv(H {m0}) / sigma200 at {HITOMI[0]:.3g} r200, CR, z = {z:g}",
                 f"~0.2 (Fig. 15; Hitomi, Perseus: {HITOMI[1]:.3g})", _f(d), res["cr"]))
    return rows


def report(cfg, sel_path, clusters_dir, out):
    from sample_config import epoch_tag

    ch = read_choice(sel_path)
    cl = ch["cluster"]
    cc = cfg["coolcore"]
    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    n, nh = cfg["zoom"]["n_lattice"], cc["n_lattice_hr"]
    lines = ["", f"## The cool-core cluster (Sect. 5.2, Figs. 13-16): `{cl}`", "",
             f"Selection (`coolcore/selection.csv`): **{ch['rule']}** -- {ch['note']}. "
             f"Chosen: `{cl}` ({ch['state']} in the classification, Pi3 {float(ch['Pi3_class']):.3g}), Pi3(r500) of the radiative run "
             f"{float(ch['Pi3_' + CR_VARIANT]):.3g}, S0 {float(ch['S0_' + CR_VARIANT]):.3g} keV cm^2, M200 "
             f"{float(ch['M200_' + CR_VARIANT]) * cfg['cosmology']['hubble']:.3g} h^-1 Msun (paper: cl = 133, "
             f"Pi3 = -9.4, M200 = 1.04e14 h^-1 Msun, a cool core of a ~200-cluster sample).", "",
             f"Runs: AD = adiabatic, CR = radiative, CR STD = radiative_std ({n}^3 zoom lattice), CR HR = "
             f"radiative on a {nh}^3 lattice ({(nh / n) ** 3:.2f}x the particles; paper ~2x, 74^3 baseline). "
             f"Generated by scripts/sample_coolcore.py from the runs' analysis CSVs.", ""]
    curves = ["epoch,run,quantity,x,y"]
    for z in cc["epochs"]:
        tag = epoch_tag(z)
        runs = {}
        for lab, var in cc["runs"].items():
            d = os.path.join(clusters_dir, cl, var)
            runs[lab] = read_run(cfg, os.path.join(d, f"ana_{tag}"), os.path.join(d, f"cc_{tag}"))
        for lab, (q, _) in runs.items():
            for k in sorted(q):
                for x, y in zip(*q[k]):
                    curves.append(f"{z:.2f},{lab},{k},{x:.8g},{y:.8g}")
        sc, sh = runs["CR"][1], runs["CR HR"][1]
        res = {"cr": f"{n}^3 lattice, {sc['n200']} particles in r200 (CR)",
               "hr": f"{nh}^3 vs {n}^3 lattice, {sh['n200']} vs {sc['n200']} particles in r200"}
        figures(cfg, runs, cl, tag, os.path.join(out, "figures"))
        stars = ", ".join(f"{lab} {s['n_star_500']}" for lab, (_, s) in runs.items() if lab != "AD")
        lines += [f"At z = {z:g}: S0 [keV cm^2] " + ", ".join(f"{lab} {_f(s['S0'])}" for lab, (_, s) in runs.items())
                  + f"; star particles within r500: {stars}.", "",
                  "| quantity | paper (Valdarnini 2019) | ours | resolution |", "|---|---|---|---|"]
        lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in conclusions(cfg, runs, z, res)]
        lines.append("")
    write_atomic(os.path.join(out, "coolcore.csv"), "\n".join(curves) + "\n")
    write_atomic(os.path.join(out, "results.md"), "\n".join(lines))
    return cl


def main(argv):
    import sample_config

    if len(argv) != 6 or argv[1] not in ("select", "report"):
        print(__doc__, file=sys.stderr)
        return 2
    cfg = sample_config.load(argv[2])
    if not cfg["coolcore"]["enabled"]:
        print("sample_coolcore: coolcore.enabled is false in this configuration", file=sys.stderr)
        return 2
    try:
        if argv[1] == "select":
            rows = selection_rows(cfg, argv[3], argv[4])
            best, rule, note = choose(rows, cfg["coolcore"]["s0_max"])
            os.makedirs(os.path.dirname(os.path.abspath(argv[5])), exist_ok=True)
            write_atomic(argv[5], selection_csv(cfg, rows, best, rule, note))
            print(f"sample_coolcore: chose {best['cluster']} ({rule}): {note}")
        else:
            cl = report(cfg, argv[3], argv[4], argv[5])
            print(f"sample_coolcore: {cl}: wrote {argv[5]}/results.md, coolcore.csv, figures/")
    except (CoolCoreError, OSError, KeyError) as err:
        print(f"sample_coolcore: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
