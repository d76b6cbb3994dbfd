#!/bin/bash
# xct-synth -> xct2centroids round trip: recall/precision and centre RMS against the ground truth,
# exp.h5 + CSV + QA images written. Args: bin dir, test-data dir (tests/data), scratch dir.
set -euo pipefail
BIN=$1; DATA=$2; S=$3
rm -rf "$S"; mkdir -p "$S"
"$BIN/xct-synth" --generate 200 --generate-seed 4 --voxels-per-diameter 13 --preset moderate -o "$S/scan.tif" 2> "$S/synth.log"
dims=$(grep -o '([0-9]*x[0-9]*x[0-9]*' "$S/synth.log" | tr -d '(' | tr 'x' ' ')
"$BIN/xct2centroids" "$S/scan.tif" -o "$S/exp.h5" --csv "$S/centres.csv" --qa "$S/qa" > "$S/summary.txt" 2> "$S/progress.log"
test -s "$S/exp.h5"; test -s "$S/centres.csv"; test -s "$S/qa/diameter_histogram.png"; ls "$S"/qa/xy_z*.png > /dev/null
head -1 "$S/centres.csv" | grep -q '^id,x,y,z,r,flags,fit_quality,fit_rms,fit_sigma_vox,x_vox,y_vox,z_vox$'
grep -q "beads found" "$S/summary.txt"
# Thresholds: the issue's moderate targets (recall/precision >= 0.99 on 200 beads, RMS <= 0.1 voxel).
/usr/bin/python3 "$(dirname "$0")/../../bench/seg_match.py" "$S/scan.truth.csv" "$S/centres.csv" $dims --json > "$S/match.json"
/usr/bin/python3 - "$S/match.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
print(m)
ok = m["recall"] >= 0.99 and m["precision"] >= 0.99 and m["rms_bulk"] <= 0.1 and m["rms_wall"] <= 0.2
sys.exit(0 if ok else 1)
PY
echo "seg_roundtrip: ok"
# Slabs: two --slab runs merged, and the in-process slab loop, give the same beads.
"$BIN/xct2centroids" "$S/scan.tif" -o "$S/s0.h5" --slab 0/2 -q > /dev/null
"$BIN/xct2centroids" "$S/scan.tif" -o "$S/s1.h5" --slab 1/2 -q > /dev/null
"$BIN/xct2centroids" merge "$S/s0.h5" "$S/s1.h5" -o "$S/merged.h5" --csv "$S/merged.csv" > /dev/null
"$BIN/xct2centroids" "$S/scan.tif" -o "$S/slabs.h5" --csv "$S/slabs.csv" --slab-height 40 -q > /dev/null
for f in merged slabs; do
  /usr/bin/python3 "$(dirname "$0")/../../bench/seg_match.py" "$S/scan.truth.csv" "$S/$f.csv" $dims --json > "$S/$f.json"
  /usr/bin/python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); print(sys.argv[1], m["recall"], m["precision"], m["rms_bulk"]); sys.exit(0 if m["recall"] >= 0.99 and m["precision"] >= 0.99 and m["rms_bulk"] <= 0.1 else 1)' "$S/$f.json"
done
echo "seg_roundtrip: slabs ok"
