#!/usr/bin/env bash
# gx-convert on bad input and bad usage: exit 3 (bad input) or 2 (usage), a one-line message
# naming the file, and no output (nor temporary) left behind.
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -u
BIN=$1; DATA=$2; S=$3
rm -rf "$S"; mkdir -p "$S"
CONVERT="$BIN/gx-convert"
fail=0

# expect CODE OUTPUT NEEDLE -- ARGS...: runs gx-convert, checks the exit code, that stderr's last
# line holds NEEDLE, and that OUTPUT (and any temporary) does not exist.
expect() {
  local code=$1 out=$2 needle=$3; shift 4
  "$CONVERT" "$@" > "$S/stdout" 2> "$S/stderr"
  local rc=$?
  local msg; msg=$(tail -n 1 "$S/stderr")
  if [ "$rc" != "$code" ]; then echo "FAIL: exit $rc (want $code): gx-convert $*: $msg"; fail=1; fi
  if ! grep -qF -- "$needle" <<< "$msg"; then echo "FAIL: message lacks '$needle': $msg"; fail=1; fi
  if [ -e "$out" ]; then echo "FAIL: output $out left behind by gx-convert $*"; fail=1; fi
  if ls "$S" | grep -q '\.tmp\.'; then echo "FAIL: temporary left: $(ls "$S")"; fail=1; fi
}

printf '3\ndiameter=1\nP 0 0 0\nP 1 0 0\n' > "$S/truncated.xyz"
printf '2\nLattice="4 1 0 0 4 0 0 0 4" diameter=1\nP 0 0 0\nP 1 0 0\n' > "$S/triclinic.xyz"
printf 'id,x,y,z,r\n1,0,0,0,1\n2,nan,0,0,1\n' > "$S/nan.csv"
printf 'id,x,y,z,r\n1,0,0,0,1\n2,5,0,0,0\n' > "$S/zero_radius.csv"
printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z radius\n4 0.5 0.5 0.5 0.1\n9 0.5 0.5 0.5 0.1\n' > "$S/coincident.dump"
printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z\n1 0.5 0.5 0.5\n' > "$S/no_radius.dump"
printf 'id,x,y,z,r\n1,0,0,0,1\n' > "$S/one.csv"
printf '1\nradius=1 time=0\nP 0 0 0\n1\nradius=1 time=1\nP 0 0 1\n' > "$S/two_frames.xyz"

expect 3 "$S/o.h5" "gx-convert: bad input: $S/missing.xyz: cannot open" -- "$S/missing.xyz" -o "$S/o.h5"
expect 3 "$S/o.h5" "bad input: $S/truncated.xyz: " -- "$S/truncated.xyz" -o "$S/o.h5"
expect 3 "$S/o.vtp" "triclinic" -- "$S/triclinic.xyz" -o "$S/o.vtp"
expect 3 "$S/o.dump" "bad input: $S/nan.csv: " -- "$S/nan.csv" -o "$S/o.dump"
expect 3 "$S/o.csv" "radius of particle id 2" -- "$S/zero_radius.csv" -o "$S/o.csv"
expect 3 "$S/o.pvd" "coincident particles id 4 and id 9" -- "$S/coincident.dump" -o "$S/o.pvd"
expect 3 "$S/o.h5" "missing column radius" -- "$S/no_radius.dump" -o "$S/o.h5"
expect 3 "$S/o.h5" "no file matches" -- "$S/nodump.*" -o "$S/o.h5"
expect 3 "$S/o.h5" "outside the cylinder" -- "$DATA/finney_pack/finney_pack_4021.csv" --cylinder-radius 5 -o "$S/o.h5"
expect 2 "$S/o.h5" "usage error" --
expect 2 "$S/o.h5" "usage error" -- "$S/one.csv"
expect 2 "$S/o.foo" "unknown output format" -- "$S/one.csv" -o "$S/o.foo"
expect 2 "$S/o.h5" "unknown length unit" -- "$S/one.csv" -o "$S/o.h5" --unit furlong
expect 2 "$S/o.h5" "out of range" -- "$S/one.csv" -o "$S/o.h5" --frame 3
expect 2 "$S/o.h5" "--frame must be" -- "$S/one.csv" -o "$S/o.h5" --frame first
expect 2 "$S/o.vtp" "choose it with --frame" -- "$S/two_frames.xyz" -o "$S/o.vtp"
expect 2 "$S/o.h5" "usage error" -- "$S/one.csv" -o "$S/o.h5" --radius -1
# Output = input: refused before anything is read or written.
"$CONVERT" "$S/one.csv" -o "$S/one.csv" 2> "$S/stderr"
rc=$?
[ $rc = 2 ] && grep -q "is the input" "$S/stderr" || { echo "FAIL: output = input gave exit $rc: $(cat "$S/stderr")"; fail=1; }
[ "$(cat "$S/one.csv")" = "$(printf 'id,x,y,z,r\n1,0,0,0,1')" ] || { echo "FAIL: the input was changed"; fail=1; }

# A good conversion still works, and --help exits 0.
"$CONVERT" --help > /dev/null || { echo "FAIL: --help"; fail=1; }
"$CONVERT" "$S/one.csv" -o "$S/good.h5" 2> /dev/null || { echo "FAIL: good conversion"; fail=1; }
[ -s "$S/good.h5" ] || { echo "FAIL: no good.h5"; fail=1; }

[ $fail = 0 ] && echo "convert_bad_input: all checks passed"
exit $fail
