#!/bin/bash
# Accuracy and speed of xct2centroids vs the scikit-image baseline on volumes rendered by xct-synth.
# usage: bench/seg_accuracy.sh BIN_DIR [SCRATCH_DIR] [--big]   (ONLY=case runs one case)
#   --big adds the 5000-bead ~30-Mvoxel scan of the issue's speed/memory target (takes minutes).
# Prints one line per (case, method): recall, precision, centre RMS bulk/wall (voxels), CPU s, peak RSS.
set -euo pipefail
BIN=$1; S=${2:-/tmp/seg_bench}; BIG=0
[ "${3:-}" = "--big" ] && BIG=1
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$S"
cases=(
  "clean     250 11 14 --preset clean"
  "clean16   250 21 16 --preset clean"
  "moderate  250 12 13 --preset moderate"
  "hard      250 13 13 --preset hard"
  "cut13     250 14 13 --preset moderate --crop 25:85"
)
[ $BIG = 1 ] && cases+=("big5000  5000 5 16 --preset moderate")
printf "%-9s %-9s %7s %7s %7s %9s %9s %8s %9s\n" case method truth recall prec rms_bulk rms_wall cpu_s peak_MiB
for c in "${cases[@]}"; do
  set -- $c; name=$1; n=$2; seed=$3; vpd=$4; shift 4
  [ -n "${ONLY:-}" ] && [ "$ONLY" != "$name" ] && continue
  "$BIN/xct-synth" --generate $n --generate-seed $seed --voxels-per-diameter $vpd "$@" -o "$S/$name.tif" 2> "$S/$name.synth.log"
  dims=$(grep -o '([0-9]*x[0-9]*x[0-9]*' "$S/$name.synth.log" | tr -d '(' | tr 'x' ' ')
  /usr/bin/time -v "$BIN/xct2centroids" "$S/$name.tif" -o "$S/$name.h5" --csv "$S/$name.gx.csv" -q > "$S/$name.gx.summary" 2> "$S/$name.gx.time" || true
  /usr/bin/time -v /usr/bin/python3 "$HERE/skimage_baseline.py" "$S/$name.tif" "$S/$name.sk.csv" 2> "$S/$name.sk.time" || true
  for m in gx sk; do
    cpu=$(awk -F': ' '/User time/{u=$2}/System time/{s=$2}END{printf "%.2f", u+s}' "$S/$name.$m.time")
    rss=$(awk -F': ' '/Maximum resident/{printf "%.0f", $2/1024}' "$S/$name.$m.time")
    if [ -s "$S/$name.$m.csv" ]; then
      read -r ti rc pr rb rw <<< "$(/usr/bin/python3 "$HERE/seg_match.py" "$S/$name.truth.csv" "$S/$name.$m.csv" $dims --json |
        /usr/bin/python3 -c 'import json,sys; m=json.load(sys.stdin); print(m["truth_inside"], "%.4f"%m["recall"], "%.4f"%m["precision"], "%.4f"%m["rms_bulk"], "%.4f"%m["rms_wall"])')"
    else
      ti=-; rc=-; pr=-; rb=-; rw=-
    fi
    printf "%-9s %-9s %7s %7s %7s %9s %9s %8s %9s\n" "$name" "$([ $m = gx ] && echo xct2cent || echo skimage)" "$ti" "$rc" "$pr" "$rb" "$rw" "$cpu" "$rss"
  done
done
