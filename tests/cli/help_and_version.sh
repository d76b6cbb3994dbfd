#!/usr/bin/env bash
# One command-line language across the six tools (README, "Common options"):
#  - --help prints on stdout, exits 0 and shows an example command line (also for subcommands);
#  - --version prints "TOOL (granxtal) VERSION" on stdout and exits 0;
#  - -q/--quiet, -v/--verbose and -o/--output exist in every tool; --threads N in every tool that
#    runs threads; --json FILE and --csv FILE mean a summary JSON and a per-particle CSV wherever
#    they exist; --unit is the one spelling of the length unit;
#  - the old spellings still parse (compare --out, --length-unit) but are not shown by --help;
#  - an unknown option is a usage error (exit 2) with a one-line message on stderr.
# Args: BIN_DIR DATA_DIR SCRATCH_DIR
set -u
bin=$1
fail=0
bad() { echo "FAIL: $*"; fail=1; }
help_of() { "$bin/$1" "${@:2}" --help 2>/dev/null; }
check_help() {  # tool [subcommand]: exit 0, options and an example on stdout
  local out rc
  out=$(help_of "$@"); rc=$?
  [ $rc -eq 0 ] && grep -qi "options" <<<"$out" && grep -q "^Example:" <<<"$out" ||
    bad "$* --help -> exit $rc, $(wc -l <<<"$out") lines, example: $(grep -c '^Example:' <<<"$out")"
}
has_opt() {  # tool "help args" option...
  local tool=$1 sub=$2; shift 2
  local out; out=$(help_of "$tool" $sub)
  for o in "$@"; do grep -q -E -- "(^|[ ,])$o([ ,=]|$)" <<<"$out" || bad "$tool $sub --help does not show $o"; done
}
for tool in analyze compare demsim gx-convert xct2centroids xct-synth; do
  check_help "$tool"
  v=$("$bin/$tool" --version 2>/dev/null); rc=$?
  [ $rc -eq 0 ] && grep -q -E "^$tool \(granxtal\) [0-9]+\.[0-9]+\.[0-9]+$" <<<"$v" || bad "$tool --version -> exit $rc: $v"
  has_opt "$tool" "" -q --quiet -v --verbose
  err=$("$bin/$tool" --no-such-option 2>&1 >/dev/null); rc=$?
  if [ $rc -ne 2 ] || [ "$(wc -l <<<"$err")" -ne 1 ]; then bad "$tool --no-such-option -> exit $rc: $err"; fi
done
check_help demsim run
check_help demsim resume
check_help demsim export-liggghts
check_help xct2centroids merge
has_opt analyze "" -o --output --threads --json --csv --unit
has_opt compare "" -o --output --threads --json --unit
has_opt gx-convert "" -o --output --unit
has_opt xct2centroids "" -o --output --threads --json --csv --unit
has_opt xct-synth "" -o --output --threads --csv
has_opt demsim run -o --output --threads --json
has_opt demsim export-liggghts -o --output --threads
# Old spellings: hidden, still accepted (a usage error names no unknown option).
for old in --out --length-unit; do
  help_of compare | grep -q -E -- "(^|[ ,])$old([ ,=]|$)" && bad "compare --help still shows $old"
done
err=$("$bin/compare" --exp /nonexistent.h5 --sim /nonexistent.h5 --out /tmp/gx_none --length-unit mm 2>&1); rc=$?
[ $rc -eq 3 ] || bad "compare with --out/--length-unit -> exit $rc: $err (want 3: the missing input)"
[ $fail -eq 0 ] && echo "help_and_version: every tool speaks the common options"
exit $fail
