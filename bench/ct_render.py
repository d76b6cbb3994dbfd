#!/usr/bin/python3
"""Tomographic rendering of a sphere packing: a scan made by a different process than xct-synth.

usage: ct_render.py PACKING.csv OUT.mha [options]   (ct_render.py --help lists them)

xct-synth (segmentation/gx/seg/synth_render.hpp) draws the image directly: partial-volume grey
values, a Gaussian PSF, white noise and ring/cupping terms added in image space. This renderer
instead simulates the measurement and reconstructs it, so that its artefacts arise the way a lab
scanner's do:
1. Projections: parallel-beam line integrals through the spheres, the container wall (annulus)
   and the bottom plate, computed analytically and integrated exactly over each detector bin
   (chord 2 sqrt(rho^2 - t^2) has the antiderivative t sqrt(rho^2 - t^2) + rho^2 asin(t / rho));
   each detector row integrates over its voxel height by 4-point Gauss-Legendre sampling.
2. Polychromatic beam (3 energy bins, energy-dependent attenuation of glass and PMMA): the log of
   a sum of exponentials, so thick paths are under-attenuated and cupping appears by itself.
3. Detector: Poisson photon noise, then a Lorentzian scintillator PSF along the detector rows and
   columns (it blurs the quantum noise too; after the ramp filter the noise is not white), then
   per-bin gain errors left after flat-field correction (rings, centred on the rotation axis,
   which can be off the container axis).
4. Truncation: a detector narrower than the object cuts the field of view (bright rims at its
   edge, the region outside the reconstruction circle is set to 0 as scanners do); a z range cuts
   beads at the top and bottom faces.
5. Filtered back-projection (ramp x Hann window), 180 degrees, reconstructed on the voxel grid;
   optionally only a box (a crop of a larger sample).
Grey values: uint16, a linear map of the reconstructed attenuation. Output: MetaImage (.mha,
spacing in mm) and OUT.truth.csv (x_vox,y_vox,z_vox,r_vox in voxel index coordinates of OUT.mha,
x,y,z,r in the container frame in mm), the columns seg_match.py reads.

Packing CSV: columns x,y,z,r (any length unit; --mm-per-unit, default: the median diameter is
--diameter-mm). Container mode (default): the cylinder's axis is the packing's (x, y) centre, its
inner radius touches the outermost bead, the plate's top face touches the lowest bead.
Box mode (--box L): no container; the sample is the beads within --sample-radius of the axis, and
the output is the cube of side L bead diameters at --box-centre, so beads are cut on all six faces.
"""
import argparse, csv, sys
import numpy as np
from scipy.ndimage import convolve1d

# Energy bins of the beam (weights) and linear attenuation per bead diameter at each: soda-lime
# glass beads and a PMMA container, roughly 40/60/90 keV behind 1 mm Al (relative values matter).
SPECTRUM_W = np.array([0.30, 0.45, 0.25])
MU_GLASS = np.array([0.30, 0.14, 0.085])   # per d
MU_PMMA = np.array([0.060, 0.042, 0.034])  # per d
GL_NODES = np.array([-0.861136311594053, -0.339981043584856, 0.339981043584856, 0.861136311594053])
GL_WEIGHTS = np.array([0.347854845137454, 0.652145154862546, 0.652145154862546, 0.347854845137454])


def chord_integral(t, rho):
    """Integral from 0 to t of the chord 2 sqrt(rho^2 - s^2) (t clipped to [-rho, rho])."""
    t = np.clip(t, -rho, rho)
    return t * np.sqrt(np.maximum(rho * rho - t * t, 0.0)) + rho * rho * np.arcsin(np.where(rho > 0, t / np.maximum(rho, 1e-300), 0.0))


def disk_bins(u_centre, rho, u_edge0, nu):
    """Bin-integrated chords of disks (centres u_centre, radii rho: 1-D arrays) on a detector of nu
    unit bins whose first edge is at u_edge0. Returns (disk index, bin index, value) of every bin a
    disk touches."""
    if rho.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    lo = np.floor(u_centre - rho - u_edge0).astype(np.int64)
    src, idx, val = [], [], []
    for k in range(int(np.ceil(2 * rho.max())) + 2):
        b = lo + k
        a0 = u_edge0 + b - u_centre
        v = chord_integral(a0 + 1.0, rho) - chord_integral(a0, rho)
        ok = (b >= 0) & (b < nu) & (v > 0)
        src.append(np.nonzero(ok)[0]); idx.append(b[ok]); val.append(v[ok])
    return np.concatenate(src), np.concatenate(idx), np.concatenate(val)


