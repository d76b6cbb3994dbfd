#!/usr/bin/python3
"""Match detected bead centres to the xct-synth ground truth and print recall, precision and RMS.

usage: seg_match.py TRUTH.csv DETECTED.csv NX NY NZ [--json]
Truth: xct-synth's <scan>.truth.csv (x_vox,y_vox,z_vox,r_vox). Detected: any CSV with x_vox,y_vox,z_vox
(xct2centroids --csv, skimage_baseline.py). A detection matches the nearest unmatched true bead within
0.5 r (greedy by distance). Recall/precision over beads whose centre is inside the volume; centre RMS
over matched beads lying fully inside the volume, split into bulk and wall (touching the container).
"""
import csv, json, sys
import numpy as np

def load(path, cols):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return np.array([[float(r[c]) for c in cols] for r in rows]) if rows else np.zeros((0, len(cols)))

def main():
    truth_p, det_p = sys.argv[1], sys.argv[2]
    nx, ny, nz = (int(a) for a in sys.argv[3:6])
    t = load(truth_p, ["x_vox", "y_vox", "z_vox", "r_vox", "x", "y", "r"])
    d = load(det_p, ["x_vox", "y_vox", "z_vox"])
    dims = np.array([nx, ny, nz], float)
    def inside(p):
        return np.all((p >= -0.5) & (p <= dims - 0.5), axis=1)
    tin = inside(t[:, :3]); din = inside(d[:, :3]) if len(d) else np.zeros(0, bool)
    full = np.all((t[:, :3] - t[:, 3:4] >= -0.5) & (t[:, :3] + t[:, 3:4] <= dims - 0.5), axis=1)
    rho = np.hypot(t[:, 4], t[:, 5])
    rc = rho.max() + t[:, 6].max() if len(t) else 0  # container radius ~ outermost bead edge
    wall = rho + t[:, 6] > rc - 0.02 * t[:, 6].mean()
    # candidate pairs
    from scipy.spatial import cKDTree
    pairs = []
    if len(d):
        tree = cKDTree(d[:, :3])
        for i in range(len(t)):
            for j in tree.query_ball_point(t[i, :3], 0.5 * t[i, 3]):
                pairs.append((np.linalg.norm(d[j, :3] - t[i, :3]), i, j))
    pairs.sort()
    tm = -np.ones(len(t), int); dm = -np.ones(len(d), int); err = np.zeros((len(t), 3))
    for dist, i, j in pairs:
        if tm[i] < 0 and dm[j] < 0:
            tm[i] = j; dm[j] = i; err[i] = d[j, :3] - t[i, :3]
    matched_in = np.sum((tm >= 0) & tin)
    recall = matched_in / max(1, tin.sum())
    # precision: detections inside the volume that match a true bead
    precision = np.sum((dm >= 0) & din) / max(1, din.sum())
    sel_b = (tm >= 0) & full & ~wall; sel_w = (tm >= 0) & full & wall
    rms = lambda s: float(np.sqrt(np.mean(np.sum(err[s] ** 2, axis=1)))) if s.sum() else float("nan")
    out = dict(truth_inside=int(tin.sum()), detected_inside=int(din.sum()), matched=int(matched_in),
               recall=float(recall), precision=float(precision), rms_bulk=rms(sel_b), rms_wall=rms(sel_w),
               n_bulk=int(sel_b.sum()), n_wall=int(sel_w.sum()),
               bias=[float(x) for x in (err[sel_b].mean(axis=0) if sel_b.sum() else [0, 0, 0])])
    if "--json" in sys.argv:
        print(json.dumps(out))
    else:
        print("truth %d  detected %d  matched %d  recall %.4f  precision %.4f  RMS bulk %.4f (%d)  wall %.4f (%d)  bias %s" % (
            out["truth_inside"], out["detected_inside"], out["matched"], recall, precision, out["rms_bulk"], out["n_bulk"],
            out["rms_wall"], out["n_wall"], np.round(out["bias"], 3)))

main()
