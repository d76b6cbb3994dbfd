#!/usr/bin/env bash
# sim.h5 and exp.h5 carry complete metadata, and every tool's per-particle CSV speaks the .h5's
# language:
#  - every frame's box bounds (never zeros, hi > lo, holding every sphere), the container height,
#    every protocol key with its value plus derived.* (dt ...), provenance (tool, version, command
#    line, created; the input and its SHA-256 where there is one), a unit attribute on every
#    dataset that has a unit (positions, velocities, radii, times, lid, bounds, GT, energy ...);
#  - analyze --csv, xct2centroids --csv, gx-convert -o .csv and xct-synth --csv start with
#    id,x,y,z,r; every further column of analyze's and xct2centroids' CSV is a dataset of their .h5
#    with the same name and the same values.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$S"; mkdir -p "$S"; cd "$S"
. "$(dirname "$0")/lib/make_inputs.sh"
make_sim "$BIN"
"$BIN/xct2centroids" "$src/sample_data/xct_scan.tif" -o exp.h5 --csv exp.csv -q > /dev/null
"$BIN/analyze" sim.h5 --frame all -o simA.h5 --csv simA.csv -q
"$BIN/gx-convert" exp.h5 -o conv.csv -q
"$BIN/xct-synth" exp.h5 --voxels-per-diameter 6 -o synth.tif --csv synth_truth.csv -q
/usr/bin/python3 - "$src/sample_data/xct_scan.tif" <<'PY'
import csv, hashlib, sys, h5py, numpy as np
scan = sys.argv[1]
def check_h5(path, tool, input_path=None):
    f = h5py.File(path, "r")
    pa, obs = f["particles/all"], f["observables"]
    T = pa["position/value"].shape[0]
    pos, rad = pa["position/value"][...], pa["radius"][...]
    lo, hi = obs["box_lo/value"][...], obs["box_hi/value"][...]
    assert lo.shape == hi.shape == (T, 3), path
    assert (hi > lo).all(), (path, "box bounds", lo, hi)
    for k in range(T):
        assert (pos[k] - rad[:, None] >= lo[k] - 1e-15).all() and (pos[k] + rad[:, None] <= hi[k] + 1e-15).all(), (path, k)
    c = f["parameters/container"].attrs
    assert c["kind"] == "cylinder" and np.isfinite(c["height"]) and c["height"] > 0, (path, dict(c))
    assert (np.asarray(c["hi"]) > np.asarray(c["lo"])).all(), (path, "container lo/hi")
    p = f["parameters/provenance"].attrs
    for key in ("tool", "version", "command_line", "created"):
        assert p[key], (path, "provenance", key)
    assert p["tool"] == tool
    if input_path:
        assert p["input_path"] == input_path
        assert p["input_sha256"] == hashlib.sha256(open(input_path, "rb").read()).hexdigest(), path
    units = {"particles/all/position/value": "m", "particles/all/radius": "m", "particles/all/position/time": "s",
             "observables/box_lo/value": "m", "observables/box_hi/value": "m", "observables/lid_z/value": "m"}
    if "velocity" in pa: units["particles/all/velocity/value"] = "m s-1"
    for name, u in [("gt", "m2 s-2")]:
        if name in pa: units[f"particles/all/{name}/value"] = u
    for name, u in [("GT_mean", "m2 s-2"), ("GT_HC", "m2 s-2"), ("kinetic_energy", "J"), ("max_overlap", "m"),
                    ("diameter", "m"), ("voxel_size", "m"), ("container_radius", "m")]:
        if name in obs: units[f"observables/{name}/value"] = u
    for d, u in units.items():
        assert f[d].attrs.get("unit") == u, (path, d, f[d].attrs.get("unit"), u)
    return f
s = check_h5("sim.h5", "demsim")
run = s["parameters/run"].attrs
for key in ("container.diameter", "container.height", "particles.count", "material.youngs_modulus",
            "material.stiffness_scale", "vibration.amplitude", "vibration.frequency", "vibration.periods",
            "derived.dt", "derived.steps_per_period", "derived.youngs_modulus", "derived.lid_mass"):
    assert key in run, ("sim.h5 parameters/run lacks", key)
assert float(run["derived.dt"]) > 0
assert s["parameters/container"].attrs["height"] == float(run["container.height"])
e = check_h5("exp.h5", "xct2centroids", scan)
check_h5("simA.h5", "analyze")
def header(path): return open(path).readline().strip().split(",")
for path in ("simA.csv", "exp.csv", "conv.csv", "synth_truth.csv"):
    assert header(path)[:5] == ["id", "x", "y", "z", "r"], (path, header(path))
def same_as_h5(csv_path, h5, frame, scale):
    rows = list(csv.DictReader(open(csv_path)))
    pa = h5py.File(h5, "r")["particles/all"]
    for col in header(csv_path):
        v = np.array([float(r[col]) for r in rows])
        if col == "id": ref = pa["id"][...]
        elif col in "xyz": ref = pa["position/value"][frame][:, "xyz".index(col)] / scale
        elif col == "r": ref = pa["radius"][...] / scale
        elif col in ("vx", "vy", "vz"): ref = pa["velocity/value"][frame][:, ["vx", "vy", "vz"].index(col)] / scale
        else:
            assert col in pa, (csv_path, "column", col, "is not a dataset of", h5)
            ref = pa[col + "/value"][frame]
        assert np.allclose(v, ref, rtol=1e-15, atol=0, equal_nan=True), (csv_path, col)
    return len(rows)
n1 = same_as_h5("simA.csv", "simA.h5", -1, 1.0)
n2 = same_as_h5("exp.csv", "exp.h5", 0, 1e-3)
print(f"outputs_metadata: sim.h5/exp.h5/analyze .h5 complete; CSVs of analyze ({n1} rows) and xct2centroids ({n2}) "
      "match their .h5 column for column")
PY
