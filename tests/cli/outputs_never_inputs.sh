#!/usr/bin/env bash
# No command destroys its own input (issue: data loss): an output that is an input under any name
# (./, a symlink, a hard link), compare -o DIR where DIR holds the inputs, demsim --checkpoint equal
# to -o, two outputs that are one file: exit 2 before any work, a one-line message naming the
# paths, and every input byte-identical afterwards.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); DATA=$(cd "$2" && pwd); S=$3
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }
cp "$DATA/orientorder/ico13_open.xyz" p.xyz
"$BIN/gx-convert" p.xyz -o p.csv -q || fail "setup csv"
"$BIN/gx-convert" p.xyz -o p.h5 -q || fail "setup h5"
cp "$src/sample_data/xct_scan.tif" s.tif
ln -s p.csv link.csv; ln p.h5 hard.h5
mkdir -p inputs; "$BIN/gx-convert" p.xyz -o inputs/exp.h5 -q; "$BIN/gx-convert" p.xyz -o inputs/sim.h5 -q
sha256sum p.xyz p.csv p.h5 s.tif inputs/exp.h5 inputs/sim.h5 > before.sha
expect2() {  # name, then the command: exit 2, one line on stderr
  local name=$1; shift
  "$@" > out.txt 2> err.txt; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, want 2: $(cat err.txt)"
  [ "$(wc -l < err.txt)" -eq 1 ] || fail "$name: the message is not one line: $(cat err.txt)"
  grep -q -E "is the input|holds the input|same file|inside the output folder" err.txt || fail "$name: $(cat err.txt)"
}
expect2 "analyze --csv = input" "$BIN/analyze" p.csv --csv p.csv
expect2 "analyze --csv = ./input" "$BIN/analyze" p.csv --csv ./p.csv
expect2 "analyze -o = symlink to input" "$BIN/analyze" link.csv -o p.csv
expect2 "analyze --json = --csv" "$BIN/analyze" p.xyz --json a.json --csv ./a.json
expect2 "gx-convert -o hard link of input" "$BIN/gx-convert" p.h5 -o hard.h5
expect2 "xct2centroids -o the scan" "$BIN/xct2centroids" s.tif -o s.tif
expect2 "xct2centroids --csv the scan" "$BIN/xct2centroids" s.tif -o e.h5 --csv ./s.tif
expect2 "xct-synth -o its input" "$BIN/xct-synth" p.h5 -o p.h5
expect2 "xct-synth --csv its input" "$BIN/xct-synth" p.csv -o x.tif --csv ./p.csv
expect2 "demsim --checkpoint = -o" "$BIN/demsim" run --set particles.count=10 -o run.h5 --checkpoint ./run.h5
expect2 "demsim -o = --initial" "$BIN/demsim" run --initial p.h5 -o p.h5
expect2 "compare -o the inputs' folder" "$BIN/compare" --exp inputs/exp.h5 --sim inputs/sim.h5 -o inputs
(cd inputs && expect2 "compare -o ." "$BIN/compare" --exp exp.h5 --sim sim.h5 -o .)
expect2 "compare --json inside -o" "$BIN/compare" --exp p.h5 --sim p.h5 -o out --json out/r.json
sha256sum -c --quiet before.sha || fail "an input changed"
[ ! -e run.h5 ] && [ ! -e e.h5 ] && [ ! -e x.tif ] && [ ! -e a.json ] || fail "a refused command wrote an output"
echo "outputs_never_inputs: 14 refusals, every input intact"
