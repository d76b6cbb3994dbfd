#!/usr/bin/env bash
# Interleaved speed pairs, demsim against LIGGGHTS: each pair runs one bench_demsim case and then
# the same case in LIGGGHTS (bench/liggghts_bench.sh), back to back. A slow drift of the machine
# then shows in both runs of a pair, and the pair's ratio is less affected by it than a ratio of
# two separate batches. Prints one line per pair and then the median and range of the ratios.
# Usage: bench/dem_pairs_vs_liggghts.sh BUILD_DIR BED.h5 [PAIRS] [THREADS] [MU] [CASES]
#   CASES: which stiffnesses, "0 1" by default (0: 63 MPa, dt 6.25e-6 s; 1: 63 GPa, dt 2e-7 s).
#   THREADS: demsim threads = LIGGGHTS MPI ranks (default 1); MU: 0 or 0.5 (default 0.5).
# Needs Debian's liggghts (as root: OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1).
set -eu
[ $# -ge 2 ] || { echo "usage: $0 BUILD_DIR BED.h5 [PAIRS] [THREADS] [MU] [CASES]" >&2; exit 2; }
B="$(realpath "$1")"; BED="$(realpath "$2")"; PAIRS="${3:-5}"; NT="${4:-1}"; MU="${5:-0.5}"; CASES="${6:-0 1}"
[ -x "$B/bench/bench_demsim" ] || { echo "$0: $B/bench/bench_demsim: not built" >&2; exit 3; }
[ -f "$BED" ] || { echo "$0: $BED: no such file" >&2; exit 3; }
case "$MU" in 0) MU10=0 ;; 0.5) MU10=5 ;; *) echo "$0: MU must be 0 or 0.5" >&2; exit 2 ;; esac
HERE="$(cd "$(dirname "$0")" && pwd)"
WORK="$(mktemp -d)"; trap 'rm -rf "$WORK"' EXIT
echo "pairs: $PAIRS, threads/ranks: $NT, mu: $MU, bed: $BED, start $(date -u +%FT%TZ)"
for r in $(seq 1 "$PAIRS"); do
  for stiff in $CASES; do
    if [ "$stiff" = 1 ]; then steps=10000; else steps=5000; fi
    d=$(GX_DEMSIM_BENCH_INITIAL="$BED" "$B/bench/bench_demsim" \
          --benchmark_filter="threads:$NT/stiff:$stiff/mu10:$MU10/" 2>&1 |
        grep -o "particle_steps_per_s=[0-9.]*M" | head -1 | grep -o "[0-9.]*")
    l=$("$HERE/liggghts_bench.sh" "$BED" "$stiff" "$MU" "$NT" "$steps" "$WORK/l_$stiff" | tail -1 |
        grep -o "[0-9.e+]* wall" | cut -d' ' -f1)
    [ -n "$d" ] && [ -n "$l" ] || { echo "$0: pair $r stiff $stiff: a run gave no rate" >&2; exit 1; }
    echo "pair $r stiff $stiff demsim ${d}e6 liggghts $l ratio $(/usr/bin/python3 -c "print('%.3f' % ($d * 1e6 / $l))")"
  done
done | tee "$WORK/pairs.txt"
/usr/bin/python3 - "$WORK/pairs.txt" <<'PY'
import sys, statistics
rows = [l.split() for l in open(sys.argv[1]) if l.startswith("pair")]
for s in sorted({r[3] for r in rows}):
    q = sorted(float(r[-1]) for r in rows if r[3] == s)
    print("stiff %s: median ratio %.3f, range %.3f-%.3f over %d pairs" % (s, statistics.median(q), q[0], q[-1], len(q)))
PY
echo "end $(date -u +%FT%TZ)"
