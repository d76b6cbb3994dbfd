#!/usr/bin/python3
"""Per-job times of a finished gx-study folder, and what they project for a cluster.

usage: study_timings.py STUDY_DIR [--cores N]

Reads every bed's settle.log and run's vibrate.log (demsim's own `elapsed` of its last attempt,
plus earlier attempts when a job was resumed), and the frame analyses' count. Prints a table by
label, the core-seconds in total, and for a Slurm cluster of N free cores (default: one per run)
the critical path: the longest bed, the longest run of that bed, and its frames analysed in one
job at the measured per-frame time, as `gx-study run --slurm` submits them (docs/study.md).
"""
import json, re, sys
from pathlib import Path

ELAPSED = re.compile(r"elapsed (\d+) s")


def job_seconds(log):
    """Sum over the attempts in LOG (run_or_resume.sh appends one per attempt) of the last
    `elapsed` each attempt printed."""
    total, last = 0, None
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith(("gx-study: starting", "gx-study: resuming")):  # an attempt begins
            if last is not None:
                total += last
            last = None
        m = ELAPSED.search(line)
        if m:
            last = int(m.group(1))
    return total + (last or 0)


def main():
    d = Path(sys.argv[1])
    cores = int(sys.argv[sys.argv.index("--cores") + 1]) if "--cores" in sys.argv else 0
    plan = json.loads((d / "study.json").read_text())
    beds = {b: job_seconds(d / "beds" / b / "settle.log") for b in plan["beds"] if (d / "beds" / b / "settle.log").exists()}
    runs = {}
    for r, info in plan["runs"].items():
        log = d / "runs" / r / "vibrate.log"
        if log.exists():
            runs[r] = (job_seconds(log), info)
    print(f"{'hash':12s} {'seconds':>8s}  label")
    for b, s in sorted(beds.items(), key=lambda x: -x[1]):
        print(f"{b:12s} {s:8d}  bed")
    for r, (s, info) in sorted(runs.items(), key=lambda x: -x[1][0]):
        print(f"{r:12s} {s:8d}  {info.get('label', '')}")
    core_s = sum(beds.values()) + sum(s * plan["runs"][r].get("threads", 1) for r, (s, _) in runs.items())
    print(f"beds {len(beds)}: {sum(beds.values())} s; runs {len(runs)}: {sum(s for s, _ in runs.values())} s; "
          f"core-seconds (threads counted) {core_s}")
    if runs and beds:
        worst = max(runs, key=lambda r: runs[r][0])
        bed = plan["runs"][worst]["bed"]
        per_frame = float(sys.argv[sys.argv.index("--frame-s") + 1]) if "--frame-s" in sys.argv else 0.3
        frames = json.loads((d / "runs" / worst / "demsim.json").read_text()).get("frames", 0)
        path = beds.get(bed, 0) + runs[worst][0] + frames * per_frame
        n = cores or len(runs)
        waves = -(-len(runs) // n)
        print(f"cluster with {n} free cores: critical path bed {beds.get(bed, 0)} s + run {runs[worst][0]} s + "
              f"{frames} frames x {per_frame} s = {path / 60:.1f} min" + (f" (x about {waves} waves of runs)" if waves > 1 else ""))


if __name__ == "__main__":
    main()
