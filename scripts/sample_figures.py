#!/usr/bin/python3
"""Ensemble figures of a cluster sample, numbered as in Valdarnini (2019) Sect. 5.1.

    sample_figures.py CONFIG ENSEMBLE_DIR        (reads ENSEMBLE_DIR/ensemble.csv, writes ENSEMBLE_DIR/figures/)

Medians (lines) and 16th-84th percentile bands (shaded) per subsample (RX left, PT right) and
physics variant, at z = 0 unless said:
  fig01_entropy.png        S / S500 (eq. 39)                                    Fig. 1
  fig02_filter_lengths.png H(r) / r200 of each filter method                    Fig. 2
  fig03_spectra.png        E(k~) of v and delta v, Psi(k~) = E_c / E (density-weighted: Fig. 3;
                           volume-weighted analyses: Fig. 4)                     Figs. 3/4
  fig06_structure.png      S2_par, S2_perp / sigma200^2 (volume; thick: density)  Fig. 6
  fig07_eps_d.png          eps_d = dv^3 / l [sigma200^3 / r200], RX solid, PT dashed   Fig. 7
  fig08_gamma_t.png        Gamma_t = rho dv^3 / l (and Gamma_c of RX)            Fig. 8
  fig09_energies.png       E_th, E_kin, E_turb of RX [rho_c sigma200^2]          Fig. 9
  fig10_enstrophy.png      f_omega (eq. 41) and enstrophy (eq. 40) of RX         Fig. 10
  fig11_enstrophy_sources.png  the eq. (43) terms at each epoch (rows), RX / PT (columns)  Fig. 11
  fig05_spectra_cooling.png    Fig. 3 for the radiative variants (cooling runs)     Fig. 5
  fig12_enstrophy_sources_cooling.png  Fig. 11 for the first radiative variant      Fig. 12
Not made (figures/missing.txt says why): Figs. 5 and 12 without a radiative variant, Fig. 4 or 3 (the other
spectrum weighting: one weighting per sample run), the H_B / H_ns curves of Figs. 2-3, 7-8 unless
those methods are in analysis.methods.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sample_config  # noqa: E402
from sample_ensemble import read_ensemble  # noqa: E402

COL = {"adiabatic": "C0", "adiabatic_std": "C2", "adiabatic_acswitch": "C5", "radiative": "C3", "radiative_std": "C4"}
SUBS = ("RX", "PT")


def curve(ax, d, color, label, ls="-", fill=True, logy=True, lw=1.5):
    if d is None:
        return False
    m = np.isfinite(d["median"])
    if logy:
        m &= d["median"] > 0
    if not m.any():
        return False
    ax.plot(d["x"][m], d["median"][m], ls, color=color, label=label, lw=lw)
    if fill:
        lo, hi = d["p16"][m], d["p84"][m]
        if logy:
            lo = np.where(lo > 0, lo, np.nan)
        ax.fill_between(d["x"][m], lo, hi, color=color, alpha=0.2, lw=0)
    return True


def panels(title, ylabel, xlabel="r / r200"):
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, s in zip(axs, SUBS):
        ax.set_title(f"{s}: {title}")
        ax.set_xlabel(xlabel)
        ax.set_xscale("log")
    axs[0].set_ylabel(ylabel)
    return fig, axs


def save(fig, axs, path, logy=True):
    for ax in np.ravel(axs):
        if logy and ax.has_data():
            ax.set_yscale("log")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def spectra(ens, cfg, phys, methods, path):
    """E(k~) of v and delta v and Psi = E_c / E per subsample for the variants `phys` (Figs. 3-5)."""
    g = lambda ph, s, q, z=0.0: ens.get((ph, z, s, q))  # noqa: E731
    w = cfg["analysis"]["weight"]
    fig, axs = plt.subplots(2, 2, figsize=(10, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for j, s in enumerate(SUBS):
        for ph in phys:
            ls_std = ":" if ph.endswith("_std") else "-"
            curve(axs[0, j], g(ph, s, "spec_v_E"), "k", f"v, {ph}", ls=ls_std, fill=False)
            curve(axs[0, j], g(ph, s, "spec_dv_E"), COL.get(ph, "C1"), f"delta v ({methods[0]}), {ph}", ls=ls_std)
            curve(axs[1, j], g(ph, s, "spec_dv_Psi"), COL.get(ph, "C1"), f"{ph}", ls=ls_std, logy=False)
        k = np.array([2.0, cfg["analysis"]["grid"] / 2])
        axs[0, j].plot(k, 1e-3 * (k / 2) ** (-5 / 3), "k--", lw=0.8, label="k^-5/3")
        axs[0, j].set_title(f"{s}: {w}-weighted spectra (eq. 25)")
        axs[1, j].set_xlabel("k~ = k L_sp / 2 pi")
        axs[1, j].set_xscale("log")
        axs[1, j].set_ylabel("Psi = E_c / E")
        axs[0, j].set_xscale("log")
        axs[0, j].set_yscale("log")
    save(fig, axs, path, logy=False)


def enstrophy_sources(ens, cfg, ph, path):
    """The eq. (43) terms at each epoch (rows), RX / PT (columns), for one variant (Figs. 11-12)."""
    ep = cfg["epochs"]
    fig, axs = plt.subplots(len(ep), 2, figsize=(10, 3.6 * len(ep)), squeeze=False)
    terms = ("F_adv", "F_stretch", "F_comp", "F_baroc", "F_diss")
    for i, z in enumerate(ep):
        for j, s in enumerate(SUBS):
            ax = axs[i, j]
            for t, c in zip(terms, ("C0", "C1", "C2", "C3", "C4")):
                curve(ax, ens.get((ph, z, s, "prof_" + t)), c, t, logy=False, fill=(t == "F_baroc"))
            ax.set_xscale("log")
            ax.set_yscale("symlog", linthresh=1e-2)
            ax.set_title(f"{s}, z = {z:.2f}, {ph}")
            ax.set_xlabel("r / r200")
            ax.set_ylabel("[(sigma200 / r200)^3]")
    save(fig, axs, path, logy=False)


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    cfg = sample_config.load(argv[1])
    ens = read_ensemble(os.path.join(argv[2], "ensemble.csv"))
    out = os.path.join(argv[2], "figures")
    os.makedirs(out, exist_ok=True)
    phys = cfg["physics"]
    methods = cfg["analysis"]["methods"]
    z0 = 0.0
    g = lambda ph, s, q, z=z0: ens.get((ph, z, s, q))  # noqa: E731
    made = []

    fig, axs = panels("entropy", "S / S500")
    for ax, s in zip(axs, SUBS):
        for ph in phys:
            curve(ax, g(ph, s, "prof_S_S500"), COL.get(ph, "C1"), ph)
    save(fig, axs, os.path.join(out, "fig01_entropy.png"))
    made.append("fig01_entropy.png")

    fig, axs = panels(f"filtering lengths ({phys[0]})", "H / r200")
    for ax, s in zip(axs, SUBS):
        for i, m in enumerate(methods):
            curve(ax, g(phys[0], s, f"H_{m}"), f"C{i + 3}", f"H ({m})", fill=(i == 0))
    save(fig, axs, os.path.join(out, "fig02_filter_lengths.png"))
    made.append("fig02_filter_lengths.png")

    w = cfg["analysis"]["weight"]
    # Figs. 3/4 show the adiabatic variants, Fig. 5 the radiative ones (the paper's cooling runs).
    adiabatic = [p for p in phys if not p.startswith("radiative")]
    radiative = [p for p in phys if p.startswith("radiative")]
    name = "fig03_spectra.png" if w == "density" else "fig04_spectra.png"
    if adiabatic:
        spectra(ens, cfg, adiabatic, methods, os.path.join(out, name))
        made.append(name)
    if radiative:
        spectra(ens, cfg, radiative, methods, os.path.join(out, "fig05_spectra_cooling.png"))
        made.append("fig05_spectra_cooling.png")

    # Fig. 6: volume-weighted S2_perp (solid) and S2_par (dashed); the thick line is the
    # density-weighted S2_perp, as in the paper.
    fig, axs = panels("structure functions", "S2 / sigma200^2")
    for ax, s in zip(axs, SUBS):
        for ph in phys:
            c = COL.get(ph, "C1")
            curve(ax, g(ph, s, "sf_S2_perp_volume"), c, f"S2_perp vol, {ph}")
            curve(ax, g(ph, s, "sf_S2_par_volume"), c, f"S2_par vol, {ph}", ls="--", fill=False)
            curve(ax, g(ph, s, "sf_S2_perp_density"), c, f"S2_perp dens, {ph}", fill=False, lw=2.6)
    save(fig, axs, os.path.join(out, "fig06_structure.png"))
    made.append("fig06_structure.png")

    for fname, q, lab in (("fig07_eps_d.png", "prof_eps_d", "eps_d [sigma200^3 / r200]"),
                          ("fig08_gamma_t.png", "prof_Gamma_t", "Gamma_t [rho_c sigma200^3 / r200]")):
        fig, axs = plt.subplots(1, len(phys), figsize=(5 * len(phys), 4.2), squeeze=False)
        for ax, ph in zip(axs[0], phys):
            for s, ls in zip(SUBS, ("-", "--")):
                curve(ax, g(ph, s, q), "C2", f"{s}, H ({methods[0]})", ls=ls, fill=(s == "RX"))
            if q == "prof_Gamma_t":
                curve(ax, g(ph, "RX", "prof_Gamma_c"), "k", "Gamma_c (RX)", fill=False)
            ax.set_title(ph)
            ax.set_xscale("log")
            ax.set_xlabel("r / r200")
            ax.set_ylabel(lab)
        save(fig, axs, os.path.join(out, fname))
        made.append(fname)

    fig, axs = plt.subplots(1, len(phys), figsize=(5 * len(phys), 4.2), squeeze=False)
    for ax, ph in zip(axs[0], phys):
        for q, c in (("prof_E_th", "C3"), ("prof_E_kin", "C0"), ("prof_E_turb", "C2")):
            curve(ax, g(ph, "RX", q), c, q[5:])
        ax.set_title(f"RX energy densities, {ph}")
        ax.set_xscale("log")
        ax.set_xlabel("r / r200")
        ax.set_ylabel("E [rho_c sigma200^2]")
    save(fig, axs, os.path.join(out, "fig09_energies.png"))
    made.append("fig09_energies.png")

    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for ph in phys:
        curve(axs[0], g(ph, "RX", "prof_f_omega"), COL.get(ph, "C1"), ph, logy=False)
        curve(axs[1], g(ph, "RX", "prof_enstrophy"), COL.get(ph, "C1"), ph)
    axs[0].set_ylabel("f_omega (eq. 41)")
    axs[1].set_ylabel("enstrophy [(sigma200 / r200)^2]")
    axs[1].set_yscale("log")
    for ax in axs:
        ax.set_xscale("log")
        ax.set_xlabel("r / r200")
        ax.set_title("RX")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig10_enstrophy.png"), dpi=110)
    plt.close(fig)
    made.append("fig10_enstrophy.png")

    if adiabatic:
        enstrophy_sources(ens, cfg, adiabatic[0], os.path.join(out, "fig11_enstrophy_sources.png"))
        made.append("fig11_enstrophy_sources.png")
    if radiative:
        enstrophy_sources(ens, cfg, radiative[0], os.path.join(out, "fig12_enstrophy_sources_cooling.png"))
        made.append("fig12_enstrophy_sources_cooling.png")

    missing = [] if radiative else ["fig05, fig12: add a radiative variant (cooling + star formation) to physics"]
    if not adiabatic:
        missing.append("fig03/fig04, fig11: add an adiabatic variant to physics")
    missing += [("fig04" if w == "density" else "fig03") + ": the other spectrum weighting (analysis.weight = "
               + ("volume" if w == "density" else "density") + ") needs a second sample analysis"]
    for m, lab in (("bspline-delta", "H_B^Delta"), ("th-ns", "H_th^ns")):
        if m not in methods:
            missing.append(f"the {lab} curves of Figs. 2-3, 7-8: add '{m}' to analysis.methods")
    missing.append("eps_d, Gamma_t, spectra of filters other than the first of analysis.methods: "
                   "isph analyze cluster writes profiles and delta-v spectra for its first method only")
    with open(os.path.join(out, "missing.txt"), "w") as f:
        f.write("\n".join(missing) + "\n")
    print(f"sample_figures: {len(made)} figures in {out}: {', '.join(made)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
