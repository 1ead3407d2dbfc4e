#!/usr/bin/env python3
"""Gas fraction within r200 of a zoom cluster (docs/VALIDATION.md, the adiabatic zoom cluster).

Usage: zoom_gas_fraction.py SNAPSHOT FRAME_CSV [--hubble 0.7] [--omega-b 0.0486] [--omega-m 0.3]

SNAPSHOT is an ISPH snapshot (comoving, GADGET units: kpc/h), FRAME_CSV the frame.csv that
`isph analyze cluster` wrote for it (centre and r200 in physical kpc). Sums the masses of gas,
dark matter and boundary particles within r200 of the analysis centre and prints M200, f_gas and
f_gas / (Omega_b / Omega_m), with the analysis' own S0 and f_gas_500 beside them.
"""
import argparse
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from figures import read_csv  # noqa: E402  (the one reader of our CSV format)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("frame")
    ap.add_argument("--hubble", type=float, default=0.7)
    ap.add_argument("--omega-b", type=float, default=0.0486)
    ap.add_argument("--omega-m", type=float, default=0.3)
    a = ap.parse_args()
    cols, _, _ = read_csv(a.frame)
    if not cols or len(next(iter(cols.values()))) == 0:
        sys.exit(f"{a.frame}: no data row")
    fr = {k: float(v[0]) for k, v in cols.items()}
    cosmic = a.omega_b / a.omega_m
    with h5py.File(a.snapshot, "r") as f:
        scale = f["Header"].attrs["Time"]
        # frame.csv is in physical kpc; the snapshot in comoving kpc/h.
        c = np.array([fr["centre_x"], fr["centre_y"], fr["centre_z"]]) * a.hubble / scale
        r200 = fr["r200"] * a.hubble / scale
        mass = {}
        for t in ("PartType0", "PartType1", "PartType2", "PartType4"):
            if t not in f:
                continue
            x = f[t + "/Coordinates"][:]
            m = f[t + "/Masses"][:]
            mass[t] = m[np.linalg.norm(x - c, axis=1) < r200].sum()
    total = sum(mass.values())
    if total <= 0 or "PartType0" not in mass:
        sys.exit(f"{a.snapshot}: no gas within r200")
    fg = mass["PartType0"] / total
    print(f"{a.snapshot}: M200 {fr['m200']:.4g} Msun, r200 {fr['r200']:.0f} kpc; "
          f"f_gas(<r200) {fg:.4f} = {fg / cosmic:.3f} of cosmic; S0 {fr['S0']:.0f} keV cm^2; "
          f"f_gas_500 {fr['f_gas_500']:.4f} = {fr['f_gas_500'] / cosmic:.3f} of cosmic")


if __name__ == "__main__":
    main()
