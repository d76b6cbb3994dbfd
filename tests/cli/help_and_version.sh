#!/usr/bin/env bash
# Every tool prints its help on stdout and exits 0 for --help (also for a subcommand's --help);
# an unknown option is a usage error (exit 2) with a one-line message on stderr.
# Args: BIN_DIR DATA_DIR SCRATCH_DIR
set -u
bin=$1
fail=0
check_help() {  # tool args... : expects exit 0 and a "Usage" / "Options" text on stdout
  local out rc
  out=$("$bin/$1" "${@:2}" 2>/dev/null); rc=$?
  if [ $rc -ne 0 ] || ! grep -qi "options" <<<"$out"; then
    echo "FAIL: $* -> exit $rc, $(wc -l <<<"$out") lines of help"; fail=1
  fi
}
for tool in analyze compare demsim gx-convert xct2centroids xct-synth; do
  check_help "$tool" --help
  err=$("$bin/$tool" --no-such-option 2>&1 >/dev/null); rc=$?
  if [ $rc -ne 2 ] || [ "$(wc -l <<<"$err")" -ne 1 ]; then echo "FAIL: $tool --no-such-option -> exit $rc: $err"; fail=1; fi
done
check_help demsim run --help
check_help demsim export-liggghts --help
check_help xct2centroids merge --help
[ $fail -eq 0 ] && echo "help_and_version: ok"
exit $fail
