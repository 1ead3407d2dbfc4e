#!/usr/bin/python3
"""Measured Sedov-Taylor shock radius of an `isph run examples/sedov.toml` output against the
similarity solution R = xi0 (E t^2 / rho0)^(1/5) (xi0 = 1.15167 for gamma = 5/3).

The measured radius is the peak of the radially binned density (bins of 1/200 of the box),
refined with a parabola: the same estimator as tests/support/engine_runs.cpp. Also the heating
ahead of the shock (issue 9; docs/VALIDATION.md "pre-shock heating"), measured beyond the kernel
reach of the front: the particles beyond 1.2 R_ST with P above 100x the ambient pressure, the
median P between 1.2 and 1.4 R_ST and the largest P between 1.5 and 1.6 R_ST (the ambient
pressure is ics.sedov.p0).
Usage: scripts/sedov_report.py OUTPUT_DIR   (Debian's /usr/bin/python3 with h5py and numpy)
"""
import glob
import sys
import tomllib

import h5py
import numpy as np

XI0 = {5.0 / 3.0: 1.15167, 1.4: 1.03275}


def main(outdir):
    snaps = sorted(glob.glob(f"{outdir}/snapshot_*.hdf5"))
    if not snaps:
        sys.exit(f"sedov_report: no snapshots in {outdir}")
    f = h5py.File(snaps[-1], "r")
    par = f["Parameters"]
    text = par.attrs["used_parameters_toml"] if "used_parameters_toml" in par.attrs else bytes(par["used_parameters_toml"][:])
    if isinstance(text, bytes):
        text = text.decode()
    cfg = tomllib.loads(text)
    gamma = cfg["hydro"]["gamma"]
    xi0 = next((v for g, v in XI0.items() if abs(g - gamma) < 1e-9), None)
    if xi0 is None:
        sys.exit(f"sedov_report: no tabulated xi0 for gamma = {gamma}")
    E, rho0 = cfg["ics"]["sedov"]["energy"], cfg["ics"]["sedov"]["rho0"]
    t = float(f["Header"].attrs["Time"])
    g = f["PartType0"]
    L = np.atleast_1d(f["Header"].attrs["BoxSize"])[0]
    x = g["Coordinates"][:] - 0.5 * L
    r = np.sqrt((x ** 2).sum(axis=1))
    rho = g["Density"][:]
    nb, rmax = 100, 0.5 * L
    idx = (r / rmax * nb).astype(int)
    ok = idx < nb
    s = np.bincount(idx[ok], weights=rho[ok], minlength=nb)
    n = np.bincount(idx[ok], minlength=nb)
    prof = np.where(n > 0, s / np.maximum(n, 1), 0.0)
    ip = 1 + int(np.argmax(prof[1:-1]))
    y0, y1, y2 = prof[ip - 1], prof[ip], prof[ip + 1]
    den = y0 - 2 * y1 + y2
    off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    R = (ip + 0.5 + off) * rmax / nb
    R_exact = xi0 * (E * t * t / rho0) ** 0.2
    print(f"Sedov-Taylor blast at t = {t:.4g} ({g['Coordinates'].shape[0]} particles, "
          f"gradients = {cfg['hydro']['gradients']}):")
    print(f"  measured shock radius R = {R:.4f}")
    print(f"  Sedov-Taylor value      = {R_exact:.4f}  (xi0 = {xi0}, E = {E}, rho0 = {rho0})")
    print(f"  relative difference     = {100 * (R / R_exact - 1):+.2f} %")
    if "Pressure" in g:
        P = g["Pressure"][:]
        p_amb = cfg["ics"]["sedov"]["p0"]
        x_ = r / R_exact
        far = x_ > 1.2
        band = (x_ > 1.2) & (x_ < 1.4)
        edge = (x_ > 1.5) & (x_ < 1.6)
        print(f"  ahead of the shock (ambient P = {p_amb:.3g}): {int((far & (P > 100 * p_amb)).sum())} particles "
              f"beyond 1.2 R_ST with P > 100 P_amb; median P in 1.2-1.4 R_ST {np.median(P[band]) if band.any() else float('nan'):.3g}; "
              f"max P in 1.5-1.6 R_ST {P[edge].max() if edge.any() else float('nan'):.3g}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/sedov")
