#!/usr/bin/env bash
# Issue 3 validation: the F6 rise of the D30 bed under vibration, demsim vs LIGGGHTS 3.8 on the same
# protocol and from the same settled packing; plus the settled packing fraction of each engine.
#
# Usage: bench/f6_rise_vs_liggghts.sh BIN_DIR SCRATCH [PERIODS]
#   BIN_DIR  holds demsim, analyze, gx-convert;  SCRATCH  work folder (re-runs skip finished stages)
#   PERIODS  vibration periods (default 300);  env: MU (0), EVERY (output every N periods, 10),
#            AMP (vibration.amplitude, 0.00023), LID (lid.enabled, false: see below), STAGES (default "lsettle dsettle lvib dvib drep dalt table")
# Protocol: Table 1 D30 (5000 spheres, d 2.3 mm, e 0.6, nu 0.2, A 0.1 d, f 50 Hz, lid 3 Pa), E scaled to
# 63 MPa (stiffness_scale 1e-3, dt 6.25e-6 s = 3200 steps/period), relaxation 0.01 s.
# The lid is off by default: LIGGGHTS has no free rigid plate and the exported deck's servo lid
# (fix mesh/surface/stress/servo, no inertia, vel_max 4 A 2 pi f) presses the bed down far more than
# demsim's free 3 Pa lid and freezes it (F6 stalls; measured 2026-12-14). LID=true runs that protocol.
# Stages:
#   lsettle  LIGGGHTS: the exported deck with 0 periods (insertion + settling)  -> lg_settle/dump.initial
#   dsettle  demsim: insertion + settling, 0 periods                           -> dem_settle.h5 (frame 0)
#   lvib     LIGGGHTS: the exported deck for PERIODS, its insertion/settling replaced by read_data of
#            lg_settle/dump.initial (positions and velocities)                  -> lg_vib/dump.vib.*
#   dvib     demsim run --initial lg_settle/dump.initial                        -> dem_vib.h5
#   drep     demsim from the same packing with every position displaced by a random 1e-8 m (chaos:
#            the run-to-run spread of two trajectories from the "same" state) -> dem_rep.h5
#   dalt     demsim from its own settled packing (dsettle: another insertion)   -> dem_alt.h5
#   table    analyze every frame of each run; prints period, F6 and F6_cw/bw/core per run
# Cost at 300 periods (1 thread, measured 2026-12-14): LIGGGHTS ~4.1e6 particle-steps per CPU-s, ~20 CPU-min
# for lvib and ~3 for lsettle; demsim ~1.1e7, ~7 CPU-min per vibration run, ~5 for dsettle.
# Every engine runs on one thread / one rank. As root, Open MPI may need
# OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 (set here).
set -eu
BIN="$(realpath "$1")"; mkdir -p "$2"; W="$(realpath "$2")"; P="${3:-300}"
MU="${MU:-0}"; EVERY="${EVERY:-10}"; AMP="${AMP:-0.00023}"; LID="${LID:-false}"
STAGES="${STAGES:-lsettle dsettle lvib dvib drep dalt table}"
PY=/usr/bin/python3
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
CFG=(--preset D30 --set material.stiffness_scale=0.001 --set time.dt=6.25e-6 --set "material.friction=$MU"
     --set "vibration.amplitude=$AMP" --set relax.max_time=0.01 --set threads=1 --set "lid.enabled=$LID")
VIB=(--set "vibration.periods=$P" --set "output.every_periods=$EVERY")
has() { [[ " $STAGES " == *" $1 "* ]]; }
log() { echo "f6_rise: $*" >&2; }

if has lsettle && [ ! -s "$W/lg_settle/dump.initial" ]; then
  log "LIGGGHTS settling (exported deck, 0 periods)"
  "$BIN/demsim" export-liggghts "${CFG[@]}" --set vibration.periods=0 -o "$W/lg_settle"
  (cd "$W/lg_settle" && liggghts -in in.demsim -log none -echo none > run.out 2>&1)
fi
if has dsettle && [ ! -s "$W/dem_settle.h5" ]; then
  log "demsim settling (0 periods)"
  "$BIN/demsim" run "${CFG[@]}" --set vibration.periods=0 -o "$W/dem_settle.h5" 2> "$W/dem_settle.log"
fi

if has lvib && [ ! -s "$W/lg_vib/done" ]; then
  log "LIGGGHTS vibration, $P periods, from lg_settle/dump.initial"
  "$BIN/demsim" export-liggghts "${CFG[@]}" "${VIB[@]}" -o "$W/lg_vib"
  # The exported deck inserts and settles; replace that by reading the settled packing so that both
  # engines start from the same state (positions and velocities of lg_settle/dump.initial).
  $PY - "$W/lg_vib/in.demsim" "$W/lg_settle/dump.initial" "$W/lg_vib" <<'PY'
