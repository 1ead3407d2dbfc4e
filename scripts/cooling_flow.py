#!/usr/bin/env python3
"""The cooling flow of an idealised cluster run (issue 10; paper Sect. 2.4) from its snapshots.

Usage:
  cooling_flow.py RUN_DIR [--tables DIR] [--t-ref-gyr 1.0] [--r-centre 0.05] [--t-cold 1e5]
                  [--window T0,T1|auto] [--out FILE.csv] [--check] [--mdot-factor 3] [--drift-max 0.02]

Reads RUN_DIR/snapshot_*.hdf5 (ISPH snapshots of a cluster centred on the origin of the static
potential, potential.center) and RUN_DIR/energy.csv and prints, per snapshot:
  t [Gyr], the central cooling time t_cool(< r_centre r200) of the hot gas, the central density,
  the mass-weighted radial velocity of the hot gas inside the cooling radius, the cooling radius
  r_cool (t_cool(r_cool) = t_ref), the X-ray luminosity L_cool = sum of m Gamma_c / rho over the
  hot gas within r_cool, the temperature T(r_cool) and the classical mass deposition rate
      Mdot_classical = 2 mu m_p L_cool / (5 k_B T(r_cool))
  (the enthalpy flux (5/2) k T Mdot / (mu m_p) radiated inside r_cool; Fabian 1994), the cold gas
  mass M_cold (T < t_cold; with star formation on, cold gas plus the stars formed) and the
  deposition rate Mdot = dM_cold / dt measured between snapshots.
Over the window (default: the second half of the run) Mdot is the least-squares slope of M_cold(t)
and Mdot_classical the mean over the window's snapshots; both are written to the summary.

The cooling rate is computed here, independently of the C++ module, from the Sutherland & Dopita
(1993) CIE tables (column log Lambda_norm, linear in log T, log Lambda linear in [Fe/H] between the
tables, linear in Z below [Fe/H] = -3, no cooling below 10^4 K or at the run's temperature floor):
  Gamma_c = n_e n_t Lambda_norm(T, Z),  n_H = X rho / m_p,  n_e = x_e n_H (x_e: the snapshot's
  ElectronAbundance),  n_t = (1 + (1 - X) / (4 X)) n_H,  T = (gamma - 1) mu m_p u / k_B,
  mu = 4 / (1 + 3 X + 4 X x_e),  t_cool(bin) = sum m u / sum m Gamma_c / rho.
X, Z_sun, the floor and h come from the snapshot's used parameters; lengths are reported in kpc/h
(code units), times in Gyr, masses in Msun and rates in Msun/yr (h taken out).

--check (the ctest): exit 1 unless (0) the total luminosity computed here agrees to 10% with the
engine's d(radiated)/dt from energy.csv at the snapshots before any gas is cold, (a) the central
t_cool of the last snapshot is below that of the first, (b) the hot gas inside r_cool flows in (v_r < 0, mass-weighted, averaged over the window's
snapshots) and the mass flux through r_cool (-sum m v_r / dr over the shell 0.8-1.25 r_cool, the
window's mean) is within a factor f of Mdot (in a steady cooling flow they are equal), (c) the
central density rises, (d) Mdot / Mdot_classical lies within [1/f, f] (f = --mdot-factor), and
(e) the energy.csv `conserved` drift is below --drift-max of the radiated energy.
Bad input (no snapshots, missing datasets or tables) is an error naming the file (exit 2).
"""
import argparse
import csv
import glob
import json
import math
import os
import sys
import tomllib

import h5py
import numpy as np

M_P = 1.67262192369e-24  # g
K_B = 1.380649e-16       # erg / K
GYR = 3.15576e16         # s
MSUN = 1.98847e33        # g

# Sutherland & Dopita files and their [Fe/H] (mzero: primordial).
METAL_TABLES = [("m-30.cie", -3.0), ("m-20.cie", -2.0), ("m-15.cie", -1.5), ("m-10.cie", -1.0),
                ("m-05.cie", -0.5), ("m-00.cie", 0.0), ("m+05.cie", 0.5)]


def fail(where, why):
    print(f"cooling_flow.py: {where}: {why}", file=sys.stderr)
    sys.exit(2)


