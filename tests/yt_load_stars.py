"""Loads a radiative ISPH snapshot with stars in yt 4.1.4 (Debian's /usr/bin/python3): PartType4
Masses, StellarFormationTime, InitialMass and Metallicity and the gas Metallicity read back as the
file's datasets (h5py), and yt's gas temperature follows the file's ElectronAbundance,
T = (gamma - 1) u mu m_p / k_B with mu = 4 / (1 + 3 X + 4 X x_e), X = 0.76 and yt's m_p
(the H-atom mass) and k_B (yt's GADGET frontend; computed here from the datasets, independently of ISPH). Units as in yt_load.py."""
import sys

import h5py
import numpy as np
import yt

yt.set_log_level(40)
path = sys.argv[1]
with h5py.File(path, "r") as f:
    par = f["Parameters"].attrs
    unit_base = {k: float(par[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")}
    hdr = f["Header"].attrs
    assert hdr["Flag_StellarAge"] == 1 and hdr["Flag_Metals"] == 1 and hdr["Flag_Cooling"] == 1
    star = {k: f["PartType4/" + k][()] for k in ("Masses", "StellarFormationTime", "InitialMass", "Metallicity", "ParticleIDs")}
    gas = {k: f["PartType0/" + k][()] for k in ("Metallicity", "ElectronAbundance", "InternalEnergy", "ParticleIDs")}

ds = yt.load(path, unit_base=unit_base)
assert type(ds).__name__ == "GadgetHDF5Dataset", type(ds).__name__
ad = ds.all_data()
assert "PartType4" in ds.particle_types_raw, ds.particle_types_raw
o4 = np.argsort(ad["PartType4", "ParticleIDs"].v)
r4 = np.argsort(star["ParticleIDs"])
m4 = ad["PartType4", "Masses"].to("code_mass").v[o4]
assert m4.size == star["Masses"].size == 5
assert np.allclose(m4, star["Masses"][r4], rtol=1e-12, atol=0)
for name in ("StellarFormationTime", "InitialMass", "Metallicity"):
    v = ad["PartType4", name].v[o4]
    assert np.array_equal(v, star[name][r4]), (name, v, star[name])
o0 = np.argsort(ad["PartType0", "ParticleIDs"].v)
r0 = np.argsort(gas["ParticleIDs"])
z = ad["PartType0", "Metallicity"].v[o0]
assert np.array_equal(z, gas["Metallicity"][r0])
X = 0.76
mu = 4.0 / (1 + 3 * X + 4 * X * gas["ElectronAbundance"][r0])
# yt's constants: its `mp` is the hydrogen-atom mass (1.00794 u), kb the CODATA 2010 value.
m_p, k_B = 1.6737352238051868e-24, 1.3806488e-16
T_ref = (2.0 / 3.0) * gas["InternalEnergy"][r0] * 1e10 * mu * m_p / k_B  # u in (km/s)^2
T_yt = ad["PartType0", "temperature"].to("K").v[o0]
rel = np.max(np.abs(T_yt / T_ref - 1))
assert rel < 1e-6, rel
print(f"yt {yt.__version__}: {m4.size} stars, StellarFormationTime {star['StellarFormationTime'].min():.2f}.."
      f"{star['StellarFormationTime'].max():.2f}, gas Z max {z.max():.3f}, T from ElectronAbundance max rel. error {rel:.1e}")
