#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs the whole ctest suite.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/tools/install_deps.sh"
"$here/tools/build.sh"
ctest --test-dir "${GX_BUILD_DIR:-$here/build}" --output-on-failure -j2 --timeout 600
