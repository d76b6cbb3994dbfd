#!/bin/bash
# Accuracy of xct2centroids (and the scikit-image baseline, when installed) on scans made by a
# different process than its own renderer: bench/ct_render.py simulates the projections (exact
# partial volume, polychromatic beam, Poisson noise, scintillator PSF, detector gain errors,
# truncation) and reconstructs them by filtered back-projection. Classes of issue 16's table.
# usage: bench/seg_independent.sh BIN_DIR [SCRATCH_DIR]   (ONLY=class runs one class)
# Prints one line per (class, method): truth beads inside, recall, precision, centre RMS bulk/wall
# (voxels), CPU s, peak RSS.
set -euo pipefail
BIN=$(cd "$1" && pwd); S=${2:-/tmp/seg_independent}
HERE=$(cd "$(dirname "$0")" && pwd); REPO=$(cd "$HERE/.." && pwd)
PY=/usr/bin/python3
mkdir -p "$S"; cd "$S"

# Packings: a random dense bed of 250 beads in a cylinder (xct-synth's generator, rendered here only
# for its truth table at 3 voxels per diameter) and Finney's measured random packing.
[ -s bed250.truth.csv ] || "$BIN/xct-synth" --generate 250 --generate-seed 11 --voxels-per-diameter 3 --preset clean \
  -o bed250.tif 2> /dev/null
FINNEY=$REPO/tests/data/finney_pack/finney_pack_4021.csv

# class | packing | ct_render options | xct2centroids options
classes=(
  "clean      bed250 --vox-per-d 16 --photons 1e6 --psf 0.3|"
  "typical    bed250 --vox-per-d 16 --photons 2e4 --psf 0.6 --gain-sd 0.001 --wall-material glass|"
  "hard       bed250 --vox-per-d 16 --photons 3e3 --psf 1.0 --gain-sd 0.004 --axis-offset 6 -4 --fov 0.95|"
  "hard13cut  bed250 --vox-per-d 13 --photons 3e3 --psf 1.0 --gain-sd 0.004 --axis-offset 5 -3 --fov 0.95 --z-range 2 6|"
  "box14      finney --vox-per-d 14 --photons 2e4 --psf 0.6 --gain-sd 0.001 --box 12 --seed 3|--no-container"
)
printf "%-10s %-9s %7s %7s %7s %9s %9s %8s %9s\n" class method truth recall prec rms_bulk rms_wall cpu_s peak_MiB
for c in "${classes[@]}"; do
  render=${c%%|*}; seg=${c#*|}
  set -- $render; name=$1; pack=$2; shift 2
  [ -n "${ONLY:-}" ] && [ "$ONLY" != "$name" ] && continue
  packing=$([ "$pack" = finney ] && echo "$FINNEY" || echo "$S/$pack.truth.csv")
  [ -s "$name.mha" ] || $PY "$HERE/ct_render.py" "$packing" "$name.mha" "$@" 2> "$name.render.log"
  dims=$(awk -F' = ' '/^DimSize/{print $2}' "$name.mha" | head -1)
  /usr/bin/time -v "$BIN/xct2centroids" "$name.mha" -o "$name.h5" --csv "$name.gx.csv" -q $seg \
    > /dev/null 2> "$name.gx.time" || true
  methods=(gx)
  if $PY -c 'import skimage' 2> /dev/null; then
    /usr/bin/time -v $PY "$HERE/skimage_baseline.py" "$name.mha" "$name.sk.csv" 2> "$name.sk.time" || true
    methods+=(sk)
  fi
  for m in "${methods[@]}"; do
    cpu=$(awk -F': ' '/User time/{u=$2}/System time/{s=$2}END{printf "%.2f", u+s}' "$name.$m.time")
    rss=$(awk -F': ' '/Maximum resident/{printf "%.0f", $2/1024}' "$name.$m.time")
    if [ -s "$name.$m.csv" ]; then
      read -r ti rc pr rb rw <<< "$($PY "$HERE/seg_match.py" "$name.truth.csv" "$name.$m.csv" $dims --json |
        $PY -c 'import json,sys; m=json.load(sys.stdin); print(m["truth_inside"], "%.4f"%m["recall"], "%.4f"%m["precision"], "%.4f"%m["rms_bulk"], "%.4f"%m["rms_wall"])')"
    else
      ti=-; rc=-; pr=-; rb=-; rw=-
    fi
    printf "%-10s %-9s %7s %7s %7s %9s %9s %8s %9s\n" "$name" "$([ $m = gx ] && echo xct2cent || echo skimage)" \
      "$ti" "$rc" "$pr" "$rb" "$rw" "$cpu" "$rss"
  done
done
