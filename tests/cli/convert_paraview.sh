#!/usr/bin/env bash
# ParaView reads what gx-convert writes (exit 77, SKIPPED, when python3-paraview is not installed): a VTP
# through VTK's vtkXMLPolyDataReader with every array checked against the CSV export, and a PVD
# through paraview.simple.PVDReader with its time steps.
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -eu
BIN=$1; DATA=$2; S=$3
rm -rf "$S"; mkdir -p "$S"
if ! /usr/bin/python3 -c "import vtkmodules.vtkIOXML, paraview.simple" 2> /dev/null; then
  echo "convert_paraview: python3-paraview not installed: SKIPPED"; exit 77
fi
XYZ="$DATA/orientorder/fcc111_slab_periodic_xy.xyz"
"$BIN/gx-convert" "$XYZ" -o "$S/slab.vtp" 2> "$S/log"
"$BIN/gx-convert" "$XYZ" -o "$S/slab.csv" 2>> "$S/log"
/usr/bin/python3 - "$S/slab.vtp" "$S/slab.csv" <<'PY'
import csv, sys
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
r = vtkXMLPolyDataReader()
r.SetFileName(sys.argv[1])
r.Update()
assert r.GetErrorCode() == 0
o = r.GetOutput()
rows = list(csv.DictReader(open(sys.argv[2])))
n = len(rows)
assert o.GetNumberOfPoints() == n and o.GetNumberOfVerts() == n, (o.GetNumberOfPoints(), n)
pd = o.GetPointData()
rad, ids, vel = pd.GetArray("radius"), pd.GetArray("id"), pd.GetArray("velocity")
assert vel.GetNumberOfComponents() == 3
for i, row in enumerate(rows):
    assert o.GetPoint(i) == (float(row["x"]), float(row["y"]), float(row["z"])), i
    assert rad.GetValue(i) == float(row["r"]) and ids.GetValue(i) == int(row["id"])
    assert vel.GetTuple3(i) == (float(row["vx"]), float(row["vy"]), float(row["vz"])), i
print("VTK reads the VTP:", n, "points, every value identical")
PY

for step in 0 10 20; do
  printf 'ITEM: TIMESTEP\n%s\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z radius c_q6\n1 0.25 0.5 0.5 0.1 0.5\n2 0.75 0.5 0.5 0.1 0.25\n' \
    "$step" > "$S/d.$step"
done
"$BIN/gx-convert" "$S/d.%d" -o "$S/run.pvd" 2>> "$S/log"
/usr/bin/python3 - "$S/run.pvd" <<'PY' 2> "$S/pv.err" || { cat "$S/pv.err"; exit 1; }
import sys
from paraview.simple import PVDReader, servermanager
p = PVDReader(FileName=sys.argv[1])
assert list(p.TimestepValues) == [0.0, 10.0, 20.0], p.TimestepValues
p.UpdatePipeline(20.0)
d = servermanager.Fetch(p)
assert d.GetNumberOfPoints() == 2
q6 = d.GetPointData().GetArray("c_q6")
assert (q6.GetValue(0), q6.GetValue(1)) == (0.5, 0.25)
print("ParaView reads the PVD: 3 time steps")
PY
echo "convert_paraview: all checks passed"
