#!/usr/bin/env bash
# A full disk (a 64 KiB tmpfs): every writer exits 1 with one line naming the file and the system
# error, never crashes (HDF5's exit handler segfaulted: exit 139), and leaves nothing under the
# output name that pretends to be valid; an existing exp.h5 survives xct2centroids --qa failing.
# Needs root to mount the tmpfs (CI and the README's test command run as root); exit 77 (SKIPPED)
# otherwise. Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); DATA=$(cd "$2" && pwd); S=$3
src=$(cd "$(dirname "$0")/../.." && pwd)
umount "$S/disk" "$S/disk2" 2> /dev/null
rm -rf "$S"; mkdir -p "$S/disk" "$S/disk2"; cd "$S" || exit 1
mount -t tmpfs -o size=64k tmpfs disk 2> /dev/null || { echo "full_disk: cannot mount a tmpfs (not root): SKIPPED"; exit 77; }
trap 'umount "$S/disk" "$S/disk2" 2> /dev/null' EXIT
mount -t tmpfs -o size=1m tmpfs disk2 || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }
"$BIN/gx-convert" "$DATA/finney_pack/finney_pack_4021.csv" -o big.h5 -q || fail "setup"
expect1() {  # name output command...: exit 1, one line naming the output, no file left at output
  local name=$1 out=$2; shift 2
  "$@" > /dev/null 2> err.txt; local rc=$?
  [ $rc -eq 1 ] || fail "$name: exit $rc, want 1: $(cat err.txt)"
  [ "$(wc -l < err.txt)" -eq 1 ] || fail "$name: not one line: $(cat err.txt)"
  grep -q "No space left on device" err.txt || fail "$name: the message lacks the system error: $(cat err.txt)"
  [ ! -e "$out" ] || fail "$name: $out left behind"
  [ -z "$(ls disk)" ] || fail "$name: temporaries left: $(ls disk)"
}
expect1 "gx-convert to h5" disk/x.h5 "$BIN/gx-convert" big.h5 -o disk/x.h5 -q
expect1 "gx-convert to dump" disk/x.dump "$BIN/gx-convert" big.h5 -o disk/x.dump -q
expect1 "analyze -o" disk/a.h5 "$BIN/analyze" big.h5 -o disk/a.h5 --no-voronoi -q
expect1 "demsim run" disk/s.h5 "$BIN/demsim" run --set particles.count=200 --set container.diameter=0.012 \
  --set material.stiffness_scale=0.001 --set vibration.periods=4 --set output.every_periods=1 -q -o disk/s.h5 \
  --checkpoint ckpt
# xct2centroids --qa on a full disk keeps the exp.h5 that was there.
"$BIN/xct2centroids" "$src/sample_data/xct_scan.tif" -o disk2/exp.h5 -q > /dev/null || fail "setup exp.h5"
sha256sum disk2/exp.h5 > exp.sha
dd if=/dev/zero of=disk2/filler bs=4k 2> /dev/null
"$BIN/xct2centroids" "$src/sample_data/xct_scan.tif" -o disk2/exp.h5 --qa disk2/qa -q > /dev/null 2> err.txt; rc=$?
[ $rc -eq 1 ] && [ "$(wc -l < err.txt)" -eq 1 ] || fail "xct2centroids --qa on a full disk: exit $rc: $(cat err.txt)"
sha256sum -c --quiet exp.sha || fail "xct2centroids replaced exp.h5 although its QA images failed"
echo "full_disk: 5 writers exit 1 with one line, nothing half-written left, exp.h5 kept"