import re, sys
deck, dump, out = sys.argv[1:4]
L = open(dump).read().split("\n")
i = [k for k, l in enumerate(L) if l.startswith("ITEM: ATOMS")][0]
cols = L[i].split()[2:]
rows = [l.split() for l in L[i + 1:] if l.strip()]
c = {n: cols.index(n) for n in ("id", "x", "y", "z", "vx", "vy", "vz", "radius")}
text = open(deck).read().split("\n")
rho = [l for l in text if l.startswith("#   particles.density")][0].split("=")[1].strip()
o, skip_run = [], False
for l in text:
    if l.startswith("region domain block"):
        b = l.split()[3:9]
        with open(out + "/bed.data", "w") as f:
            f.write("LIGGGHTS data file (f6_rise_vs_liggghts: %s)\n\n%d atoms\n1 atom types\n\n" % (dump, len(rows)))
            f.write("%s %s xlo xhi\n%s %s ylo yhi\n%s %s zlo zhi\n\nAtoms\n\n" % tuple(b))
            for r in rows:   # atom_style granular: id type diameter density x y z
                f.write("%s 1 %.9g %s %s %s %s\n" % (r[c["id"]], 2 * float(r[c["radius"]]), rho, r[c["x"]], r[c["y"]], r[c["z"]]))
            f.write("\nVelocities\n\n")
            for r in rows:   # id vx vy vz wx wy wz
                f.write("%s %s %s %s 0 0 0\n" % (r[c["id"]], r[c["vx"]], r[c["vy"]], r[c["vz"]]))
        o.append("read_data bed.data   # f6_rise_vs_liggghts: the settled packing instead of insertion + settling")
        continue
    if l.startswith("create_box") or re.match(r"(region ins|fix pts|fix pdd|fix ins|fix settle_damp|unfix settle_damp)\b", l):
        continue
    if l.startswith("# settle"):
        skip_run = True
        continue
    if skip_run and l.startswith("run "):
        skip_run = False
        continue
    o.append(l)
open(deck, "w").write("\n".join(o))
PY
  (cd "$W/lg_vib" && rm -f dump.vib.* && /usr/bin/time -f "%e s wall %U s user %S s sys" -o time.txt \
     liggghts -in in.demsim -log none -echo none > run.out 2>&1 && touch done)
fi

dem_vib() {  # name initial-packing
  [ -s "$W/$1.h5" ] && grep -q "demsim: done" "$W/$1.log" 2>/dev/null && return 0
  log "demsim vibration $1, $P periods, from $2"
  /usr/bin/time -f "%e s wall %U s user %S s sys" -o "$W/$1.time" \
    "$BIN/demsim" run "${CFG[@]}" "${VIB[@]}" --initial "$2" -o "$W/$1.h5" 2> "$W/$1.log"
}
has dvib && dem_vib dem_vib "$W/lg_settle/dump.initial"
if has drep; then
  [ -s "$W/perturbed.dump" ] || $PY - "$W/lg_settle/dump.initial" "$W/perturbed.dump" <<'PY'
import sys, numpy as np
L = open(sys.argv[1]).read().split("\n")
i = [k for k, l in enumerate(L) if l.startswith("ITEM: ATOMS")][0]
cols = L[i].split()[2:]
rng = np.random.default_rng(7)
out = L[:i + 1]
for l in L[i + 1:]:
    if not l.strip(): continue
    v = l.split()
    for n in ("x", "y", "z"):
        v[cols.index(n)] = "%.12g" % (float(v[cols.index(n)]) + rng.uniform(-1e-8, 1e-8))
    out.append(" ".join(v))
open(sys.argv[2], "w").write("\n".join(out) + "\n")
PY
  dem_vib dem_rep "$W/perturbed.dump"
fi
has dalt && [ -s "$W/dem_settle.h5" ] && dem_vib dem_alt "$W/dem_settle.h5"

if has table; then
  # Both engines go through the same path: LAMMPS dumps (no lid position) -> gx-convert with the
  # container radius -> analyze, so that the bed height (hence the top layer and the packing
  # fraction) is estimated from the spheres in the same way for both.
  R=0.015
  if ls "$W"/lg_vib/dump.vib.* > /dev/null 2>&1; then
    "$BIN/gx-convert" "$W/lg_vib/dump.vib.*" -o "$W/lg_vib.h5" --cylinder-radius $R 2> /dev/null
  fi
  for r in dem_vib dem_rep dem_alt dem_settle; do
    [ -s "$W/$r.h5" ] || continue
    "$BIN/gx-convert" "$W/$r.h5" -o "$W/$r.dump" --frame all 2> /dev/null &&
      "$BIN/gx-convert" "$W/$r.dump" -o "$W/$r.cmp.h5" --cylinder-radius $R 2> /dev/null || log "convert $r failed"
  done
  [ -s "$W/lg_vib.h5" ] && "$BIN/analyze" "$W/lg_vib.h5" --frame all --no-voronoi --threads 1 -q --json "$W/lg_vib.json"
  for r in dem_vib dem_rep dem_alt; do
    [ -s "$W/$r.cmp.h5" ] && "$BIN/analyze" "$W/$r.cmp.h5" --frame all --no-voronoi --threads 1 -q --json "$W/$r.json"
  done
  [ -s "$W/dem_settle.cmp.h5" ] && "$BIN/analyze" "$W/dem_settle.cmp.h5" --frame 0 --no-voronoi --threads 1 -q --json "$W/dem_settle.json"
  $PY - "$W" "$EVERY" <<'PY'