def read_cie(path):
    """(log T, log Lambda_norm, ne/nH) of one .cie table."""
    rows, header = [], False
    with open(path) as f:
        for line in f:
            if not header:
                header = line.startswith("log(T)")
                continue
            if line.strip():
                v = line.split()
                if len(v) != 12:
                    fail(path, f"expected 12 columns, got {len(v)}: {line.strip()}")
                rows.append([float(x) for x in v])
    if not rows:
        fail(path, "no table rows after the 'log(T)' header")
    a = np.array(rows)
    return a[:, 0], a[:, 5], a[:, 1] / a[:, 2]


class CoolingTables:
    def __init__(self, directory, z_solar):
        zero = os.path.join(directory, "mzero.cie")
        if not os.path.exists(zero):
            fail(zero, "missing (Sutherland & Dopita 1993 tables: give --tables DIR or ISPH_COOLING_DIR)")
        self.zero = read_cie(zero)
        self.metal = [(feh, read_cie(os.path.join(directory, n))) for n, feh in METAL_TABLES
                      if os.path.exists(os.path.join(directory, n))]
        self.z_solar = z_solar

    @staticmethod
    def _log_lambda(tab, lt):
        logt, logl, _ = tab
        out = np.interp(lt, logt, logl)  # held at the first row below it
        hi = lt > logt[-1]
        out[hi] = logl[-1] + 0.5 * (lt[hi] - logt[-1])  # free-free above 10^8.5 K
        return out

    def lambda_norm(self, T, Z):
        """Lambda_norm(T, Z) in erg cm^3 s^-1 per particle (arrays)."""
        T = np.asarray(T, float)
        Z = np.broadcast_to(np.asarray(Z, float), T.shape)
        lt = np.log10(np.maximum(T, 1e-300))
        lam = np.zeros_like(T)
        ok = lt >= 4.0
        if not self.metal:
            lam[ok] = 10 ** self._log_lambda(self.zero, lt[ok])
            return lam
        fehs = np.array([m[0] for m in self.metal])
        with np.errstate(divide="ignore"):
            feh = np.where(Z > 0, np.log10(np.maximum(Z, 1e-300) / self.z_solar), -np.inf)
        l0 = 10 ** self._log_lambda(self.zero, lt)
        logm = np.array([self._log_lambda(m[1], lt) for m in self.metal])  # (tables, particles)
        low = feh <= fehs[0]
        w = Z / (self.z_solar * 10 ** fehs[0])
        lam_low = (1 - w) * l0 + w * 10 ** logm[0]
        fc = np.clip(feh, fehs[0], fehs[-1])
        k = np.clip(np.searchsorted(fehs, fc, side="right") - 1, 0, len(fehs) - 2)
        idx = np.arange(T.size)
        wk = (fc - fehs[k]) / (fehs[k + 1] - fehs[k])
        lam_mid = 10 ** ((1 - wk) * logm[k, idx] + wk * logm[k + 1, idx])
        lam = np.where(low, lam_low, lam_mid)
        lam[~ok] = 0.0
        return lam


def read_snapshot(path):
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        fail(path, f"cannot open ({e})")
    with f:
        for need in ("ISPH", "Parameters", "PartType0"):
            if need not in f:
                fail(path, f"no group {need} (not an ISPH snapshot with gas)")
        isph = f["ISPH"].attrs
        par = tomllib.loads(f["Parameters"].attrs["used_parameters_toml"].decode())
        g = f["PartType0"]
        d = {}
        for name in ("Coordinates", "Velocities", "Masses", "Density", "InternalEnergy"):
            if name not in g:
                fail(path, f"PartType0/{name} missing")
            d[name] = g[name][:]
        d["ElectronAbundance"] = g["ElectronAbundance"][:] if "ElectronAbundance" in g else None
        z0 = par.get("cooling", {}).get("metallicity", 0.0)
        d["Metallicity"] = g["Metallicity"][:] if "Metallicity" in g else np.full(len(d["Masses"]), z0)
        d["star_mass"] = float(f["PartType4/Masses"][:].sum()) if "PartType4" in f and "Masses" in f["PartType4"] else 0.0
        d["sfr"] = float(g["StarFormationRate"][:].sum()) if "StarFormationRate" in g else 0.0  # code mass / code time
        d["time"] = float(f["Header"].attrs["Time"])
        d["L_cm"] = float(isph["unit_length_cm"])
        d["M_g"] = float(isph["unit_mass_g"])
        d["V_cm_s"] = float(isph["unit_velocity_cm_s"])
        d["gamma"] = float(isph["gamma"])
        d["par"] = par
    return d


