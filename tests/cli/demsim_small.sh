#!/usr/bin/env bash
# demsim end to end: a tiny protocol (200 spheres, E x 1e-3, 4 periods) writes a valid sim.h5;
# interrupt + resume; export-liggghts; exit codes for bad configuration and bad --initial.
# Args: BIN_DIR DATA_DIR SCRATCH_DIR
set -u
BIN="$(cd "$1" && pwd)"; SCRATCH="$3"
mkdir -p "$SCRATCH"; cd "$SCRATCH" || exit 1
rm -f small.h5 small.h5.ckpt
fail() { echo "FAIL: $*" >&2; exit 1; }
SMALL=(--set particles.count=200 --set container.diameter=0.012 --set material.stiffness_scale=0.001
       --set vibration.periods=4 --set output.every_periods=2 --set relax.max_time=0.05)
"$BIN/demsim" run "${SMALL[@]}" -o small.h5 2> run.log || { cat run.log; fail "demsim run exited $?"; }
[ -s small.h5 ] || fail "small.h5 missing"
[ -s small.h5.ckpt ] || fail "checkpoint missing"
/usr/bin/python3 - <<'PY' || fail "sim.h5 content"
import h5py, numpy as np
f = h5py.File("small.h5", "r")
pos = f["particles/all/position/value"]
assert pos.shape[0] == 4 and pos.shape[1] == 200, pos.shape   # initial, periods 2 and 4, final
stage = f["observables/stage/value"][:]
assert list(stage) == [0, 1, 1, 2], stage
f6 = f["observables/F6/value"][:]
assert np.all(np.isfinite(f6)), f6
phi = f["observables/packing_fraction/value"][:]
assert np.all((phi > 0.3) & (phi < 0.75)), phi
PY
grep -q "particle-steps/s" run.log || fail "no progress line"
# Interrupt (real SIGINT through the handler, raised after 1 period) + resume == uninterrupted, bit for bit.
rm -f int.h5 int.h5.ckpt
GX_DEMSIM_SIGINT_AFTER_PERIODS=1 "$BIN/demsim" run "${SMALL[@]}" -o int.h5 2> int.log; rc=$?
[ $rc -eq 130 ] || { cat int.log; fail "interrupted run: want exit 130, got $rc"; }
/usr/bin/python3 -c "import h5py; f=h5py.File('int.h5','r'); n=f['particles/all/position/value'].shape[0]; assert n >= 1, n" \
  || fail "interrupted run left an unreadable sim.h5"
"$BIN/demsim" resume int.h5.ckpt 2> resume.log || { cat resume.log; fail "resume"; }
/usr/bin/python3 - <<'PY' || fail "resumed run differs from the uninterrupted one"
import h5py, numpy as np
a = h5py.File("small.h5", "r")["particles/all/position/value"][:]
b = h5py.File("int.h5", "r")["particles/all/position/value"][:]
assert a.shape == b.shape, (a.shape, b.shape)
assert np.array_equal(a, b), np.abs(a - b).max()
PY
# TOML protocol file
cat > p.toml <<'TOML'
preset = "D30"
[particles]
count = 100
[container]
diameter = 0.012
[material]
stiffness_scale = 0.001
friction = 0.2
[vibration]
periods = 1
[relax]
max_time = 0.02
TOML
"$BIN/demsim" run p.toml -o toml.h5 2> toml.log || { cat toml.log; fail "demsim run p.toml"; }
# --initial from the first frame of the previous run
"$BIN/demsim" run --initial small.h5 "${SMALL[@]}" --set vibration.periods=1 -o init.h5 2> init.log || { cat init.log; fail "--initial"; }
# Exit codes: 2 bad --set key, 2 bad value, 2 overlap guard, 3 bad --initial, 3 bad TOML key.
"$BIN/demsim" run --set no.such=1 -o x.h5 2>/dev/null; [ $? -eq 2 ] || fail "bad --set key: want exit 2"
"$BIN/demsim" run --set particles.count=abc -o x.h5 2>/dev/null; [ $? -eq 2 ] || fail "bad value: want exit 2"
"$BIN/demsim" run --set material.stiffness_scale=1e-6 -o x.h5 2>/dev/null; [ $? -eq 2 ] || fail "overlap guard: want 2"
echo "not a packing" > bad.xyz
"$BIN/demsim" run --initial bad.xyz "${SMALL[@]}" -o x.h5 2>/dev/null; [ $? -eq 3 ] || fail "bad --initial: want exit 3"
"$BIN/demsim" run --initial does_not_exist.h5 "${SMALL[@]}" -o x.h5 2>/dev/null; [ $? -eq 3 ] || fail "missing --initial: want 3"
printf '[material]\nfrictio = 0.2\n' > bad.toml
"$BIN/demsim" run bad.toml -o x.h5 2>/dev/null; [ $? -eq 3 ] || fail "bad TOML key: want exit 3"
[ ! -e x.h5 ] || fail "a failed run left x.h5"
"$BIN/demsim" export-liggghts "${SMALL[@]}" -o deck 2>/dev/null || fail "export-liggghts"
grep -q "pair_style gran model hertz tangential history" deck/in.demsim || fail "deck content"
# A damaged checkpoint never resumes: 6 single-bit flips spread over the file, a truncated copy and
# a copy with bytes appended: exit 3, one line naming the file (2 of 6 flips used to resume silently
# with other results, others crashed in the force loop).
size=$(stat -c %s small.h5.ckpt)
for k in 1 2 3 4 5 6; do
  off=$(( size * k / 7 ))
  cp small.h5.ckpt flip.ckpt
  /usr/bin/python3 -c "
