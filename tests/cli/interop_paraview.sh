#!/usr/bin/env bash
# The files users open in ParaView, opened with ParaView's own VTK readers (python3-paraview):
#  - a demsim trajectory (whose frames hold NaN observables such as GT_HC) -> gx-convert -> .pvd:
#    paraview.simple.PVDReader sees every frame at its time; vtkXMLPolyDataReader reads each .vtp
#    with N points, every point array with N tuples, finite except the documented NaN-valued ones,
#    and every value equal to the sim.h5 value (h5py);
#  - an xct2centroids exp.h5 -> .vtp: the same checks.
# Exit 77 (SKIPPED) when python3-paraview is missing. Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S"
/usr/bin/python3 -c "import paraview.simple, vtkmodules.vtkIOXML, h5py" 2> /dev/null ||
  { echo "interop_paraview: python3-paraview or python3-h5py not installed: SKIPPED"; exit 77; }
. "$(dirname "$0")/lib/make_inputs.sh"
make_sim "$BIN"; make_exp "$BIN"
"$BIN/gx-convert" sim.h5 -o sim.pvd -q
"$BIN/gx-convert" exp.h5 -o exp.vtp -q
/usr/bin/python3 - <<'PY'
import math, h5py, numpy as np
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
from vtkmodules.util.numpy_support import vtk_to_numpy
from paraview.simple import PVDReader
# Point arrays that may hold NaN by definition (docs/text_formats.md): phi_voronoi of cells cut by
# an unknown boundary. Field data: F6 of an empty region, GT of an empty group.
NAN_OK = {"phi_voronoi"}
def check(vtp, h5, k):
    r = vtkXMLPolyDataReader(); r.SetFileName(vtp); r.Update()
    assert r.GetErrorCode() == 0, vtp
    o = r.GetOutput()
    f = h5py.File(h5, "r"); pa = f["particles/all"]
    n = pa["id"].shape[0]
    assert o.GetNumberOfPoints() == n and o.GetNumberOfVerts() == n, (vtp, o.GetNumberOfPoints(), n)
    pts = vtk_to_numpy(o.GetPoints().GetData())
    assert np.array_equal(pts, pa["position/value"][k]), vtp
    pd = o.GetPointData()
    names = [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]
    for name in names:
        a = vtk_to_numpy(pd.GetArray(name))
        assert a.shape[0] == n, (vtp, name, a.shape)
        if name not in NAN_OK: assert np.isfinite(a).all(), (vtp, name)
        if name == "radius": ref = pa["radius"][...]
        elif name == "id": ref = pa["id"][...]
        elif name == "velocity": ref = pa["velocity/value"][k]
        else: ref = pa[name + "/value"][k]
        assert np.array_equal(a, ref, equal_nan=True), (vtp, name)
    fd = o.GetFieldData()
    fields = {fd.GetArrayName(i): fd.GetArray(i).GetValue(0) for i in range(fd.GetNumberOfArrays())}
    for name in f["observables"]:
        if name in ("box_lo", "box_hi", "lid_z"): continue
        v = f["observables"][name]["value"][k]
        assert name in fields, (vtp, name)
        assert fields[name] == v or (math.isnan(v) and math.isnan(fields[name])), (vtp, name, fields[name], v)
    assert fields["TimeValue"] == f["particles/all/position/time"][k]
    return n, names, sum(math.isnan(x) for x in fields.values())
t = h5py.File("sim.h5", "r")["particles/all/position/time"][...]
p = PVDReader(FileName="sim.pvd")
assert np.allclose(p.TimestepValues, t, rtol=1e-15, atol=0), (p.TimestepValues, t)
nan_fields = 0
for k in range(len(t)):
    n, names, nn = check("sim_%04d.vtp" % k, "sim.h5", k)
    nan_fields += nn
assert nan_fields > 0, "the test trajectory should hold NaN observables (GT of an empty group)"
n, names, _ = check("exp.vtp", "exp.h5", 0)
print("interop_paraview: ParaView reads sim.pvd (%d frames, %d NaN field values kept as NaN) and exp.vtp (%d points, arrays %s)"
      % (len(t), nan_fields, n, " ".join(names)))
PY
