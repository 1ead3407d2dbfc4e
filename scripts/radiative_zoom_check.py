#!/usr/bin/python3
"""The radiative zoom cluster against the adiabatic one (issue 10; paper Sect. 2.4 and 5).
Usage: radiative_zoom_check.py [--rad out/zoom_cluster_radiative] [--adi out/zoom_cluster]
       [--snapshot NAME] [--cold-T 1e5]
Each DIR holds run/ (the snapshots, isph.log, energy.csv) and halos/halos.hdf5 (isph halos on the
last snapshot). Prints, for both runs, from the particles of the last snapshot around the most
massive halo (its CenterComoving, M200/R200, M500/R500 of isph halos: all particle types):
  f_star(<r500)  stellar mass / total mass within r500 (and / baryons)
  f_gas(<r200)   gas mass / total mass within r200
  rho_0/rho_c    central gas density: median SPH density of the 32 gas particles nearest the centre
                 (physical, in units of the critical density at the snapshot's z); and the
                 mass-weighted mean within 0.02 r200
  S0, S/S500     S = k_B T / n_e^(2/3) per gas particle (keV cm^2), mass-weighted in log radial
                 shells; S0 of the fit S(r) = S0 + S1 (r/r500)^alpha on 0.01 <= r/r500 <= 1 (the
                 form of Rasia et al. 2015, who call a cool core S0 < 60 keV cm^2); S500 of
                 eq. (39) with the snapshot's h, f_b = Omega_b / Omega_m and E(z)
  f_cold         mass fraction of the gas within r200 with T < --cold-T (default 1e5 K)
and the run's steps, wall time and the share of the phases from the end of isph.log, plus the
budgets (radiated, feedback: the snapshot's ISPH attributes; energy.csv's last row). Exit status 2 on a missing file (named).
The temperature uses mu from the gas ElectronAbundance x_e where the snapshot has it
(mu = 4 / (1 + 3X + 4X x_e), the cooling module's rule), else fully ionised gas.
"""
import argparse
import glob
import math
import os
import re
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sample_ensemble import s500_keV_cm2  # noqa: E402  (the one eq. 39)

X_H = 0.76
K_B = 1.380649e-16
M_P = 1.67262192369e-24
KEV = 1.602176634e-9
MSUN = 1.98847e33
KPC = 3.0856775814913673e21


def fail(msg):
    print("radiative_zoom_check: " + msg, file=sys.stderr)
    sys.exit(2)


def need(path):
    if not os.path.exists(path):
        fail(path + ": not found")
    return path


def last_snapshot(run_dir):
    snaps = sorted(glob.glob(os.path.join(run_dir, "snapshot_*.hdf5")))
    if not snaps:
        fail(run_dir + ": no snapshot_*.hdf5")
    return snaps[-1]


def phase_table(log_path):
    """The phase table after the last 'done: N steps' line of isph.log: {name: (wall s, cpu s)}."""
    out = {"phases": {}, "steps": None, "first": None, "last": None}
    if not os.path.exists(log_path):
        return out
    lines = open(log_path, errors="replace").read().splitlines()
    stamp = lambda l: re.match(r"\[(\d+):(\d+):(\d+)\]", l)
    for l in lines:
        m = stamp(l)
        if m:
            sec = int(m.group(1)) * 3600 + int(m.group(2)) * 60 + int(m.group(3))
            out["first"] = sec if out["first"] is None else out["first"]
            out["last"] = sec
    done = [k for k, l in enumerate(lines) if re.search(r"done: \d+ steps", l)]
    if not done:
        return out
    out["steps"] = int(re.search(r"done: (\d+) steps", lines[done[-1]]).group(1))
    for l in lines[done[-1] + 1:]:
        m = re.search(r"\]\s+(\S.*?)\s+([0-9.]+) s\s+\(\s*[0-9.]+%\)\s+cpu\s+([0-9.]+) s", l)
        if not m:
            break
        out["phases"][m.group(1).strip()] = (float(m.group(2)), float(m.group(3)))
    return out