def nfw_r200(par):
    """r200 (code length) of the run's NFW potential: r_s c."""
    pot = par.get("potential", {})
    if pot.get("type") != "nfw":
        return None
    return pot["scale"] * pot["concentration"]


def analyse(d, tables, t_ref_gyr, r_centre, t_cold):
    par = d["par"]
    cool = par.get("cooling", {})
    X = cool.get("hydrogen_fraction", 0.76)
    floor = cool.get("temperature_floor", 1e4)
    h = par["run"].get("hubble", 0.7)
    t_unit = d["L_cm"] / d["V_cm_s"]
    centre = np.array(par.get("potential", {}).get("center", [0.0, 0.0, 0.0]))
    x = d["Coordinates"] - centre
    r = np.linalg.norm(x, axis=1)
    v_r = np.einsum("ij,ij->i", d["Velocities"], x) / np.maximum(r, 1e-30)
    m = d["Masses"]
    rho_cgs = d["Density"] * d["M_g"] / d["L_cm"] ** 3
    u_cgs = d["InternalEnergy"] * d["V_cm_s"] ** 2
    x_e = d["ElectronAbundance"] if d["ElectronAbundance"] is not None else np.full(len(m), 1 + (1 - X) / (2 * X))
    mu = 4.0 / (1 + 3 * X + 4 * X * x_e)
    T = (d["gamma"] - 1) * mu * M_P * u_cgs / K_B
    n_h = X * rho_cgs / M_P
    y_t = 1 + (1 - X) / (4 * X)
    lam = tables.lambda_norm(T, d["Metallicity"])
    lam[T <= floor] = 0.0
    gamma_c = n_h * x_e * n_h * y_t * lam           # erg cm^-3 s^-1
    lum = m * d["M_g"] * gamma_c / rho_cgs          # erg / s per particle
    eth = m * d["M_g"] * u_cgs                       # erg per particle
    hot = T >= t_cold
    r200 = nfw_r200(par)
    if r200 is None:
        fail("snapshot", "potential.type is not nfw: no cluster centre / r200 to measure from")
    # t_cool profile of the hot gas: log bins over [0.005, 1] r200, thermal energy / luminosity.
    edges = r200 * np.logspace(np.log10(0.005), 0, 31)
    ib = np.digitize(r, edges) - 1
    prof_r, prof_tc = [], []
    for b in range(len(edges) - 1):
        s = hot & (ib == b)
        if s.sum() >= 8 and lum[s].sum() > 0:
            prof_r.append(math.sqrt(edges[b] * edges[b + 1]))
            prof_tc.append(eth[s].sum() / lum[s].sum() / GYR)
    prof_r, prof_tc = np.array(prof_r), np.array(prof_tc)
    # r_cool: the outermost crossing of t_cool = t_ref going inward from r200 (log interpolation).
    r_cool = float("nan")
    above = prof_tc > t_ref_gyr
    for b in range(len(prof_r) - 1, 0, -1):
        if above[b] and not above[b - 1]:
            f = math.log(t_ref_gyr / prof_tc[b - 1]) / math.log(prof_tc[b] / prof_tc[b - 1])
            r_cool = float(math.exp(math.log(prof_r[b - 1]) + f * math.log(prof_r[b] / prof_r[b - 1])))
            break
    if not math.isfinite(r_cool) and len(prof_tc) and np.all(prof_tc <= t_ref_gyr):
        r_cool = float(prof_r[-1])
    rc = r_centre * r200
    sc = hot & (r < rc)
    out = {
        "t_code": d["time"], "t_gyr": d["time"] * t_unit / GYR, "r200": r200,
        "n_hot_centre": int(sc.sum()),
        "t_cool_centre_gyr": float(eth[sc].sum() / lum[sc].sum() / GYR) if sc.any() and lum[sc].sum() > 0 else float("inf"),
        # Central density: the mean of the 32 densest gas particles within r_centre (hydrogen number density).
        "n_h_centre": float(np.sort(n_h[r < rc])[-32:].mean()) if (r < rc).sum() >= 32 else float("nan"),
        "n_h_centre_hot": float(np.median(n_h[sc])) if sc.any() else float("nan"),
        "r_cool": r_cool,
        "M_cold_msun_h": float((m[~hot].sum() + d["star_mass"]) * d["M_g"] / MSUN * h),
        "M_stars_msun_h": float(d["star_mass"] * d["M_g"] / MSUN * h),
        "L_all_erg_s": float(lum.sum()),
        "t_unit_s": t_unit, "E_unit_erg": d["M_g"] * d["V_cm_s"] ** 2,
        "sfr_msun_yr": d["sfr"] * d["M_g"] / MSUN / (t_unit / 3.15576e7),
    }
    if math.isfinite(r_cool):
        sin = hot & (r < r_cool)
        shell = hot & (r > 0.8 * r_cool) & (r < 1.25 * r_cool)
        L = float(lum[sin].sum())
        T_rc = float(np.average(T[shell], weights=m[shell])) if shell.any() else float("nan")
        mu_rc = float(np.average(mu[shell], weights=m[shell])) if shell.any() else float("nan")
        # Mass flux through r_cool: -sum m v_r / (shell thickness) over the hot gas of the shell.
        flux = -float((m[shell] * v_r[shell]).sum()) / (0.45 * r_cool) if shell.any() else float("nan")
        out.update({
            "mdot_in_rcool_msun_yr": flux * d["M_g"] / MSUN / (d["L_cm"] / d["V_cm_s"] / 3.15576e7) ,
            "v_r_in_kms": float(np.average(v_r[sin], weights=m[sin])) if sin.any() else float("nan"),
            "L_cool_erg_s": L, "T_rcool_K": T_rc,
            "mdot_classical_msun_yr": 2 * mu_rc * M_P * L / (5 * K_B * T_rc) / MSUN * 3.15576e7,
        })
    else:
        out.update({"v_r_in_kms": float("nan"), "mdot_in_rcool_msun_yr": float("nan"), "L_cool_erg_s": float("nan"), "T_rcool_K": float("nan"),
                    "mdot_classical_msun_yr": float("nan")})
    out["profile"] = list(zip((prof_r / r200).tolist(), prof_tc.tolist()))
    out["h"] = h
    return out


