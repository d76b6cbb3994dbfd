#!/usr/bin/env bash
# compare on bad input and bad usage: a one-line message naming the problem, a distinct exit code
# (2 usage, 3 bad input, 4 no match), and no output folder (nor temporary) left behind.
# Different diameters warn and continue (exit 0, in units of d).
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -u
BIN=$1; S=$3
rm -rf "$S"; mkdir -p "$S"
C="$BIN/compare"
PY=/usr/bin/python3
fail=0

# expect CODE NEEDLE -- ARGS...: runs compare -o $S/out ARGS, checks the exit code, the last
# stderr line, and that neither $S/out nor a temporary exists.
expect() {
  local code=$1 needle=$2; shift 3
  rm -rf "$S/out"
  "$C" -o "$S/out" "$@" > "$S/stdout" 2> "$S/stderr"
  local rc=$?
  local msg; msg=$(tail -n 1 "$S/stderr")
  if [ "$rc" != "$code" ]; then echo "FAIL: exit $rc (want $code): compare $*: $msg"; fail=1; fi
  if ! grep -qF -- "$needle" <<< "$msg"; then echo "FAIL: message lacks '$needle': $msg"; fail=1; fi
  if [ -e "$S/out" ]; then echo "FAIL: output left behind by compare $*"; fail=1; fi
  if ls "$S" | grep -q '\.tmp\.'; then echo "FAIL: temporary left: $(ls "$S")"; fail=1; fi
}

"$C" --make-synthetic "$S/sim.h5" --frames 6 --particles 400 2> /dev/null || { echo "FAIL: generator"; exit 1; }
"$C" --make-synthetic "$S/exp.h5" --frames 6 --particles 400 --synthetic-exp 3 2> /dev/null || { echo "FAIL: generator"; exit 1; }

# Usage.
expect 2 "usage error" -- --exp "$S/exp.h5" --sim "$S/sim.h5" --pick last
expect 2 "usage error" -- --exp "$S/exp.h5" --sim "$S/sim.h5" --palette neon
expect 2 "usage error" -- --exp "$S/exp.h5" --sim "$S/sim.h5" --match-region top
expect 2 "required" -- --exp "$S/exp.h5"
# Missing / unreadable files.
expect 3 "missing.h5" -- --exp "$S/missing.h5" --sim "$S/sim.h5"
printf 'not an hdf5 file\n' > "$S/junk.h5"
expect 3 "junk.h5" -- --exp "$S/exp.h5" --sim "$S/junk.h5"
# Frames with NaN.
$PY - "$S" <<'PYEOF'
import h5py, shutil, sys, numpy as np
s = sys.argv[1]
shutil.copy(s + "/sim.h5", s + "/nan.h5")
with h5py.File(s + "/nan.h5", "r+") as f:
    v = f["particles/all/position/value"]; a = v[...]; a[2, 17, 0] = np.nan; v[...] = a
# A trajectory without positions and without metrics.
shutil.copy(s + "/sim.h5", s + "/nopos.h5")
with h5py.File(s + "/nopos.h5", "r+") as f:
    del f["particles/all/position"]
# An empty trajectory: zero frames.
shutil.copy(s + "/exp.h5", s + "/empty.h5")
with h5py.File(s + "/empty.h5", "r+") as f:
    g = f["particles/all/position"]
    for name in ("value", "step", "time"):
        if name in g:
            d = g[name]; shape = (0,) + d.shape[1:]; dt = d.dtype; attrs = dict(d.attrs)
            del g[name]; nd = g.create_dataset(name, shape=shape, dtype=dt, maxshape=(None,) + shape[1:])
            for k, v in attrs.items(): nd.attrs[k] = v
PYEOF
expect 3 "nan.h5" -- --exp "$S/exp.h5" --sim "$S/nan.h5"
expect 3 "nopos.h5" -- --exp "$S/exp.h5" --sim "$S/nopos.h5"
expect 3 "empty.h5" -- --exp "$S/exp.h5" --sim "$S/empty.h5"
# CSV (importable format, read directly) of centres with a NaN.
printf 'id,x,y,z,r\n1,0,0,0,0.5\n2,nan,0,0,0.5\n' > "$S/nan.csv"
expect 3 "nan.csv" -- --exp "$S/nan.csv" --sim "$S/sim.h5" --length-unit 1
# Mismatched units: the experiment's CSV read in mm, the simulation dimensionless.
$PY - "$S" <<'PYEOF'
import h5py, sys
s = sys.argv[1]
with h5py.File(s + "/exp.h5", "r") as f:
    p = f["particles/all/position/value"][0]; r = f["particles/all/radius"][...]
