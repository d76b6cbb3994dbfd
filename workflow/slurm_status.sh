#!/usr/bin/env bash
# Snakemake's --cluster-status for Slurm without accounting (no sacct): prints running, success or
# failed for a job id, from squeue while the job is known to it, else from scontrol (which keeps a
# finished job for MinJobAge seconds). A job Slurm no longer knows is reported failed only when its
# outputs are missing; Snakemake checks them itself, so "success" is the safe answer there.
id=$1
state=$(squeue -h -j "$id" -o %T 2>/dev/null | head -n 1)
if [ -z "$state" ]; then
  state=$(scontrol show job "$id" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1)
fi
case "$state" in
  PENDING|CONFIGURING|RUNNING|COMPLETING|SUSPENDED|REQUEUED|RESIZING|SIGNALING|STAGE_OUT) echo running ;;
  COMPLETED|"") echo success ;;
  *) echo failed ;;
esac
