"""Loads an ISPH snapshot with yt 4.1.4 (Debian's /usr/bin/python3) and checks it is detected as
GADGET HDF5, that densities and positions in code units equal the datasets, that the unit system
matches the Parameters group, and that derived fields (temperature) work.

yt 4.1.4's GadgetHDF5Dataset does not read UnitLength_in_cm & co. from the file on its own (it
only uses the `unit_base` argument, else assumes kpc/h, 1e10 Msun/h, km/s), so the script passes
the file's Parameters units as unit_base, which is how ISPH snapshots are meant to be loaded."""
import sys

import h5py
import numpy as np
import yt

yt.set_log_level(40)
path = sys.argv[1]

with h5py.File(path, "r") as f:
    par = f["Parameters"].attrs
    unit_base = {k: float(par[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")}
    rho_file = f["PartType0/Density"][()]
    pos_file = f["PartType0/Coordinates"][()]
    ids_file = f["PartType0/ParticleIDs"][()]
    n_dm = f["Header"].attrs["NumPart_Total"][1]
    hubble = float(f["Header"].attrs["HubbleParam"])
    box = float(f["Header"].attrs["BoxSize"])

ds = yt.load(path, unit_base=unit_base)
assert type(ds).__name__ == "GadgetHDF5Dataset", type(ds).__name__
assert ds.cosmological_simulation == 1
# code_length is comoving kpc/h: UnitLength_in_cm / h at a = 1.
assert abs(ds.length_unit.to("cm").v / (unit_base["UnitLength_in_cm"] / hubble) - 1) < 1e-12
assert abs(ds.mass_unit.to("g").v / (unit_base["UnitMass_in_g"] / hubble) - 1) < 1e-12
assert np.allclose(ds.domain_right_edge.to("code_length").v, box, rtol=1e-12)

ad = ds.all_data()
order = np.argsort(ad["PartType0", "ParticleIDs"].v)
ref = np.argsort(ids_file)
rho = ad["gas", "density"].to("code_mass/code_length**3").v[order]
assert rho.size == rho_file.size
rel = np.max(np.abs(rho / rho_file[ref] - 1))
assert rel < 1e-12, rel
pos = ad["PartType0", "particle_position"].to("code_length").v[order]
assert np.allclose(pos, pos_file[ref], rtol=1e-12, atol=0)
temp = ad["gas", "temperature"].to("K").v
assert np.all(np.isfinite(temp)) and np.all(temp > 0)
assert ad["PartType1", "particle_mass"].size == n_dm
print(f"yt {yt.__version__}: {type(ds).__name__}, density max rel. error {rel:.2e}, "
      f"T = {temp.mean():.4g} K")
