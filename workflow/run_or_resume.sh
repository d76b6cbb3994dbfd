#!/usr/bin/env bash
# One demsim job of the study workflow: continues from the checkpoint when an earlier attempt was
# interrupted (scancel, Ctrl-C, a lost node), else starts the run. demsim writes OUTPUT's frames
# into OUTPUT.partial.h5, renamed to OUTPUT only when the run is complete: Snakemake deletes the
# declared output of a failed job, and the resumed run needs the frames written before the
# interruption. The checkpoint is removed once the run is complete. LOG is not a Snakemake log
# (Snakemake would delete it before the next attempt): every attempt appends to it, so that it
# shows where a run was interrupted and where it resumed (gx-study status reads it).
#   run_or_resume.sh BIN CHECKPOINT OUTPUT JSON LOG PROTOCOL [demsim run options...]
set -uo pipefail
bin=$1 ckpt=$2 out=$3 json=$4 log=$5 protocol=$6
shift 6
work="${out%.h5}.partial.h5"
if [ -s "$ckpt" ]; then
  echo "gx-study: resuming from $ckpt ($(date -u +%FT%TZ), $(hostname))" >> "$log"
  "$bin/demsim" resume "$ckpt" --json "$json" 2>> "$log"
else
  rm -f "$work"
  echo "gx-study: starting ($(date -u +%FT%TZ), $(hostname))" >> "$log"
  "$bin/demsim" run "$protocol" "$@" -o "$work" --checkpoint "$ckpt" --json "$json" 2>> "$log"
fi
rc=$?
# A checkpoint demsim refuses (exit 3: damaged) would fail every later attempt: set it aside, so
# that the next attempt starts the run again.
if [ "$rc" -eq 3 ] && [ -s "$ckpt" ] && grep -q "gx-study: resuming from" "$log" && tail -n 3 "$log" | grep -q "$ckpt"; then
  mv -f "$ckpt" "$ckpt.refused"
  echo "gx-study: $ckpt refused by demsim; set aside as $ckpt.refused" >> "$log"
fi
if [ "$rc" -eq 0 ]; then
  mv -f "$work" "$out" && rm -f "$ckpt" || rc=1
fi
exit "$rc"