def parse():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("packing"); ap.add_argument("out")
    ap.add_argument("--vox-per-d", type=float, default=16.0, help="voxels per median bead diameter")
    ap.add_argument("--diameter-mm", type=float, default=2.3, help="physical median diameter (mm)")
    ap.add_argument("--angles", type=int, default=720, help="projections over 180 degrees")
    ap.add_argument("--photons", type=float, default=2e4, help="unattenuated photons per detector bin and projection")
    ap.add_argument("--gain-sd", type=float, default=0.0, help="sd of the residual per-bin gain error (rings)")
    ap.add_argument("--psf", type=float, default=0.5, help="Lorentzian PSF half width at half maximum (detector bins)")
    ap.add_argument("--axis-offset", type=float, nargs=2, default=[0.0, 0.0], help="rotation axis minus container axis (voxels)")
    ap.add_argument("--fov", type=float, default=0.0, help="detector half-width / container outer radius (< 1 cuts the wall; 0: covers everything)")
    ap.add_argument("--z-range", type=float, nargs=2, default=None, help="z slab kept, in bead diameters above the plate's top face")
    ap.add_argument("--wall-d", type=float, default=0.3, help="wall thickness (d)")
    ap.add_argument("--plate-d", type=float, default=0.6, help="plate thickness (d)")
    ap.add_argument("--wall-material", choices=["pmma", "glass"], default="pmma", help="container material (glass: brighter than the beads' Otsu threshold)")
    ap.add_argument("--no-container", action="store_true")
    ap.add_argument("--box", type=float, default=0.0, help="box mode: side of the output cube (d)")
    ap.add_argument("--box-centre", type=float, nargs=3, default=None, help="box centre (packing units; default the packing's centre)")
    ap.add_argument("--sample-radius", type=float, default=0.0, help="box mode: radius of the sample around the box axis (d; default box diagonal/2 + 1)")
    ap.add_argument("--seed", type=int, default=1)
    return ap.parse_args()


def load_packing(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"ct_render: {path}: no beads")
    return np.array([[float(r[c]) for c in ("x", "y", "z", "r")] for r in rows])


class Scene:
    """Spheres and container in voxel units; axis of the container at (0, 0), the plate's top face or
    the sample's bottom at z = 0 in the frame the truth is written in."""

    def __init__(self, a, P):
        self.d_units = 2 * np.median(P[:, 3])
        self.s = a.vox_per_d / self.d_units                 # voxels per packing unit
        self.mm_per_vox = a.diameter_mm / a.vox_per_d
        self.box = a.box > 0
        if self.box:
            c = np.array(a.box_centre) if a.box_centre else 0.5 * (P[:, :3].min(0) + P[:, :3].max(0))
            rs = (a.sample_radius or (a.box * np.sqrt(0.5) + 1.0)) * self.d_units
            P = P[np.hypot(P[:, 0] - c[0], P[:, 1] - c[1]) <= rs]
            self.axis_xy = c[:2]; z0 = c[2] - 0.5 * a.box * self.d_units
        else:
            self.axis_xy = 0.5 * (P[:, :2].min(0) + P[:, :2].max(0))
            z0 = (P[:, 2] - P[:, 3]).min()
        v = (P[:, :3] - np.array([*self.axis_xy, z0])) * self.s
        self.c = v; self.r = P[:, 3] * self.s
        self.container = not (a.no_container or self.box)
        if self.container:
            self.r_in = (np.hypot(v[:, 0], v[:, 1]) + self.r).max()
            self.r_out = self.r_in + a.wall_d * a.vox_per_d
            # the plate's bottom face on a row boundary (rows are integrated by quadrature, exact
            # for beads but not for a step inside a row)
            self.plate = (-float(max(1, round(a.plate_d * a.vox_per_d))), 0.0)
        else:  # the sample's outermost bead edge (box mode: beads selected by their centres)
            self.r_out = (np.hypot(v[:, 0], v[:, 1]) + self.r).max() + 1.0


def grid(a, sc):
    """Voxel-centre coordinates (container frame, voxels) of the output: x = y centres, z centres."""
    if sc.box:
        h = 0.5 * a.box * a.vox_per_d
        n = int(np.ceil(2 * h))
        xy = (np.arange(n) - (n - 1) / 2.0)
        z = np.arange(n) + 0.5 * (2 * h - n) + 0.5
        return xy, z
    n = int(np.ceil(2 * (sc.r_out + 3)))
    xy = np.arange(n) - (n - 1) / 2.0
    zmin = (sc.plate[0] - 3) if sc.container else -3.0
    zmax = (sc.c[:, 2] + sc.r).max() + 3
    z = np.arange(np.floor(zmin), np.ceil(zmax)) + 0.5
    if a.z_range:
        z = z[(z >= a.z_range[0] * a.vox_per_d) & (z <= a.z_range[1] * a.vox_per_d)]
    return xy, z


