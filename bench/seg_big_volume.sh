#!/bin/bash
# Issue 4, big volumes: a 2000 x 2000 x 2000 8-bit scan of ~3.8e5 beads rendered by xct-synth (streamed
# page by page: memory bounded by a chunk of pages) and segmented by xct2centroids in z-slabs
# (`--slab K/N`, one process per slab, then `xct2centroids merge`), on a machine with 24 GiB.
# usage: bench/seg_big_volume.sh BIN_DIR SCRATCH_DIR
#   env: N_BEADS (385000), VPD (25 voxels per diameter), CONTAINER_D (79.07 bead diameters: 2000
#   voxels across), NZ (2000 pages), SEED (21), ITER (300 relaxation iterations of the packing),
#   NSLAB (8), SLABS (slabs to run, default all; "none": render only), THREADS (2),
#   KEEP_SCAN (1: leaves the 8 GB TIFF).
# Prints peak RSS and CPU time (user + sys) of every step, and recall / precision / centre RMS against
# the ground truth (bench/seg_match.py) for every slab core and, when all slabs ran, for the merge.
set -euo pipefail
BIN=$1; S=$2
HERE=$(cd "$(dirname "$0")" && pwd)
N_BEADS=${N_BEADS:-385000}; VPD=${VPD:-25}; CONTAINER_D=${CONTAINER_D:-79.07}; NZ=${NZ:-2000}; SEED=${SEED:-21}
ITER=${ITER:-300}; NSLAB=${NSLAB:-8}; THREADS=${THREADS:-2}
mkdir -p "$S"
cpu() { awk -F': ' '/User time/{u=$2}/System time/{s=$2}END{printf "%.1f", u+s}' "$1"; }
rss() { awk -F': ' '/Maximum resident/{printf "%.0f", $2/1024}' "$1"; }
scan=$S/big.tif
if [ ! -s "$scan" ]; then
  # Packing: gx::seg::make_synthetic_packing (random centres at phi 0.5, radii grown in 50 stages,
  # overlaps relaxed with weak gravity; 300 iterations leave overlaps < 0.003 r), then the moderate
  # preset (blur 1, noise 8.8, rings, cupping). The bed is taller than NZ pages: its top is cut.
  /usr/bin/time -v "$BIN/xct-synth" --generate "$N_BEADS" --generate-seed "$SEED" --generate-iterations "$ITER" \
    --generate-container-diameters "$CONTAINER_D" --voxels-per-diameter "$VPD" --preset moderate \
    --crop 0:"$NZ" -o "$scan" 2> "$S/synth.log"
fi
dims=$(grep -o '([0-9]*x[0-9]*x[0-9]*' "$S/synth.log" | tr -d '(' | tr 'x' ' ')
read -r NX NY NZV <<< "$dims"
echo "scan $scan: $NX x $NY x $NZV voxels, $(du -h "$scan" | cut -f1)"
[ -n "$(grep -s 'User time' "$S/synth.log")" ] &&
  echo "xct-synth: cpu $(cpu "$S/synth.log") s, peak RSS $(rss "$S/synth.log") MiB"
[ "${SLABS:-}" = none ] && exit 0
# Accuracy on the core pages [z0, z1) of a slab (truth and detections with their centre there).
match() {  # DETECTED.csv z0 z1 label
  /usr/bin/python3 - "$S/big.truth.csv" "$1" "$2" "$3" "$S/m.$$.truth.csv" "$S/m.$$.det.csv" <<'EOF'
import csv, sys
t, d, z0, z1, to, do = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), sys.argv[5], sys.argv[6]
for src, dst in ((t, to), (d, do)):
    with open(src) as f, open(dst, "w") as g:
        r = csv.reader(f); h = next(r); w = csv.writer(g); w.writerow(h); iz = h.index("z_vox")
        for row in r:
            if z0 - 0.5 <= float(row[iz]) < z1 - 0.5: w.writerow(row)
EOF
  printf "%-12s " "$4"
  /usr/bin/python3 "$HERE/seg_match.py" "$S/m.$$.truth.csv" "$S/m.$$.det.csv" "$NX" "$NY" "$NZV"
  rm -f "$S/m.$$.truth.csv" "$S/m.$$.det.csv"
}
all=1
for k in $(seq 0 $((NSLAB - 1))); do
  if [ -n "${SLABS:-}" ] && ! [[ " $SLABS " == *" $k "* ]]; then all=0; continue; fi
  if [ ! -s "$S/slab$k.h5" ]; then
    OMP_NUM_THREADS=$THREADS /usr/bin/time -v "$BIN/xct2centroids" "$scan" --diameter 2.3 --slab "$k/$NSLAB" \
      -o "$S/slab$k.h5" --csv "$S/slab$k.csv" > "$S/slab$k.summary" 2> "$S/slab$k.log"
  fi
  pages=$(grep -o 'pages [0-9]*-[0-9]* (core [0-9]*-[0-9]*)' "$S/slab$k.log")
  read -r c0 c1 <<< "$(echo "$pages" | sed 's/.*core \([0-9]*\)-\([0-9]*\).*/\1 \2/')"
  echo "slab $k/$NSLAB: $pages: cpu $(cpu "$S/slab$k.log") s, peak RSS $(rss "$S/slab$k.log") MiB, $(grep -o 'beads found *[0-9]*' "$S/slab$k.summary")"
  match "$S/slab$k.csv" "$c0" $((c1 + 1)) "  core"
done
if [ $all = 1 ]; then
  /usr/bin/time -v "$BIN/xct2centroids" merge "$S"/slab?.h5 -o "$S/big.h5" --csv "$S/big.gx.csv" > "$S/merge.summary" 2> "$S/merge.log"
  total=0
  for k in $(seq 0 $((NSLAB - 1))); do total=$(awk -v a="$total" -v b="$(cpu "$S/slab$k.log")" 'BEGIN{print a + b}'); done
  echo "merge: cpu $(cpu "$S/merge.log") s; all slabs: cpu $total s"
  match "$S/big.gx.csv" 0 "$NZV" "merged"
fi
[ "${KEEP_SCAN:-1}" = 1 ] || rm -f "$scan"
