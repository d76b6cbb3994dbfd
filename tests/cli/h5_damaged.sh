#!/usr/bin/env bash
# Damaged .h5 files found by fuzzing (tests/data/h5_damaged/SOURCE.md) are bad input for every
# reader: exit 3 with one line naming the file and the dataset, never a read past libhdf5's buffers
# or numbers made up from them.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); DATA=$(cd "$2" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail=0
for f in "$DATA"/h5_damaged/*.h5; do
  for cmd in "analyze $f --json x.json -q" "gx-convert $f -o x.csv -q"; do
    set -- $cmd
    "$BIN/$1" "${@:2}" > /dev/null 2> err.txt; rc=$?
    if [ $rc -ne 3 ] || [ "$(wc -l < err.txt)" -ne 1 ] || ! grep -q "$(basename "$f").*damaged file" err.txt; then
      echo "FAIL: $cmd -> exit $rc: $(cat err.txt)"; fail=1
    fi
  done
done
[ ! -e x.json ] && [ ! -e x.csv ] || { echo "FAIL: output written"; fail=1; }
[ $fail -eq 0 ] && echo "h5_damaged: every damaged file refused by analyze and gx-convert (exit 3)"
exit $fail
