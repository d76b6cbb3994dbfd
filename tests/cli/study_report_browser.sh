#!/usr/bin/env bash
# The study report as a user sees it: index.html of a small study opened in headless Chromium
# (Debian's chromium) over HTTP; every image loads and the page logs nothing to the console. A
# broken page (a missing image, a script error) is seen as broken, so the check can fail.
# Args: BIN_DIR DATA_DIR SCRATCH_DIR
set -u
BIN="$(cd "$1" && pwd)"; SCRATCH="$3"; ROOT="$(pwd)"
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v snakemake >/dev/null || { echo "SKIPPED: snakemake not installed"; exit 77; }
command -v chromium >/dev/null || { echo "SKIPPED: chromium not installed (Debian package chromium)"; exit 77; }
. "$ROOT/tests/cli/lib/browser_check.sh"
rm -rf "$SCRATCH"; mkdir -p "$SCRATCH"; cd "$SCRATCH" || exit 1
cat > tiny.toml <<'TOML'
[study]
name = "tiny"
[base]
particles.count = 120
container.diameter = 0.012
material.stiffness_scale = 0.001
vibration.periods = 40
output.every_periods = 10
[axes]
vibration.amplitude_d = [0.1, 0.2]
material.friction = [0.0, 0.5]
TOML
"$BIN/gx-study" run tiny.toml -o s --jobs 2 -q > run.log 2>&1 || { tail -20 run.log; fail "gx-study run exited $?"; }
n=$(grep -c '<img ' s/report/index.html)
[ "$n" -ge 11 ] || fail "index.html shows $n images"
out=$(browser_check s/report index.html)
echo "$out"
echo "$out" | grep -q "images $n/$n" || fail "not every image loaded: $out"
echo "$out" | grep -q CONSOLE && fail "console messages: $out"
# The control: a page with a missing image and a script error.
printf '<html><body><img src="missing.png"><script>undefined_function();</script></body></html>' > s/report/broken.html
out=$(browser_check s/report broken.html)
echo "$out" | grep -q "images 0/1" || fail "the broken image was not seen: $out"
echo "$out" | grep -q "CONSOLE" || fail "the script error was not seen: $out"
echo "study_report_browser: ok"