def energy_budget(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        head = f.readline().strip().split(",")
        rows = [r.strip().split(",") for r in f if r.strip() and not r.startswith("#")]
    if not rows:
        return None
    last = rows[-1]
    col = {c.split(" ")[0]: i for i, c in enumerate(head)}
    get = lambda name: float(last[col[name]]) if name in col else float("nan")
    first = rows[0]
    get0 = lambda name: float(first[col[name]]) if name in col else float("nan")
    return {k: get(k) for k in ("radiated", "feedback", "thermal_to_stars", "conserved", "thermal", "total")} | {
        "conserved0": get0("conserved")}


def measure(d, snap_name, cold_T):
    run = os.path.join(d, "run")
    snap = os.path.join(run, snap_name) if snap_name else last_snapshot(run)
    need(snap)
    halos = need(os.path.join(d, "halos", "halos.hdf5"))
    H = h5py.File(halos, "r")["Halos"]
    i0 = int(np.argmax(H["M200"][...]))
    c = H["CenterComoving"][i0]
    m200, m500 = float(H["M200"][i0]), float(H["M500"][i0])
    f = h5py.File(snap, "r")
    hd = f["Header"].attrs
    a, h = float(hd["Time"]), float(hd["HubbleParam"])
    om, ol = float(hd["Omega0"]), float(hd["OmegaLambda"])
    prm = f["Parameters"].attrs["used_parameters_toml"]
    prm = prm.decode() if isinstance(prm, bytes) else str(prm)
    mob = re.search(r"omega_b = ([0-9.eE+-]+)", prm)
    ob = float(mob.group(1)) if mob else float("nan")
    z = 1 / a - 1
    E = math.sqrt(om / a ** 3 + ol + (1 - om - ol) / a ** 2)
    # Lengths: comoving kpc/h; masses 1e10 Msun/h; densities comoving code units.
    kpc_phys = a / h  # one comoving kpc/h in physical kpc
    r200 = float(H["R200Comoving"][i0])
    r500 = float(H["R500"][i0]) / kpc_phys  # physical kpc -> comoving kpc/h
    msun = 1e10 / h
    rho_c = 2.775e-8 * E ** 2  # critical density in code units (1e10 h^2 Msun / kpc^3), physical

    def load(pt, name):
        g = "PartType%d" % pt
        return f[g][name][...] if g in f and name in f[g] else None

    rad, mass = {}, {}
    for pt in range(6):
        x = load(pt, "Coordinates")
        if x is None or len(x) == 0:
            continue
        rad[pt] = np.linalg.norm(x - c, axis=1)
        mass[pt] = load(pt, "Masses")
    r_g, m_g = rad[0], mass[0]
    rho_g = load(0, "Density") / a ** 3  # physical, code units
    u = load(0, "InternalEnergy") * 1e10  # (km/s)^2 -> cm^2/s^2, physical
    xe = load(0, "ElectronAbundance")
    if xe is None:
        xe = np.full(len(u), 1 + (1 - X_H) / (2 * X_H))
    mu = 4.0 / (1 + 3 * X_H + 4 * X_H * xe)
    T = (2.0 / 3.0) * u * mu * M_P / K_B
    rho_cgs = rho_g * 1e10 * MSUN * h ** 2 / KPC ** 3
    n_e = xe * X_H * rho_cgs / M_P
    S = K_B * T / KEV / n_e ** (2 / 3)

    def within(pt, r):
        return float(mass[pt][rad[pt] < r].sum()) if pt in rad else 0.0

    tot500 = sum(within(pt, r500) for pt in rad)
    tot200 = sum(within(pt, r200) for pt in rad)
    star500 = within(4, r500)
    gas500, gas200 = within(0, r500), within(0, r200)
    res = {"snapshot": snap, "z": z, "M200": m200, "M500": m500, "r200_kpc": r200 * kpc_phys,
           "r500_kpc": r500 * kpc_phys, "n_star": len(rad.get(4, [])),
           "f_star_500": star500 / tot500, "f_star_bar_500": star500 / max(star500 + gas500, 1e-300),
           "f_gas_200": gas200 / tot200, "f_b": ob / om,
           "f_bar_200": (gas200 + within(4, r200)) / tot200}
    near = np.argsort(r_g)[:32]
    res["rho0"] = float(np.median(rho_g[near])) / rho_c
    res["rho0_r_kpc"] = float(r_g[near].max()) * kpc_phys
    inner = r_g < 0.02 * r200
    res["rho_002"] = float((m_g[inner] * rho_g[inner]).sum() / m_g[inner].sum()) / rho_c if inner.any() else float("nan")
    in200 = r_g < r200
    res["f_cold"] = float(m_g[in200 & (T < cold_T)].sum() / m_g[in200].sum())
    res["T_mw_200"] = float((m_g[in200] * T[in200]).sum() / m_g[in200].sum())
    # Entropy profile: mass-weighted S in 16 log shells over [0.01, 1.5] r500.
    s500 = s500_keV_cm2(m500, z, h, om, ol, ob)
    edges = np.logspace(-2, math.log10(1.5), 17) * r500
    rb, sb = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (r_g >= lo) & (r_g < hi)
        if sel.sum() >= 8:
            rb.append(math.sqrt(lo * hi) / r500)
            sb.append(float((m_g[sel] * S[sel]).sum() / m_g[sel].sum()))
    rb, sb = np.array(rb), np.array(sb)
    res["S500"] = s500
    res["profile"] = list(zip(rb, sb / s500))
    res["S0"], res["S_fit"] = fit_s0(rb, sb)
    res["S_inner"] = float(sb[0]) if len(sb) else float("nan")
    res["S_inner_r"] = float(rb[0]) if len(rb) else float("nan")
    # The run's budgets stored in the snapshot (ISPH group; energy.csv has no row at t_end).
    isph = f["ISPH"].attrs if "ISPH" in f else {}
    e_th = float((m_g * load(0, "InternalEnergy")).sum())
    res["radiated_frac"] = float(isph.get("radiated_energy", 0.0)) / e_th
    res["feedback_frac"] = float(isph.get("feedback_energy", 0.0)) / e_th
    res["nH_max"] = float(n_e.max() / xe[np.argmax(n_e)])
    return res


def fit_s0(x, s):
    """S(x) = S0 + S1 x^alpha by least squares in log S over (S0 >= 0, S1 > 0, alpha) on x <= 1."""
    sel = x <= 1.0
    x, s = x[sel], s[sel]
    if len(x) < 4:
        return float("nan"), None
    try:
        from scipy.optimize import curve_fit
    except ImportError:
        return float("nan"), None

    def model(lx, ls0, ls1, al):
        return np.log(np.exp(ls0) + np.exp(ls1) * np.exp(lx) ** al)

    best = None
    for g0 in (0.1, 0.5, 1.0):
        try:
            p, _ = curve_fit(model, np.log(x), np.log(s), p0=(math.log(g0 * s[0]), math.log(s[-1]), 1.1), maxfev=20000)
        except Exception:
            continue
        r = float(((model(np.log(x), *p) - np.log(s)) ** 2).sum())
        if best is None or r < best[0]:
            best = (r, p)
    if best is None:
        return float("nan"), None
    p = best[1]
    return float(math.exp(p[0])), (float(math.exp(p[1])), float(p[2]), math.sqrt(best[0] / len(x)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rad", default="out/zoom_cluster_radiative")
    ap.add_argument("--adi", default="out/zoom_cluster")
    ap.add_argument("--snapshot", default=None, help="snapshot file name in DIR/run (default: the last)")
    ap.add_argument("--cold-T", type=float, default=1e5, help="cold gas: T below this [K]")
    o = ap.parse_args()
    R = {"radiative": measure(o.rad, o.snapshot, o.cold_T), "adiabatic": measure(o.adi, o.snapshot, o.cold_T)}
    keys = [("z", "z", "%.3f"), ("M200", "M200 [Msun]", "%.4g"), ("M500", "M500 [Msun]", "%.4g"),
            ("r200_kpc", "r200 [kpc]", "%.1f"), ("r500_kpc", "r500 [kpc]", "%.1f"), ("n_star", "star particles", "%d"),
            ("f_star_500", "f_star(<r500) = M_*/M_tot", "%.4f"), ("f_star_bar_500", "M_*/(M_* + M_gas) (<r500)", "%.4f"),
            ("f_gas_200", "f_gas(<r200) = M_gas/M_tot", "%.4f"), ("f_bar_200", "f_bar(<r200)", "%.4f"),
            ("f_b", "Omega_b/Omega_m", "%.4f"),
            ("rho0", "rho_0/rho_c (32 nearest gas, median)", "%.4g"), ("rho0_r_kpc", "  radius of those 32 [kpc]", "%.2f"),
            ("rho_002", "rho/rho_c (<0.02 r200, mass-weighted)", "%.4g"),
            ("S500", "S500 eq. (39) [keV cm^2]", "%.1f"), ("S0", "S0 fit [keV cm^2]", "%.4g"),
            ("S_inner", "S innermost shell [keV cm^2]", "%.4g"), ("S_inner_r", "  at r/r500", "%.3f"),
            ("f_cold", "f_cold(<r200): T < %.0e K" % o.cold_T, "%.4f"), ("T_mw_200", "T mass-weighted (<r200) [K]", "%.4g"),
            ("nH_max", "largest gas n_H [cm^-3]", "%.3g"), ("radiated_frac", "radiated / gas thermal energy now", "%.4f"),
            ("feedback_frac", "SN feedback / gas thermal energy now", "%.4f")]
    print("%-40s %16s %16s %10s" % ("quantity", "radiative", "adiabatic", "rad/adi"))
    for k, name, fmt in keys:
        a, b = R["radiative"][k], R["adiabatic"][k]
        ratio = (a / b) if isinstance(a, (int, float)) and isinstance(b, (int, float)) and b not in (0, 0.0) else float("nan")
        print("%-40s %16s %16s %10.3g" % (name, fmt % a, fmt % b, ratio))
    print("\nentropy profile S/S500 (mass-weighted shells):")
    print("%10s %14s %14s" % ("r/r500", "radiative", "adiabatic"))
    pa = dict((round(x, 4), y) for x, y in R["adiabatic"]["profile"])
    for x, y in R["radiative"]["profile"]:
        print("%10.4f %14.4g %14.4g" % (x, y, pa.get(round(x, 4), float("nan"))))
    for name, d in (("radiative", o.rad), ("adiabatic", o.adi)):
        fit = R[name]["S_fit"]
        if fit:
            print("%s: S(r) = %.3g + %.3g (r/r500)^%.2f keV cm^2 (rms log residual %.2f)" % (name, R[name]["S0"], *fit))
        eb = energy_budget(os.path.join(d, "run", "energy.csv"))
        if eb:
            print("%s energy.csv (last row, code units): radiated %.4g, feedback %.4g, thermal_to_stars %.4g, "
                  "conserved %.6g (first row %.6g)" % (name, eb["radiated"], eb["feedback"], eb["thermal_to_stars"],
                                                    eb["conserved"], eb["conserved0"]))
        pt = phase_table(os.path.join(d, "run", "isph.log"))
        if pt["phases"]:
            ph = pt["phases"]
            wall = sum(v[0] for v in ph.values())
            cpu = sum(v[1] for v in ph.values())
            out_cpu = sum(ph[k][1] for k in ("snapshots", "energy log") if k in ph)
            src = ph.get("sources", (0.0, 0.0))
            span = (pt["last"] - pt["first"]) % 86400 if pt["first"] is not None else float("nan")
            print("%s isph.log: %d steps; phases: wall %.1f s, cpu %.1f s (log span %.0f s); sources: wall %.1f s, "
                  "cpu %.1f s = %.1f%% of the cpu, %.1f%% of the step's cpu without output (sources / the rest of "
                  "the step: %.3f)" % (name, pt["steps"], wall, cpu, span, src[0], src[1], 100 * src[1] / cpu,
                                       100 * src[1] / (cpu - out_cpu), src[1] / (cpu - out_cpu - src[1])))
            print("  " + "; ".join("%s %.1f" % (k, v[1]) for k, v in sorted(ph.items(), key=lambda kv: -kv[1][1])) +
                  " (cpu s)")
        else:
            print("%s isph.log: no phase table (run not finished?)" % name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
