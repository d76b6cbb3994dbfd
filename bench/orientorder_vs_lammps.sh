#!/usr/bin/env bash
# Order metrics, granxtal vs LAMMPS `compute orientorder/atom nnn 12 degrees 2 4 6 wl/hat yes`,
# on the same random dense packings (made by LAMMPS itself), in the same run.
# Usage: bench/orientorder_vs_lammps.sh [BUILD_DIR] [N ...]   (default N: 10000 100000 1000000)
# Prints one table row per N: LAMMPS compute seconds (run with the compute minus the same run
# without it), granxtal metric seconds (full set: Q4 Q6 W4 W6 S6 f6 class region GT, the packing
# with velocities so that GT is computed), ratio,
# peak RSS of both, and the largest per-particle difference of Q4/Q6/W4/W6.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$here/build}" && pwd); shift || true
sizes=("$@"); [ ${#sizes[@]} -gt 0 ] || sizes=(10000 100000 1000000)
work=${GX_BENCH_WORK:-/tmp/gx_bench_orientorder}; mkdir -p "$work"; cd "$work"
cp "$here/bench/lammps_gen_random_dense.in" gen.in
cp "$here/bench/lammps_orientorder.in" oo.in
PY=/usr/bin/python3
# Equal resources: granxtal on T OpenMP threads against LAMMPS on T MPI ranks (T = 1, 2), each
# LAMMPS time = run with the compute minus the same run without it, each measured REPEAT times
# (best kept: the least disturbed run, for both tools alike).
repeat=${GX_BENCH_REPEAT:-3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_WAIT_POLICY=passive
best() { sort -g | head -1; }
lmp_run() {  # ranks withcompute -> "wall_s rss_kib" (rss: of rank 0's process tree as time sees it)
  if [ "$1" -eq 1 ]; then
    { /usr/bin/time -f "%e %M" lmp -in oo.in -var N "$N" -var withcompute "$2" -log none -screen none; } 2>&1 | tail -1
  else
    { /usr/bin/time -f "%e %M" mpirun -np "$1" --bind-to none lmp -in oo.in -var N "$N" -var withcompute "$2" -log none -screen none; } 2>&1 | tail -1
  fi
}
printf "%-9s %-8s %-12s %-12s %-8s %-12s %-12s %-10s\n" N threads lammps_s granxtal_s ratio lammps_MiB gx_MiB max_diff
for N in "${sizes[@]}"; do
  [ -f pack_$N.dump ] || lmp -in gen.in -var N "$N" -log none -screen none
  # Our full set includes the granular temperature (eq 12), which needs velocities: the same dump
  # with Gaussian velocities (fixed seed) in place of LAMMPS' own (the readers refuse a column
  # given twice); LAMMPS reads positions only either way.
  [ -f packv_$N.dump ] || $PY - "$N" <<'PYEOF'
import sys, numpy as np
N = sys.argv[1]
lines = open(f"pack_{N}.dump").read().splitlines()
h = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
cols = lines[h].split()[2:]
keep = [i for i, c in enumerate(cols) if c not in ("vx", "vy", "vz")]
rows = [" ".join(r.split()[i] for i in keep) for r in lines[h + 1:]]
v = np.random.default_rng(12).normal(size=(len(rows), 3))
with open(f"packv_{N}.dump", "w") as o:
    o.write("\n".join(lines[:h]) + "\nITEM: ATOMS " + " ".join(cols[i] for i in keep) + " vx vy vz\n")
    o.write("\n".join(f"{r} {a:.6g} {b:.6g} {c:.6g}" for r, (a, b, c) in zip(rows, v)) + "\n")
PYEOF
  for th in 1 2; do
    lmp_times=(); lmp_mib=0
    for r in $(seq "$repeat"); do
      t_with=$(lmp_run $th 1); t_without=$(lmp_run $th 0)
      lmp_times+=("$($PY -c "print(f'{float(\"${t_with% *}\") - float(\"${t_without% *}\"):.3f}')")")
      lmp_mib=$(( ${t_with#* } / 1024 ))
    done
    lmp_s=$(printf "%s\n" "${lmp_times[@]}" | best)
    gx_times=()
    for r in $(seq "$repeat"); do
      out=$( { OMP_NUM_THREADS=$th /usr/bin/time -f "RSS %M" "$build/bin/analyze" packv_$N.dump --radius 0.5 --no-voronoi \
               --timing -q --csv gx_$N.csv; } 2>&1 )
      gx_times+=("$(echo "$out" | sed -n 's/.*metrics \([0-9.]*\) s.*/\1/p')")
      gx_mib=$(( $(echo "$out" | sed -n 's/^RSS \([0-9]*\)/\1/p') / 1024 ))
    done
    gx_s=$(printf "%s\n" "${gx_times[@]}" | best)
    diff=-
    if [ "$N" -le 100000 ] && [ $th -eq 1 ]; then
      lmp -in oo.in -var N "$N" -var withcompute 1 -var dumpout 1 -log none -screen none
      diff=$($PY - "$N" <<'PYEOF'
import sys, numpy as np
N = sys.argv[1]
ref = np.loadtxt(f"oo_{N}.dump", skiprows=9)
ref = ref[np.argsort(ref[:, 0])]
gx = np.genfromtxt(f"gx_{N}.csv", delimiter=",", names=True, dtype=None, encoding=None)
ours = np.column_stack([gx["q4"], gx["q6"], gx["w4"], gx["w6"]])  # the .h5 names (write_centres_csv)
print(f"{np.abs(ours - ref[:, 1:5]).max():.1e}")
PYEOF
)
    fi
    ratio=$($PY -c "print(f'{$lmp_s / max($gx_s, 1e-9):.1f}')")
    printf "%-9s %-8s %-12s %-12s %-8s %-12s %-12s %-10s\n" "$N" "$th" "$lmp_s" "$gx_s" "$ratio" "$lmp_mib" "$gx_mib" "$diff"
  done
done
