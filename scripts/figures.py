#!/usr/bin/python3
"""Figures of an `isph analyze cluster --out DIR` run, in the style of Valdarnini (2019).

Usage:  scripts/figures.py DIR            (PNGs go to DIR/figures/)
        scripts/figures.py --equilibrium SNAP_T0 SNAP_T1 OUTDIR
            hydrostatic-equilibrium check of an unstirred idealised-cluster run (ISPH snapshots
            in a static NFW potential): shell-mean SPH density at t1 vs t0 inside r500 and the
            mass-weighted radial velocity rms inside r500 in units of sigma200; writes
            OUTDIR/equilibrium.png, prints PASS/FAIL (|drho/rho| < 10% in every shell,
            v_r,rms < 0.05 sigma200) and exits 1 on FAIL.

Reads whatever the analysis produced (each figure is skipped when its inputs are absent):
  spectra.png          E(k), E_s, E_c of v and of delta v, and Psi(k) = E_c / E     (Figs. 2-3)
  filter_lengths.png   H(r)/r200 (median, quartiles; per-particle cloud) and dv(r)   (Figs. 4-5)
  structure.png        S2(r), S2_par, S2_perp / sigma200^2                           (Sect. 4.1)
  dissipation.png      eps_d, turbulent heating Gamma_t vs radiative cooling Gamma_c (Figs. 13-14)
  energies.png         E_th, E_kin, E_turb and E_turb / E_th                         (Fig. 15)
  enstrophy.png        enstrophy, filling factor f_omega, enstrophy sources          (eqs. 40-43)
  timescales.png       t_cool, t_ff, P_BV, P_stir and the Froude number              (Fig. 16)
  shocks.png           Mach-number distribution of the shock finder                  (Appendix A)
CSV format: analysis/outputs.hpp ('#' provenance lines, then a "name [unit]" header).
"""
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    """Columns (dict name -> array), units (dict name -> unit), provenance (dict)."""
    prov, header, rows = {}, None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("#"):
                if " = " in line:
                    k, v = line[2:].split(" = ", 1)
                    prov[k] = v
                continue
            if header is None:
                header = line.split(",")
                continue
            if line:
                rows.append([float(x) for x in line.split(",")])
    names = [h.split(" [")[0] for h in header]
    units = {n: (h.split(" [", 1)[1][:-1] if " [" in h else "") for n, h in zip(names, header)}
    a = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return {n: a[:, i] for i, n in enumerate(names)}, units, prov


def title_of(prov):
    snap = os.path.basename(prov.get("snapshot", "?"))
    r200 = prov.get("r200", "?")
    s200 = prov.get("sigma200", "?")
    return f"{snap}: r200 = {r200}, sigma200 = {s200}"


def positive(x, y):
    m = np.isfinite(x) & np.isfinite(y) & (y > 0) & (x > 0)
    return x[m], y[m]


