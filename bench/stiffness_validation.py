#!/usr/bin/python3
"""The stiffness validation of docs/study.md "Stiffness": a finished studies/stiffness.toml study.

usage: stiffness_validation.py STUDY_DIR [STUDY_DIR ...] OUT_DIR   (the runs of all folders together)

For each friction and stiffness scale: F6(t), gamma(t) (packing fraction) and the class
fractions (HCP, FCC, surface hexagon, other) of every replica (seed), their mean, and for each
reduced stiffness the comparison with the full-stiffness (scale 1) replicas:
  d(t)      = mean over the reduced replicas - mean over the full replicas, at each vibrating frame
  spread(t) = max - min over the full replicas (two replicas: |r1 - r2|), the chaos of the DEM
  pass      = RMS_t d <= RMS_t spread   (the reduced curve stays within the replicas' spread;
              for two full and three reduced replicas of one distribution E[d^2] = 5/12 E[spread^2])
Writes OUT_DIR/stiffness_series.dat (gnuplot blocks), OUT_DIR/stiffness_table.md and prints the
table. Frames: vibrating frames (stage 0, 1) at equal periods in every run.
"""
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

CLASSES = {"HCP": 2, "FCC": 1, "surface_hexagon": 3, "other": 0}


def load_run(path):
    f = h5py.File(path, "r")
    stage = f["observables/stage/value"][:]
    keep = stage <= 1
    out = {"periods": f["observables/periods/value"][:][keep],
           "F6": f["observables/F6/value"][:][keep],
           "gamma": f["observables/packing_fraction/value"][:][keep]}
    cls = f["particles/all/class/value"][:][keep]
    for name, code in CLASSES.items():
        out[name] = (cls == code).mean(axis=1)
    return out


def main():
    studies, out_dir = sys.argv[1:-1], sys.argv[-1]
    os.makedirs(out_dir, exist_ok=True)
    groups = {}  # (friction, scale) -> list of runs
    seen = set()
    for study in studies:
        plan = json.load(open(os.path.join(study, "study.json")))
        for h, r in plan["runs"].items():
            sim = os.path.join(study, "runs", h, "sim.h5")
            if h in seen or not os.path.exists(sim):
                continue
            seen.add(h)
            key = (float(r["axes"]["material.friction"]), float(r["axes"]["material.stiffness_scale"]))
            groups.setdefault(key, []).append((r["axes"].get("seed", "1"), load_run(sim)))
    metrics = ["F6", "gamma"] + list(CLASSES)
    rows = []
    with open(os.path.join(out_dir, "stiffness_series.dat"), "w") as dat:
        dat.write("# blocks (index i): friction stiffness_scale; columns: periods then, per metric "
                  + " ".join(metrics) + ", mean min max over the replicas\n")
        for (mu, scale) in sorted(groups, key=lambda k: (k[0], -k[1])):
            runs = sorted(groups[(mu, scale)])
            n = min(len(r["periods"]) for _, r in runs)
            dat.write(f"# friction {mu} stiffness_scale {scale} replicas {len(runs)}\n")
            for k in range(n):
                dat.write(f"{runs[0][1]['periods'][k]:g}")
                for m in metrics:
                    v = np.array([r[m][k] for _, r in runs])
                    dat.write(f" {v.mean():.6g} {v.min():.6g} {v.max():.6g}")
                dat.write("\n")
            dat.write("\n\n")
        for mu in sorted({k[0] for k in groups}):
            full = groups.get((mu, 1.0), [])
            if len(full) < 2:
                continue
            n_full = min(len(r["periods"]) for _, r in full)
            for scale in sorted({k[1] for k in groups if k[0] == mu and k[1] != 1.0}, reverse=True):
                red = groups[(mu, scale)]
                n = min(n_full, min(len(r["periods"]) for _, r in red))
                row = {"friction": mu, "scale": scale, "replicas_full": len(full), "replicas_reduced": len(red)}
                ok = True
                for m in metrics:
                    f = np.array([r[m][:n] for _, r in full])
                    g = np.array([r[m][:n] for _, r in red])
                    d = g.mean(axis=0) - f.mean(axis=0)
                    spread = f.max(axis=0) - f.min(axis=0)
                    rms_d, rms_s = float(np.sqrt(np.mean(d[1:] ** 2))), float(np.sqrt(np.mean(spread[1:] ** 2)))
                    row[m] = (rms_d, rms_s, rms_d <= rms_s)
                    ok = ok and rms_d <= rms_s
                row["pass"] = ok
                rows.append(row)
    lines = ["| mu | E scale | replicas (full / reduced) | " + " | ".join(
        f"{m}: RMS d / RMS spread" for m in metrics) + " | within the spread |",
             "|---" * (len(metrics) + 4) + "|"]
    for r in rows:
        cells = [f"{r[m][0]:.4f} / {r[m][1]:.4f}{'' if r[m][2] else ' (no)'}" for m in metrics]
        lines.append(f"| {r['friction']:g} | {r['scale']:g} | {r['replicas_full']} / {r['replicas_reduced']} | "
                     + " | ".join(cells) + f" | {'yes' if r['pass'] else 'no'} |")
    table = "\n".join(lines) + "\n"
    open(os.path.join(out_dir, "stiffness_table.md"), "w").write(table)
    print(table, end="")
    write_figure(out_dir, sorted(groups, key=lambda k: (k[0], -k[1])), metrics)


def write_figure(out_dir, keys, metrics):
    """stiffness_validation.gp (+ .png when gnuplot is there): F6(t) and gamma(t), one panel per
    friction, one colour per stiffness, the band between the replicas' min and max."""
    colours = {1.0: "#000000", 0.01: "#0072B2", 0.001: "#D55E00"}
    frictions = sorted({k[0] for k in keys})
    col = {m: 2 + 3 * i for i, m in enumerate(metrics)}
    gp = ["set terminal pngcairo size 1000,680 enhanced font 'Sans,9'", "set output 'stiffness_validation.png'",
          f"set multiplot layout 2,{len(frictions)}", "set grid", "set key bottom right font ',9'",
          "set style fill transparent solid 0.2 noborder", "set xlabel 'vibration periods'"]
    for metric, ylabel in (("F6", "F_6"), ("gamma", "packing fraction")):
        for mu in frictions:
            gp.append(f"set title 'D30, A = 0.2d, mu = {mu:g}: {ylabel} (band: replicas min-max)'")
            gp.append(f"set ylabel '{ylabel}'")
            parts = []
            for i, (m, scale) in enumerate(keys):
                if m != mu:
                    continue
                c = colours.get(scale, "#009E73")
                j = col[metric]
                parts.append(f"'stiffness_series.dat' index {i} u 1:{j + 1}:{j + 2} w filledcurves lc rgb '{c}' notitle")
                parts.append(f"'' index {i} u 1:{j} w l lw 2 lc rgb '{c}' t 'E = {63 * scale:g} GPa'")
            gp.append("plot " + ", ".join(parts))
    gp.append("unset multiplot")
    open(os.path.join(out_dir, "stiffness_validation.gp"), "w").write("\n".join(gp) + "\n")
    if shutil.which("gnuplot"):
        subprocess.run(["gnuplot", "stiffness_validation.gp"], cwd=out_dir, check=True)


if __name__ == "__main__":
    main()
