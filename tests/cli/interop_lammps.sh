#!/usr/bin/env bash
# Dumps users open in LAMMPS: a demsim trajectory and an xct2centroids exp.h5, each converted by
# gx-convert to a LAMMPS dump, are read by LAMMPS itself (`read_dump ... box yes add keep`, every
# stored step of the trajectory) and written back by `write_dump`: every atom is there with id >= 1
# (demsim's ids start at 0: the dump holds id + 1, as gx-convert says), positions and velocities
# exactly as in the .h5, the box the dump's BOX BOUNDS.
# Exit 77 (SKIPPED) when lmp is missing. Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S"
command -v lmp > /dev/null || { echo "interop_lammps: lmp (Debian lammps) not installed: SKIPPED"; exit 77; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
. "$(dirname "$0")/lib/make_inputs.sh"
make_sim "$BIN"; make_exp "$BIN"
"$BIN/gx-convert" sim.h5 -o sim.dump 2> convert.log
grep -q "ids written as id + 1" convert.log
"$BIN/gx-convert" exp.h5 -o exp.dump -q
steps=$(/usr/bin/python3 -c "import h5py; print(' '.join(str(s) for s in h5py.File('sim.h5','r')['particles/all/position/step'][...]))")
back() {  # dump step velocities? -> LAMMPS read_dump + write_dump
  local dump=$1 step=$2 vel=$3 out=$4 fields="x y z" cols="id x y z"
  if [ "$vel" = 1 ]; then fields="x y z vx vy vz"; cols="id x y z vx vy vz"; fi
  cat > back.in <<LMP
units si
atom_style sphere
boundary f f f
region big block -1 1 -1 1 -1 1
create_box 1 big
read_dump $dump $step $fields box yes add keep
write_dump all custom $out $cols modify sort id format float %.17g
LMP
  lmp -in back.in -log none -screen none
}
for st in $steps; do back sim.dump "$st" 1 "sim_back_$st.dump"; done
back exp.dump 0 0 exp_back.dump
/usr/bin/python3 - $steps <<'PY'
import sys, h5py, numpy as np
def lammps_dump(path):
    lines = open(path).read().split("\n")
    i = lines.index("ITEM: BOX BOUNDS ff ff ff")
    box = np.array([[float(v) for v in lines[i + 1 + a].split()] for a in range(3)])
    j = [k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS")][0]
    cols = lines[j].split()[2:]
    rows = np.array([[float(v) for v in l.split()] for l in lines[j + 1:] if l.strip()])
    return box, {c: rows[:, k] for k, c in enumerate(cols)}
def check(h5, k, path, vel):
    f = h5py.File(h5, "r")
    pa = f["particles/all"]
    ids = pa["id"][...]
    box, d = lammps_dump(path)
    assert len(d["id"]) == len(ids), (path, len(d["id"]), len(ids))
    off = 1 - ids.min() if ids.min() < 1 else 0
    assert np.array_equal(d["id"].astype(np.int64), ids + off), path
    assert d["id"].min() >= 1
    pos = pa["position/value"][k]
    for a, c in enumerate("xyz"):
        assert np.array_equal(d[c], pos[:, a]), (path, c, np.abs(d[c] - pos[:, a]).max())
    if vel:
        v = pa["velocity/value"][k]
        for a, c in enumerate(("vx", "vy", "vz")):
            assert np.array_equal(d[c], v[:, a]), (path, c)
    lo, hi = f["observables/box_lo/value"][k], f["observables/box_hi/value"][k]
    assert np.array_equal(box[:, 0], lo) and np.array_equal(box[:, 1], hi), (path, box, lo, hi)
    assert (hi > lo).all()
    return len(ids)
steps = sys.argv[1:]
for k, st in enumerate(steps): n = check("sim.h5", k, f"sim_back_{st}.dump", True)
m = check("exp.h5", 0, "exp_back.dump", False)
print(f"interop_lammps: LAMMPS read_dump read all {len(steps)} steps of the demsim dump ({n} atoms, ids from 1, "
      f"positions, velocities and box exact) and the exp.h5 dump ({m} atoms)")
PY