def fig_spectra(d, out):
    files = [os.path.join(d, "spectrum_v.csv")] + sorted(glob.glob(os.path.join(d, "spectrum_dv_*.csv")))
    files = [f for f in files if os.path.exists(f)]
    if not files:
        return None
    fig, (ax, axp) = plt.subplots(2, 1, figsize=(6.4, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    prov = {}
    for f, col in zip(files, ["C0", "C3", "C2", "C4"]):
        c, u, prov = read_csv(f)
        r200 = float(prov["r200"].split()[0])
        kr = c["k"] * r200 / (2 * np.pi)  # k in units of 2 pi / r200
        lab = "v" if f.endswith("spectrum_v.csv") else "delta v (" + os.path.basename(f)[12:-4] + ")"
        ax.loglog(*positive(kr, c["E"]), "-", color=col, lw=2, label=f"E(k), {lab}")
        ax.loglog(*positive(kr, c["E_s"]), "--", color=col, lw=1, label="E_s (solenoidal)")
        ax.loglog(*positive(kr, c["E_c"]), ":", color=col, lw=1, label="E_c (compressive)")
        axp.semilogx(kr, c["Psi"], "-o", color=col, ms=3, label=lab)
    c, u, prov = read_csv(files[0])
    r200 = float(prov["r200"].split()[0])
    kr = c["k"] * r200 / (2 * np.pi)
    E = c["E"]
    if np.isfinite(E[1]) and E[1] > 0:
        ax.loglog(kr[1:], E[1] * (kr[1:] / kr[1]) ** (-5.0 / 3.0), "k-", lw=0.6, alpha=0.5, label="k^-5/3")
    ax.set_ylabel("E(k) (eq. 25)")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title_of(prov), fontsize=8)
    axp.axhline(1.0 / 3.0, color="gray", lw=0.6, ls="--")
    axp.set_ylim(0, 1)
    axp.set_xlabel("k [2 pi / r200]   (cube side L_sp = " + prov.get("size", "?") + ")")
    axp.set_ylabel("Psi = E_c / E")
    axp.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def fig_filters(d, out):
    files = sorted(glob.glob(os.path.join(d, "filter_*_radial.csv")))
    if not files:
        return None
    fig, (ax, axd) = plt.subplots(1, 2, figsize=(11, 4.5))
    prov = {}
    try:
        import h5py
    except ImportError:
        h5py = None
    for f, col in zip(files, ["C0", "C1", "C2", "C3", "C4", "C5", "C6"]):
        c, u, prov = read_csv(f)
        m = os.path.basename(f)[7:-11]
        h5 = os.path.join(d, f"filter_{m}.hdf5")
        if h5py is not None and os.path.exists(h5):
            with h5py.File(h5, "r") as hf:
                r200 = float(prov["r200"].split()[0])
                rr, H = hf["r_r200"][:], hf["H"][:] / r200
                sel = np.random.default_rng(1).permutation(len(rr))[:3000]
                ax.loglog(rr[sel], np.maximum(H[sel], 1e-4), ".", ms=1, color=col, alpha=0.25)
        ok = c["n"] > 0
        ax.loglog(c["r_r200"][ok], c["H_median_r200"][ok], "-", color=col, lw=2, label=f"{m} median")
        ax.fill_between(c["r_r200"][ok], c["H_q25_r200"][ok], c["H_q75_r200"][ok], color=col, alpha=0.2)
        axd.loglog(c["r_r200"][ok], c["dv_median_sigma200"][ok], "-", color=col, lw=2, label=f"{m} median")
        axd.loglog(c["r_r200"][ok], c["dv_mean_sigma200"][ok], "--", color=col, lw=1, label=f"{m} mean")
    ax.set_xlabel("r / r200")
    ax.set_ylabel("H / r200 (filtering length)")
    ax.legend(fontsize=8)
    ax.set_title(title_of(prov), fontsize=8)
    axd.set_xlabel("r / r200")
    axd.set_ylabel("dv / sigma200 (small-scale velocity)")
    axd.set_ylim(bottom=1e-3)  # isolated edge particles have dv = 0 for fixed-H filters
    axd.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def fig_structure(d, out):
    f = os.path.join(d, "structure_v.csv")
    if not os.path.exists(f):
        return None
    c, u, prov = read_csv(f)
    s2 = float(prov["sigma200"].split()[0]) ** 2
    ok = c["n_pairs"] > 0
    x = c["r_r200"][ok]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.loglog(x, c["S2"][ok] / s2, "k-o", ms=3, label="S2")
    ax.loglog(x, c["S2_par"][ok] / s2, "C0--", label="S2 longitudinal")
    ax.loglog(x, c["S2_perp"][ok] / s2, "C3--", label="S2 transverse")
    if ok.sum() > 2:
        i = ok.sum() // 2
        ax.loglog(x, c["S2"][ok][i] / s2 * (x / x[i]) ** (2.0 / 3.0), "k:", lw=0.8, label="r^2/3")
    ax.set_xlabel("r / r200")
    ax.set_ylabel("S2(r) / sigma200^2")
    ax.set_title(title_of(prov), fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def profile_plot(c, prov, out, panels, suptitle):
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.5))
    axes = np.atleast_1d(axes)
    r = c["r"]
    for ax, (cols, ylabel, logy) in zip(axes, panels):
        for name, style, lab in cols:
            if name not in c:
                continue
            y = c[name]
            if logy:
                ax.loglog(*positive(r, np.abs(y)), style, label=lab)
            else:
                m = np.isfinite(y)
                ax.semilogx(r[m], y[m], style, label=lab)
        ax.set_xlabel("r / r200")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
    fig.suptitle(suptitle + "\n" + title_of(prov), fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def fig_profiles(d, outdir):
    f = os.path.join(d, "profiles.csv")
    if not os.path.exists(f):
        return []
    c, u, prov = read_csv(f)
    made = []
    made.append(profile_plot(c, prov, os.path.join(outdir, "dissipation.png"), [
        ([("eps_d", "C0-o", "eps_d = dv^3 / l")], "eps_d [sigma200^3 / r200]", True),
        ([("Gamma_t", "C3-o", "Gamma_t = rho eps_d (turbulent heating)"),
          ("Gamma_c", "C0--s", "Gamma_c (radiative cooling)")], "[rho_c sigma200^3 / r200]", True)],
        "Turbulent dissipation and heating vs cooling (filter " + prov.get("filter", "?") + ")"))
    made.append(profile_plot(c, prov, os.path.join(outdir, "energies.png"), [
        ([("E_th", "C3-o", "E_th"), ("E_kin", "C0-s", "E_kin (vbar)"), ("E_turb", "C2-^", "E_turb (dv)")],
         "energy density [rho_c sigma200^2]", True)],
        "Thermal, bulk kinetic and turbulent energy densities"))
    if "E_turb" in c and "E_th" in c:
        ax = plt.figure(figsize=(5.2, 4)).gca()
        ax.loglog(*positive(c["r"], c["E_turb"] / c["E_th"]), "C2-o", label="E_turb / E_th")
        ax.loglog(*positive(c["r"], c["E_kin"] / c["E_th"]), "C0-s", label="E_kin / E_th")
        ax.set_xlabel("r / r200")
        ax.set_ylabel("ratio")
        ax.legend(fontsize=8)
        ax.set_title(title_of(prov), fontsize=8)
        ax.figure.tight_layout()
        p = os.path.join(outdir, "energy_ratios.png")
        ax.figure.savefig(p, dpi=110)
        plt.close(ax.figure)
        made.append(p)
    made.append(profile_plot(c, prov, os.path.join(outdir, "enstrophy.png"), [
        ([("enstrophy", "C0-o", "enstrophy omega^2/2")], "[(sigma200/r200)^2]", True),
        ([("f_omega", "C1-o", "filling factor f_omega (eq. 41)")], "f_omega", False),
        ([("F_adv", "C0-", "|F_adv|"), ("F_stretch", "C1-", "|F_stretch|"), ("F_comp", "C2-", "|F_comp|"),
          ("F_baroc", "C3-", "|F_baroc|"), ("F_diss", "C4-", "|F_diss|")], "[(sigma200/r200)^3]", True)],
        "Enstrophy, filling factor and enstrophy sources (eq. 43)"))
    made.append(profile_plot(c, prov, os.path.join(outdir, "timescales.png"), [
        ([("t_cool", "C0-o", "t_cool"), ("t_ff", "C1-s", "t_ff"), ("t_ff_rho", "C1:", "1/sqrt(G rho)"),
          ("P_BV", "C2-^", "P_BV"), ("P_stir", "C3-v", "P_stir = 2 pi l / dv")], "time [r200 / sigma200]", True),
        ([("Fr", "C3-o", "Froude number Fr = dv / (omega_BV l)")], "Fr", True)],
        "Time scales and Froude number (Fig. 16 style)"))
    return made


def fig_shocks(d, out):
    f = os.path.join(d, "mach_histogram.csv")
    if not os.path.exists(f):
        return None
    c, u, prov = read_csv(f)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    m = c["n"] > 0
    ax.loglog(c["Mach"][m], c["n"][m], "k-o", ms=3)
    ax.set_xlabel("Mach number")
    ax.set_ylabel("particles per log bin")
    ax.set_title(f"shock finder (Appendix A): {prov.get('n_shocks', '?')} shocked particles\n" + title_of(prov),
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def read_isph_snapshot(path):
    """Gas positions (code units), velocities, masses, SPH densities, time and the NFW potential."""
    import h5py
    import tomllib
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        x, v, m, rho = g["Coordinates"][:], g["Velocities"][:], g["Masses"][:], g["Density"][:]
        t = float(f["Header"].attrs["Time"])
        G = float(f["ISPH"].attrs["unit_G"])
        txt = f["Parameters"].attrs["used_parameters_toml"]
    par = tomllib.loads(txt.decode() if isinstance(txt, bytes) else txt)
    pot = par.get("potential", {})
    if pot.get("type") != "nfw":
        raise SystemExit(f"{path}: not a run in a static NFW potential (potential.type = {pot.get('type')})")
    return x, v, m, rho, t, G, pot


def nfw_radii(G, pot):
    """r200, r500, sigma200 of the potential (code units, H0 = 0.1 km/s per kpc/h)."""
    rho_c = 3 * 0.1 ** 2 / (8 * np.pi * G)
    M200, c, rs = pot["mass"], pot["concentration"], pot["scale"]
    mu = lambda x: np.log1p(x) - x / (1 + x)  # noqa: E731
    M = lambda r: M200 * mu(r / rs) / mu(c)  # noqa: E731
    r200 = rs * c
    lo, hi = 1e-3 * r200, r200
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if M(mid) / (4 / 3 * np.pi * mid ** 3) > 500 * rho_c:
            lo = mid
        else:
            hi = mid
    return r200, 0.5 * (lo + hi), np.sqrt(G * M200 / r200)


def equilibrium(s0, s1, outdir):
    x0, v0, m0, d0, t0, G, pot = read_isph_snapshot(s0)
    x1, v1, m1, d1, t1, _, _ = read_isph_snapshot(s1)
    cen = np.array(pot.get("center", [0, 0, 0]), dtype=float)
    r200, r500, s200 = nfw_radii(G, pot)
    edges = np.logspace(np.log10(0.05 * r200), np.log10(r500), 9)
    r0 = np.linalg.norm(x0 - cen, axis=1)
    r1 = np.linalg.norm(x1 - cen, axis=1)
    # Shell means of the SPH densities (the ICs put whole Fibonacci shells at one radius, so a
    # mass histogram at t0 would be quantised by the shells; the SPH density is smooth).
    def shell_mean(r, rho):
        s_ = np.histogram(r, edges, weights=rho)[0]
        n_ = np.histogram(r, edges)[0]
        return s_ / np.maximum(n_, 1)
    rho0 = shell_mean(r0, d0)
    rho1 = shell_mean(r1, d1)
    dev = np.abs(rho1 / rho0 - 1)
    inside = (r1 < r500) & (r1 > 0)
    vr = np.einsum("ij,ij->i", v1[inside], (x1[inside] - cen)) / r1[inside]
    vr_rms = np.sqrt(np.sum(m1[inside] * vr ** 2) / np.sum(m1[inside])) / s200
    os.makedirs(outdir, exist_ok=True)
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(6, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    rc = np.sqrt(edges[1:] * edges[:-1]) / r200
    ax.loglog(rc, rho0, "k-o", ms=3, label=f"t = {t0:g}")
    ax.loglog(rc, rho1, "C3--s", ms=3, label=f"t = {t1:g} (no stirring)")
    ax.set_ylabel("shell mean SPH gas density [code units]")
    ax.legend(fontsize=8)
    ax.set_title(f"hydrostatic equilibrium: v_r,rms(<r500) = {vr_rms:.4f} sigma200, "
                 f"max |drho/rho| = {dev.max():.3f}", fontsize=8)
    axr.semilogx(rc, rho1 / rho0 - 1, "C3-o", ms=3)
    axr.axhspan(-0.1, 0.1, color="gray", alpha=0.2)
    axr.set_xlabel("r / r200 (inside r500)")
    axr.set_ylabel("rho(t1)/rho(t0) - 1")
    fig.tight_layout()
    out = os.path.join(outdir, "equilibrium.png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    ok = dev.max() < 0.10 and vr_rms < 0.05
    print(f"equilibrium check ({s0} -> {s1}, t = {t0:g} -> {t1:g}): max |drho/rho| inside r500 = {dev.max():.4f} "
          f"(< 0.10), v_r,rms inside r500 = {vr_rms:.4f} sigma200 (< 0.05; stirring 0.25): "
          f"{'PASS' if ok else 'FAIL'}")
    print("wrote", out)
    return 0 if ok else 1


def main(argv):
    if len(argv) == 5 and argv[1] == "--equilibrium":
        return equilibrium(argv[2], argv[3], argv[4])
    if len(argv) != 2 or not os.path.isdir(argv[1]):
        sys.stderr.write("usage: scripts/figures.py DIR   (DIR written by `isph analyze cluster --out DIR`)\n")
        return 2
    d = argv[1]
    outdir = os.path.join(d, "figures")
    os.makedirs(outdir, exist_ok=True)
    made = [fig_spectra(d, os.path.join(outdir, "spectra.png")),
            fig_filters(d, os.path.join(outdir, "filter_lengths.png")),
            fig_structure(d, os.path.join(outdir, "structure.png")),
            fig_shocks(d, os.path.join(outdir, "shocks.png"))]
    made += fig_profiles(d, outdir)
    made = [m for m in made if m]
    pr = os.path.join(d, "power_ratios.csv")
    if os.path.exists(pr):
        c, u, prov = read_csv(pr)
        print(f"power ratios: Pi3_bar = {c['Pi3'][-1]:.3f} (aperture {prov.get('aperture', '?')})")
    if not made:
        sys.stderr.write(f"figures.py: no analysis outputs found in {d}\n")
        return 2
    for m in made:
        print("wrote", m)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
