#!/usr/bin/python3
"""`sphark run` on the verification scenes end to end: the linear sound wave (second-order
convergence, amplitude-normalised error bounds), the Gresho-Chan vortex (L1(v_phi) bound, the
Balsara switch's benefit) and the Noh implosion (runs to the end without NaN or step collapse,
L1(rho) bounds, first-order convergence in 1-D, the post-shock plateau), and the plot scripts'
independent evaluation of the same norms.

Every bound is the value measured on this machine (one thread, default -ts_type arkode) times
the margin stated beside it, so that a regression of more than that breaks it.

Usage: script_scenes_a.py SPHARK_EXE SOURCE_DIR
"""
import math
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks, SceneRunner, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)


def ok_run(res, key):
    return res["rc"] == 0 and key in res["final"] and math.isfinite(res["final"][key])


def snapshot_finite(path):
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        return all(np.isfinite(g[k][:]).all() for k in ("Coordinates", "Velocities", "Density",
                                                         "InternalEnergy", "Pressure"))


def plot(script, snap, *extra):
    p = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "examples", script), snap,
                        snap[:-5] + ".png", *extra], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout + p.stderr


with tempfile.TemporaryDirectory() as tmp:
    # --- 1. Linear sound wave, 1-D (A = 1e-4, one period, no dissipation) -------------------
    sw = {}
    for n in (32, 64):
        sw[n] = run("soundwave1d", "-scene_n", str(n), folder=os.path.join(tmp, f"sw{n}"))
        check(ok_run(sw[n], "L1(v)/cA"), f"soundwave1d n = {n} runs to t = 1" + why(sw[n]))
    if ok_run(sw[32], "L1(v)/cA") and ok_run(sw[64], "L1(v)/cA"):
        e32, e64 = sw[32]["final"]["L1(v)/cA"], sw[64]["final"]["L1(v)/cA"]
        order = math.log2(e32 / e64)
        print(f"     soundwave1d: L1(v)/cA {e32:.5g} (n = 32), {e64:.5g} (n = 64), "
              f"order {order:.3f}; "
              f"L1(rho)/A {sw[64]['final']['L1(rho)/A']:.5g} (n = 64)")
        # Measured order 1.98 (kh -> kh/2: the cubic spline's O((kh)^2) dispersion error).
        check(order > 1.5, f"soundwave1d: L1(v) convergence order 32 -> 64 = {order:.3f} > 1.5")
        # Measured 0.025773 (n = 32) and 0.0065161 / 0.0065612 (n = 64): margin 1.1.
        check(e32 < 0.0284, f"soundwave1d n = 32: L1(v)/cA = {e32:.5g} < 0.0284")
        check(e64 < 0.00717, f"soundwave1d n = 64: L1(v)/cA = {e64:.5g} < 0.00717")
        check(sw[64]["final"]["L1(rho)/A"] < 0.00722,
              f"soundwave1d n = 64: L1(rho)/A = {sw[64]['final']['L1(rho)/A']:.5g} < 0.00722")
        # The initial density perturbation has the right sign and size: measured 0.00102 at t = 0
        # (displacing the wrong way would give ~1.27).
        e0 = sw[64]["first"].get("L1(rho)/A", float("nan"))
        check(e0 < 0.0015,
              f"soundwave1d n = 64, t = 0: L1(rho)/A = {e0:.4g} < 0.0015 (the IC is the wave)")
        # The time error is negligible: a tight adaptive run changes L1(v) by < 1%
        # (measured 0.001%).
        tight = run("soundwave1d", "-scene_n", "64", "-ts_type", "arkode", "-ts_rtol", "1e-10",
                    "-ts_atol", "1e-12", "-sph_cfl", "0.3",
                    folder=os.path.join(tmp, "swt"))
        et = tight["final"].get("L1(v)/cA", float("nan"))
        check(ok_run(tight, "L1(v)/cA") and abs(et / e64 - 1) < 0.01,
              f"soundwave1d: ARKODE at rtol 1e-10 L1(v)/cA {et:.6g} within 1% of {e64:.6g} "
              "(time error negligible)")
        # Linear regime and amplitude normalisation: A = 1e-3 within 2% of A = 1e-4
        # (measured 0.05%).
        big = run("soundwave1d", "-scene_n", "64", "-scene_amplitude", "1e-3",
                  folder=os.path.join(tmp, "swa"))
        ea = big["final"].get("L1(v)/cA", float("nan"))
        check(ok_run(big, "L1(v)/cA") and abs(ea / e64 - 1) < 0.02,
              f"soundwave1d: A = 1e-3 gives L1(v)/cA {ea:.6g}, within 2% of A = 1e-4")
        snap = os.path.join(tmp, "sw64", "soundwave1d_0001.hdf5")
        rc, out = plot("plot_soundwave.py", snap)
        m = re.search(r"L1\(v\)/cA ([0-9.eE+-]+)", out)
        good = rc == 0 and m and abs(float(m.group(1)) / e64 - 1) < 1e-4
        check(good and os.path.exists(snap[:-5] + ".png"),
              "plot_soundwave.py: exit 0, PNG written, its L1(v)/cA agrees with the run's"
              + ("" if rc == 0 else ": " + out[-300:]))
        rc, _ = plot("plot_soundwave.py", snap, "--max-l1", "0.001")
        check(rc == 1, "plot_soundwave.py --max-l1 0.001 fails (exit %d)" % rc)

    # --- 2. Linear sound wave, 2-D, 32 x 32 ------------------------------------------------
    r = run("soundwave2d", folder=os.path.join(tmp, "sw2d"))
    check(ok_run(r, "L1(v)/cA"), "soundwave2d (32 x 32) runs to t = 1" + why(r))
    if ok_run(r, "L1(v)/cA"):
        ev, er = r["final"]["L1(v)/cA"], r["final"]["L1(rho)/A"]
        print(f"     soundwave2d 32 x 32: L1(v)/cA {ev:.5g}, L1(rho)/A {er:.5g}")
        # Measured 0.0032583 and 0.0046448: margin 1.1.
        check(ev < 0.00358, f"soundwave2d: L1(v)/cA = {ev:.5g} < 0.00358")
        check(er < 0.00511, f"soundwave2d: L1(rho)/A = {er:.5g} < 0.00511")

    # --- 3. Gresho-Chan vortex, 24 x 24 to t = 1 ------------------------------------------
    # The earlier defaults (classic scheme, cubic spline, Balsara switch) keep their bounds; the
    # shipped ones (IAD, reconstructed viscosity, Wendland C4 at 60 neighbours) have their own.
    old = ["-sph_scheme", "classic", "-sph_av_reconstruct", "false", "-sph_kernel", "cubic",
           "-sph_neighbours", "0"]
    gb = run("gresho", "-scene_n", "24", *old, "-sph_av_switch", "balsara", folder=os.path.join(tmp, "gb"))
    gn = run("gresho", "-scene_n", "24", *old, "-sph_av_switch", "none", folder=os.path.join(tmp, "gn"))
    gi = run("gresho", "-scene_n", "24", folder=os.path.join(tmp, "gi"))
    check(ok_run(gb, "L1(v_phi)"), "gresho 24 x 24 (Balsara) runs to t = 1" + why(gb))
    check(ok_run(gn, "L1(v_phi)"), "gresho 24 x 24 (no switch) runs to t = 1" + why(gn))
    check(ok_run(gi, "L1(v_phi)"), "gresho 24 x 24 (shipped: iad, C4) runs to t = 1" + why(gi))
    if ok_run(gi, "L1(v_phi)"):
        li = gi["final"]["L1(v_phi)"]
        print(f"     gresho 24 x 24, t = 1, shipped options: L1(v_phi) {li:.5g} ({gi['steps']} steps)")
        # Measured 0.085948: margin 1.1.
        check(li < 0.0945, f"gresho (iad, C4 at 60 neighbours): L1(v_phi) = {li:.5g} < 0.0945")
    if ok_run(gb, "L1(v_phi)") and ok_run(gn, "L1(v_phi)"):
        lb, ln = gb["final"]["L1(v_phi)"], gn["final"]["L1(v_phi)"]
        print(f"     gresho 24 x 24, t = 1: L1(v_phi) {lb:.5g} (Balsara, {gb['steps']} steps), "
              f"{ln:.5g} (no switch, {gn['steps']} steps)")
        # Measured 0.22206 (Balsara): margin 1.1.
        check(lb < 0.244, f"gresho (Balsara): L1(v_phi) = {lb:.5g} < 0.244")
        # Measured ratio 0.756: the switch keeps the viscosity out of the shear flow.
        check(lb < 0.85 * ln,
              f"gresho: the Balsara switch helps, L1 {lb:.4g} < 0.85 x {ln:.4g} (no switch)")
        snap = os.path.join(tmp, "gb", "gresho_0001.hdf5")
        rc, out = plot("plot_gresho.py", snap)
        m = re.search(r"L1\(v_phi\) ([0-9.eE+-]+)", out)
        check(rc == 0 and m and abs(float(m.group(1)) / lb - 1) < 1e-4,
              "plot_gresho.py: exit 0, its L1(v_phi) agrees with the run's"
              + ("" if rc == 0 else ": " + out[-300:]))

    # --- 4. Noh implosion, 1-D: 100 and 200 particles on [-1, 1] to t = 0.6 ---------------
    noh = {}
    for n in (100, 200):
        folder = os.path.join(tmp, f"noh1d_{n}")
        noh[n] = r = run("noh1d", "-scene_n", str(n), folder=folder)
        good = ok_run(r, "L1(rho)") and snapshot_finite(os.path.join(folder, "noh1d_0001.hdf5"))
        check(good, f"noh1d n = {n} runs to t = 0.6, no NaN" + why(r))
    if ok_run(noh[100], "L1(rho)") and ok_run(noh[200], "L1(rho)"):
        f1, f2 = noh[100]["final"], noh[200]["final"]
        order = math.log2(f1["L1(rho)"] / f2["L1(rho)"])
        print(f"     noh1d: L1(rho) {f1['L1(rho)']:.5g} (n = 100, {noh[100]['steps']} steps), "
              f"{f2['L1(rho)']:.5g} (n = 200, {noh[200]['steps']} steps), order {order:.3f}; "
              f"plateau {f1['rho_post']:.5g}, {f2['rho_post']:.5g}")
        # Measured 639 steps (n = 100): margin 1.25; a step collapse takes thousands.
        check(noh[100]["steps"] < 800,
              f"noh1d n = 100: {noh[100]['steps']} steps < 800 (no step collapse)")
        # Measured 0.12905: margin 1.1.
        check(f1["L1(rho)"] < 0.142, f"noh1d n = 100: L1(rho) = {f1['L1(rho)']:.5g} < 0.142")
        # Measured order 1.01 (a shock: first order).
        check(order > 0.8, f"noh1d: L1(rho) convergence order 100 -> 200 = {order:.3f} > 0.8")
        # Measured 3.9945: within 1% of 4.
        check(abs(f1["rho_post"] / 4 - 1) < 0.01,
              f"noh1d: plateau median rho {f1['rho_post']:.5g} within 1% of 4")

    # --- 5. Noh implosion, 2-D: 48 x 48 on [-1, 1]^2 to t = 0.6 ---------------------------
    folder = os.path.join(tmp, "noh2d")
    r = run("noh2d", "-scene_n", "48", folder=folder)
    snap = os.path.join(folder, "noh2d_0001.hdf5")
    good = ok_run(r, "L1(rho)") and snapshot_finite(snap)
    check(good, "noh2d 48 x 48 runs to t = 0.6, no NaN" + why(r))
    if good:
        f = r["final"]
        print(f"     noh2d 48 x 48: L1(rho) {f['L1(rho)']:.5g}, L1(v) {f['L1(v)']:.5g}, "
              f"plateau {f['rho_post']:.5g}, "
              f"{r['steps']} steps, {r['rejected']} rejected")
        # Measured 376 steps: margin 1.3.
        check(r["steps"] < 490, f"noh2d: {r['steps']} steps < 490 (no step collapse)")
        # Measured 2.753: margin 1.1.
        check(f["L1(rho)"] < 3.03, f"noh2d: L1(rho) = {f['L1(rho)']:.5g} < 3.03")
        # Measured 12.737 (-20%: wall heating and the 3-smoothing-length-wide shock at this
        # resolution; 13.86 at 64 x 64): at least 12.0 (-25%), not above 16.8 (+5%).
        check(12.0 < f["rho_post"] < 16.8,
              f"noh2d: plateau median rho {f['rho_post']:.5g} in (12.0, 16.8) (exact 16)")
        rc, out = plot("plot_noh.py", snap)
        m = re.search(r"L1\(rho\) ([0-9.eE+-]+)", out)
        check(rc == 0 and m and abs(float(m.group(1)) / f["L1(rho)"] - 1) < 1e-4,
              "plot_noh.py: exit 0, its L1(rho) agrees with the run's"
              + ("" if rc == 0 else ": " + out[-300:]))
        rc, _ = plot("plot_noh.py", snap, "--max-rel-l1", "0.05")
        check(rc == 1, "plot_noh.py --max-rel-l1 0.05 fails (exit %d)" % rc)

    # --- 6. The 3-D scenes at 8^3 (smoke tests: the resolved runs take minutes) ----------------
    r = run("soundwave3d", "-scene_n", "8", folder=os.path.join(tmp, "sw3d"))
    ev = r["final"].get("L1(v)/cA", float("nan"))
    # Measured 0.181 with the shipped IAD + Wendland C4 at 100 neighbours (the classic scheme with
    # the cubic spline: 0.22683, bound 0.25, a phase error of 4-6% at any resolution).
    check(ok_run(r, "L1(v)/cA") and ev < 0.2,
          f"soundwave3d 8^3 runs, L1(v)/cA = {ev:.5g} < 0.2" + why(r))
    # The wave speed at the shipped 16^3: -1.58% measured (it converges at second order, -0.43%
    # at 32^3); the classic scheme on this lattice: -4.2%.
    r = run("soundwave3d", folder=os.path.join(tmp, "sw3d16"))
    cf = r["final"].get("c_fit/c-1", float("nan"))
    check(ok_run(r, "c_fit/c-1") and -0.02 < cf < -0.012,
          f"soundwave3d 16^3: c_fit/c - 1 = {cf:+.5f} in (-0.02, -0.012)" + why(r))
    folder = os.path.join(tmp, "noh3d")
    r = run("noh3d", "-scene_n", "8", folder=folder)
    # Measured 60 steps: margin 1.3 (at 8^3 the shock is unresolved: only that it runs).
    good = ok_run(r, "L1(rho)") and snapshot_finite(os.path.join(folder, "noh3d_0001.hdf5"))
    check(good and r["steps"] < 78,
          f"noh3d 8^3 runs to t = 0.6, no NaN, {r.get('steps')} steps < 78" + why(r))

    # --- 7. Bad scene options ----------------------------------------------------------------
    for scene, args, needle in [("soundwave1d", ["-scene_amplitude", "0.5"], "amplitude"),
                                ("noh1d", ["-scene_n", "9"], "even"),
                                ("gresho", ["-scene_n", "2"], "at least")]:
        r = run(scene, *args, folder=os.path.join(tmp, "bad"))
        check(r["rc"] != 0 and needle in r["log"] and "Segmentation" not in r["log"],
              f"{scene} {' '.join(args)} -> exit {r['rc']}, says '{needle}'")

checks.finish()