def energy_drift(path):
    if not os.path.exists(path):
        fail(path, "missing (the run's energy log)")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for col in ("conserved", "radiated", "time"):
        if not rows or col not in rows[0]:
            fail(path, f"no column {col}")
    c0, c1 = float(rows[0]["conserved"]), float(rows[-1]["conserved"])
    rad = float(rows[-1]["radiated"])
    worst = max(abs(float(r["conserved"]) - c0) for r in rows)
    series = (np.array([float(r["time"]) for r in rows]), np.array([float(r["radiated"]) for r in rows]))
    return {"conserved_drift": c1 - c0, "conserved_worst": worst, "radiated": rad,
            "drift_over_radiated": worst / rad if rad > 0 else float("inf")}, series


def engine_luminosity(series, t, half):
    """The engine's total luminosity d(radiated)/dt (code units) around code time t, from energy.csv."""
    tt, rad = series
    i0, i1 = np.searchsorted(tt, t - half), min(np.searchsorted(tt, t + half), len(tt) - 1)
    return (rad[i1] - rad[i0]) / (tt[i1] - tt[i0]) if tt[i1] > tt[i0] else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--tables", default=os.environ.get("ISPH_COOLING_DIR", ""),
                    help="Sutherland & Dopita table directory (default $ISPH_COOLING_DIR)")
    ap.add_argument("--t-ref-gyr", type=float, default=1.0, help="t_cool at the cooling radius [Gyr]")
    ap.add_argument("--r-centre", type=float, default=0.05, help="central region radius / r200")
    ap.add_argument("--t-cold", type=float, default=1e5, help="cold gas below this temperature [K]")
    ap.add_argument("--window", default="", help="T0,T1 in Gyr, or auto (from the onset of cold gas to the end): the Mdot window (default: the second half of the run)")
    ap.add_argument("--out", default="", help="CSV of the per-snapshot numbers (default RUN_DIR/cooling_flow.csv)")
    ap.add_argument("--check", action="store_true", help="exit 1 unless the cooling flow checks pass")
    ap.add_argument("--mdot-factor", type=float, default=3.0)
    ap.add_argument("--drift-max", type=float, default=0.02)
    a = ap.parse_args()
    if not a.tables:
        fail("--tables", "no cooling tables: give --tables DIR or set ISPH_COOLING_DIR")
    snaps = sorted(glob.glob(os.path.join(a.run_dir, "snapshot_*.hdf5")))
    if len(snaps) < 3:
        fail(a.run_dir, f"{len(snaps)} snapshot_*.hdf5 files; need at least 3")
    first = read_snapshot(snaps[0])
    tables = CoolingTables(a.tables, first["par"].get("cooling", {}).get("solar_metallicity", 0.02))
    rows = [analyse(read_snapshot(s), tables, a.t_ref_gyr, a.r_centre, a.t_cold) for s in snaps]
    h = rows[0]["h"]
    t = np.array([r["t_gyr"] for r in rows])
    mc = np.array([r["M_cold_msun_h"] for r in rows]) / h  # Msun
    if a.window == "auto":  # from the last snapshot without cold gas (the onset) to the end
        k0 = max([k for k in range(len(mc)) if mc[k] <= 0] or [0])
        t0, t1 = t[min(k0, len(t) - 2)], t[-1]
    elif a.window:
        t0, t1 = (float(v) for v in a.window.split(","))
    else:
        t0, t1 = 0.5 * t[-1], t[-1]
    win = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if win.sum() < 2:
        fail("--window", f"[{t0}, {t1}] Gyr holds {win.sum()} snapshots; need 2")
    mdot = float(np.polyfit(t[win] * 1e9, mc[win], 1)[0])  # Msun / yr
    mcl = np.array([r["mdot_classical_msun_yr"] for r in rows])
    mdot_cl = float(np.nanmean(mcl[win])) if np.isfinite(mcl[win]).any() else float("nan")
    drift, series = energy_drift(os.path.join(a.run_dir, "energy.csv"))
    # The luminosity computed here against the engine's radiated energy per unit time, at the
    # snapshots before any gas is cold (afterwards single particles crossing 1e5 K make it noisy).
    lum_ratio = []
    for k in range(1, len(rows) - 1):
        if mc[k] > 0:
            break
        half = 0.2 * (rows[k]["t_code"] - rows[k - 1]["t_code"])
        le = engine_luminosity(series, rows[k]["t_code"], half) * rows[k]["E_unit_erg"] / rows[k]["t_unit_s"]
        lum_ratio.append(rows[k]["L_all_erg_s"] / le)
    lum_dev = float(np.max(np.abs(np.array(lum_ratio) - 1))) if lum_ratio else float("nan")

    hdr = ("t_Gyr", "tcool_c_Gyr", "nH_c_cm3", "r_cool_kpch", "vr_in_kms", "L_cool_erg_s", "T_rcool_K",
           "Mdot_cl_Msun_yr", "M_cold_Msun", "Mdot_Msun_yr", "SFR_Msun_yr", "Mdot_in_rcool")
    print(" ".join(f"{s:>14s}" for s in hdr))
    out_rows = []
    for k, r in enumerate(rows):
        md = (mc[k] - mc[k - 1]) / ((t[k] - t[k - 1]) * 1e9) if k > 0 else float("nan")
        vals = (r["t_gyr"], r["t_cool_centre_gyr"], r["n_h_centre"], r["r_cool"], r["v_r_in_kms"], r["L_cool_erg_s"],
                r["T_rcool_K"], r["mdot_classical_msun_yr"], mc[k], md, r["sfr_msun_yr"], r["mdot_in_rcool_msun_yr"])
        out_rows.append(vals)
        print(" ".join(f"{v:14.5g}" for v in vals))
    out = a.out or os.path.join(a.run_dir, "cooling_flow.csv")
    with open(out, "w") as f:
        f.write(f"# cooling_flow.py {a.run_dir}: t_ref = {a.t_ref_gyr} Gyr, r_centre = {a.r_centre} r200, "
                f"cold below {a.t_cold:g} K; lengths kpc/h, M_cold in Msun (cold gas + stars)\n")
        f.write(",".join(hdr) + "\n")
        for vals in out_rows:
            f.write(",".join(f"{v:.8g}" for v in vals) + "\n")
    summary = {
        "window_gyr": [t0, t1], "mdot_msun_yr": mdot, "mdot_classical_msun_yr": mdot_cl,
        "mdot_in_rcool_mean_msun_yr": float(np.nanmean([r["mdot_in_rcool_msun_yr"] for r, w in zip(rows, win) if w])),
        "sfr_mean_msun_yr": float(np.mean([r["sfr_msun_yr"] for r, w in zip(rows, win) if w])),
        "m_stars_last_msun": rows[-1]["M_stars_msun_h"] / h,
        "ratio": mdot / mdot_cl if mdot_cl > 0 else float("nan"),
        "t_cool_centre_first_gyr": rows[0]["t_cool_centre_gyr"], "t_cool_centre_last_gyr": rows[-1]["t_cool_centre_gyr"],
        "n_h_centre_first": rows[0]["n_h_centre"], "n_h_centre_last": rows[-1]["n_h_centre"],
        "v_r_in_last_kms": rows[-1]["v_r_in_kms"], "r_cool_last_kpch": rows[-1]["r_cool"],
        "t_cool_profile_first": rows[0]["profile"], "t_cool_profile_last": rows[-1]["profile"],
        "luminosity_ratio_python_over_engine": lum_ratio, "luminosity_worst_deviation": lum_dev,
        **drift,
    }
    with open(os.path.splitext(out)[0] + "_summary.json", "w") as f:
        json.dump(summary, f, indent=1)
    print(f"window {t0:.3f}-{t1:.3f} Gyr: Mdot = {mdot:.4g} Msun/yr (dM_cold/dt), classical "
          f"2 mu m_p L_cool / (5 k T) = {mdot_cl:.4g} Msun/yr, ratio {summary['ratio']:.3f}; "
          f"mass inflow through r_cool {summary['mdot_in_rcool_mean_msun_yr']:.4g} Msun/yr; "
          f"mean SFR {summary['sfr_mean_msun_yr']:.4g} Msun/yr, stars {summary['m_stars_last_msun']:.4g} Msun at the end")
    print(f"central t_cool {rows[0]['t_cool_centre_gyr']:.4g} -> {rows[-1]['t_cool_centre_gyr']:.4g} Gyr, "
          f"central n_H {rows[0]['n_h_centre']:.4g} -> {rows[-1]['n_h_centre']:.4g} cm^-3, "
          f"v_r inside r_cool {rows[-1]['v_r_in_kms']:.4g} km/s at the end")
    print(f"energy: radiated {drift['radiated']:.6g}, worst |conserved - conserved(0)| {drift['conserved_worst']:.4g} "
          f"({drift['drift_over_radiated']:.3e} of the radiated energy)")
    print(f"total luminosity here / the engine's d(radiated)/dt at {len(lum_ratio)} snapshots before cold gas: "
          f"worst deviation {lum_dev:.3e}")
    vr_win = float(np.nanmean([r["v_r_in_kms"] for r, w in zip(rows, win) if w]))
    flux_win = summary["mdot_in_rcool_mean_msun_yr"]
    if a.check:
        checks = [
            ("luminosity agrees with the engine's radiated energy to 10%", len(lum_ratio) > 0 and lum_dev < 0.1),
            ("central t_cool falls", rows[-1]["t_cool_centre_gyr"] < rows[0]["t_cool_centre_gyr"]),
            ("inflow inside r_cool (window-mean v_r < 0)", vr_win < 0),
            (f"mass flux through r_cool within a factor {a.mdot_factor} of Mdot (steady flow: equal)",
             mdot > 0 and flux_win > 0 and 1 / a.mdot_factor <= flux_win / mdot <= a.mdot_factor),
            ("central density rises", rows[-1]["n_h_centre"] > rows[0]["n_h_centre"]),
            (f"Mdot within a factor {a.mdot_factor} of the classical estimate",
             mdot > 0 and mdot_cl > 0 and 1 / a.mdot_factor <= mdot / mdot_cl <= a.mdot_factor),
            (f"conserved drift < {a.drift_max} of radiated", drift["drift_over_radiated"] < a.drift_max),
        ]
        bad = [n for n, ok in checks if not ok]
        for n, ok in checks:
            print(f"check {'PASS' if ok else 'FAIL'}: {n}")
        if bad:
            sys.exit(1)


if __name__ == "__main__":
    main()
