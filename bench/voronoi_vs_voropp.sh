#!/usr/bin/env bash
# Voronoi cell volumes: granxtal (gx::ana::VoronoiCells) against voro++'s command-line tool
# (Debian package voro++) on the same random dense packings (d = 1, phi ~ 0.6, non-periodic box).
# Checks that the volumes agree (voro++ prints 6 significant digits, so the bound is 1e-5
# relative) and prints the time ratio, end to end (read text, compute, write text) for both.
#
# usage: bench/voronoi_vs_voropp.sh [BUILD_DIR] [N ...]     (defaults: build, 10000 100000)
# Our side runs with OMP_NUM_THREADS=1 and OMP_NUM_THREADS=$THREADS (default 2; voro++ is single
# threaded). Wall times on a shared machine are noisy: the user CPU times are printed too.
set -euo pipefail
build=${1:-build}
shift || true
sizes=${*:-10000 100000}
threads=${THREADS:-2}
exe="$build/bench/bench_voronoi"
[[ -x "$exe" ]] || { echo "voronoi_vs_voropp: $exe not built (cmake --build $build --target bench_voronoi)" >&2; exit 2; }
command -v voro++ > /dev/null || { echo "voronoi_vs_voropp: voro++ not installed (apt-get install -y voro++)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
printf "%8s %10s %10s %10s %8s %8s %10s %10s %12s\n" N voro++_s ours1_s "ours${threads}_s" ratio1 "ratio${threads}" rss_v++_kB rss_ours_kB max_rel_diff
for n in $sizes; do
  box=$("$exe" --write-points "$n" 1 "$tmp/p.txt")
  /usr/bin/time -f "%e %M %U" -o "$tmp/tv" voro++ -o -c "%i %v" $box "$tmp/p.txt"
  OMP_NUM_THREADS=1 /usr/bin/time -f "%e %M %U" -o "$tmp/t1" "$exe" --volumes "$tmp/p.txt" "$tmp/ours.txt" $box 2> "$tmp/log1"
  OMP_NUM_THREADS=$threads /usr/bin/time -f "%e %M %U" -o "$tmp/tn" "$exe" --volumes "$tmp/p.txt" "$tmp/ours.txt" $box 2> "$tmp/logn"
  read -r tv rv uv < "$tmp/tv"
  read -r t1 r1 u1 < "$tmp/t1"
  read -r tn rn un < "$tmp/tn"
  diff=$(/usr/bin/python3 - "$tmp/p.txt.vol" "$tmp/ours.txt" <<'PY'
import sys
import numpy as np
a = np.loadtxt(sys.argv[1]); b = np.loadtxt(sys.argv[2])
a = a[np.argsort(a[:, 0])]; b = b[np.argsort(b[:, 0])]
if a.shape != b.shape or not np.array_equal(a[:, 0], b[:, 0]):
    print("mismatch"); sys.exit(0)
print("%.3e" % np.max(np.abs(a[:, 1] - b[:, 1]) / a[:, 1]))
PY
)
  ratio1=$(/usr/bin/python3 -c "print('%.2f' % ($tv / max($t1, 1e-3)))")
  ration=$(/usr/bin/python3 -c "print('%.2f' % ($tv / max($tn, 1e-3)))")
  printf "%8s %10s %10s %10s %8s %8s %10s %10s %12s\n" "$n" "$tv" "$t1" "$tn" "$ratio1" "$ration" "$rv" "$rn" "$diff"
  echo "  user CPU s: voro++ $uv, ours 1 thread $u1 (ratio $(/usr/bin/python3 -c "print('%.2f' % ($uv / max($u1, 1e-3)))")), ours $threads threads $un"
  echo "  ours (1 thread): $(cat "$tmp/log1")"
  echo "  ours ($threads threads): $(cat "$tmp/logn")"
  if [[ "$diff" == mismatch ]] || ! /usr/bin/python3 -c "import sys; sys.exit(0 if float('$diff') <= 1e-5 else 1)"; then
    echo "voronoi_vs_voropp: volumes differ for N=$n (max relative difference $diff > 1e-5)" >&2
    status=4
  fi
done
exit $status
