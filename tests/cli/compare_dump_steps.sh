#!/usr/bin/env bash
# compare on a trajectory of LAMMPS dumps without ITEM: TIME (one file per step), given as users type
# it: the shell's expansion of an unquoted pattern, and the quoted pattern itself. Both read the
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
# -o with a trailing slash (as compare's own --help example writes it), new and existing folder.
"$BIN/compare" --exp exp.h5 --sim 'dump.vib.*' -o slash/ --no-figures --bootstrap 0 -q > /dev/null 2>&1 || fail "-o slash/ (new)"
"$BIN/compare" --exp exp.h5 --sim 'dump.vib.*' -o slash/ --no-figures --bootstrap 0 -q > /dev/null 2>&1 || fail "-o slash/ (existing)"
[ -s slash/report.json ] && [ -z "$(ls -d slash.* 2> /dev/null)" ] || fail "-o slash/: $(ls)"
echo "compare_dump_steps: dumps without times are matched in steps, as a list and as a pattern"
