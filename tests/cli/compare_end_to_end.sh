#!/usr/bin/env bash
# compare end to end on a synthetic known answer: a jittered-FCC trajectory whose F6 rises
# (compare --make-synthetic), and an "experiment" at frame K's noise level with independent noise.
# Checks: exit 0, the match is frame K (+-1: the frames' F6 step ~0.02 exceeds the experiment's
# sampling scatter ~0.01), the distances lie at the noise floor, every report and figure file
# exists (PNG, PDF, .dat, .gp), report.json's schema, the stdout summary, the HTML is
# self-contained, and a re-run replaces OUT atomically.
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -u
BIN=$1; S=$3
rm -rf "$S"; mkdir -p "$S"
C="$BIN/compare"
PY=/usr/bin/python3
fail=0
K=10
"$C" --make-synthetic "$S/sim.h5" --frames 20 --particles 1500 --seed 3 2> "$S/gen.err" || { echo "FAIL: generator"; cat "$S/gen.err"; exit 1; }
"$C" --make-synthetic "$S/exp.h5" --frames 20 --particles 1500 --seed 3 --synthetic-exp $K 2>> "$S/gen.err" || { echo "FAIL: generator (exp)"; exit 1; }
"$C" --exp "$S/exp.h5" --sim "$S/sim.h5" -o "$S/out" --bootstrap 50 --threads 2 > "$S/stdout" 2> "$S/stderr"
rc=$?
if [ $rc != 0 ]; then echo "FAIL: exit $rc"; cat "$S/stderr"; exit 1; fi
grep -q "^matched " "$S/stdout" || { echo "FAIL: no 'matched' line in the summary"; fail=1; }
grep -q "W1(S6)" "$S/stdout" || { echo "FAIL: no W1 line in the summary"; fail=1; }
for f in report.md report.html report.json; do [ -s "$S/out/$f" ] || { echo "FAIL: $f missing"; fail=1; }; done
for fig in fig1_f6_time fig2_s6_hist fig3_q6w4_density fig4_cg_s6_slices fig5_classes fig6_phi_profiles fig7_distance_time; do
  for ext in png pdf gp; do [ -s "$S/out/$fig.$ext" ] || { echo "FAIL: $fig.$ext missing"; fail=1; }; done
  ls "$S/out/$fig"*.dat > /dev/null 2>&1 || { echo "FAIL: $fig has no .dat"; fail=1; }
done
grep -q 'src="data:image/png;base64,' "$S/out/report.html" || { echo "FAIL: HTML without embedded PNGs"; fail=1; }
if grep -q '<img[^>]*src="[^d]' "$S/out/report.html"; then echo "FAIL: HTML refers to external images"; fail=1; fi
$PY - "$S/out/report.json" $K <<'PYEOF' || fail=1
import json, sys
j = json.load(open(sys.argv[1])); k = int(sys.argv[2])
ok = True
def check(cond, msg):
    global ok
    if not cond:
        print("FAIL:", msg); ok = False
check(j["schema_version"] == "1.0.0", "schema_version")
m = j["matched"][0]
check(abs(m["frame"] - k) <= 1, "matched frame %d, want %d +- 1" % (m["frame"], k))
check(abs(m["F6"] - j["experiment"]["F6"]) < 0.03, "F6 of the matched frame far from F6_exp")
nf = j["noise_floor"]
for name, slack in (("w1_s6", 0.05), ("ks_s6", 0.02), ("js_q6w4", 0.02), ("energy_q6w4", 0.002)):
    v = m["distances"][name]["value"]; f = nf[name]["mean"] + 3 * nf[name]["sd"] + slack
    check(v <= f, "%s = %g above the noise floor %g" % (name, v, f))
# The first frame is far from the experiment: the distance curve must show it.
check(j["per_frame"]["w1_s6"][0] > 5 * nf["w1_s6"]["mean"], "first frame not distinguishable")
check(len(j["per_frame"]["F6"]) == 20, "per-frame series length")
check(j["inputs"]["simulation"]["sha256"] != "", "provenance sha256")
check(j["match"]["crossings"][0]["periods"] is not None, "periods (frequency stored in the parameters)")
sys.exit(0 if ok else 1)
PYEOF
# Re-run with other options into the same OUT: replaced as a whole, no temporary left.
"$C" --exp "$S/exp.h5" --sim "$S/sim.h5" -o "$S/out" --bootstrap 0 --no-figures --pick all --palette cb --match-region core > "$S/stdout2" 2> "$S/stderr2"
rc=$?
[ $rc = 0 ] || { echo "FAIL: re-run exit $rc"; cat "$S/stderr2"; fail=1; }
[ -e "$S/out/fig2_s6_hist.png" ] && { echo "FAIL: old PNG survived the atomic replacement"; fail=1; }
[ -s "$S/out/fig2_s6_hist.gp" ] || { echo "FAIL: --no-figures still writes the scripts"; fail=1; }
ls "$S" | grep -q -e '\.tmp\.' -e '\.old\.' && { echo "FAIL: temporary left: $(ls "$S")"; fail=1; }
$PY -c "import json,sys; j=json.load(open('$S/out/report.json')); sys.exit(0 if j['region_match'] and j['region_match']['region']=='core' and j['options']['pick']=='all' and len(j['matched'])==len(j['match']['crossings']) else 1)" \
  || { echo "FAIL: --pick all / --match-region core not reflected"; fail=1; }
# The simulation as a LAMMPS/LIGGGHTS text dump (importable format read directly; steps only).
$PY - "$S" <<'PYEOF'
import h5py, sys
s = sys.argv[1]
with h5py.File(s + "/sim.h5", "r") as f:
    P = f["particles/all/position/value"][...]; r = f["particles/all/radius"][...]
    ids = f["particles/all/id"][...]; steps = f["particles/all/position/step"][...]
with open(s + "/sim.dump", "w") as o:
    for k in range(P.shape[0]):
        o.write("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n-12 12\n-12 12\n0 30\n"
                "ITEM: ATOMS id x y z radius\n" % (steps[k], P.shape[1]))
        for i in range(P.shape[1]):
            o.write("%d %.9g %.9g %.9g %.9g\n" % (ids[i], P[k, i, 0], P[k, i, 1], P[k, i, 2], r[i]))
PYEOF
"$C" --exp "$S/exp.h5" --sim "$S/sim.dump" -o "$S/out_dump" --length-unit 1 --bootstrap 0 --no-figures > "$S/stdout3" 2> "$S/stderr3"
rc=$?
[ $rc = 0 ] || { echo "FAIL: dump input exit $rc: $(tail -n 1 "$S/stderr3")"; fail=1; }
$PY -c "import json,sys; j=json.load(open('$S/out_dump/report.json')); sys.exit(0 if j['time_axis']=='step' and abs(j['matched'][0]['frame']-$K)<=1 else 1)" \
  || { echo "FAIL: dump input: time axis or match"; fail=1; }
[ $fail = 0 ] && echo "compare_end_to_end: OK"
exit $fail
