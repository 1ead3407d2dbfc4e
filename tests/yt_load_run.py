"""yt 4.1.4 loads the snapshot that `isph run` wrote (Debian's /usr/bin/python3): detected as
GADGET HDF5, ('gas', 'density') equal to our Density dataset, positions equal, for any box
(the Sod tube is rectangular: BoxSize is written as a scalar, the exact box in BoxSize_xyz)."""
import sys

import h5py
import numpy as np
import yt

yt.set_log_level(40)
path = sys.argv[1]
with h5py.File(path, "r") as f:
    par = f["Parameters"].attrs
    unit_base = {"length": (float(par["UnitLength_in_cm"]), "cm"), "mass": (float(par["UnitMass_in_g"]), "g"),
                 "velocity": (float(par["UnitVelocity_in_cm_per_s"]), "cm/s")}
    rho_file = f["PartType0/Density"][()]
    pos_file = f["PartType0/Coordinates"][()]
    ids_file = f["PartType0/ParticleIDs"][()]
ds = yt.load(path, unit_base=unit_base)
assert type(ds).__name__ == "GadgetHDF5Dataset", type(ds).__name__
ad = ds.all_data()
order = np.argsort(ad["PartType0", "ParticleIDs"].v)
ref = np.argsort(ids_file)
rho = ad["gas", "density"].to("code_mass/code_length**3").v[order]
rel = np.max(np.abs(rho / rho_file[ref] - 1))
assert rho.size == rho_file.size and rel < 1e-12, rel
pos = ad["PartType0", "particle_position"].to("code_length").v[order]
assert np.allclose(pos, pos_file[ref], rtol=1e-12, atol=0)
print(f"yt {yt.__version__} loaded {path}: {rho.size} gas particles, density max rel. error {rel:.2e}")
