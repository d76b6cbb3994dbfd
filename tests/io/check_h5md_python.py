#!/usr/bin/python3
"""Checks that an H5MD file written by granxtal opens in h5py and in MDAnalysis.

usage: check_h5md_python.py FILE N T EXPECTED

EXPECTED is a text file written by the test: one line per frame and particle,
"frame id x y z [vx vy vz]" in metres and m/s (%.17g; no velocities: the file must have none),
plus lines "box frame lx ly lz" for box containers. Exits non-zero with a one-line reason on the first failure.
"""
import sys
import warnings

import numpy as np


def fail(msg):
    print("check_h5md_python: FAIL: " + msg)
    sys.exit(1)


def main():
    if len(sys.argv) != 5:
        fail("usage: check_h5md_python.py FILE N T EXPECTED")
    path, n, t, expected_path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    exp_pos = np.zeros((t, n, 3))
    exp_vel = np.zeros((t, n, 3))
    exp_ids = np.zeros(n, dtype=np.int64)
    exp_box = {}
    counts = np.zeros(t, dtype=int)
    has_vel = None
    with open(expected_path) as f:
        for line in f:
            w = line.split()
            if w[0] == "box":
                exp_box[int(w[1])] = np.array([float(x) for x in w[2:5]])
                continue
            k = int(w[0])
            i = counts[k]
            counts[k] += 1
            exp_ids[i] = int(w[1])
            exp_pos[k, i] = [float(x) for x in w[2:5]]
            has_vel = len(w) == 8
            if has_vel:
                exp_vel[k, i] = [float(x) for x in w[5:8]]

    # --- h5py: the layout of docs/formats.md, values bit-exact --------------------------------
    import h5py
    with h5py.File(path, "r") as f:
        if list(f["h5md"].attrs["version"]) != [1, 1]:
            fail("/h5md version is not [1, 1]")
        if f["h5md/creator"].attrs["name"] != "granxtal":
            fail("/h5md/creator name is not granxtal")
        pa = f["particles/all"]
        if pa["box"].attrs["dimension"] != 3:
            fail("box dimension is not 3")
        if len(pa["box"].attrs["boundary"]) != 3:
            fail("box boundary does not hold 3 strings")
        pos = pa["position/value"]
        if pos.shape != (t, n, 3):
            fail("position/value shape %s, expected %s" % (pos.shape, (t, n, 3)))
        if pos.attrs["unit"] != "m":
            fail("position unit is not m")
        if pa["position/step"].shape != (t,) or pa["position/time"].shape != (t,):
            fail("step/time shape")
        if not np.array_equal(pos[...], exp_pos):
            fail("position values differ from the expected ones (h5py)")
        if has_vel != ("velocity" in pa):
            fail("velocity group present: %s, expected: %s" % ("velocity" in pa, has_vel))
        if has_vel and not np.array_equal(pa["velocity/value"][...], exp_vel):
            fail("velocity values differ (h5py)")
        if has_vel and pa["velocity/value"].attrs["unit"] != "m s-1":
            fail("velocity unit is not 'm s-1'")
        if not np.array_equal(pa["id"][...], exp_ids):
            fail("id values differ (h5py)")
        if pa["radius"].shape != (n,) or not (pa["radius"][...] > 0).all():
            fail("radius shape or values")
        for name in f["observables"]:
            if f["observables"][name]["value"].shape[0] != t:
                fail("observable %s does not hold T values" % name)
        if "F6" not in f["observables"]:
            fail("observable F6 missing")
        if pa["q6/value"].shape != (t, n):
            fail("q6/value shape")
        if "kind" not in f["parameters/container"].attrs:
            fail("/parameters/container kind missing")

    # --- MDAnalysis 2.4 --------------------------------------------------------------------------
    warnings.simplefilter("ignore")
    import MDAnalysis as mda
    from MDAnalysis.coordinates.H5MD import H5MDReader

    # MDAnalysis 2.4 does not know the SI length unit "m": stock MDAnalysis raises RuntimeError.
    # Record that (so this check notices when a newer MDAnalysis learns it), then register it.
    stock_ok = "m" in H5MDReader._unit_translation["length"]
    if not stock_ok:
        u = mda.Universe.empty(n, trajectory=False)
        try:
            u.load_new(path, format="H5MD")
            fail("expected stock MDAnalysis to reject length unit 'm'")
        except RuntimeError as e:
            if "'m'" not in str(e):
                fail("unexpected MDAnalysis error: %s" % e)
        H5MDReader._unit_translation["length"]["m"] = "m"
    if "m" not in mda.units.lengthUnit_factor:
        mda.units.lengthUnit_factor["m"] = 1e-10  # Angstrom per metre, as units.py defines factors

    # Native units (metres, m/s), float32 in MDAnalysis.
    u = mda.Universe.empty(n, trajectory=False)
    u.load_new(path, format="H5MD", convert_units=False)
    if u.atoms.n_atoms != n:
        fail("MDAnalysis n_atoms %d != %d" % (u.atoms.n_atoms, n))
    if u.trajectory.n_frames != t:
        fail("MDAnalysis n_frames %d != %d" % (u.trajectory.n_frames, t))
    for k, ts in enumerate(u.trajectory):
        if not np.allclose(ts.positions, exp_pos[k], rtol=2e-7, atol=0):
            fail("MDAnalysis native positions differ at frame %d" % k)
        if has_vel and not np.allclose(ts.velocities, exp_vel[k], rtol=2e-7, atol=0):
            fail("MDAnalysis native velocities differ at frame %d" % k)
        if has_vel != ts.has_velocities:
            fail("MDAnalysis has_velocities is %s" % ts.has_velocities)
        if "F6" not in ts.data:
            fail("MDAnalysis ts.data lacks observable F6")
        if k in exp_box:
            if ts.dimensions is None or not np.allclose(ts.dimensions[:3], exp_box[k], rtol=2e-7):
                fail("MDAnalysis box dimensions differ at frame %d: %s" % (k, ts.dimensions))
            if not np.allclose(ts.dimensions[3:], 90.0):
                fail("MDAnalysis box angles are not 90 degrees")
        elif ts.dimensions is not None:
            fail("MDAnalysis found a box in a file without one")

    # Converted to MDAnalysis units (Angstrom, Angstrom/ps).
    u = mda.Universe.empty(n, trajectory=False)
    u.load_new(path, format="H5MD")
    for k, ts in enumerate(u.trajectory):
        if not np.allclose(ts.positions, exp_pos[k] * 1e10, rtol=2e-7, atol=0):
            fail("MDAnalysis Angstrom positions differ at frame %d" % k)
        if has_vel and not np.allclose(ts.velocities, exp_vel[k] * 1e-2, rtol=2e-7, atol=0):
            fail("MDAnalysis Angstrom/ps velocities differ at frame %d" % k)
    print("check_h5md_python: OK (h5py exact; MDAnalysis %s: n_atoms=%d n_frames=%d; stock unit 'm' %s)"
          % (mda.__version__, n, t, "supported" if stock_ok else "unsupported, registered by the reader snippet"))


if __name__ == "__main__":
    main()
