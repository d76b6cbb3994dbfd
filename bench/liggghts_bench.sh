#!/usr/bin/env bash
# LIGGGHTS 3.8 reference for bench_demsim: the same D30 bed (a LAMMPS/LIGGGHTS dump or the first
# frame of a sim.h5), the same walls, vibration, lid weight, skin, dt and contact law; prints
# particle-steps per second from LIGGGHTS' "Loop time".
# Usage: bench/liggghts_bench.sh INITIAL(.dump|.h5) STIFF(0|1) MU NPROCS STEPS [WORKDIR]
set -eu
INIT="$(realpath "$1")"; STIFF="$2"; MU="$3"; NP="$4"; STEPS="$5"; WORK="${6:-$(mktemp -d)}"
mkdir -p "$WORK/meshes"; cd "$WORK"
/usr/bin/python3 - "$INIT" "$STIFF" <<'PY'
import sys, numpy as np
path, stiff = sys.argv[1], sys.argv[2] == "1"
if path.endswith(".h5"):
    import h5py
    f = h5py.File(path, "r")
    x = f["particles/all/position/value"][0]
    r = np.full(len(x), 0.00115)
else:
    L = open(path).read().split("\n")
    i = [k for k, l in enumerate(L) if l.startswith("ITEM: ATOMS")][0]
    cols = L[i].split()[2:]
    a = np.array([[float(v) for v in l.split()] for l in L[i + 1:] if l.strip()])
    x = a[:, [cols.index("x"), cols.index("y"), cols.index("z")]]
    r = a[:, cols.index("radius")]
if stiff:
    r = r / 1.004          # same shrink as bench_demsim at 63 GPa
with open("bed.data", "w") as o:
    o.write("LIGGGHTS data file (bench)\n\n%d atoms\n1 atom types\n\n" % len(x))
    o.write("-0.0165 0.0165 xlo xhi\n-0.0165 0.0165 ylo yhi\n-0.001 %.6f zlo zhi\n\nAtoms\n\n" % (x[:, 2].max() + 0.01))
    for k in range(len(x)):
        o.write("%d 1 %.9g 2230 %.9g %.9g %.9g\n" % (k + 1, 2 * r[k], x[k, 0], x[k, 1], x[k, 2]))
open("ztop", "w").write("%.9g" % (x[:, 2] + r).max())
PY
ZTOP=$(cat ztop)
if [ "$STIFF" = 1 ]; then E=63e9; DT=2e-7; else E=63e6; DT=6.25e-6; fi
plate() {  # name half-width normal-sign
  echo "solid $1"; local h=$2 s=$3
  if [ "$s" = 1 ]; then T="-$h -$h $h -$h $h $h|-$h -$h $h $h -$h $h"; else T="-$h -$h $h $h $h -$h|-$h -$h -$h $h $h $h"; fi
  IFS='|'; for t in $T; do IFS=' ' read -r a b c d e f <<<"$t"
    printf ' facet normal 0 0 %s\n  outer loop\n   vertex %s %s 0\n   vertex %s %s 0\n   vertex %s %s 0\n  endloop\n endfacet\n' "$s" $a $b $c $d $e $f; done
  unset IFS; echo "endsolid $1"; }
plate plate 0.0173 1 > meshes/plate.stl
plate lid 0.0173 -1 > meshes/lid.stl
cat > in.bench <<DECK
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
hard_particles yes
read_data bed.data
neighbor 0.00023 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype $E
fix m2 all property/global poissonsRatio peratomtype 0.2
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.6
fix m4 all property/global coefficientFriction peratomtypepair 1 $MU
pair_style gran model hertz tangential history
pair_coeff * *
timestep $DT
fix gravi all gravity 9.8 vector 0.0 0.0 -1.0
fix cyl all wall/gran model hertz tangential history primitive type 1 zcylinder 0.015 0.0 0.0
fix plate all mesh/surface file meshes/plate.stl type 1
fix lid all mesh/surface/stress/servo file meshes/lid.stl type 1 move 0. 0. $ZTOP com 0. 0. $ZTOP ctrlPV force axis 0. 0. 1. target_val -0.00212 vel_max 0.3 kp 5.
fix walls all wall/gran model hertz tangential history mesh n_meshes 2 meshes plate lid
fix integr all nve/sphere
fix shake all move/mesh mesh plate wiggle amplitude 0. 0. 0.00023 period 0.02
thermo 1000
run ${WARM:-$((STEPS / 5))}
run $STEPS
DECK
# bash `time` also reports the CPU seconds of the whole process tree (user + sys of mpirun's
# children), so that a loaded machine can be corrected for: the loop's CPU time is estimated as
# Loop time x (process CPU / process wall), comparable with Google Benchmark's CPU column.
TIMEFORMAT="%R %U %S"
{ time {
if [ "$NP" = 1 ]; then liggghts -in in.bench -log none -echo none > out.txt 2>&1 || true
else mpirun --allow-run-as-root --oversubscribe -np "$NP" liggghts -in in.bench -log none -echo none > out.txt 2>&1 || true; fi
} ; } 2> time.txt
LOOP=$(grep "^Loop time" out.txt | tail -1)
[ -n "$LOOP" ] || { tail -20 out.txt; exit 1; }
echo "$LOOP"
/usr/bin/python3 -c "
import sys
w = sys.argv[1].split(); t = float(w[3]); n = int(w[8]); a = int(w[11])
wall, usr, sys_ = map(float, open('time.txt').read().split()[-3:])
cpu = t * (usr + sys_) / wall
print('LIGGGHTS particle-steps/s: %.4g wall, %.4g per CPU-second (loop CPU est. %.3g s; process CPU/wall %.2f)  (stiff=$STIFF mu=$MU np=$NP)'
      % (n * a / t, n * a / cpu, cpu, (usr + sys_) / wall))" "$LOOP"