import json, math, os, sys
W, every = sys.argv[1], int(sys.argv[2])
SPP = 3200   # steps per period (dt 6.25e-6 s, f 50 Hz)
def frames(name):
    p = os.path.join(W, name + ".json")
    if not os.path.exists(p): return {}
    fr = json.load(open(p))["frames"]
    s0 = fr[0]["step"]
    out = {}
    for f in fr:   # vibration frames only (the relaxed final frame is not on a period boundary)
        k = f["step"] - s0
        if k % SPP == 0: out[k // SPP] = f
    return out
def row(f):
    g = f["F6_region"]
    return (f["F6"], g.get("CW", math.nan), g.get("BW", math.nan), g.get("core", math.nan))
names = {"dem_vib": "demsim", "lg_vib": "LIGGGHTS", "dem_rep": "demsim-perturbed", "dem_alt": "demsim-own-packing"}
data = {r: frames(r) for r in names}
runs = [r for r in names if data[r]]
phi = lambda r: data[r][0]["packing_fraction"] if data.get(r) and 0 in data[r] else math.nan
st = frames("dem_settle")
print("# settled packing fraction (analyze, bed height estimated from the spheres):")
print("#   LIGGGHTS settling %.4f   demsim settling %.4f" % (phi("lg_vib"), st[0]["packing_fraction"] if st else math.nan))
print("# initial state of demsim/LIGGGHTS/perturbed runs = the LIGGGHTS-settled packing; demsim-own-packing = demsim's")
print("# columns per run: F6 F6_cw F6_bw F6_core   (runs: %s)" % ", ".join(names[r] for r in runs))
print("period " + " | ".join("%-33s" % names[r] for r in runs))
periods = sorted(set().union(*[set(data[r]) for r in runs]))
for k in periods:
    cells = []
    for r in runs:
        f = data[r].get(k)
        cells.append("%.4f %.4f %.4f %.4f    " % row(f) if f else "   -      -      -      -       ")
    print("%6d " % k + " | ".join(cells))
# Summary. Two chaotic DEM trajectories agree only statistically: compare F6 averaged over windows
# of WIN periods, and per frame the RMS difference to demsim of LIGGGHTS against that of the
# perturbed demsim run (the run-to-run spread from the same initial state).
WIN = 50
def mean(v): return sum(v) / len(v) if v else math.nan
common = [k for k in periods if all(k in data[r] for r in runs)]
if "dem_vib" in runs:
    for only_common in (True, False):
        print("# window means of F6 over %s (periods (a,b]; the initial frame excluded)"
              % ("the frames all runs have" if only_common else "every frame of each run"))
        print("# window     " + " ".join("%-20s" % names[r] for r in runs))
        for a in range(0, max(periods), WIN):
            cells = []
            for r in runs:
                v = [data[r][k]["F6"] for k in data[r] if a < k <= a + WIN and (k in common or not only_common)]
                cells.append("%-20s" % ("%.4f (n=%d)" % (mean(v), len(v)) if v else "-"))
            if any(c.strip() != "-" for c in cells): print("# %4d-%-4d  " % (a, a + WIN) + " ".join(cells))
    # "common": only the frames every run has, so that the LIGGGHTS difference and the run-to-run
    # spread are measured over the same periods; "all": every frame the pair shares.
    allk = [k for k in common if k > 0]
    for key, lab in (("F6", "F6"), ("CW", "F6_cw"), ("BW", "F6_bw"), ("core", "F6_core")):
        for r, ks in [(r, allk) for r in runs if r != "dem_vib"] + \
                     [(r, [k for k in data["dem_vib"] if k in data[r] and k > 0]) for r in runs if r != "dem_vib"]:
            if not ks: continue
            val = lambda f: f["F6"] if key == "F6" else f["F6_region"].get(key, math.nan)
            d = [val(data["dem_vib"][k]) - val(data[r][k]) for k in ks]
            print("# %-7s demsim - %-18s %-6s %3d frames (periods %d-%d): mean %+.4f  rms %.4f"
                  % (lab, names[r], "common" if ks is allk else "all", len(ks), ks[0], ks[-1], mean(d),
                     mean([x * x for x in d]) ** 0.5))
PY
fi
