#!/usr/bin/env bash
# gx-study end to end on the shipped studies/mini.toml, locally through Snakemake: 8 runs from 2
# settled beds, every frame analysed, sim.h5 per run with Voronoi phi and the GT groups, the
# report's figures (fig1-fig8: PNG, PDF, data, script) and index.html; a rerun does nothing; a new
# axis value runs only the new conditions; status; bad input and usage exit codes.
# Args: BIN_DIR DATA_DIR SCRATCH_DIR
set -u
BIN="$(cd "$1" && pwd)"; SCRATCH="$3"; ROOT="$(pwd)"
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v snakemake >/dev/null || { echo "SKIPPED: snakemake not installed (Debian package snakemake)"; exit 77; }
rm -rf "$SCRATCH"; mkdir -p "$SCRATCH"; cd "$SCRATCH" || exit 1
S=study R=report

"$BIN/gx-study" run "$ROOT/studies/mini.toml" -o $S --jobs 2 -q > run.log 2>&1 || { tail -30 run.log; fail "gx-study run exited $?"; }
"$BIN/gx-study" status $S > status.txt || fail "status exited $?"
grep -q "mini: 8 runs: 8 done, 0 analysing, 0 running, 0 failed, 0 to do" status.txt || { cat status.txt; fail "status"; }
[ "$(grep -c '^bed   done' status.txt)" = 2 ] || fail "two settled beds expected"
grep -q "400/400" status.txt || fail "periods in status"
/usr/bin/python3 - "$S" <<'PY' || fail "sim.h5 content"
import h5py, json, numpy as np, sys, os
s = sys.argv[1]
plan = json.load(open(f"{s}/study.json"))
assert len(plan["runs"]) == 8 and len(plan["beds"]) == 2
bed_of = {}
for h, r in plan["runs"].items():
    f = h5py.File(f"{s}/runs/{h}/sim.h5", "r")
    stage = f["observables/stage/value"][:]
    assert list(stage) == [0] + [1] * 8 + [2], stage            # settled, periods 50..400, relaxed
    periods = f["observables/periods/value"][:]
    assert periods[0] == 0 and periods[-2] == 400, periods
    phi = f["particles/all/phi_voronoi/value"][:]
    assert phi.shape == (10, 300) and np.isfinite(phi).mean() > 0.99, phi.shape
    for name in ["F6", "F6_cw", "F6_bw", "F6_core", "packing_fraction", "GT_mean", "GT_LL"]:
        assert name in f["observables"], name
    assert np.all(np.isfinite(f["observables/F6/value"][:]))
    # Every run of a bed starts from the same positions.
    p0 = f["particles/all/position/value"][0]
    bed_of.setdefault(r["bed"], p0)
    assert np.array_equal(bed_of[r["bed"]], p0), "runs of one bed differ at period 0"
    # The protocol of the run is the file's parameters.
    assert float(f["parameters/run"].attrs["material.friction"]) == float(r["axes"]["material.friction"])
    assert not os.path.exists(f"{s}/runs/{h}/frames/0.h5"), "per-frame files are temporary"
    assert not os.path.exists(f"{s}/runs/{h}/demsim.h5.ckpt"), "finished runs keep no checkpoint"
print("ok")
PY

# The study's own report and a second one elsewhere, with the experiment line of Fig. 8.
[ -s $S/report/index.html ] || fail "the workflow's report is missing"
"$BIN/gx-study" report $S -o $R --exp "$S/runs/$(ls $S/runs | head -1)/sim.h5" -q 2> report.log || { cat report.log; fail "report exited $?"; }
for f in fig1_packing fig2_phase_A0 fig2_phase_A1 fig3_regions fig4_s6_distributions fig4_granular_temperature \
         fig5_w4q6 fig6_rupture fig7_final_A0 fig7_final_A1 fig8_friction; do
  for ext in png pdf gp; do [ -s "$R/$f.$ext" ] || fail "$R/$f.$ext missing"; done
  grep -q "src=\"$f.png\"" $R/index.html || fail "index.html does not show $f.png"
  (cd $R && gnuplot "$f.gp" 2> /dev/null) || fail "$f.gp does not re-render"
