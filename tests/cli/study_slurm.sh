#!/usr/bin/env bash
# gx-study run --slurm through a real single-node Slurm (tools/slurm_local.sh: Debian's slurm-wlm
# and munge) on the shipped studies/mini.toml: every job goes through sbatch; one running vibrate
# job is cancelled with scancel after its first checkpoint; the failed study says so in
# `gx-study status`; the rerun resumes that run from its checkpoint (not from zero), and every
# run's sim.h5 equals a local run's bit for bit (same threads).
# Args: BIN_DIR DATA_DIR SCRATCH_DIR
set -u
BIN="$(cd "$1" && pwd)"; SCRATCH="$3"; ROOT="$(pwd)"
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v snakemake >/dev/null || { echo "SKIPPED: snakemake not installed"; exit 77; }
[ "$(id -u)" -eq 0 ] || { echo "SKIPPED: the local Slurm needs root"; exit 77; }
"$ROOT/tools/slurm_local.sh" start || fail "tools/slurm_local.sh start"
command -v sbatch >/dev/null || fail "sbatch missing after tools/slurm_local.sh start"
rm -rf "$SCRATCH"; mkdir -p "$SCRATCH"; cd "$SCRATCH" || exit 1
MINI="$ROOT/studies/mini.toml"

"$BIN/gx-study" run "$MINI" -o local --jobs 2 -q > local.log 2>&1 || { tail -20 local.log; fail "local run exited $?"; }

"$BIN/gx-study" run "$MINI" -o slurm --slurm --jobs 4 > slurm1.log 2>&1 &
study=$!
cleanup() { kill "$study" 2>/dev/null; scancel --name=gx-study 2>/dev/null; true; }
trap cleanup EXIT
# Wait for a vibrate job that has written its first checkpoint and is not near its end (at most
# 200 of 400 periods), find its Slurm job, cancel it.
victim="" job=""
for _ in $(seq 3000); do
  for ck in slurm/runs/*/demsim.h5.ckpt; do
    [ -s "$ck" ] || continue
    victim=$(basename "$(dirname "$ck")")
    p=$(tr '\r' '\n' < "slurm/runs/$victim/vibrate.log" 2>/dev/null | grep -o "periods [0-9]*/400" | tail -n 1 | grep -o "[0-9]*/" | tr -d /)
    [ -n "$p" ] && [ "$p" -le 200 ] || { victim=""; continue; }
    job=$(grep -l "runs/$victim/demsim.json" slurm/slurm/*.log 2>/dev/null | head -n 1 | xargs -r basename | sed 's/\.log$//')
    [ -n "$job" ] && squeue -h -j "$job" -o %T 2>/dev/null | grep -q RUNNING && break 2
    victim="" job=""
  done
  sleep 0.1
done
[ -n "$job" ] || { kill $study; fail "no running vibrate job with a checkpoint was seen"; }
echo "cancelling Slurm job $job (run $victim)"
scancel "$job"
wait $study; rc=$?
[ $rc -ne 0 ] || fail "the study with a cancelled job exited 0"
done_before=$(tr '\r' '\n' < slurm/runs/$victim/vibrate.log | grep "demsim: interrupted" | tail -n 1)
[ -n "$done_before" ] || fail "demsim did not write its checkpoint on the cancel (no 'interrupted' in its log)"
"$BIN/gx-study" status slurm > status1.txt
grep "$victim" status1.txt | grep -q "failed" || { cat status1.txt; fail "status does not show the cancelled run failed"; }
grep "$victim" status1.txt | grep -q "\[checkpoint\]" || { cat status1.txt; fail "no checkpoint kept"; }

"$BIN/gx-study" run "$MINI" -o slurm --slurm --jobs 4 > slurm2.log 2>&1 || { tail -30 slurm2.log; fail "rerun exited $?"; }
grep -q "gx-study: resuming from runs/$victim/demsim.h5.ckpt" slurm/runs/$victim/vibrate.log || fail "the run did not resume"
resumed=$(grep -o "resuming at t = [^,]*, step [0-9]*, [0-9]* periods done" slurm/runs/$victim/vibrate.log)
n=$(echo "$resumed" | grep -o "[0-9]* periods done" | grep -o "^[0-9]*")
[ -n "$n" ] && [ "$n" -gt 0 ] || fail "resumed from zero ($resumed)"
echo "cancelled at '$done_before'; $resumed"
"$BIN/gx-study" status slurm | grep -q "8 runs: 8 done" || fail "status after the rerun"
ls slurm/slurm/*.log > /dev/null 2>&1 || fail "no Slurm job logs: the jobs did not go through sbatch"

/usr/bin/python3 - <<'PY' || fail "Slurm and local results differ"
import h5py, numpy as np, os
runs = sorted(os.listdir("local/runs"))
assert runs == sorted(os.listdir("slurm/runs")) and len(runs) == 8
for h in runs:
    a, b = h5py.File(f"local/runs/{h}/sim.h5", "r"), h5py.File(f"slurm/runs/{h}/sim.h5", "r")
    for ds in ["particles/all/position/value", "particles/all/velocity/value", "particles/all/s6/value",
               "particles/all/phi_voronoi/value", "observables/F6/value", "observables/time/value"
               if "observables/time" in a else "observables/F6/time"]:
        assert np.array_equal(a[ds][()], b[ds][()]), (h, ds)
print("8 runs equal bit for bit")
PY
echo "study_slurm: ok"
