#!/usr/bin/env bash
# Benchmark of issue "compare you can trust": compare with 3 experiments x 4 simulations, each
# simulation 200 frames x 5000 particles, metrics not precomputed on the experiments (stored in the
# synthetic trajectories), permutation tests, best fits, all pair figures and the Fig. 9 layouts,
# on 2 cores (target: under 2 minutes, whole process).
# Usage: bench/compare_multi_perf.sh BIN_DIR [SCRATCH_DIR] [THREADS]
# (GX_BENCH_FRAMES and GX_BENCH_PARTICLES shrink it for a quick try; defaults 200 and 5000.)
# Data: the synthetic jittered-FCC trajectories of `compare --make-synthetic` (gx/cmp/synthetic.hpp),
# seeds 1-4; the experiments are frames 60, 120 and 160's noise levels of seed 1, independent noise.
set -eu
BIN=${1:?usage: compare_multi_perf.sh BIN_DIR [SCRATCH_DIR] [THREADS]}
S=${2:-/tmp/gx_compare_multi_perf}
T=${3:-2}
F=${GX_BENCH_FRAMES:-200}
N=${GX_BENCH_PARTICLES:-5000}
mkdir -p "$S"
C="$BIN/compare"
for s in 1 2 3 4; do
  [ -s "$S/sim$s.h5" ] || "$C" --make-synthetic "$S/sim$s.h5" --frames "$F" --particles "$N" --seed $s 2> /dev/null
done
ks=$(awk -v f="$F" 'BEGIN{print int(0.3 * f), int(0.6 * f), int(0.8 * f)}')
for k in $ks; do
  [ -s "$S/exp$k.h5" ] || "$C" --make-synthetic "$S/exp$k.h5" --frames "$F" --particles "$N" --seed 1 --synthetic-exp $k 2> /dev/null
done
PIN=""
if command -v taskset > /dev/null; then PIN="taskset -c 0-$((T - 1))"; fi
rm -rf "$S/out"
start=$(date +%s.%N)
set -- $ks
$PIN "$C" --exp "$S/exp$1.h5" --exp "$S/exp$2.h5" --exp "$S/exp$3.h5" --sim "$S/sim*.h5" -o "$S/out" --threads "$T" \
  > "$S/summary.txt" 2> "$S/stderr.txt"
end=$(date +%s.%N)
cat "$S/summary.txt"
echo "compare_multi_perf: 3 experiments x 4 simulations x $F frames x $N particles, $T threads, figures on: $(awk "BEGIN{print $end - $start}") s wall"
