#!/usr/bin/env python3
"""Linear growth check of a DM-only comoving run (issue 4 validation): the matter power spectrum
of the final snapshot over that of the ICs, in the lowest k bins, against (D(a1)/D(a0))^2 of flat
LCDM (Heath integral). Usage: growth_check.py ICS.hdf5 SNAPSHOT.hdf5 [--grid 64] [--kmax-bins 4]
Prints one line per k bin and the mean ratio / expected; exit status 1 if off by more than --tol.
"""
import argparse
import sys

import h5py
import numpy as np
from scipy import integrate


def growth(a, om, ol):
    E = lambda x: np.sqrt(om / x**3 + ol)
    I = integrate.quad(lambda x: 1.0 / (x * E(x)) ** 3, 0, a)[0]
    return E(a) * I


def cic_power(path, n):
    with h5py.File(path, "r") as f:
        L = float(np.atleast_1d(f["Header"].attrs["BoxSize"])[0])
        a = float(f["Header"].attrs["Time"])
        om = float(f["Header"].attrs.get("Omega0", 0.3))
        ol = float(f["Header"].attrs.get("OmegaLambda", 0.7))
        x = f["PartType1/Coordinates"][...]
    g = (x / L * n) % n
    i0 = np.floor(g).astype(int)
    d = g - i0
    rho = np.zeros((n, n, n))
    for dx in (0, 1):
        wx = d[:, 0] if dx else 1 - d[:, 0]
        for dy in (0, 1):
            wy = d[:, 1] if dy else 1 - d[:, 1]
            for dz in (0, 1):
                wz = d[:, 2] if dz else 1 - d[:, 2]
                np.add.at(rho, ((i0[:, 0] + dx) % n, (i0[:, 1] + dy) % n, (i0[:, 2] + dz) % n), wx * wy * wz)
    delta = rho / rho.mean() - 1
    dk = np.fft.rfftn(delta)
    k = np.fft.fftfreq(n) * n
    kz = np.fft.rfftfreq(n) * n
    kk = np.sqrt(k[:, None, None] ** 2 + k[None, :, None] ** 2 + kz[None, None, :] ** 2)
    p = np.abs(dk) ** 2
    return kk, p, a, om, ol


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ics")
    ap.add_argument("snapshot")
    ap.add_argument("--grid", type=int, default=64)
    ap.add_argument("--kmax-bins", type=int, default=4)
    ap.add_argument("--tol", type=float, default=0.15)
    o = ap.parse_args()
    k0, p0, a0, om, ol = cic_power(o.ics, o.grid)
    k1, p1, a1, _, _ = cic_power(o.snapshot, o.grid)
    expect = (growth(a1, om, ol) / growth(a0, om, ol)) ** 2
    num = den = 0.0
    print(f"a0 = {a0:.4f}, a1 = {a1:.4f}, (D1/D0)^2 = {expect:.2f}")
    for b in range(1, o.kmax_bins + 1):
        m = (k0 >= b - 0.5) & (k0 < b + 0.5)
        r = p1[m].sum() / p0[m].sum()
        num += p1[m].sum()
        den += p0[m].sum()
        print(f"  k = {b} (2 pi / L): {m.sum():5d} modes, P1/P0 = {r:9.2f}, / expected = {r / expect:.3f}")
    ratio = num / den / expect
    print(f"lowest {o.kmax_bins} bins together: measured / expected growth of P(k) = {ratio:.3f}")
    return 0 if abs(ratio - 1) < o.tol else 1


if __name__ == "__main__":
    sys.exit(main())
