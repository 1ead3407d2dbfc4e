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
       scripts/sedov_report.py SNAPSHOT.hdf5 --energy E --rho0 RHO --p0 P [--gamma G]
The second form measures any snapshot with a blast at the box centre: a run from an ICs file
(whose parameters carry no ics.sedov table) or another code's output (SWIFT's Densities and
Pressures are read as well as our Density and Pressure); it also prints the total energy.
"""
import argparse
import glob
import sys
import tomllib

import h5py
import numpy as np

XI0 = {5.0 / 3.0: 1.15167, 1.4: 1.03275}


def field(g, *names):
    for n in names:
        if n in g:
            return g[n][:]
    return None


def main(args):
    if args.path.endswith(".hdf5"):
        f = h5py.File(args.path, "r")
    else:
        snaps = sorted(glob.glob(f"{args.path}/snapshot_*.hdf5"))
        if not snaps:
            sys.exit(f"sedov_report: no snapshots in {args.path}")
        f = h5py.File(snaps[-1], "r")
    if args.energy is not None:
        if args.rho0 is None or args.p0 is None:
            sys.exit("sedov_report: --energy needs --rho0 and --p0")
        gamma, E, rho0, p_amb, scheme = args.gamma, args.energy, args.rho0, args.p0, "?"
    else:
        par = f["Parameters"]
        text = par.attrs["used_parameters_toml"] if "used_parameters_toml" in par.attrs else bytes(par["used_parameters_toml"][:])
        if isinstance(text, bytes):
            text = text.decode()
        cfg = tomllib.loads(text)
        if "sedov" not in cfg["ics"]:
            sys.exit("sedov_report: the run's parameters have no ics.sedov table (ICs from a file?): "
                     "give --energy, --rho0 and --p0")
        gamma, scheme = cfg["hydro"]["gamma"], cfg["hydro"]["gradients"]
        E, rho0, p_amb = cfg["ics"]["sedov"]["energy"], cfg["ics"]["sedov"]["rho0"], cfg["ics"]["sedov"]["p0"]
    xi0 = next((v for g, v in XI0.items() if abs(g - gamma) < 1e-9), None)
    if xi0 is None:
        sys.exit(f"sedov_report: no tabulated xi0 for gamma = {gamma}")
    t = float(f["Header"].attrs["Time"])
    g = f["PartType0"]
    L = np.atleast_1d(f["Header"].attrs["BoxSize"])[0]
    x = g["Coordinates"][:] - 0.5 * L
    r = np.sqrt((x ** 2).sum(axis=1))
    rho = field(g, "Density", "Densities")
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
          f"gradients = {scheme}):")
    print(f"  measured shock radius R = {R:.4f}")
    print(f"  Sedov-Taylor value      = {R_exact:.4f}  (xi0 = {xi0}, E = {E}, rho0 = {rho0})")
    print(f"  relative difference     = {100 * (R / R_exact - 1):+.2f} %")
    print(f"  peak of the density profile = {prof[ip]:.4f}  (largest particle density {rho.max():.4f})")
    P = field(g, "Pressure", "Pressures")
    u, m, v = field(g, "InternalEnergy", "InternalEnergies"), field(g, "Masses"), field(g, "Velocities")
    if u is not None and m is not None and v is not None:
        e = (m * (u + 0.5 * (v ** 2).sum(axis=1))).sum()
        print(f"  total energy            = {e:.6f}  ({100 * (e / E - 1):+.3f} % of E)")
    if P is not None:
        x_ = r / R_exact
        far = x_ > 1.2
        band = (x_ > 1.2) & (x_ < 1.4)
        edge = (x_ > 1.5) & (x_ < 1.6)
        print(f"  ahead of the shock (ambient P = {p_amb:.3g}): {int((far & (P > 100 * p_amb)).sum())} particles "
              f"beyond 1.2 R_ST with P > 100 P_amb; median P in 1.2-1.4 R_ST {np.median(P[band]) if band.any() else float('nan'):.3g}; "
              f"max P in 1.5-1.6 R_ST {P[edge].max() if edge.any() else float('nan'):.3g}")
        # The front by direction: on a lattice a point blast runs ahead along the body diagonals
        # (SWIFT's too), so heat far ahead there is not by itself conduction's doing.
        d = np.sort(np.abs(x) / np.maximum(r, 1e-300)[:, None], axis=1)[:, ::-1]
        fronts = []
        for name, u in (("axes", (1.0, 0.0, 0.0)), ("face diagonals", (0.5 ** 0.5, 0.5 ** 0.5, 0.0)),
                        ("body diagonals", (3 ** -0.5,) * 3)):
            cone = (d * np.array(u)).sum(axis=1) > 0.99
            hot = cone & (P > 1000 * p_amb)
            fronts.append(f"{name} {r[hot].max() / R_exact:.3f}" if hot.any() else f"{name} -")
        print("  outermost P > 1000 P_amb in 8 degree cones, in R_ST: " + ", ".join(fronts))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("path", nargs="?", default="out/sedov", help="output directory or snapshot file")
    ap.add_argument("--energy", type=float, help="blast energy E (with --rho0, --p0: no parameters read)")
    ap.add_argument("--rho0", type=float, help="ambient density")
    ap.add_argument("--p0", type=float, help="ambient pressure")
    ap.add_argument("--gamma", type=float, default=5.0 / 3.0, help="adiabatic index (default 5/3)")
    main(ap.parse_args())
