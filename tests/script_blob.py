#!/usr/bin/python3
"""`sphark run` on the blob test (blob2d, blob3d; Agertz et al. 2007) end to end. There is no exact
solution, so the checks are conservation, symmetry and the retained cloud mass fraction against
its measured values (src/scenes/blob.cpp defines every diagnostic; docs/verification.md):

- momentum to round-off for the integrators whose every stage sums the pair forces
  antisymmetrically (arkode, the leapfrog), to a stated bound for the individual-step types
  (kdkbins, mri), and the energy change to a stated bound for each;
- the mirror symmetry about the box's axis (the cloud's centre of mass on the axis) to round-off
  for every integrator: mirror-image particles get the same steps;
- the retained mass fraction, as the run prints it and as examples/plot_blob.py computes it from
  the snapshots, and the cloud's drift downstream, within bands around the measured values.

Usage: script_blob.py SPHARK_EXE SOURCE_DIR   (about 20 s on two threads)
"""
import glob
import os
import subprocess
import sys
import tempfile

from sphark_testing import Checks, SceneRunner, last, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)


def series(r, name):
    return [s.get(name, float("nan")) for s in r["errors"]]


with tempfile.TemporaryDirectory() as tmp:
    # 1. blob2d as shipped (n = 32: 3040 ambient and 316 cloud particles; arkode at 1e-2, CFL 0.8),
    #    snapshots every 0.05 to t = 2 tau_cr = 0.3629.
    folder = os.path.join(tmp, "b2")
    r = run("blob2d", "-snapshot_dt", "0.05", folder=folder)
    check(r["rc"] == 0 and len(r["errors"]) == 9, f"blob2d runs, 9 snapshots ({len(r['errors'])})" + why(r))
    if r["rc"] == 0:
        dp, axis, frac = series(r, "dp_rel"), series(r, "cloud_axis"), series(r, "cloud_frac")
        check(max(dp) < 1e-13, f"blob2d arkode: momentum to round-off, max dp_rel {max(dp):.2e} < 1e-13")
        check(max(axis) < 1e-10, f"blob2d arkode: symmetric, max cloud_axis {max(axis):.2e} R < 1e-10 R")
        check(0.95 < frac[0] <= 1, f"blob2d: cloud_frac(0) = {frac[0]:.4f} in (0.95, 1] (measured 0.975: "
              "the edge particles' summation density is below 0.64 rho_cloud)")
        check(0.3 < frac[-1] < 0.55, f"blob2d: cloud_frac(2 tau_cr) = {frac[-1]:.4f} in (0.3, 0.55) (measured 0.411)")
        check(all(b < a + 0.02 for a, b in zip(frac, frac[1:])),
              "blob2d: the retained fraction does not grow: " + " ".join(f"{f:.3f}" for f in frac))
        dz = last(r, "cloud_dz")
        check(2.5 < dz < 4.5, f"blob2d: the cloud is pushed downstream by {dz:.3f} R in (2.5, 4.5) (measured 3.57)")
        check(abs(r["energy"]) < 1e-3, f"blob2d arkode: |dE/E| = {abs(r['energy']):.2e} < 1e-3 (measured 1.3e-4)")
        snaps = sorted(glob.glob(os.path.join(folder, "blob2d_*.hdf5")))
        p = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "examples", "plot_blob.py"), *snaps,
                            "--out", os.path.join(tmp, "blob2d.png"), "--min-frac", "0.3", "--max-frac", "0.55"],
                           capture_output=True, text=True, timeout=300)
        got = [float(line.split("cloud_frac = ")[1]) for line in p.stdout.splitlines() if "cloud_frac = " in line]
        check(p.returncode == 0 and len(got) == len(frac) and all(abs(a - b) < 1e-4 for a, b in zip(got, frac)),
              f"plot_blob.py (exit {p.returncode}) computes the printed fractions from the snapshots: "
              + " ".join(f"{g:.4f}" for g in got))

    # 2. Other integrators at CFL 0.3, t = 2 tau_cr. Measured (dp_rel, cloud_axis, |dE/E|):
    #    leapfrog 1.7e-16..4.6e-15, 1.5e-12, 4.5e-3; kdkbins 1.0e-4, 4.5e-13, 2.4e-5;
    #    mri 2.5e-6, 2.7e-13, 2.6e-6.
    for ts, dp_bound, axis_bound, de_bound in [("basicsymplectic", 1e-13, 1e-9, 6e-3),
                                               ("kdkbins", 5e-4, 1e-9, 1e-4),
                                               ("mri", 2e-5, 1e-9, 2e-5)]:
        r = run("blob2d", "-ts_type", ts, "-sph_cfl", "0.3", "-snapshot_dt", "0.1",
                folder=os.path.join(tmp, ts))
        if not check(r["rc"] == 0 and len(r["errors"]) == 5, f"blob2d -ts_type {ts} runs" + why(r)):
            continue
        dp, axis = max(series(r, "dp_rel")), max(series(r, "cloud_axis"))
        check(dp < dp_bound, f"blob2d {ts}: max dp_rel {dp:.2e} < {dp_bound:g}")
        check(axis < axis_bound, f"blob2d {ts}: symmetric, max cloud_axis {axis:.2e} R < {axis_bound:g} R")
        check(abs(r["energy"]) < de_bound, f"blob2d {ts}: |dE/E| = {abs(r['energy']):.2e} < {de_bound:g}")
        frac = last(r, "cloud_frac")
        check(0.3 < frac < 0.55, f"blob2d {ts}: cloud_frac(2 tau_cr) = {frac:.4f} in (0.3, 0.55)")

    # 3. blob3d as shipped (n = 16: 12288 ambient, 152 cloud particles) to t = 0.25 tau_cr.
    r = run("blob3d", "-ts_max_time", "0.045", folder=os.path.join(tmp, "b3"))
    check(r["rc"] == 0 and "12440 particles" in r["log"], "blob3d runs, 12440 particles" + why(r))
    if r["rc"] == 0:
        check(max(series(r, "dp_rel")) < 1e-12 and max(series(r, "cloud_axis")) < 1e-10,
              f"blob3d arkode: dp_rel {max(series(r, 'dp_rel')):.2e} < 1e-12, cloud_axis "
              f"{max(series(r, 'cloud_axis')):.2e} R < 1e-10 R")
        f0 = r["first"].get("cloud_frac", float("nan"))
        check(abs(f0 - 0.85) < 0.01, f"blob3d: cloud_frac(0) = {f0:.4f} (measured 0.85)")

    # 4. Bad input.
    for args, needle in [(["-scene_length", "3.01"], "multiple of"), (["-scene_r", "0.6"], "inside the box"),
                         (["-scene_chi", "0.5"], "at least 1"), (["-sph_eos", "isothermal"], "ideal")]:
        r = run("blob2d", *args, folder=os.path.join(tmp, "bad"))
        check(r["rc"] != 0 and needle in r["log"], f"blob2d {' '.join(args)}: exit {r['rc']}, says '{needle}'")

checks.finish()
