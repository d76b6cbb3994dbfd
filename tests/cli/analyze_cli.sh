#!/usr/bin/env bash
# analyze end to end: CSV columns, JSON summary (F6 against the fixture's summary.csv), .h5 output
# readable by h5py with the metrics, exit codes for bad input (3) and usage (2), no output left behind.
set -euo pipefail
bin=$(cd "$1" && pwd); data=$(cd "$2" && pwd); scratch=$3
rm -rf "$scratch"; mkdir -p "$scratch"; cd "$scratch"
fx=$data/orientorder
fail() { echo "FAIL: $*" >&2; exit 1; }

"$bin/analyze" "$fx/hcp_noise01_open.xyz" --csv pp.csv --json s.json -o out.h5 -q
# The CSV has every tool's leading columns and the .h5 names of the metrics.
[ "$(head -1 pp.csv)" = "id,x,y,z,r,vx,vy,vz,f6,gt,phi_voronoi,q4,q6,s6,w4,w6,class,fig6_class,region" ] || fail "CSV header: $(head -1 pp.csv)"
[ "$(wc -l < pp.csv)" -eq 2017 ] || fail "CSV rows"
/usr/bin/python3 - "$fx" <<'PY'
import csv, json, sys, h5py, numpy as np
fx = sys.argv[1]
s = json.load(open("s.json"))["summary"]
ref = {r["fixture"]: r for r in csv.DictReader(open(f"{fx}/summary.csv"))}["hcp_noise01_open"]
assert abs(s["F6"] - float(ref["F6"])) < 1e-9, (s["F6"], ref["F6"])
assert s["N"] == 2016
assert abs(s["mean_Q6"] - float(ref["mean_Q6"])) < 1e-9
with h5py.File("out.h5", "r") as f:
    q6 = f["particles/all/q6/value"][0]
    assert q6.shape == (2016,)
    F6 = f["observables/F6/value"][0]
    assert abs(F6 - s["F6"]) < 1e-15
r = np.genfromtxt(f"{fx}/hcp_noise01_open.ref.csv", delimiter=",", names=True, dtype=None, encoding=None)
ours = np.genfromtxt("pp.csv", delimiter=",", names=True, dtype=None, encoding=None)
assert np.abs(ours["q6"] - r["Q6"]).max() < 1e-12
assert np.abs(ours["gt"] - r["GT_self_nb13"]).max() < 1e-12
with h5py.File("out.h5", "r") as f:  # the CSV's columns are the .h5's fields, value for value
    for name in ("q4", "q6", "w4", "w6", "s6", "f6", "gt", "phi_voronoi", "class", "region"):
        h = f[f"particles/all/{name}/value"][0]
        assert np.array_equal(h, ours[name]) or np.allclose(h, ours[name], rtol=0, atol=0, equal_nan=True), name
print("analyze: F6", s["F6"], "matches summary.csv")
PY

# A measured packing without a container (Finney): metrics computed, no packing fraction invented,
# outer Voronoi cells reported as cut by an unknown boundary.
"$bin/analyze" "$data/finney_pack/finney_pack_4021.csv" --unit mm --json finney.json -q
/usr/bin/python3 - <<'PY'
import json
s = json.load(open("finney.json"))["summary"]
assert s["N"] == 4021 and 0.0 < s["F6"] < 0.3, s["F6"]
assert s["packing_fraction"] is None
assert s["voronoi"]["cells_cut_unknown"] > 0 and s["voronoi"]["cells_ok"] > 0
PY

# Bad input: exit 3, one line naming the file, no output left.
set +e
printf '2\nLattice="10 0 0 0 10 0 0 0 10" Properties=species:S:1:pos:R:3 diameter=1\nP 1 1 1\nP 1 1 1\n' > coincident.xyz
"$bin/analyze" coincident.xyz --csv bad.csv 2> err.txt; rc=$?
set -e
[ $rc -eq 3 ] || fail "coincident: exit $rc"
grep -q "coincident.xyz" err.txt || fail "message does not name the file: $(cat err.txt)"
[ "$(wc -l < err.txt)" -eq 1 ] || fail "message is not one line"
[ ! -e bad.csv ] || fail "output left behind"
set +e
"$bin/analyze" does_not_exist.h5 --json x.json 2>/dev/null; rc=$?
[ $rc -eq 3 ] || fail "missing file: exit $rc"
"$bin/analyze" "$fx/ico13_open.xyz" --frame 5 --json x.json 2>/dev/null; rc=$?
[ $rc -eq 2 ] || fail "bad --frame: exit $rc"
"$bin/analyze" 2>/dev/null; rc=$?
[ $rc -eq 2 ] || fail "no input: exit $rc"
set -e
[ ! -e x.json ] || fail "output left behind"
echo "analyze_cli: OK"
