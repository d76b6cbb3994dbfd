#!/usr/bin/env bash
# The README's main command: scan -> exp.h5 -> sim.h5 -> compare -> figures, on sample_data/.
#   1. xct2centroids: sub-voxel bead centres from the shipped synthetic XCT scan (container fitted)
#   2. demsim: a short vibration of a packing like the experiment (same D, d, N, bed height),
#      at reduced stiffness (E x 1e-3, the documented scaling) so it runs in seconds; A = 0.13 d
#      (0.3 mm, Gamma = 3.0), where the bed orders past the scan's F6 within the 100 periods
#   3. compare: the simulated state at equal F6 within the vibration, distances, figure pairs,
#      report. When the run does not reach the scan's F6 while vibrating, compare exits 4 and so
#      does the demo, saying so.
# Installs missing Debian packages and builds first. Output: out/demo/ (override with GX_DEMO_OUT).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/tools/install_deps.sh"
"$here/tools/build.sh" > "$here/build.log" 2>&1 || { tail -40 "$here/build.log"; exit 1; }
bin=${GX_BUILD_DIR:-$here/build}/bin
out=${GX_DEMO_OUT:-$here/out/demo}
mkdir -p "$out"
start=$(date +%s)

echo "== 1/3 xct2centroids: sample_data/xct_scan.tif -> $out/exp.h5" >&2
"$bin/xct2centroids" "$here/sample_data/xct_scan.tif" -o "$out/exp.h5" --csv "$out/centres.csv" --qa "$out/qa"

echo "== 2/3 demsim: vibrated packing like the experiment -> $out/sim.h5" >&2
"$bin/demsim" run --like "$out/exp.h5" \
  --set material.stiffness_scale=0.001 --set vibration.amplitude=0.0003 \
  --set vibration.periods=100 --set output.every_periods=4 --set seed=12 --threads 1 \
  -o "$out/sim.h5"

echo "== 3/3 compare: exp.h5 vs sim.h5 at equal F6 -> $out/compare/" >&2
rc=0
"$bin/compare" --exp "$out/exp.h5" --sim "$out/sim.h5" -o "$out/compare" || rc=$?
if [ $rc -eq 4 ]; then
  echo "demo: the 100-period demo run does not reach the experiment's F6 while vibrating (see the line above)" >&2
  exit 4
fi
[ $rc -eq 0 ] || exit $rc
echo "demo: done in $(( $(date +%s) - start )) s; report: $out/compare/report.md (and report.html), QA images: $out/qa/"
