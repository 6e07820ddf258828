#!/usr/bin/python3
"""`sphark relax` (glass initial conditions by damped SPH) and the scenes' glass option
(-scene_ic glass, -scene_glass FILE) end to end, at small sizes (seconds).

Usage: script_glass.py SPHARK_EXE SOURCE_DIR
"""
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks, SceneRunner, last, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)


def relax(*args):
    p = subprocess.run([EXE, "relax", *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout + p.stderr


with tempfile.TemporaryDirectory() as tmp:
    # 1. -help lists every option of the command.
    rc, out = relax("-help")
    want = ["-o", "-relax_dim", "-relax_n", "-relax_box", "-relax_start", "-relax_seed", "-sph_kernel",
            "-sph_eta", "-relax_max_steps", "-relax_rho_tol", "-relax_v_tol", "-relax_damping",
            "-relax_cfl", "-relax_monitor"]
    missing = [w for w in want if not re.search(r"^\s*" + re.escape(w) + r"\b", out, re.M)]
    check(rc == 0 and not missing, f"relax -help lists every option (missing: {missing})")

    # 2. A 2-D glass of 16^2: the random start's density noise (~1) falls below 1.5e-2 and by
    #    more than 30x (measured 1.06 -> 4.5e-3 at 32^2), the motion dies out (v_tol), the file
    #    holds 256 unit-mass-normalised particles inside the periodic unit box; the lattice of the
    #    same N is printed for comparison with noise at round-off.
    g2 = os.path.join(tmp, "g2.hdf5")
    rc, out = relax("-relax_dim", "2", "-relax_n", "16", "-o", g2, "-relax_monitor", "50")
    m = re.search(r"Stopped by (\S+) after (\d+) steps .*?rms\(rho/<rho> - 1\) (\S+) \(start (\S+)\)", out)
    check(rc == 0 and m is not None, "relax 2-D 16^2 runs" + ("" if rc == 0 else ": " + out[-300:]))
    if m:
        rms, start = float(m.group(3)), float(m.group(4))
        check(rms < 1.5e-2 and rms < start / 30,
              f"relax 2-D: rms density error {rms:.3e} < 1.5e-2 and < start {start:.3e} / 30")
        check(m.group(1) == "v_tol", f"relax 2-D: stopped because the motion died out ({m.group(1)})")
    check(len(re.findall(r"^\s+step\s+\d+:", out, re.M)) >= 2, "relax prints its progress every -relax_monitor steps")
    lat = re.search(r"glass / lattice of the same N: rms (\S+) / ([-+0-9.eE]+)", out)
    check(lat is not None and float(lat.group(2)) < 1e-12,
          f"relax: the lattice's density noise is printed for comparison ({lat.group(2) if lat else '?'})")
    if os.path.exists(g2):
        with h5py.File(g2, "r") as f:
            x = f["PartType0/Coordinates"][:]
            dim = int(f["Header"].attrs["Dimension"][0])
        check(x.shape == (256, 3) and dim == 2 and np.all((x[:, :2] >= 0) & (x[:, :2] < 1)) and np.all(x[:, 2] == 0),
              f"relax: the snapshot holds 256 particles of a 2-D unit box ({x.shape}, dim {dim})")

    # 3. Bad input: one line, non-zero exit, no file.
    for bad, what in [(["-relax_dim", "4"], "must be 1, 2 or 3"),
                      (["-relax_damping", "1.5"], "must be in (0, 1)"),
                      (["-relax_dim", "2", "-relax_box", "1,1,1"], "give 2"),
                      (["-relax_n", "2"], "at least 4")]:
        out_file = os.path.join(tmp, "bad.hdf5")
        rc, out = relax(*bad, "-o", out_file)
        check(rc != 0 and what in out and not os.path.exists(out_file) and out.count("\n") <= 2,
              f"relax {' '.join(bad)}: refused with '{what}' (exit {rc}): {out.strip()[:160]}")

    # 4. Gresho from the glass file: 256 particles, total mass 1, the exact vortex at t = 0
    #    (L1 at round-off) and a finite run to t = 0.05.
    r = run("gresho", "-scene_n", "16", "-scene_ic", "glass", "-scene_glass", g2, "-ts_max_time", "0.05",
            folder=os.path.join(tmp, "gr"))
    check(r["rc"] == 0 and r["first"].get("L1(v_phi)", 1) < 1e-12 and last(r, "L1(v_phi)") < 0.1,
          f"gresho on the glass file runs: L1(v_phi) {r['first'].get('L1(v_phi)')} at t = 0, "
          f"{last(r, 'L1(v_phi)'):.4g} at t = 0.05" + why(r))
    check("glass of 256 particles from" in r["log"], "gresho says it read the glass")
    snap = os.path.join(tmp, "gr", "gresho_0000.hdf5")
    if os.path.exists(snap):
        with h5py.File(snap, "r") as f:
            xs, ms = f["PartType0/Coordinates"][:], f["PartType0/Masses"][:]
        with h5py.File(g2, "r") as f:
            xg = f["PartType0/Coordinates"][:]
        check(len(ms) == 256 and abs(ms.sum() - 1) < 1e-12 and np.array_equal(xs, xg),
              "gresho: the glass's positions are used as they are, equal masses summing to 1")

    # 5. The 3-D sound wave on a glass relaxed in the run (no file): 8^3, A = 1e-2, one period;
    #    the wave speed is measured by the phase fit (c_fit/c - 1): on the 8^3 lattice the wave is
    #    5% slow (measured -0.051), on the glass it is fast instead (measured +0.043).
    #    (The classic scheme with the cubic spline, as these figures were measured: the shipped
    #    file has IAD with Wendland C4.)
    classic = ["-sph_scheme", "classic", "-sph_kernel", "cubic", "-sph_neighbours", "0"]
    r_l = run("soundwave3d", "-scene_n", "8", "-scene_amplitude", "1e-2", "-ts_atol", "1e-4", *classic,
              folder=os.path.join(tmp, "swl"))
    r_g = run("soundwave3d", "-scene_n", "8", "-scene_amplitude", "1e-2", "-ts_atol", "1e-4",
              "-scene_ic", "glass", *classic, folder=os.path.join(tmp, "swg"))
    cl, cg = last(r_l, "c_fit/c-1"), last(r_g, "c_fit/c-1")
    check(r_l["rc"] == 0 and -0.07 < cl < -0.035, f"soundwave3d 8^3 lattice: c_fit/c - 1 = {cl:+.4f} in (-0.07, -0.035)" + why(r_l))
    check(r_g["rc"] == 0 and 0.02 < cg < 0.065 and "relaxed in" in r_g["log"],
          f"soundwave3d 8^3 glass (relaxed in the run): c_fit/c - 1 = {cg:+.4f} in (0.02, 0.065)" + why(r_g))

    # 6. A glass of the wrong dimension, and -scene_glass without -scene_ic glass, are refused.
    r = run("soundwave3d", "-scene_n", "8", "-scene_ic", "glass", "-scene_glass", g2, folder=os.path.join(tmp, "bad1"))
    check(r["rc"] != 0 and "not a periodic 3-D unit box" in r["log"], "soundwave3d refuses a 2-D glass" + r["log"][-200:])
    r = run("gresho", "-scene_glass", g2, folder=os.path.join(tmp, "bad2"))
    check(r["rc"] != 0 and "needs -scene_ic glass" in r["log"], "gresho: -scene_glass needs -scene_ic glass")

checks.finish()
