#!/usr/bin/env bash
# Benchmark of the design card: `compare` on a 200-frame, 5000-particle trajectory, metrics not
# precomputed, figures included, on 2 cores (target: under 30 s).
# Usage: bench/compare_perf.sh BIN_DIR [SCRATCH_DIR] [THREADS]
# The trajectory is the synthetic jittered-FCC one of `compare --make-synthetic` (gx/cmp/synthetic.hpp);
# the experiment is frame 120's noise level drawn with independent noise.
set -eu
BIN=${1:?usage: compare_perf.sh BIN_DIR [SCRATCH_DIR] [THREADS]}
S=${2:-/tmp/gx_compare_perf}
T=${3:-2}
mkdir -p "$S"
C="$BIN/compare"
if [ ! -s "$S/sim200.h5" ]; then
  "$C" --make-synthetic "$S/sim200.h5" --frames 200 --particles 5000 --seed 1
fi
"$C" --make-synthetic "$S/exp.h5" --frames 200 --particles 5000 --seed 1 --synthetic-exp 120
# Pin to T cores where taskset exists, so that "2 cores" means 2 cores.
PIN=""
if command -v taskset > /dev/null; then PIN="taskset -c 0-$((T - 1))"; fi
start=$(date +%s.%N)
$PIN "$C" --exp "$S/exp.h5" --sim "$S/sim200.h5" -o "$S/out" --threads "$T" > "$S/summary.txt"
end=$(date +%s.%N)
cat "$S/summary.txt"
echo "compare_perf: 200 frames x 5000 particles, $T threads, figures on: $(awk "BEGIN{print $end - $start}") s wall"
