#!/usr/bin/env bash
# Damaged .h5 files found by fuzzing (tests/data/h5_damaged/SOURCE.md) are bad input for every
# reader: exit 3 with one line naming the file and the dataset, never a read past libhdf5's buffers
# or numbers made up from them.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); DATA=$(cd "$2" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail=0
# Two more made here from a valid file: the first global heap collection's object 1 claims 2^40
# bytes (libhdf5 1.10 copies that many), and its free-space object claims 0 bytes (libhdf5's
# collection parser then never advances: a hang, hence the timeout).
"$BIN/gx-convert" "$DATA/orientorder/fcc_noise01_open.xyz" -o valid.h5 -q || { echo "FAIL: gx-convert"; exit 1; }
/usr/bin/python3 - valid.h5 <<'PY' || { echo "FAIL: cannot patch valid.h5"; exit 1; }
import struct, sys
d = bytearray(open(sys.argv[1], "rb").read())
at = d.find(b"GCOL")
assert at >= 0, "no global heap in the file"
size = struct.unpack_from("<Q", d, at + 8)[0]
big = bytearray(d); struct.pack_into("<Q", big, at + 16 + 8, 1 << 40)
p = at + 16
while struct.unpack_from("<H", d, p)[0] != 0:
    p += 16 + (struct.unpack_from("<Q", d, p + 8)[0] + 7) // 8 * 8
    assert p + 16 <= at + size, "no free-space object"
zero = bytearray(d); struct.pack_into("<Q", zero, p + 8, 0)
open("made_heap_object_2e40.h5", "wb").write(big)
open("made_heap_free_space_0.h5", "wb").write(zero)
PY
"$BIN/analyze" valid.h5 --json valid.json -q || { echo "FAIL: the unpatched file is not read"; fail=1; }
rm -f valid.json
for f in "$DATA"/h5_damaged/*.h5 made_heap_*.h5; do
  for cmd in "analyze $f --json x.json -q" "gx-convert $f -o x.csv -q"; do
    set -- $cmd
    timeout 60 "$BIN/$1" "${@:2}" > /dev/null 2> err.txt; rc=$?
    if [ $rc -ne 3 ] || [ "$(wc -l < err.txt)" -ne 1 ] || ! grep -q "$(basename "$f").*damaged file" err.txt; then
      echo "FAIL: $cmd -> exit $rc: $(cat err.txt)"; fail=1
    fi
  done
done
[ ! -e x.json ] && [ ! -e x.csv ] || { echo "FAIL: output written"; fail=1; }
[ $fail -eq 0 ] && echo "h5_damaged: every damaged file refused by analyze and gx-convert (exit 3)"
exit $fail
