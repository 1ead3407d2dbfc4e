#!/usr/bin/env python3
"""ICs of examples/cooling_box.toml: a uniform periodic gas box at rest (GADGET layout, GADGET units:
kpc/h, 1e10 Msun/h, km/s) of hydrogen density n_H and temperature T0, for isochoric cooling.

Usage:
  cooling_box_ics.py --out FILE [--n 12] [--box 500] [--n-h 0.1] [--t0 1e8] [--metallicity 0.006]
                     [--hubble 0.7] [--hydrogen-fraction 0.76]
  cooling_box_ics.py --expect RUN_DIR [--tables DIR]

--out writes an n^3 lattice of equal-mass gas particles (u from T0 with the ionised mu = 4 / (3 + 5 X);
the run's cooling module recomputes mu(T)) and PartType0/Metallicity. The built-in `ics.problem =
"uniform"` cannot set a density or a temperature in physical units, hence this writer.

--expect RUN_DIR compares the run's snapshots with the isochoric cooling law integrated here
(RK4 of du/dt = -Gamma_c / rho with the Sutherland & Dopita tables read by scripts/cooling_flow.py,
independent of the C++ module; x_e from the primordial table as in the engine) and prints T(t) of both
and the energy.csv budget thermal + radiated. Exit 1 if T differs by more than 2% anywhere.
"""
import argparse
import csv
import glob
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cooling_flow import GYR, K_B, M_P, MSUN, CoolingTables, fail, read_cie, read_snapshot  # noqa: E402

KPC = 3.0856775814913673e21  # cm


def write_ics(a):
    h, X = a.hubble, a.hydrogen_fraction
    if a.n < 2 or a.box <= 0 or a.n_h <= 0 or a.t0 <= 0 or not 0 <= a.metallicity < 1:
        fail("arguments", "need --n >= 2, --box > 0, --n-h > 0, --t0 > 0, 0 <= --metallicity < 1")
    rho_unit = 1e10 * MSUN / h / (KPC / h) ** 3          # g cm^-3 per code density
    rho = a.n_h * M_P / X / rho_unit
    mu = 4.0 / (3 + 5 * X)
    u = K_B * a.t0 / ((5.0 / 3.0 - 1) * mu * M_P) / 1e10  # (km/s)^2
    n = a.n
    d = a.box / n
    g = (np.arange(n) + 0.5) * d
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    N = n ** 3
    if os.path.dirname(a.out):
        os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with h5py.File(a.out, "w") as f:
        hd = f.create_group("Header")
        hd.attrs["NumPart_ThisFile"] = np.array([N, 0, 0, 0, 0, 0], dtype=np.uint64)
        hd.attrs["NumPart_Total"] = np.array([N, 0, 0, 0, 0, 0], dtype=np.uint64)
        hd.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
        hd.attrs["MassTable"] = np.zeros(6)
        hd.attrs["BoxSize"] = float(a.box)
        hd.attrs["Time"] = 0.0
        hd.attrs["Redshift"] = 0.0
        hd.attrs["HubbleParam"] = h
        hd.attrs["NumFilesPerSnapshot"] = np.int32(1)
        hd.attrs["Flag_Entropy_ICs"] = np.zeros(6, dtype=np.int32)
        hd.attrs["Flag_Metals"] = np.int32(1)
        p = f.create_group("PartType0")
        p["Coordinates"] = pos
        p["Velocities"] = np.zeros((N, 3))
        p["Masses"] = np.full(N, rho * a.box ** 3 / N)
        p["ParticleIDs"] = np.arange(1, N + 1, dtype=np.uint64)
        p["InternalEnergy"] = np.full(N, u)
        p["Metallicity"] = np.full(N, a.metallicity)
    print(f"wrote {a.out}: {N} gas particles, box {a.box} kpc/h, n_H = {a.n_h} cm^-3 (rho = {rho:.6g} code), "
          f"T0 = {a.t0:g} K (u = {u:.6g} (km/s)^2), Z = {a.metallicity}")


