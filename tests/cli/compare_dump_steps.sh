#!/usr/bin/env bash
# compare (and analyze, gx-convert) on a trajectory of LAMMPS dumps without ITEM: TIME (one file per
# step), given as users type it: the shell's expansion of an unquoted pattern, and the quoted pattern. Both read the
# same 4 frames and give the same match; the report and the summary speak of steps, never of
# seconds ("t = ... s"), and there is no period count (steps are not time).
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S"
fail() { echo "FAIL: $*" >&2; exit 1; }
. "$(dirname "$0")/lib/make_inputs.sh"
make_sim "$BIN"
# LIGGGHTS names them dump.vib.STEP-like, without an extension.
for k in 0 1 2 3; do "$BIN/gx-convert" sim.h5 --frame $k -o "f$k.dump" -q; mv "f$k.dump" "dump.vib.$k"; done
grep -q "ITEM: TIME$" dump.vib.0 && fail "a default dump holds ITEM: TIME"
"$BIN/gx-convert" sim.h5 --frame 2 -o exp.h5 -q
"$BIN/compare" --exp exp.h5 --sim dump.vib.* -o list --no-figures --bootstrap 0 -q > list.txt 2> list.err
"$BIN/compare" --exp exp.h5 --sim 'dump.vib.*' -o pattern --no-figures --bootstrap 0 -q > pattern.txt 2> pattern.err
grep -q "4 frames" list.txt || fail "the list of dumps is not one 4-frame trajectory: $(cat list.txt)"
grep -q "4 frames" pattern.txt || fail "the quoted pattern is not one 4-frame trajectory"
[ "$(grep '^matched' list.txt)" = "$(grep '^matched' pattern.txt)" ] || fail "list and pattern match differently"
grep -q "^matched     step [0-9]*, frame [0-9]* (step [0-9]*)" list.txt || fail "summary: $(grep matched list.txt)"
for f in list.txt list/report.md list/report.html; do
  if grep -n -E "t = [0-9.e+-]+ s|[0-9] periods|time \(s\)" "$f"; then fail "$f prints steps as seconds or periods"; fi
done
grep -q "time (step)" list/report.md || fail "the crossing table's time column is not in steps"
/usr/bin/python3 -c "
import json; r = json.load(open('list/report.json')); assert r['time_axis'] == 'step', r['time_axis']"
# analyze and gx-convert take the same list and the same pattern.
"$BIN/analyze" dump.vib.* --frame all --json list.json -q || fail "analyze on the list"
"$BIN/analyze" 'dump.vib.*' --frame all --json pattern.json -q || fail "analyze on the pattern"
/usr/bin/python3 -c "
import json; a, b = json.load(open('list.json')), json.load(open('pattern.json'))
assert len(a['frames']) == len(b['frames']) == 4 and a['frames'] == b['frames'], (len(a['frames']), len(b['frames']))" ||
  fail "analyze: list and pattern differ"
"$BIN/gx-convert" dump.vib.* -o list.h5 -q && "$BIN/gx-convert" 'dump.vib.*' -o pattern.h5 -q || fail "gx-convert list/pattern"
/usr/bin/python3 -c "
import h5py, numpy as np
a, b = (h5py.File(f, 'r')['particles/all/position/value'][...] for f in ('list.h5', 'pattern.h5'))
assert a.shape[0] == 4 and np.array_equal(a, b)" || fail "gx-convert: list and pattern differ"
# -o with a trailing slash (as compare's own --help example writes it), new and existing folder.
"$BIN/compare" --exp exp.h5 --sim 'dump.vib.*' -o slash/ --no-figures --bootstrap 0 -q > /dev/null 2>&1 || fail "-o slash/ (new)"
"$BIN/compare" --exp exp.h5 --sim 'dump.vib.*' -o slash/ --no-figures --bootstrap 0 -q > /dev/null 2>&1 || fail "-o slash/ (existing)"
[ -s slash/report.json ] && [ -z "$(ls -d slash.* 2> /dev/null)" ] || fail "-o slash/: $(ls)"
echo "compare_dump_steps: dumps without times are matched in steps, as a list and as a pattern"
