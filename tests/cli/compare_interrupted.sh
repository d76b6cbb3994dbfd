#!/usr/bin/env bash
# compare stopped by SIGTERM or Ctrl-C (SIGINT) while gnuplot draws the figures: it stops (std::system
# used to ignore SIGINT in that phase), exits 128 + signal with one line, leaves no OUT.tmp.PID/
# folder and keeps the OUT/ of an earlier run as it was.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v gnuplot > /dev/null || { echo "compare_interrupted: gnuplot not installed: SKIPPED"; exit 77; }
"$BIN/compare" --make-synthetic sim.h5 --frames 30 --particles 3000 2> /dev/null || fail "setup"
"$BIN/compare" --make-synthetic exp.h5 --frames 30 --particles 3000 --synthetic-exp 12 2> /dev/null || fail "setup"
"$BIN/compare" --exp exp.h5 --sim sim.h5 -o out --bootstrap 20 > /dev/null 2>&1 || fail "first run"
sha=$(cat out/report.json | sha256sum)
for sig in TERM INT; do
  "$BIN/compare" --exp exp.h5 --sim sim.h5 -o out --bootstrap 20 > /dev/null 2> err.txt & pid=$!
  for i in $(seq 1 300); do grep -q "figures" err.txt 2> /dev/null && break; sleep 0.02; done
  sleep 0.2   # gnuplot is running now
  kill -$sig $pid; wait $pid; rc=$?
  want=$([ $sig = TERM ] && echo 143 || echo 130)
  [ $rc -eq $want ] || fail "SIG$sig during the figures: exit $rc, want $want: $(tail -2 err.txt)"
  grep -q "interrupted (signal" err.txt || fail "SIG$sig: no message: $(tail -2 err.txt)"
  [ -z "$(ls -d out.tmp.* 2> /dev/null)" ] || fail "SIG$sig left $(ls -d out.tmp.*)"
  [ "$(cat out/report.json | sha256sum)" = "$sha" ] || fail "SIG$sig changed the earlier out/"
done
echo "compare_interrupted: SIGTERM and SIGINT during the figures: exit 143/130, nothing left, out/ kept"
