#!/bin/bash
# xct2centroids on bad inputs: exit code 3, a one-line message naming the file, no output left.
# Args: bin dir, test-data dir (tests/data), scratch dir.
set -uo pipefail
BIN=$1; DATA=$2; S=$3
rm -rf "$S"; mkdir -p "$S"
fail=0
expect() {  # expect CODE NAME ARGS...
  local code=$1 name=$2; shift 2
  rm -f "$S/out.h5" "$S/out.csv"
  "$BIN/xct2centroids" "$@" -o "$S/out.h5" --csv "$S/out.csv" -q > "$S/$name.out" 2> "$S/$name.err"
  local rc=$?
  local lines=$(grep -c . "$S/$name.err" || true)
  if [ "$rc" != "$code" ] || [ -e "$S/out.h5" ] || [ -e "$S/out.csv" ] || [ "$lines" != 1 ]; then
    echo "FAIL $name: rc=$rc (want $code), stderr lines=$lines, outputs: $(ls "$S" | grep -c '^out\.' || true)"; cat "$S/$name.err"; fail=1
  else
    echo "ok   $name: $(cat "$S/$name.err")"
  fi
}
"$BIN/xct-synth" --generate 40 --generate-seed 2 --voxels-per-diameter 12 -o "$S/good.tif" 2> /dev/null
expect 3 missing "$S/nope.tif"
printf 'not a tiff' > "$S/junk.tif"; expect 3 junk "$S/junk.tif"
head -c 20000 "$S/good.tif" > "$S/trunc.tif"; expect 3 truncated "$S/trunc.tif"
expect 3 two_d "$DATA/als_slices/100_bead_pack.tif"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n0123' > "$S/huge.mha"
expect 3 absurd_header --unit voxel "$S/huge.mha"
printf 'ObjectType = Image\nNDims = 4\nDimSize = 8 8 8 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n' > "$S/four.mha"
head -c 1536 /dev/zero >> "$S/four.mha"; expect 3 four_d "$S/four.mha"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 32 32 32\nElementSpacing = 0.1 0.1 0.1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n' > "$S/const.mha"
head -c 32768 /dev/zero | tr '\0' 'd' >> "$S/const.mha"; expect 3 constant "$S/const.mha"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 32 32 32\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n' > "$S/nospacing.mha"
head -c 32768 /dev/urandom >> "$S/nospacing.mha"; expect 3 no_voxel_size "$S/nospacing.mha"
expect 3 no_beads --unit voxel "$S/nospacing.mha"
# Header counts that ITK's MetaIO and NRRD parsers do not bound (AFL++ found MetaIO spinning on the
# first one): refused before ITK reads the header.
printf 'ObjectType = Image\nNDims =77777777777777777777777 3\nDimSize = 4 4 4\nElementSpacing = 0.1 0.1 0.1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n' > "$S/ndims.mha"
head -c 64 /dev/urandom >> "$S/ndims.mha"; expect 3 ndims_huge "$S/ndims.mha"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 4 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n' > "$S/sizes.mha"
head -c 64 /dev/urandom >> "$S/sizes.mha"; expect 3 dimsize_count "$S/sizes.mha"
printf 'NRRD0004\ntype: uchar\ndimension: 999999999999\nsizes: 4 4 4\nencoding: raw\n\n' > "$S/dim.nrrd"
head -c 64 /dev/urandom >> "$S/dim.nrrd"; expect 3 nrrd_dimension "$S/dim.nrrd"
expect 3 wrong_diameter "$S/good.tif" --diameter 5
expect 2 bad_option "$S/good.tif" --slab 3/2
exit $fail
