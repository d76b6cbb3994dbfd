#!/usr/bin/env bash
# Fuzzes every reader, with ASan + UBSan:
#   libFuzzer (clang 14): dump, xyz, csv, h5, TOML protocol, checkpoint (gx::io, gx::sim);
#   AFL++ (afl-g++, Debian 4.04c): volume_tif, volume_mha, volume_nrrd (gx::seg; Debian's ITK
#   headers accept GCC only, so these cannot be built for libFuzzer).
# Usage: tools/fuzz.sh [SECONDS_PER_TARGET] [TARGET ...]
# (default 60 s, every target). Starts from tests/fuzz/corpus/TARGET (kept as it is; new inputs go
# to ${GX_FUZZ_DIR:-build-fuzz}/corpus/TARGET), prints one line per target (runs, executions per
# second, corpus size, findings of this run) and exits 1 when any target found a crash, sanitizer report,
# timeout (> 10 s per input) or out-of-memory (> 2 GB); the reproducers are in
# build-fuzz/findings/TARGET/ (libFuzzer) or build-fuzz-afl/out/TARGET/default/{crashes,hangs}/.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GX_FUZZ_DIR:-$here/build-fuzz}
build_afl=${GX_FUZZ_AFL_DIR:-$here/build-fuzz-afl}
seconds=${1:-60}
shift || true
libfuzzer_targets=(dump xyz csv h5 toml checkpoint)
afl_targets=(volume_tif volume_mha volume_nrrd)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${libfuzzer_targets[@]}" "${afl_targets[@]}")
want_lf=() want_afl=()
for t in "${targets[@]}"; do
  case " ${afl_targets[*]} " in *" $t "*) want_afl+=("$t") ;; *)
    case " ${libfuzzer_targets[*]} " in *" $t "*) want_lf+=("$t") ;; *) echo "fuzz.sh: no target $t" >&2; exit 2 ;; esac ;;
  esac
done

"$here/tools/install_deps.sh"
missing=()
for p in clang libclang-rt-14-dev libomp-14-dev afl++; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

found=0
report() {  # target runs rate corpus findings log
  printf '%-12s %10s %8s %8s %s\n' "$1" "$2" "$3" "$4" "$5"
  [ "$5" -eq 0 ] || { found=1; grep -m3 -E "ERROR|SUMMARY|deadly|timeout|out-of-memory" "$6" | sed 's/^/    /' || true; }
}
printf '%-12s %10s %8s %8s %s\n' target runs exec/s corpus findings

if [ ${#want_lf[@]} -gt 0 ]; then
  mkdir -p "$build"
  CC=clang CXX=clang++ cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGX_FUZZ=ON \
    -DGX_FUZZ_ENGINE=libfuzzer -DGX_BUILD_TESTS=OFF -DGX_BUILD_BENCH=OFF -DGX_WITH_SEGMENTATION=OFF > "$build/cmake.log"
  cmake --build "$build" -j2 --target $(printf 'fuzz_%s ' "${want_lf[@]}") > "$build/build.log"
  export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  for t in "${want_lf[@]}"; do
    work="$build/corpus/$t" findings="$build/findings/$t" log="$build/fuzz_$t.log"
    mkdir -p "$work" "$findings"
    marker="$build/.start_$t"; touch "$marker"  # findings of this run only (older ones are kept)
    (cd "$findings" && "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -print_final_stats=1 "$work" "$here/tests/fuzz/corpus/$t" > "$log" 2>&1) || true
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    report "$t" "$runs" "$rate" "$(ls "$work" | wc -l)" "$(find "$findings" -type f -newer "$marker" | wc -l)" "$log"
  done
fi

if [ ${#want_afl[@]} -gt 0 ]; then
  mkdir -p "$build_afl/out"
  export AFL_QUIET=1
  CC=afl-gcc CXX=afl-g++ cmake -S "$here" -B "$build_afl" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGX_FUZZ=ON \
    -DGX_FUZZ_ENGINE=afl -DGX_BUILD_TESTS=OFF -DGX_BUILD_BENCH=OFF > "$build_afl/cmake.log"
  cmake --build "$build_afl" -j2 --target $(printf 'fuzz_%s ' "${want_afl[@]}") > "$build_afl/build.log"
  # afl-fuzz needs abort_on_error to see ASan's reports; 2 GB caps allocations as libFuzzer's -rss_limit_mb.
  # malloc_context_size=0: no stack unwinding per allocation (5x faster here: the readers start ITK,
  # whose factories allocate much); a report still gives the faulting stack.
  export ASAN_OPTIONS=abort_on_error=1:symbolize=0:detect_leaks=0:allocator_may_return_null=0:max_allocation_size_mb=2048:hard_rss_limit_mb=2048:malloc_context_size=0
  export UBSAN_OPTIONS=halt_on_error=1:abort_on_error=1 AFL_SKIP_CPUFREQ=1 AFL_NO_UI=1 AFL_NO_AFFINITY=1
  export AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1
  for t in "${want_afl[@]}"; do
    out="$build_afl/out/$t" log="$build_afl/fuzz_$t.log"
    # A second run continues from the first one's queue (-i -).
    seeds="$here/tests/fuzz/corpus/$t"; [ -d "$out/default/queue" ] && seeds=-
    marker="$build_afl/.start_$t"; touch "$marker"
    (cd "$build_afl" && afl-fuzz -i "$seeds" -o "$out" -m none -t 10000 -V "$seconds" -- "$build_afl/fuzz/fuzz_$t" > "$log" 2>&1) || true
    stats="$out/default/fuzzer_stats"
    get() { grep -E "^$1 *:" "$stats" 2> /dev/null | sed 's/.*: *//' | cut -d. -f1 || echo 0; }
    n=$(find "$out/default/crashes" "$out/default/hangs" -type f -name 'id*' -newer "$marker" 2> /dev/null | wc -l)
    [ -f "$stats" ] || { echo "    afl-fuzz did not start: $(tail -3 "$log")"; found=1; continue; }
    report "$t" "$(get execs_done)" "$(get execs_per_sec)" "$(get corpus_count)" "$n" "$log"
  done
fi
exit $found