for name, scale in (("exp_mm.csv", 1.0), ("exp_big.csv", 1.03)):
    with open(s + "/" + name, "w") as out:
        out.write("id,x,y,z,r\n")
        for i, (q, ri) in enumerate(zip(p, r)):
            out.write("%d,%.9g,%.9g,%.9g,%.9g\n" % (i, q[0] * scale, q[1] * scale, q[2] * scale, ri * scale))
PYEOF
expect 3 "mismatched units" -- --exp "$S/exp_mm.csv" --sim "$S/sim.h5" --length-unit mm
# No match: F6_exp outside the trajectory's range (a 20-particle random packing has F6 ~ 0).
$PY -c "
import random
random.seed(1)
print('id,x,y,z,r')
pts=[]
while len(pts)<60:
    q=(random.uniform(-3,3),random.uniform(-3,3),random.uniform(0.5,6))
    if all(sum((a-b)**2 for a,b in zip(q,o))>1.0 for o in pts): pts.append(q)
for i,q in enumerate(pts): print('%d,%g,%g,%g,0.5'%(i,*q))
" > "$S/random.csv"
expect 4 "outside" -- --exp "$S/random.csv" --sim "$S/sim.h5" --length-unit 1
# ... unless --allow-outside: exit 0, said plainly.
rm -rf "$S/out"
"$C" -o "$S/out" --exp "$S/random.csv" --sim "$S/sim.h5" --length-unit 1 --allow-outside --no-figures > "$S/stdout" 2> "$S/stderr"
rc=$?
[ $rc = 0 ] || { echo "FAIL: --allow-outside exit $rc: $(tail -n 1 "$S/stderr")"; fail=1; }
grep -q "NO MATCH" "$S/stdout" || { echo "FAIL: outside not said plainly on stdout"; fail=1; }
grep -q "warning: NO MATCH: F6_exp" "$S/stderr" || { echo "FAIL: outside warning missing on stderr"; fail=1; }
# Different diameters (3 %): warning, continue in units of d.
rm -rf "$S/out"
"$C" -o "$S/out" --exp "$S/exp_big.csv" --sim "$S/sim.h5" --length-unit 1 --no-figures --bootstrap 10 > "$S/stdout" 2> "$S/stderr"
rc=$?
[ $rc = 0 ] || { echo "FAIL: different diameters exit $rc: $(tail -n 1 "$S/stderr")"; fail=1; }
grep -q "diameters differ" "$S/stderr" || { echo "FAIL: no diameter warning"; fail=1; }
grep -q "diameters differ" "$S/out/report.md" || { echo "FAIL: diameter warning not in the report"; fail=1; }
# Different containers (demsim cylinders of 12 and 14 mm for the same beads): exit 3 naming both
# files, unless --force, which compares them with the warning first in the report.
B=$(dirname "$C")
for D in 0.012 0.014; do
  "$B/demsim" run --set particles.count=200 --set container.diameter=$D --set material.stiffness_scale=0.001 \
    --set vibration.periods=4 --set output.every_periods=2 --set relax.max_time=0.05 -q -o "$S/cyl_$D.h5" ||
    { echo "FAIL: demsim D=$D"; fail=1; }
done
"$B/gx-convert" "$S/cyl_0.014.h5" --frame 2 -o "$S/exp14.h5" -q
expect 3 "cyl_0.012.h5: different containers: cylinder radius" -- --exp "$S/exp14.h5" --sim "$S/cyl_0.012.h5" --stage any
grep -q "exp14.h5 and .*cyl_0.012.h5" "$S/stderr" || { echo "FAIL: the refusal does not name both files: $(cat "$S/stderr")"; fail=1; }
rm -rf "$S/out"
"$C" -o "$S/out" --exp "$S/exp14.h5" --sim "$S/cyl_0.012.h5" --stage any --allow-outside --force --no-figures --bootstrap 0 \
  > /dev/null 2> "$S/stderr" || { echo "FAIL: --force exit $?: $(tail -n 1 "$S/stderr")"; fail=1; }
grep -m1 -A3 "## Warnings" "$S/out/report.md" | grep -q "FORCED: different containers" ||
  { echo "FAIL: the report does not start its warnings with the forced container mismatch"; fail=1; }
[ $fail = 0 ] && echo "compare_bad_input: OK"
exit $fail
