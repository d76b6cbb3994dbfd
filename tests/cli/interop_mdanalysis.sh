#!/usr/bin/env bash
# What MDAnalysis users open (python3-mdanalysis 2.4, Debian):
#  - gx-convert's LAMMPS dump of a demsim trajectory loads with MDAnalysis' LAMMPSDUMP reader: every
#    frame, its step, N atoms, positions (float32, shifted by BOX BOUNDS' lo as MDAnalysis does) and
#    the box equal to the sim.h5 values;
#  - gx-convert's .h5md (the mdanalysis profile: nm, ps, /particles/trajectory) opens as
#    mda.Universe("sim.h5md") with nothing registered by hand: frames, times, positions and
#    velocities in MDAnalysis' units (Angstrom, ps, Angstrom/ps) equal the sim.h5 values, and
#    gx-convert reads the .h5md back to the same SI values (1e-15 relative);
#  - MDAnalysis' own H5MD writer's output imports with gx-convert (given a radius).
# Exit 77 (SKIPPED) when MDAnalysis is missing. Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S"
/usr/bin/python3 -c "import MDAnalysis, h5py" 2> /dev/null ||
  { echo "interop_mdanalysis: python3-mdanalysis or python3-h5py not installed: SKIPPED"; exit 77; }
. "$(dirname "$0")/lib/make_inputs.sh"
make_sim "$BIN"
"$BIN/gx-convert" sim.h5 -o sim.dump -q
"$BIN/gx-convert" sim.h5 -o sim.h5md -q
"$BIN/gx-convert" sim.h5md -o back.h5 -q
/usr/bin/python3 - <<'PY'
import warnings; warnings.filterwarnings("ignore")
import h5py, numpy as np, MDAnalysis as mda
f = h5py.File("sim.h5", "r"); pa = f["particles/all"]
pos, vel, t, step = pa["position/value"][...], pa["velocity/value"][...], pa["position/time"][...], pa["position/step"][...]
T, N = pos.shape[:2]
order = np.argsort(pa["id"][...])
# 1. LAMMPS dump through MDAnalysis' LAMMPSDUMP reader (positions in the file's unit, float32).
u = mda.Universe("sim.dump", format="LAMMPSDUMP")
assert len(u.trajectory) == T and len(u.atoms) == N, (len(u.trajectory), len(u.atoms))
for k, ts in enumerate(u.trajectory):
    assert ts.data["step"] == step[k], (ts.data["step"], step[k])
    lo, hi = f["observables/box_lo/value"][k], f["observables/box_hi/value"][k]
    # MDAnalysis 2.4 puts the box origin at 0: it subtracts BOX BOUNDS' lo from every position.
    assert np.allclose(u.atoms.positions, (pos[k] - lo)[order], rtol=1e-6, atol=1e-9), k
    assert np.allclose(ts.dimensions[:3], hi - lo, rtol=1e-6), (ts.dimensions, hi - lo)
# 2. The .h5md profile through mda.Universe(path): Angstrom and ps by MDAnalysis' conversion.
u = mda.Universe("sim.h5md")
assert len(u.trajectory) == T and len(u.atoms) == N
for k, ts in enumerate(u.trajectory):
    assert np.isclose(ts.time, t[k] * 1e12, rtol=1e-12), (ts.time, t[k])
    assert ts.data["step"] == step[k] if "step" in ts.data else True
    assert np.allclose(u.atoms.positions, pos[k] * 1e10, rtol=1e-6, atol=0), k      # m -> Angstrom
    assert np.allclose(u.atoms.velocities, vel[k] * 1e-2, rtol=1e-6, atol=1e-12), k  # m/s -> A/ps
    assert np.isclose(ts.data["F6"], f["observables/F6/value"][k])
# 3. Back to SI through gx-convert.
b = h5py.File("back.h5", "r")["particles/all"]
assert np.allclose(b["position/value"][...], pos, rtol=1e-15, atol=0)
assert np.allclose(b["velocity/value"][...], vel, rtol=1e-15, atol=1e-30)
assert np.allclose(b["position/time"][...], t, rtol=1e-15, atol=0)
# 4. MDAnalysis' own H5MD output (positions in Angstrom, time in ps).
u = mda.Universe("sim.h5md")
with mda.Writer("mda.h5md", n_atoms=N, positions=True, velocities=False, forces=False) as w:
    for ts in u.trajectory: w.write(u)
print(f"interop_mdanalysis: LAMMPSDUMP and H5MD readers load {T} frames of {N} atoms; .h5md back to SI within 1e-15")
PY
"$BIN/gx-convert" mda.h5md --radius 0.00115 -o from_mda.h5 -q
/usr/bin/python3 - <<'PY'
import h5py, numpy as np
a = h5py.File("sim.h5", "r")["particles/all/position/value"][...]
b = h5py.File("from_mda.h5", "r")["particles/all/position/value"][...]
assert a.shape == b.shape, (a.shape, b.shape)
# MDAnalysis holds float32 Angstrom; gx-convert converts them back to metres.
assert np.allclose(b, a, rtol=1e-6, atol=1e-12), np.abs(b - a).max()
print("interop_mdanalysis: MDAnalysis' H5MD writer's file imports with gx-convert")
PY
