#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs the whole ctest suite.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/tools/install_deps.sh"
"$here/tools/build.sh"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
ctest --test-dir "${GX_BUILD_DIR:-$here/build}" --output-on-failure -j2 --timeout 600 2>&1 | tee "$log"
# A skipped test proves nothing: every tool the suite needs is installed above, so a skip is a failure.
if grep -q -E '\((Skipped|Not Run|Disabled)\)' "$log"; then
  echo "test.sh: FAILED: ctest skipped tests (a test's tool is missing):" >&2
  grep -E '\((Skipped|Not Run|Disabled)\)' "$log" >&2
  exit 1
fi