import sys; p, o = 'flip.ckpt', int(sys.argv[1]); b = bytearray(open(p, 'rb').read()); b[o] ^= 0x10; open(p, 'wb').write(b)" "$off"
  "$BIN/demsim" resume flip.ckpt 2> flip.err; rc=$?
  [ $rc -eq 3 ] && [ "$(wc -l < flip.err)" -eq 1 ] && grep -q "flip.ckpt" flip.err || fail "bit flip at $off: exit $rc: $(cat flip.err)"
done
head -c $(( size - 100 )) small.h5.ckpt > cut.ckpt
"$BIN/demsim" resume cut.ckpt 2> /dev/null; [ $? -eq 3 ] || fail "truncated checkpoint: want exit 3"
{ cat small.h5.ckpt; echo junk; } > long.ckpt
"$BIN/demsim" resume long.ckpt 2> /dev/null; [ $? -eq 3 ] || fail "checkpoint with appended bytes: want exit 3"
# An existing output survives every run that does not finish: a failing configuration, an
# interrupted run (the new frames go to OUT.part, resumable), and is replaced only when the run is
# complete (then equal, bit for bit, to the uninterrupted run; no .part left).
cp toml.h5 old.h5; sha256sum old.h5 > old.sha
"$BIN/demsim" run "${SMALL[@]}" --set particles.count=abc -o old.h5 2>/dev/null; [ $? -eq 2 ] || fail "bad value over old.h5"
sha256sum -c --quiet old.sha || fail "a refused run changed the existing output"
GX_DEMSIM_SIGINT_AFTER_PERIODS=1 "$BIN/demsim" run "${SMALL[@]}" -o old.h5 2> old.log; rc=$?
[ $rc -eq 130 ] || { cat old.log; fail "interrupted run over old.h5: want exit 130, got $rc"; }
sha256sum -c --quiet old.sha || fail "an interrupted run changed the existing output"
grep -q "old.h5.part holds" old.log || fail "the interruption message does not name old.h5.part: $(tail -2 old.log)"
/usr/bin/python3 -c "import h5py; assert h5py.File('old.h5.part','r')['particles/all/position/value'].shape[0] >= 1" \
  || fail "old.h5.part is not a readable partial trajectory"
"$BIN/demsim" resume old.h5.ckpt -q || fail "resume into old.h5.part"
[ ! -e old.h5.part ] || fail "old.h5.part left after the run completed"
/usr/bin/python3 - <<'PY' || fail "the completed run over old.h5 differs from the uninterrupted one"
import h5py, numpy as np
a = h5py.File("small.h5", "r")["particles/all/position/value"][:]
b = h5py.File("old.h5", "r")["particles/all/position/value"][:]
assert a.shape == b.shape and np.array_equal(a, b), (a.shape, b.shape)
PY
echo "demsim_small: OK"
