#!/usr/bin/env bash
# Snakemake's --cluster-status for Slurm without accounting (no sacct): prints running, success or
# failed for a job id, from squeue while the job is known to it, else from scontrol (which keeps a
# finished job for MinJobAge seconds). A job Slurm no longer knows ("Invalid job id") is reported
# success: Snakemake then checks its outputs itself and fails the job when they are missing. When
# Slurm does not answer at all (a busy controller), the job is still "running".
id=${1%%;*}
if out=$(squeue -h -j "$id" -o %T 2>&1); then
  state=$(printf '%s\n' "$out" | head -n 1)
else
  state=""
  case "$out" in *"Invalid job id"*) ;; *) echo running; exit 0 ;; esac
fi
if [ -z "$state" ]; then
  if out=$(scontrol show job "$id" 2>&1); then
    state=$(printf '%s\n' "$out" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1)
  else
    case "$out" in *"Invalid job id"*) state="" ;; *) echo running; exit 0 ;; esac
  fi
fi
case "$state" in
  PENDING|CONFIGURING|RUNNING|COMPLETING|SUSPENDED|REQUEUED|RESIZING|SIGNALING|STAGE_OUT) echo running ;;
  COMPLETED|"") echo success ;;
  *) echo failed ;;
esac
