#!/usr/bin/env bash
# Interoperability with LAMMPS itself (exit 77, SKIPPED, when `lmp` is not installed):
#  1. a dump written by LAMMPS (dump custom id type x y z vx vy vz radius xs ys zs xu yu zu, time
#     yes, 3 frames, shuffled rows are sorted by id) imports with every value as LAMMPS printed it;
#  2. the dump gx-convert writes is read back by LAMMPS read_dump, positions and velocities intact.
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); DATA=$2; S=$3
rm -rf "$S"; mkdir -p "$S"
if ! command -v lmp > /dev/null; then echo "convert_lammps_dump: lmp not installed: SKIPPED"; exit 77; fi
cd "$S"
cat > gen.in <<'LMP'
units si
atom_style sphere
boundary p p f
region box block 0 0.01 0 0.01 0 0.02
create_box 2 box
lattice sc 0.002
create_atoms 1 box
set type 1 diameter 0.001
set group all type/fraction 2 0.5 7
velocity all create 1.0 4928459 loop geom
fix 1 all nve/sphere
timestep 1e-6
dump d all custom 5 gen.dump id type x y z vx vy vz radius xs ys zs xu yu zu
dump_modify d time yes format float %.17g
run 10
LMP
lmp -in gen.in -log none -screen none
"$BIN/gx-convert" gen.dump -o gen.h5 2> log
"$BIN/gx-convert" gen.h5 --frame 2 -o last.csv 2>> log
/usr/bin/python3 - gen.dump last.csv <<'PY'
import csv, sys
text = open(sys.argv[1]).read().split("ITEM: ATOMS")[-1].split("\n")
cols = text[0].split()
rows = sorted(([float(v) for v in l.split()] for l in text[1:] if l.strip()), key=lambda r: r[0])
out = list(csv.DictReader(open(sys.argv[2])))
assert len(out) == len(rows) == 250
for r, o in zip(rows, out):
    d = dict(zip(cols, r))
    assert int(o["id"]) == int(d["id"]) and int(o["type"]) == int(d["type"])
    for k in ("x", "y", "z", "vx", "vy", "vz"):
        assert float(o[k]) == d[k], (k, o[k], d[k])
    assert float(o["r"]) == d["radius"]
print("LAMMPS dump -> gx-convert: 250 atoms identical")
PY
# Our dump -> LAMMPS read_dump -> LAMMPS write_dump -> compare.
"$BIN/gx-convert" gen.h5 -o ours.dump 2>> log
cat > back.in <<'LMP'
units si
atom_style sphere
boundary p p f
region box block 0 0.01 0 0.01 0 0.02
create_box 2 box
read_dump ours.dump 10 x y z vx vy vz box yes add keep
write_dump all custom back.dump id x y z vx vy vz modify sort id format float %.17g
LMP
lmp -in back.in -log none -screen none
/usr/bin/python3 - back.dump last.csv <<'PY'
import csv, sys
text = open(sys.argv[1]).read().split("ITEM: ATOMS")[-1].split("\n")
cols = text[0].split()
rows = [[float(v) for v in l.split()] for l in text[1:] if l.strip()]
out = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == 250, len(rows)
for r, o in zip(rows, out):
    d = dict(zip(cols, r))
    assert int(d["id"]) == int(o["id"])
    # LAMMPS wraps x and y into the periodic box [0, 0.01): compare by minimum image.
    for k in ("x", "y"):
        diff = float(o[k]) - d[k]
        diff -= 0.01 * round(diff / 0.01)
        assert abs(diff) <= 1e-17, (k, o[k], d[k])
    for k in ("z", "vx", "vy", "vz"):
        assert float(o[k]) == d[k], (k, o[k], d[k])
print("gx-convert dump -> LAMMPS read_dump: 250 atoms identical")
PY
echo "convert_lammps_dump: all checks passed"
