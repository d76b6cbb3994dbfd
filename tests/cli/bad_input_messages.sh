#!/usr/bin/env bash
# Bad input is named for what it is, in one line, with exit 3:
#  - an .h5 with too few particles names the .h5 read, not the file it was once converted from;
#  - a MetaImage with "DimSize 4 4 -4" says which dimension is wrong (it read 7.38e19 voxels);
#  - a MetaImage whose ElementDataFile is a folder says so (it was "constant volume");
#  - a multi-frame file whose radii change is refused by the reader (exit 3), not by the writer (1);
#  - xct2centroids merge of a part with a damaged parameter names the key (it said "stoi", exit 1).
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); S=$3
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail=0
expect3() {  # pattern, then the command
  local pat=$1; shift
  "$@" > /dev/null 2> err.txt; local rc=$?
  if [ $rc -ne 3 ] || [ "$(wc -l < err.txt)" -ne 1 ] || ! grep -q -E -- "$pat" err.txt; then
    echo "FAIL: $* -> exit $rc: $(cat err.txt)"; fail=1
  fi
}
printf '5\nLattice="10 0 0 0 10 0 0 0 10" Properties=species:S:1:pos:R:3 diameter=1\nP 1 1 1\nP 2 1 1\nP 3 1 1\nP 4 1 1\nP 5 1 1\n' > few.xyz
"$BIN/gx-convert" few.xyz -o few.h5 -q && cp few.h5 renamed.h5
expect3 "^analyze: bad input: renamed.h5: need at least 13 particles" "$BIN/analyze" renamed.h5
{ printf 'ObjectType = Image\nNDims = 3\nDimSize = 4 4 -4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n'; head -c 64 /dev/zero; } > neg.mha
expect3 "neg.mha: size '-4' in the header is not an integer in \[1, 1048576\]" "$BIN/xct2centroids" neg.mha -o n.h5 --voxel-size 0.1
printf 'ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = /etc\n' > etc.mha
expect3 "etc.mha: its data file /etc is not a regular file" "$BIN/xct2centroids" etc.mha -o n.h5 --voxel-size 0.1
printf '2\nProperties=species:S:1:pos:R:3:radius:R:1\nP 0 0 0 0.5\nP 2 0 0 0.5\n2\nProperties=species:S:1:pos:R:3:radius:R:1\nP 0 0 0 0.6\nP 2 0 0 0.5\n' > rad.xyz
expect3 "rad.xyz: frame 1 .*radius of id 0 differs from frame 0" "$BIN/gx-convert" rad.xyz -o rad.h5 -q
"$BIN/xct2centroids" "$src/sample_data/xct_scan.tif" --slab 0/2 -o s0.h5 -q > /dev/null
/usr/bin/python3 -c "import h5py; h5py.File('s0.h5', 'a')['parameters/run'].attrs['seg.volume.nz'] = 'abc'"
expect3 "s0.h5: parameter seg.volume.nz = 'abc' is not a number" "$BIN/xct2centroids" merge s0.h5 -o m.h5
[ ! -e n.h5 ] && [ ! -e rad.h5 ] && [ ! -e m.h5 ] || { echo "FAIL: outputs left"; fail=1; }
[ $fail -eq 0 ] && echo "bad_input_messages: 5 bad inputs named for what they are (exit 3, one line)"
exit $fail
