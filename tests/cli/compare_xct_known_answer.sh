#!/usr/bin/env bash
# Known answer through the whole pipeline: render frame K of a trajectory as an XCT volume
# (xct-synth, clean preset), segment it (xct2centroids), and compare the segmented packing with the
# trajectory. The match must be frame K, or a frame whose F6 is within the segmentation's error of
# F6_exp, and the distances must sit at the noise floor.
# The experiment comes out of the segmentation in metres (2.3 mm beads) while the trajectory is
# dimensionless (d = 1): --units-d compares both in units of d.
# Skips (exit 77, SKIPPED in ctest) when the segmentation tools are not built (GX_WITH_SEGMENTATION=OFF).
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -u
BIN=$1; S=$3
rm -rf "$S"; mkdir -p "$S"
PY=/usr/bin/python3
for t in compare xct-synth xct2centroids; do
  if [ ! -x "$BIN/$t" ]; then echo "compare_xct_known_answer: $t not built: SKIPPED"; exit 77; fi
done
fail=0
K=9
"$BIN/compare" --make-synthetic "$S/sim.h5" --frames 16 --particles 1200 --seed 5 2> "$S/gen.err" || { echo "FAIL: generator"; cat "$S/gen.err"; exit 1; }
"$BIN/xct-synth" "$S/sim.h5" --frame $K --preset clean -o "$S/scan.tif" > "$S/synth.out" 2> "$S/synth.err" || { echo "FAIL: xct-synth"; tail -3 "$S/synth.err"; exit 1; }
"$BIN/xct2centroids" "$S/scan.tif" -o "$S/exp.h5" > "$S/seg.out" 2> "$S/seg.err" || { echo "FAIL: xct2centroids"; tail -3 "$S/seg.err"; exit 1; }
"$BIN/compare" --exp "$S/exp.h5" --sim "$S/sim.h5" -o "$S/out" --units-d --bootstrap 30 --pick nearest > "$S/stdout" 2> "$S/stderr"
rc=$?
if [ $rc != 0 ]; then echo "FAIL: compare exit $rc: $(tail -n 1 "$S/stderr")"; exit 1; fi
cat "$S/stdout"
$PY - "$S/out/report.json" $K <<'PYEOF' || fail=1
import json, sys
j = json.load(open(sys.argv[1])); k = int(sys.argv[2])
m = j["matched"][0]; F6 = j["per_frame"]["F6"]
nf = j["noise_floor"]; ok = True
# Segmentation error of F6: beads missed or flagged cut change the sample; allow 0.02 in F6
# (the frames here step by ~0.03 in F6, so this admits K and at most its neighbours).
if not (m["frame"] == k or abs(F6[m["frame"]] - F6[k]) <= 0.02):
    print("FAIL: matched frame %d (F6 %.4f), want %d (F6 %.4f)" % (m["frame"], F6[m["frame"]], k, F6[k])); ok = False
for name, slack in (("w1_s6", 0.1), ("ks_s6", 0.03), ("js_q6w4", 0.03), ("energy_q6w4", 0.003)):
    v = m["distances"][name]["value"]; f = nf[name]["mean"] + 3 * nf[name]["sd"] + slack
    if v > f: print("FAIL: %s = %g above the noise floor %g" % (name, v, f)); ok = False
sys.exit(0 if ok else 1)
PYEOF
[ $fail = 0 ] && echo "compare_xct_known_answer: OK"
exit $fail