def expect(a):
    snaps = sorted(glob.glob(os.path.join(a.expect, "snapshot_*.hdf5")))
    if len(snaps) < 2:
        fail(a.expect, "fewer than 2 snapshot_*.hdf5")
    if not a.tables:
        fail("--tables", "no cooling tables: give --tables DIR or set ISPH_COOLING_DIR")
    s0 = read_snapshot(snaps[0])
    cool = s0["par"].get("cooling", {})
    X, floor = cool.get("hydrogen_fraction", 0.76), cool.get("temperature_floor", 1e4)
    tables = CoolingTables(a.tables, cool.get("solar_metallicity", 0.02))
    logt0, _, nenh0 = read_cie(os.path.join(a.tables, "mzero.cie"))
    xe_full = 1 + (1 - X) / (2 * X)
    y_t = 1 + (1 - X) / (4 * X)
    Z = float(np.mean(s0["Metallicity"]))
    rho = float(np.mean(s0["Density"])) * s0["M_g"] / s0["L_cm"] ** 3
    n_h = X * rho / M_P
    t_unit = s0["L_cm"] / s0["V_cm_s"]

    def x_e(T):
        return xe_full * np.interp(np.log10(T), logt0, nenh0) / nenh0[-1]

    def temperature(u):  # T = (gamma - 1) mu(T) m_p u / k, fixed point in T (arrays)
        u = np.asarray(u, float)
        T = (2.0 / 3.0) * 4 / (3 + 5 * X) * M_P * u / K_B
        for _ in range(60):
            T = (2.0 / 3.0) * 4 / (1 + 3 * X + 4 * X * x_e(np.maximum(T, 1.0))) * M_P * u / K_B
        return T

    u = float(np.mean(s0["InternalEnergy"])) * s0["V_cm_s"] ** 2
    # -du/dt = Gamma_c / rho on a fine log-u grid (1e-3 dex) from below the floor to u0, then RK4
    # of du/dt interpolated in log u (the table itself is linear in log T on 0.05 dex).
    grid = np.logspace(np.log10(u) - 5, np.log10(u) + 0.01, 5001)
    Tg = temperature(grid)
    rate = n_h * x_e(Tg) * n_h * y_t * tables.lambda_norm(Tg, np.full(Tg.shape, Z)) / rho
    rate[Tg <= floor] = 0.0
    u_floor = float(np.interp(np.log10(floor), np.log10(Tg), grid))  # T(u) is increasing

    def dudt(v):  # erg g^-1 s^-1
        return 0.0 if v <= u_floor else -float(np.interp(np.log10(v), np.log10(grid), rate))

    t_prev, worst = 0.0, 0.0
    print(f"n_H = {n_h:.4g} cm^-3, Z = {Z}, T0 = {float(temperature(u)):.5g} K")
    print(f"{'t_Gyr':>10s} {'T_run_K':>12s} {'T_expect_K':>12s} {'rel':>10s}")
    for s in snaps:
        d = read_snapshot(s)
        t = d["time"] * t_unit
        nstep = 2000
        hstep = (t - t_prev) / nstep
        for _ in range(nstep if t > t_prev else 0):
            k1 = dudt(u); k2 = dudt(u + 0.5 * hstep * k1); k3 = dudt(u + 0.5 * hstep * k2); k4 = dudt(u + hstep * k3)
            u = max(u_floor, u + hstep / 6 * (k1 + 2 * k2 + 2 * k3 + k4))  # cooling stops at the floor
        t_prev = t
        x_run = d["ElectronAbundance"] if d["ElectronAbundance"] is not None else np.full(len(d["Masses"]), xe_full)
        T_run = (2.0 / 3.0) * 4 / (1 + 3 * X + 4 * X * x_run) * M_P * d["InternalEnergy"] * d["V_cm_s"] ** 2 / K_B
        T_exp = float(temperature(u))
        rel = float(np.max(np.abs(T_run / T_exp - 1)))
        worst = max(worst, rel)
        print(f"{t / GYR:10.4f} {np.median(T_run):12.5g} {T_exp:12.5g} {rel:10.2e}")
    with open(os.path.join(a.expect, "energy.csv")) as f:
        rows = list(csv.DictReader(f))
    e0 = float(rows[0]["thermal"])
    dev = max(abs(float(r["thermal"]) + float(r["radiated"]) - e0) for r in rows) / e0
    print(f"energy.csv: max |thermal + radiated - thermal(0)| / thermal(0) = {dev:.2e}; worst T error {worst:.2e}")
    if worst > 0.02 or dev > 1e-6:
        sys.exit(1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="")
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--box", type=float, default=500.0, help="box side [kpc/h]")
    ap.add_argument("--n-h", type=float, default=0.1, help="hydrogen number density [cm^-3]")
    ap.add_argument("--t0", type=float, default=1e8, help="initial temperature [K]")
    ap.add_argument("--metallicity", type=float, default=0.006, help="metal mass fraction Z")
    ap.add_argument("--hubble", type=float, default=0.7)
    ap.add_argument("--hydrogen-fraction", type=float, default=0.76)
    ap.add_argument("--expect", default="", help="RUN_DIR: compare its snapshots with the cooling law")
    ap.add_argument("--tables", default=os.environ.get("ISPH_COOLING_DIR", ""))
    a = ap.parse_args()
    if a.expect:
        expect(a)
    elif a.out:
        write_ics(a)
    else:
        fail("arguments", "give --out FILE (write ICs) or --expect RUN_DIR")


if __name__ == "__main__":
    main()
