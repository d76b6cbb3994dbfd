#!/usr/bin/env bash
# compare matches while the bed vibrates (issue: a match "at 122 periods" in the relaxation of a
# 100-period run). A demsim trajectory whose relaxed frame is more ordered than every vibrating
# frame, against that relaxed frame as the experiment: exit 4 naming the closest vibrating frame
# and the relaxed crossing; --stage any matches in the relaxation and says so first;
# --allow-outside compares with the closest vibrating frame and the report's first line says NO
# MATCH; periods count from the vibration's start (the settled frame), not from t = 0; a dump
# without stages is matched over every frame with a warning, or from --vibration-start on.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S"
fail() { echo "FAIL: $*" >&2; exit 1; }
"$BIN/demsim" run --set particles.count=200 --set container.diameter=0.012 --set material.stiffness_scale=0.001 \
  --set vibration.periods=8 --set output.every_periods=2 --set vibration.amplitude=0.0006 --set relax.max_time=0.2 \
  --set seed=3 -q -o sim.h5
"$BIN/gx-convert" sim.h5 --frame -1 -o exp.h5 -q
/usr/bin/python3 - <<'PY' || fail "test set-up: the relaxed frame is not more ordered than every vibrating frame"
import h5py
o = h5py.File("sim.h5", "r")["observables"]
f6, st = o["F6/value"][...], o["stage/value"][...]
assert list(st) == [0, 1, 1, 1, 1, 2], list(st)
assert f6[-1] > f6[:-1].max(), list(f6)
PY
rc=0; "$BIN/compare" --exp exp.h5 --sim sim.h5 -o out --no-figures --bootstrap 0 -q > out.txt 2> err.txt || rc=$?
[ $rc -eq 4 ] || fail "vibrating frames below F6_exp: exit $rc, not 4: $(cat err.txt)"
[ "$(wc -l < err.txt)" -eq 1 ] || fail "not one line: $(cat err.txt)"
for want in "not reached in the vibrating stage (frames 0-4)" "closest vibrating frame is frame" "crossed only outside that stage" \
            "frame 5 (relaxed" "--stage any" "--allow-outside"; do
  grep -qF -- "$want" err.txt || fail "message lacks '$want': $(cat err.txt)"
done
[ ! -e out ] || fail "exit 4 left an output folder"

"$BIN/compare" --exp exp.h5 --sim sim.h5 -o any --stage any --no-figures --bootstrap 0 -q > any.txt 2> any.err ||
  fail "--stage any: $(cat any.err)"
head -3 any/report.md | grep -q "relaxed stage" || fail "report.md does not say first that the match is in the relaxation"
grep -q "the match is in the relaxed stage, not while vibrating" any.err || fail "no warning on stderr: $(cat any.err)"

"$BIN/compare" --exp exp.h5 --sim sim.h5 -o outside --allow-outside --no-figures --bootstrap 0 -q > /dev/null 2>&1 ||
  fail "--allow-outside"
head -3 outside/report.md | grep -q "NO MATCH: F6_exp" || fail "report.md does not start with NO MATCH"
/usr/bin/python3 - <<'PY' || fail "report.json"
import json, h5py
r = json.load(open("outside/report.json"))
assert r["headline"].startswith("NO MATCH"), r["headline"]
assert r["stage"]["choice"] == "vibrating" and r["stage"]["window"] == [0, 4], r["stage"]
assert r["stage"]["crossings_outside_stage"] >= 1 and r["stage"]["no_match_reason"], r["stage"]
m = r["matched"][0]
assert m["outside"] and m["stage"] == "vibrating" and m["frame"] <= 4, m
assert r["per_frame"]["stage"] == ["settled"] + ["vibrating"] * 4 + ["relaxed"], r["per_frame"]["stage"]
# Periods from the settled frame: 0, 2, 4, 6, 8 while vibrating (t = 0 is the start of settling).
t = r["per_frame"]["time"]; p = r["per_frame"]["periods"]
assert t[0] > 0.01, t[0]
assert all(abs(p[k] - 2 * k) < 1e-6 for k in range(5)), p
assert p[5] > 8, p
PY

# A dump (no stages): every frame is a candidate, with a warning naming --vibration-start.
"$BIN/gx-convert" sim.h5 -o sim.dump -q
"$BIN/compare" --exp exp.h5 --sim sim.dump -o dump --no-figures --bootstrap 0 -q > /dev/null 2> dump.err || fail "dump: $(cat dump.err)"
grep -q "carry no protocol stages.*--vibration-start" dump.err || fail "no stage warning for a dump: $(cat dump.err)"
step1=$(sed -n '/ITEM: TIMESTEP/{n;p}' sim.dump | sed -n 2p)
# From --vibration-start on, frames vibrate (a dump does not say when the vibration stopped).
"$BIN/compare" --exp exp.h5 --sim sim.dump -o dump2 --vibration-start "$step1" --no-figures --bootstrap 0 -q \
  > /dev/null 2> dump2.err || fail "--vibration-start $step1: $(cat dump2.err)"
/usr/bin/python3 -c "
import json; s = json.load(open('dump2/report.json'))['stage']
assert s['source'] == '--vibration-start' and s['window'] == [1, 5], s" || fail "--vibration-start window"
rc=0; "$BIN/compare" --exp exp.h5 --sim sim.dump -o bad --vibration-start 0.5 -q > /dev/null 2> bad.err || rc=$?
[ $rc -eq 2 ] && grep -q "suffix s" bad.err || fail "--vibration-start 0.5: exit $rc: $(cat bad.err)"
echo "compare_stage: matched while vibrating, exit 4 with the reason otherwise; --stage any, --allow-outside, dumps"