def sinograms(a, sc, z, theta, nu, u0):
    """Line integrals in bead diameters (voxels / vox_per_d) for every detector row z, angle and bin:
    arrays [nz, nangles, nu] for glass and PMMA."""
    na = len(theta)
    glass = np.zeros((len(z), na, nu)); pmma = np.zeros_like(glass)
    ax = np.array(a.axis_offset)
    cos, sin = np.cos(theta), np.sin(theta)

    def add(target, uc, rho, angle, weight):
        i, b, v = disk_bins(uc, rho, u0, nu)
        target += weight * np.bincount(angle[i] * nu + b, weights=v, minlength=na * nu).reshape(na, nu)

    for iz, zc in enumerate(z):
        for node, w in zip(GL_NODES, GL_WEIGHTS):   # the row integrates over its voxel height
            zz = zc + 0.5 * node
            dz = zz - sc.c[:, 2]
            hit = np.abs(dz) < sc.r
            if hit.any():
                rho = np.sqrt(sc.r[hit] ** 2 - dz[hit] ** 2)
                uc = np.outer(cos, sc.c[hit, 0] - ax[0]) + np.outer(sin, sc.c[hit, 1] - ax[1])  # [angle, bead]
                add(glass[iz], uc.ravel(), np.tile(rho, na), np.repeat(np.arange(na), len(rho)), 0.5 * w)
            if sc.container:
                ucw = -(cos * ax[0] + sin * ax[1])
                if sc.plate[0] <= zz <= sc.plate[1]:
                    radii = [(sc.r_out, 1.0)]
                elif zz > sc.plate[1]:
                    radii = [(sc.r_out, 1.0), (sc.r_in, -1.0)]   # the wall: outer disk minus inner
                else:
                    radii = []
                for R, sign in radii:
                    add(pmma[iz], ucw, np.full(na, R), np.arange(na), sign * 0.5 * w)
    return glass / a.vox_per_d, np.maximum(pmma, 0.0) / a.vox_per_d


def psf_kernel(hwhm):
    t = np.arange(-int(np.ceil(8 * hwhm)), int(np.ceil(8 * hwhm)) + 1)
    k = 1.0 / (1.0 + (t / hwhm) ** 2)
    return k / k.sum()


def measure(a, glass, pmma, rows, gain):
    """Polychromatic intensities -> Poisson photon counts (each detector row has its own generator,
    seeded by (seed, row), so overlapping chunks see the same noise) -> scintillator PSF along the
    bins and rows (it blurs the quantum noise too) -> gain errors left after flat-field (rings) ->
    log projections. pmma holds the container's path lengths, whatever its material."""
    I = np.zeros_like(glass)
    mu_wall = MU_GLASS if a.wall_material == "glass" else MU_PMMA
    for wE, mg, mp in zip(SPECTRUM_W, MU_GLASS, mu_wall):
        I += wE * np.exp(-(mg * glass + mp * pmma))
    if a.photons > 0:
        for i, row in enumerate(rows):
            I[i] = np.random.default_rng([a.seed, int(row) + (1 << 20)]).poisson(I[i] * a.photons) / a.photons
    if a.psf > 0:
        k = psf_kernel(a.psf)
        I = convolve1d(convolve1d(I, k, axis=2, mode="nearest"), k, axis=0, mode="nearest")
    floor = 0.5 / a.photons if a.photons > 0 else 1e-12  # a bin with no photon: half a photon
    return -np.log(np.maximum(I * gain[None, None, :], floor))


