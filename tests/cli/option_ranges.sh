#!/usr/bin/env bash
# Every numeric option is range-checked before any work: out-of-range, NaN and infinite values are
# a usage error (exit 2) with one line naming the option or key, never a crash (xct-synth
# --wall-thickness -100 aborted with an uncaught length_error and left its temporary; analyze
# --threads 65536 overflowed libgomp's stack; seed=-1 and --until-F6 nan were accepted).
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); DATA=$(cd "$2" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail=0
in="$DATA/orientorder/ico13_open.xyz"
"$BIN/gx-convert" "$in" -o p.h5 -q
expect2() {  # "name the message must hold" then the command
  local key=$1; shift
  "$@" > /dev/null 2> err.txt; local rc=$?
  if [ $rc -ne 2 ] || [ "$(wc -l < err.txt)" -ne 1 ] || ! grep -q -- "$key" err.txt; then
    echo "FAIL: $* -> exit $rc: $(cat err.txt)"; fail=1
  fi
}
expect2 --threads "$BIN/analyze" "$in" --threads 65536
expect2 --f6-threshold "$BIN/analyze" "$in" --f6-threshold nan
expect2 --radius "$BIN/analyze" "$in" --radius inf
expect2 --wall-thickness "$BIN/xct-synth" p.h5 --wall-thickness -100 -o w.tif
expect2 --grey "$BIN/xct-synth" p.h5 --grey nan -o w.tif
expect2 --cupping "$BIN/xct-synth" p.h5 --cupping 2 -o w.tif
expect2 --blur "$BIN/xct-synth" p.h5 --blur -1 -o w.tif
expect2 seed "$BIN/demsim" run --set seed=-1 -o s.h5
expect2 --until-F6 "$BIN/demsim" run --until-F6 nan -o s.h5
expect2 time.dt "$BIN/demsim" run --set time.dt=1 -o s.h5
expect2 vibration.amplitude "$BIN/demsim" run --set vibration.amplitude=inf -o s.h5
expect2 --threads "$BIN/demsim" run --threads 100000 -o s.h5
expect2 --frequency "$BIN/compare" --exp p.h5 --sim p.h5 -o c --frequency nan
expect2 --bootstrap "$BIN/compare" --exp p.h5 --sim p.h5 -o c --bootstrap -5
expect2 --denoise "$BIN/xct2centroids" p.h5 -o e.h5 --denoise 99
expect2 --radius "$BIN/gx-convert" "$in" -o x.h5 --radius -1
left=$(ls | grep -v -e '^p.h5$' -e '^err.txt$')
[ -z "$left" ] || { echo "FAIL: refused commands left files: $left"; fail=1; }
[ $fail -eq 0 ] && echo "option_ranges: 16 bad values refused with exit 2, nothing written"
exit $fail
