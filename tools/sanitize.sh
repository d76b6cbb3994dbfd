#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: a separate build
# (${GX_SANITIZE_DIR:-build-asan}, RelWithDebInfo, -DGX_SANITIZE=ON; the docs test runs the benchmarks too), then ctest.
# Any ASan/UBSan report fails the test that triggered it (halt_on_error, exit code 1 via
# -fno-sanitize-recover). Takes about twice the normal build and 3-5x the normal test time.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GX_SANITIZE_DIR:-$here/build-asan}
"$here/tools/install_deps.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGX_SANITIZE=ON -DGX_BUILD_BENCH=ON
cmake --build "$build" -j2
# Leak checking is off: HDF5 and libgomp keep global state until exit (not a defect of ours).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:halt_on_error=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The coverage study (Coverage.*) with 20 repeats: its memory, not its statistics (checked in CI).
export GX_COVERAGE_REPEATS=${GX_COVERAGE_REPEATS:-20}
ctest --test-dir "$build" --output-on-failure -j2 --timeout 1800 "$@"
