#!/usr/bin/env bash
# Fuzzes the readers with libFuzzer (clang 14 from Debian, ASan + UBSan): dump, xyz, csv, h5, TOML
# protocol, checkpoint (the volume readers need ITK, whose Debian headers accept GCC only).
# Usage: tools/fuzz.sh [SECONDS_PER_TARGET] [TARGET ...]
# (default 60 s, every target). Starts from tests/fuzz/corpus/TARGET (kept as it is; new inputs go
# to ${GX_FUZZ_DIR:-build-fuzz}/corpus/TARGET), prints one line per target (runs, executions per
# second, corpus size, findings) and exits 1 when any target found a crash, leak-free sanitizer
# report, timeout (> 10 s per input) or out-of-memory (> 2 GB); the reproducers are in
# build-fuzz/findings/TARGET/.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GX_FUZZ_DIR:-$here/build-fuzz}
seconds=${1:-60}
shift || true
"$here/tools/install_deps.sh"
missing=()
for p in clang libclang-rt-14-dev libomp-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
mkdir -p "$build"
CC=clang CXX=clang++ cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGX_FUZZ=ON \
  -DGX_BUILD_TESTS=OFF -DGX_BUILD_BENCH=OFF -DGX_WITH_SEGMENTATION=OFF > "$build/cmake.log"
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(dump xyz csv h5 toml checkpoint)
cmake --build "$build" -j2 --target $(printf 'fuzz_%s ' "${targets[@]}") > "$build/build.log"
export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
found=0
printf '%-12s %8s %10s %8s %s\n' target runs exec/s corpus findings
for t in "${targets[@]}"; do
  work="$build/corpus/$t" findings="$build/findings/$t"
  mkdir -p "$work" "$findings"
  log="$build/fuzz_$t.log"
  (cd "$findings" && "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
     -print_final_stats=1 "$work" "$here/tests/fuzz/corpus/$t" > "$log" 2>&1) || true
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  n=$(ls "$findings" | wc -l)
  printf '%-12s %8s %10s %8s %s\n' "$t" "$runs" "$rate" "$(ls "$work" | wc -l)" "$n"
  [ "$n" -eq 0 ] || { found=1; grep -m3 -E "ERROR|SUMMARY|deadly|timeout|out-of-memory" "$log" | sed 's/^/    /'; }
done
exit $found
