"""Compares ISPH's SPH-gridded density (analysis::grid_density) with yt 4.1.4's SPH deposit
ds.arbitrary_grid(left, right, dims)[('gas', 'density')] on the same snapshot (written by
test_spectrum's YtGridFixture.WriteSnapshotAndGrid). Run with Debian's /usr/bin/python3.

What yt computes (yt/utilities/lib/pixelization_routines.pyx, pixelize_sph_kernel_arbitrary_grid,
called from YTArbitraryGrid._fill_sph_particles): a scatter over particles onto cell centres,
    buff[cell] = sum_j (m_j / rho_j) f_j  8/(pi H_j^3) f(|x_cell - x_j| / H_j),  H_j = SmoothingLength,
with the cubic spline of support H (= ISPH's M4 with h = H/2; the snapshot stores H = 2h), and,
since ds.use_sph_normalization defaults to True, divides by the same sum with f_j = 1: the
Shepard-normalised form, ISPH's GridInterp::Normalised. With use_sph_normalization = False it is
the plain sum, GridInterp::Standard. Periodic images are added when the dataset is periodic.
Both forms are compared; the brief's criterion is the rms relative difference < 1%."""
import sys

import h5py
import numpy as np
import yt

yt.set_log_level(40)
snap, base, n = sys.argv[1], sys.argv[2], int(sys.argv[3])

with h5py.File(snap, "r") as f:
    par = f["Parameters"].attrs
    unit_base = {k: float(par[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")}
    box = float(f["Header"].attrs["BoxSize"])

result = {}
for name, normalise in (("normalised", True), ("standard", False)):
    ds = yt.load(snap, unit_base=unit_base)
    ds.use_sph_normalization = normalise
    left = ds.arr([0.0, 0.0, 0.0], "code_length")
    right = ds.arr([box, box, box], "code_length")
    g = ds.arbitrary_grid(left, right, dims=[n, n, n])
    rho_yt = g[("gas", "density")].to("code_mass/code_length**3").v
    rho_isph = np.fromfile(f"{base}{name}.f64", dtype=np.float64).reshape(n, n, n)  # [ix, iy, iz]
    rel = rho_isph / rho_yt - 1
    rms = float(np.sqrt(np.mean(rel**2)))
    result[name] = rms
    print(f"yt {yt.__version__} arbitrary_grid {n}^3, {name}: rms relative difference {rms:.3e}, "
          f"max {np.max(np.abs(rel)):.3e}, density range [{rho_yt.min():.4g}, {rho_yt.max():.4g}]")

assert result["normalised"] < 0.01, result
assert result["standard"] < 0.01, result
