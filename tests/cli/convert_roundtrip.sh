#!/usr/bin/env bash
# gx-convert good conversions: fixture XYZ -> h5 -> dump -> CSV with every position, velocity,
# radius and id intact (checked against the XYZ text by python3); a dump pattern -> PVD; CSV in
# mm -> VTP. Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -eu
BIN=$1; DATA=$2; S=$3
rm -rf "$S"; mkdir -p "$S"
CONVERT="$BIN/gx-convert"
XYZ="$DATA/orientorder/fcc111_slab_periodic_xy.xyz"

"$CONVERT" "$XYZ" -o "$S/slab.h5" 2> "$S/log"
"$CONVERT" "$S/slab.h5" -o "$S/slab.dump" 2>> "$S/log"
"$CONVERT" "$S/slab.dump" -o "$S/slab.csv" 2>> "$S/log"
grep -q "ITEM: BOX BOUNDS pp pp ff" "$S/slab.dump"

/usr/bin/python3 - "$XYZ" "$S/slab.csv" <<'PY'
import csv, sys
xyz, out = sys.argv[1], sys.argv[2]
lines = open(xyz).read().split("\n")
n = int(lines[0])
rows = list(csv.DictReader(open(out)))
assert len(rows) == n, (len(rows), n)
for i in range(n):
    t = lines[2 + i].split()
    r = rows[i]
    assert int(r["id"]) == i + 1  # the dump holds LAMMPS ids (>= 1): xyz line index + 1
    assert float(r["r"]) == 0.5
    for k, name in enumerate("xyz"):
        assert float(r[name]) == float(t[1 + k]), (i, name, r[name], t[1 + k])
    for k, name in enumerate(("vx", "vy", "vz")):
        assert float(r[name]) == float(t[4 + k]), (i, name)
print("positions, velocities, radii, ids identical for", n, "particles")
PY

# A pattern of LIGGGHTS-style dumps (one file per step) -> PVD, frames ordered by step.
for step in 0 500 1000; do
  z=$(/usr/bin/python3 -c "print(0.002 + $step * 1e-6)")
  printf 'ITEM: TIMESTEP\n%s\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-0.01 0.01\n-0.01 0.01\n0 0.05\nITEM: ATOMS id type x y z vx vy vz radius\n2 1 0.001 0 %s 0 0 0 0.0005\n1 1 0 0 0.0005 0 0 0 0.0005\n' \
    "$step" "$z" > "$S/dump.$step.liggghts"
done
"$CONVERT" "$S/dump.*.liggghts" -o "$S/run.pvd" --cylinder-radius 0.01 2>> "$S/log"
for k in 0000 0001 0002; do [ -s "$S/run_$k.vtp" ]; done
/usr/bin/python3 - "$S/run.pvd" <<'PY'
import sys, xml.etree.ElementTree as ET, os
pvd = sys.argv[1]
ds = ET.parse(pvd).getroot().findall("Collection/DataSet")
assert [d.get("timestep") for d in ds] == ["0", "500", "1000"], [d.get("timestep") for d in ds]
last = ET.parse(os.path.join(os.path.dirname(pvd), ds[2].get("file"))).getroot()
pts = [float(v) for v in last.find("PolyData/Piece/Points/DataArray").text.split()]
assert abs(pts[5] - 0.003) < 1e-15, pts  # id 2 (second row after sorting by id) at z = 0.003
print("pattern -> pvd ok")
PY

# CSV in millimetres -> VTP in metres; one frame of a multi-frame input with --frame.
printf 'id,x,y,z,d\n1,1,2,3,2\n2,4,5,6,2\n' > "$S/mm.csv"
"$CONVERT" "$S/mm.csv" --unit mm -o "$S/mm.vtp" 2>> "$S/log"
grep -q '0.001' "$S/mm.vtp"
"$CONVERT" "$S/run.pvd" -o "$S/x.h5" 2> /dev/null && { echo "FAIL: .pvd input accepted"; exit 1; } || true
"$CONVERT" "$S/dump.*.liggghts" --frame -1 -o "$S/last.csv" 2>> "$S/log"
/usr/bin/python3 -c "import csv,sys; r=list(csv.DictReader(open(sys.argv[1]))); assert len(r)==2 and float(r[1]['z'])==0.003 and float(r[1]['r'])==0.0005, r" "$S/last.csv"
! ls "$S" | grep -q '\.tmp\.'
echo "convert_roundtrip: all checks passed"
