#!/usr/bin/python3
"""The usual scikit-image pipeline, as the comparison baseline for xct2centroids (docs/benchmarks.md).

usage: skimage_baseline.py SCAN.tif|SCAN.mha OUT.csv [--diameter-vox D]
Steps: Gaussian denoise (sigma 1) -> Otsu threshold -> Euclidean distance transform -> peak_local_max
(min_distance = 0.35 D, D estimated from the 95th-percentile distance value unless given) -> watershed of
-distance from the peaks, masked -> regionprops centroids (x_vox = column, y_vox = row, z_vox = page).
No container handling beyond what the threshold gives: this is what a typical user script does.
Writes id,x_vox,y_vox,z_vox,r_vox (r from the region volume).
"""
import sys, time
import numpy as np
import tifffile
from scipy import ndimage as ndi
from skimage import filters, measure, segmentation, feature

def read_mha(path):
    """A MetaImage with LOCAL data (as bench/ct_render.py writes): array (z, y, x)."""
    raw = open(path, "rb").read()
    end = raw.index(b"ElementDataFile = LOCAL") + len(b"ElementDataFile = LOCAL\n")
    h = dict(l.split(" = ", 1) for l in raw[:end].decode().splitlines() if " = " in l)
    nx, ny, nz = (int(v) for v in h["DimSize"].split())
    dtype = {"MET_USHORT": "<u2", "MET_UCHAR": "u1", "MET_SHORT": "<i2", "MET_FLOAT": "<f4"}[h["ElementType"]]
    return np.frombuffer(raw[end:], dtype).reshape(nz, ny, nx)

def main():
    scan, out = sys.argv[1], sys.argv[2]
    d_given = float(sys.argv[sys.argv.index("--diameter-vox") + 1]) if "--diameter-vox" in sys.argv else 0
    t0 = time.time()
    vol = (read_mha(scan) if scan.endswith(".mha") else tifffile.imread(scan)).astype(np.float32)  # (z, y, x)
    sm = filters.gaussian(vol, sigma=1.0, preserve_range=True)
    t = filters.threshold_otsu(sm)
    mask = sm > t
    del sm
    dist = ndi.distance_transform_edt(mask)
    D = d_given if d_given > 0 else 2 * np.percentile(dist[mask], 99.5)
    peaks = feature.peak_local_max(dist, min_distance=max(2, int(0.35 * D)), threshold_abs=0.25 * D, labels=mask)
    markers = np.zeros(dist.shape, np.int32)
    markers[tuple(peaks.T)] = np.arange(1, len(peaks) + 1)
    labels = segmentation.watershed(-dist, markers, mask=mask)
    props = measure.regionprops(labels)
    with open(out, "w") as f:
        f.write("id,x_vox,y_vox,z_vox,r_vox\n")
        for i, p in enumerate(props):
            z, y, x = p.centroid
            f.write("%d,%.4f,%.4f,%.4f,%.4f\n" % (i + 1, x, y, z, (3 * p.area / (4 * np.pi)) ** (1 / 3)))
    sys.stderr.write("skimage_baseline: %d regions, D=%.2f, %.1f s\n" % (len(props), D, time.time() - t0))

main()