def fbp(p, theta, u0, xs, ys, ax, fov_r):
    """Filtered back-projection of p [nz, nangles, nu] onto the points (xs, ys) (container frame,
    voxels); points outside the reconstruction circle fov_r (around the rotation axis) get 0."""
    nz, na, nu = p.shape
    n = 1 << int(np.ceil(np.log2(2 * nu)))
    # Ram-Lak kernel sampled in space (Kak & Slaney eq. 3.61: h(0) = 1/4, h(odd k) = -1/(pi k)^2),
    # which has no DC error, times a Hann window in frequency.
    k = np.concatenate([np.arange(0, n // 2), np.arange(-n // 2, 0)])
    h = np.where(k == 0, 0.25, np.where(k % 2 == 1, -1.0 / (np.pi * np.maximum(np.abs(k), 1)) ** 2, 0.0))
    f = np.fft.rfftfreq(n)
    filt = np.real(np.fft.rfft(h)) * (0.5 + 0.5 * np.cos(np.pi * f / f.max()))
    q = np.fft.irfft(np.fft.rfft(p, n=n, axis=2) * filt, n=n, axis=2)[:, :, :nu]
    X, Y = np.meshgrid(xs - ax[0], ys - ax[1], indexing="xy")
    out = np.zeros((nz, X.size))
    for i, th in enumerate(theta):
        u = (X * np.cos(th) + Y * np.sin(th)).ravel() - u0 - 0.5
        j = np.clip(np.floor(u).astype(np.int64), 0, nu - 2)
        w = np.clip(u - j, 0.0, 1.0)
        out += q[:, i, j] * (1 - w) + q[:, i, j + 1] * w
    out *= np.pi / na
    out[:, (np.hypot(X, Y).ravel() > fov_r)] = 0.0
    return out.reshape(nz, len(ys), len(xs))


def write_mha(path, vol, spacing):
    nz, ny, nx = vol.shape
    hdr = (f"ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           f"DimSize = {nx} {ny} {nz}\nOffset = 0 0 0\nElementSpacing = {spacing} {spacing} {spacing}\n"
           f"ElementType = MET_USHORT\nElementDataFile = LOCAL\n")
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(hdr.encode()); f.write(vol.astype("<u2").tobytes())
    import os; os.replace(tmp, path)


def reconstruct(a, sc, xy, z, chunk=24):
    """The volume [nz, ny, nx] of reconstructed attenuation (per voxel), in chunks of rows, each
    simulated with the PSF's reach of extra rows on both sides (so that the faces of a z cut or a
    box are blurred by real neighbour rows) and cropped after the reconstruction."""
    ax = np.array(a.axis_offset)
    half = (a.fov * sc.r_out) if a.fov > 0 else (sc.r_out + np.hypot(*ax) + 2)
    nu = int(np.ceil(2 * half)); u0 = -nu / 2.0
    theta = np.arange(a.angles) * np.pi / a.angles
    gain = 1.0 + a.gain_sd * np.random.default_rng([a.seed, 1 << 30]).standard_normal(nu)
    m = len(psf_kernel(a.psf)) // 2 if a.psf > 0 else 0
    print(f"ct_render: {len(sc.r)} beads, grid {len(xy)}x{len(xy)}x{len(z)}, {a.angles} angles x {nu} bins",
          file=sys.stderr)
    out = np.zeros((len(z), len(xy), len(xy)), np.float32)
    for i0 in range(0, len(z), chunk):
        i1 = min(len(z), i0 + chunk)
        rows = np.arange(i0 - m, i1 + m)             # row indices relative to z[0]
        zr = z[0] + rows                             # their centres (rows are one voxel apart)
        glass, pmma = sinograms(a, sc, zr, theta, nu, u0)
        p = measure(a, glass, pmma, rows, gain)[m:m + (i1 - i0)]
        out[i0:i1] = fbp(p, theta, u0, xy, xy, ax, nu / 2.0 - 1.0)
        print(f"ct_render: rows {i1}/{len(z)}", file=sys.stderr)
    return out


def write_truth(path, sc, xy, z):
    """Voxel index coordinates of the output grid and container-frame mm; inside = the centre lies
    in the volume."""
    x_vox = sc.c[:, 0] - xy[0]; y_vox = sc.c[:, 1] - xy[0]; z_vox = sc.c[:, 2] - z[0]
    dims = np.array([len(xy), len(xy), len(z)])
    inside = np.all((np.c_[x_vox, y_vox, z_vox] >= -0.5) & (np.c_[x_vox, y_vox, z_vox] <= dims - 0.5), axis=1)
    mm = sc.mm_per_vox
    with open(path, "w", newline="") as f:
        w = csv.writer(f); w.writerow(["id", "x_vox", "y_vox", "z_vox", "r_vox", "x", "y", "z", "r", "inside"])
        for i in range(len(sc.r)):
            w.writerow([i, f"{x_vox[i]:.6f}", f"{y_vox[i]:.6f}", f"{z_vox[i]:.6f}", f"{sc.r[i]:.6f}",
                        f"{sc.c[i,0]*mm:.6f}", f"{sc.c[i,1]*mm:.6f}", f"{sc.c[i,2]*mm:.6f}", f"{sc.r[i]*mm:.6f}",
                        int(inside[i])])


def main():
    a = parse()
    sc = Scene(a, load_packing(a.packing))
    xy, z = grid(a, sc)
    mu = reconstruct(a, sc, xy, z)
    # grey = 4000 + 36000 mu / mu_glass(effective): pore ~4000, bead ~40000 before artefacts
    mu_eff = float(np.dot(SPECTRUM_W, MU_GLASS)) / a.vox_per_d
    grey = np.clip(np.rint(4000 + 36000 * mu / mu_eff), 0, 65535)
    write_mha(a.out, grey, sc.mm_per_vox)
    write_truth(a.out.rsplit(".", 1)[0] + ".truth.csv", sc, xy, z)
    print(f"ct_render: wrote {a.out} ({len(xy)}x{len(xy)}x{len(z)}, {sc.mm_per_vox:.4f} mm/voxel)", file=sys.stderr)


if __name__ == "__main__":
    main()
