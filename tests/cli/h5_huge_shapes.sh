#!/usr/bin/env bash
# An .h5 whose shapes promise more than the file holds (a 2 KB file declaring 2e9 particles, made
# with h5py: chunked, nothing written) is refused with exit 3 and one line naming the dataset,
# before any allocation (it allocated 48 GB and was killed before), by every reader.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
/usr/bin/python3 - <<'PY' || { echo "FAIL: h5py"; exit 1; }
import h5py, numpy as np
with h5py.File("huge.h5", "w") as f:
    f.create_group("h5md").attrs["version"] = np.array([1, 1])
    g = f.create_group("particles/all")
    g.create_group("box").attrs["dimension"] = 3
    p = g.create_group("position")
    p.create_dataset("value", shape=(1, 2_000_000_000, 3), dtype="f8", chunks=(1, 1024, 3))
    p.create_dataset("step", data=np.array([0], dtype="i8"))
    g.create_dataset("radius", shape=(2_000_000_000,), dtype="f8", chunks=(4096,))
PY
fail=0
for cmd in "analyze huge.h5 --json x.json -q" "gx-convert huge.h5 -o x.csv -q" "xct-synth huge.h5 -o x.tif -q" \
           "compare --exp huge.h5 --sim huge.h5 -o c -q"; do
  set -- $cmd
  timeout 60 "$BIN/$1" "${@:2}" > /dev/null 2> err.txt; rc=$?
  if [ $rc -ne 3 ] || [ "$(wc -l < err.txt)" -ne 1 ] || ! grep -q "position/value: shape" err.txt; then
    echo "FAIL: $cmd -> exit $rc: $(head -c 300 err.txt)"; fail=1
  fi
done
[ $fail -eq 0 ] && echo "h5_huge_shapes: 4 readers refuse a file declaring 2e9 particles (exit 3)"
exit $fail
