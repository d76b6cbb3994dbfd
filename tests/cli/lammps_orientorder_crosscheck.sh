#!/usr/bin/env bash
# Independent cross-check: Q4, Q6, W-hat4, W-hat6 of `analyze` against LAMMPS
# `compute orientorder/atom nnn 12 degrees 2 4 6 wl/hat yes` on a random dense periodic packing that
# LAMMPS itself makes (bench/lammps_gen_random_dense.in). Tolerance 1e-10 per particle (the
# fixtures agree with LAMMPS to ~1e-15; the dump carries 17 significant digits).
set -euo pipefail
bin=$(cd "$1" && pwd); data=$2; scratch=$3
here=$(cd "$(dirname "$0")/../.." && pwd)
command -v lmp >/dev/null || { echo "lmp (Debian lammps) is not installed (tools/install_deps.sh installs it): SKIPPED"; exit 77; }
rm -rf "$scratch"; mkdir -p "$scratch"; cd "$scratch"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
N=3000
lmp -in "$here/bench/lammps_gen_random_dense.in" -var N $N -log none -screen none
lmp -in "$here/bench/lammps_orientorder.in" -var N $N -var withcompute 1 -var dumpout 1 -log none -screen none
"$bin/analyze" pack_$N.dump --radius 0.5 --no-voronoi -q --csv gx.csv
/usr/bin/python3 - "$N" <<'PY'
import sys, numpy as np
N = int(sys.argv[1])
ref = np.loadtxt(f"oo_{N}.dump", skiprows=9)
ref = ref[np.argsort(ref[:, 0])]
gx = np.genfromtxt("gx.csv", delimiter=",", names=True, dtype=None, encoding=None)
assert len(gx) == N == len(ref), (len(gx), len(ref))
assert np.array_equal(gx["id"], ref[:, 0].astype(int))
ours = np.column_stack([gx["q4"], gx["q6"], gx["w4"], gx["w6"]])
diff = np.abs(ours - ref[:, 1:5]).max(axis=0)
print("max |granxtal - LAMMPS| Q4 Q6 W4hat W6hat:", " ".join(f"{d:.2e}" for d in diff))
sys.exit(0 if diff.max() < 1e-10 else 1)
PY
