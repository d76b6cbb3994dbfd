#!/usr/bin/env bash
# Blind known answer through the whole pipeline, on a real DEM trajectory: a mid-vibration frame K of
# a demsim run (1000 beads, reduced stiffness) rendered as a scan (xct-synth, moderate preset, 12
# voxels per diameter), segmented (xct2centroids) and compared with the trajectory. The match is
# within +-1 stored frame of K; K is among the frames indistinguishable from the best fit; every
# vibrating frame whose F6 differs from K's by >= 0.1 is outside that set with p < 0.01.
# Skips (exit 77, SKIPPED in ctest) when the segmentation tools are not built.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); S=$3
for t in compare xct-synth xct2centroids demsim; do
  if [ ! -x "$BIN/$t" ]; then echo "compare_blind_demsim: $t not built: SKIPPED"; exit 77; fi
done
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail() { echo "FAIL: $*"; exit 1; }
"$BIN/demsim" run --set particles.count=1000 --set container.diameter=0.0276 --set material.stiffness_scale=0.001 \
  --set vibration.amplitude=0.0003 --set vibration.periods=40 --set output.every_periods=4 --set relax.max_time=0.3 \
  --set seed=5 --threads 1 -q -o sim.h5 || fail "demsim"
# K: the first frame from 16 periods on whose F6 is 0.11 above the settled bed's, so that frames
# 0.1 away in F6 exist (the bed orders as it vibrates; the run is deterministic at one thread).
K=$(/usr/bin/python3 -c "
import h5py
o = h5py.File('sim.h5', 'r')['observables']
f6, per = o['F6/value'][...], o['periods/value'][...]
ks = [k for k in range(len(f6) - 1) if per[k] >= 16 and f6[k] >= f6[0] + 0.11]
print(ks[0] if ks and per[ks[0]] <= 36 else -1)")
[ "$K" -ge 0 ] || fail "test set-up: the run does not order by 0.11 in F6 between 16 and 36 periods"
"$BIN/xct-synth" sim.h5 --frame $K --voxels-per-diameter 12 --preset moderate --seed 3 -o scan.tif -q || fail "xct-synth"
"$BIN/xct2centroids" scan.tif -o exp.h5 -q > seg.txt 2>&1 || fail "xct2centroids: $(tail -2 seg.txt)"
"$BIN/compare" --exp exp.h5 --sim sim.h5 -o out --no-figures -q > out.txt 2> err.txt || fail "compare: $(tail -1 err.txt)"
cat out.txt
/usr/bin/python3 - "$K" <<'PY' || exit 1
import json, sys
k = int(sys.argv[1])
r = json.load(open("out/report.json"))
F6, stage = r["per_frame"]["F6"], r["per_frame"]["stage"]
p, b = r["per_frame"]["best_fit_p_value"], r["best_fit"]
m = r["matched"][0]
ok = True
def bad(msg):
    global ok
    print("FAIL: " + msg); ok = False
if r["experiment"]["n_included"] < 990: bad("segmentation found %d of 1000 beads" % r["experiment"]["n_included"])
if abs(m["frame"] - k) > 1: bad("matched frame %d, source frame %d" % (m["frame"], k))
if m["stage"] != "vibrating": bad("matched in stage %s" % m["stage"])
if k not in b["indistinguishable"]: bad("source frame %d not indistinguishable from the best fit %d: p = %s" % (k, b["frame"], p[k]))
far = [j for j in range(len(F6)) if stage[j] in ("settled", "vibrating") and abs(F6[j] - F6[k]) >= 0.1]
if not far: bad("test set-up: no frame differs from the source by 0.1 in F6: %s" % F6)
for j in far:
    if j in b["indistinguishable"] or not (p[j] < 0.01): bad("frame %d (F6 %.3f vs %.3f) has p = %s" % (j, F6[j], F6[k], p[j]))
print("source %d, matched %d, best %d, indistinguishable %s, far frames %s" % (k, m["frame"], b["frame"], b["indistinguishable"], far))
sys.exit(0 if ok else 1)
PY
echo "compare_blind_demsim: OK"