done
ls $R/*.log > /dev/null 2>&1 && fail "a gnuplot log was left: $(ls $R/*.log)"
grep -q "F6_exp = " $R/fig8_friction.gp || fail "the experiment line is missing from fig8"
/usr/bin/python3 - "$R" <<'PY' || fail "report.json"
import json, sys
j = json.load(open(sys.argv[1] + "/report.json"))
assert len(j["runs"]) == 8 and all(r["state"] == "done" for r in j["runs"])
assert all(0 < r["F6_final"] < 1 and 0.3 < r["gamma_final"] < 0.75 for r in j["runs"]), j["runs"]
assert len(j["phases"]) == 16 and {p["phase"] for p in j["phases"]} <= {1, 2, 3}, j["phases"]
assert all(f["png"] for f in j["figures"]), [f["name"] for f in j["figures"] if not f["png"]]
PY

# A report of a partly finished study: every figure is still drawn (missing panels say so).
mkdir -p part && cp -r $S/study.json $S/runs $S/beds part/ && rm part/runs/"$(ls part/runs | head -1)"/sim.h5
"$BIN/gx-study" report part -o part_report -q 2> part.log || { cat part.log; fail "report of a partial study exited $?"; }
ls part_report/*.log > /dev/null 2>&1 && fail "gnuplot failed on a partial study: $(ls part_report/*.log)"
[ "$(grep -c 'not finished' part_report/index.html)" -ge 1 ] || fail "the unfinished run is not listed"
[ "$(ls part_report/fig*.png | wc -l)" = 11 ] || fail "figures missing from the partial report"

# A rerun finds nothing to do and touches no output.
before=$(stat -c %Y $S/runs/*/sim.h5 | sort | md5sum)
"$BIN/gx-study" run "$ROOT/studies/mini.toml" -o $S --jobs 2 > rerun.log 2>&1 || fail "rerun exited $?"
grep -q "Nothing to be done" rerun.log || { tail rerun.log; fail "the rerun did work"; }
[ "$(stat -c %Y $S/runs/*/sim.h5 | sort | md5sum)" = "$before" ] || fail "the rerun touched outputs"

# One more amplitude: only its 4 conditions would run (no settling: the beds are shared).
sed 's/vibration.amplitude_d = \[0.1, 0.2\]/vibration.amplitude_d = [0.1, 0.2, 0.15]/' "$ROOT/studies/mini.toml" > more.toml
"$BIN/gx-study" run more.toml -o $S --jobs 2 --dry-run > dry.log 2>&1 || { tail dry.log; fail "dry run exited $?"; }
grep -Eq "^vibrate +4 " dry.log || { grep -A12 "Job stats" dry.log; fail "expected 4 vibrate jobs"; }
grep -Eq "^settle " dry.log && fail "the dry run would settle again"
"$BIN/gx-study" status $S | grep -q "mini: 8 runs" || fail "the dry run changed the study's plan"

# Bad input and usage.
printf '[axes]\nmaterial.frction = [0, 1]\n' > bad.toml
"$BIN/gx-study" run bad.toml -o bad 2> bad.err; rc=$?
[ $rc = 3 ] || fail "bad study file: exit $rc, expected 3"
grep -q "bad.toml: \[axes\] material.frction: unknown key" bad.err || { cat bad.err; fail "message"; }
[ "$(wc -l < bad.err)" = 1 ] || fail "the error is not one line"
"$BIN/gx-study" status "$SCRATCH" 2> st.err; rc=$?
[ $rc = 3 ] || fail "status of a non-study folder: exit $rc"
grep -q "no study.json" st.err || fail "status message"
"$BIN/gx-study" run "$ROOT/studies/mini.toml" -o x --partition p 2> /dev/null; rc=$?
[ $rc = 2 ] || fail "--partition without --slurm: exit $rc, expected 2"
sed 's/^threads = 1/threads = 2/' "$ROOT/studies/mini.toml" > two.toml
"$BIN/gx-study" run two.toml -o x --jobs 1 2> two.err; rc=$?
[ $rc = 2 ] && grep -q "below the study's 2 threads" two.err || { cat two.err; fail "--jobs below the threads: exit $rc"; }
"$BIN/gx-study" run "$ROOT/studies/mini.toml" -o x --slurm --partition 'a;rm' 2> part.err; rc=$?
[ $rc = 2 ] || fail "a partition with a ';': exit $rc, expected 2"
"$BIN/gx-study" run "$ROOT/studies/mini.toml" -o x --snakemake /nonexistent/snakemake -q 2> sm.err; rc=$?
[ $rc = 1 ] && grep -q "cannot start /nonexistent/snakemake" sm.err || { cat sm.err; fail "missing snakemake: exit $rc"; }
echo "study_mini: ok"
