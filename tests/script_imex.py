#!/usr/bin/python3
"""`sphark run` with implicit physics end to end: IMEX (ARKODE ARKStep, PETSc arkimex) against the
exact solutions of the diffusion, shear-wave and cooling scenes, against the explicit treatment, the
temporal order of ARKODE's ARK pairs, and the bad inputs of an implicit method (about a minute on
one thread).

Usage: script_imex.py SPHARK_EXE SOURCE_DIR
"""
import math
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import CODE_DEFAULTS, Checks, SceneRunner, last

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
# The Sod tube at the code's integrator settings (its bounds were measured there), not at its
# options file's, which are tuned for ARKODE's default pair.
run = SceneRunner(EXE, SRC, base=CODE_DEFAULTS, scenes={"sod1d"})


def final_snapshot(folder, scene):
    with h5py.File(os.path.join(folder, scene + "_0001.hdf5"), "r") as f:
        return f["PartType0/Velocities"][:], f["PartType0/InternalEnergy"][:]


def tail(res):
    return "" if res["rc"] == 0 else ": " + res["log"][-300:]


with tempfile.TemporaryDirectory() as tmp:
    # 1. Diffusion 1-D, 600 particles, kappa = 10 (diffusion number 282): IMEX steps far beyond the
    #    explicit limit, the error at the spatial level (measured L1 9.0e-6, 18 steps).
    r = run("diffusion1d", "-scene_n", "600", "-sph_conductivity", "10", folder=os.path.join(tmp, "d1"))
    check(r["rc"] == 0, "diffusion1d IMEX runs" + tail(r))
    l1 = last(r, "L1(e)/A")
    check(l1 < 2e-5, f"diffusion1d IMEX: L1(e)/A = {l1:.3g} < 2e-5 (measured 9.0e-6)")
    t_end = 1.5 * 0.05 ** 2 / 10
    ratio = t_end / max(r["steps"], 1) / r["explicit_limit"]
    check(ratio >= 50, f"diffusion1d IMEX: mean step {ratio:.0f}x the explicit diffusion limit (>= 50)")
    check(abs(r["energy"]) < 1e-12, f"diffusion1d: energy conserved, {r['energy']:.2e}")

    snap = os.path.join(tmp, "d1", "diffusion1d_0001.hdf5")
    p = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "examples", "plot_diffusion.py"), snap,
                        os.path.join(tmp, "d1.png")], capture_output=True, text=True, timeout=120)
    m = re.search(r"L1\(e\)/A = (\S+)", p.stdout)
    check(p.returncode == 0 and m and abs(float(m.group(1)) - l1) < 0.01 * l1,
          f"plot_diffusion.py agrees with the run's L1 (exit {p.returncode}): {p.stdout.strip()[:150]}")

    # 2. PETSc arkimex on the same split: the same error.
    a = run("diffusion1d", "-scene_n", "600", "-sph_conductivity", "10", "-ts_type", "arkimex",
            folder=os.path.join(tmp, "d1a"))
    la = last(a, "L1(e)/A")
    check(a["rc"] == 0 and abs(la - l1) < 0.2 * l1 + 2e-6,
          f"diffusion1d arkimex: L1(e)/A = {la:.3g} agrees with arkode's {l1:.3g}" + tail(a))

    q = run("diffusion1d", "-scene_n", "600", "-sph_conductivity", "10", "-arkode_dq_jtimes",
            folder=os.path.join(tmp, "d1q"))
    lq = last(q, "L1(e)/A")
    check(q["rc"] == 0 and abs(lq - l1) < 0.2 * l1 + 2e-6,
          f"diffusion1d difference-quotient J v: L1(e)/A = {lq:.3g} agrees with {l1:.3g}" + tail(q))

    # 3. IMEX and explicit agree at tight tolerance (measured 3.7e-10).
    tight = ["-scene_n", "100", "-ts_rtol", "1e-10", "-ts_atol", "1e-12"]
    ri = run("diffusion1d", *tight, folder=os.path.join(tmp, "di"))
    re_ = run("diffusion1d", *tight, "-arkode_imex", "0", folder=os.path.join(tmp, "de"))
    if ri["rc"] == 0 and re_["rc"] == 0:
        ei, ee = final_snapshot(os.path.join(tmp, "di"), "diffusion1d")[1], final_snapshot(os.path.join(tmp, "de"), "diffusion1d")[1]
        d = float(np.abs(ei - ee).max())
        check(d < 1e-8, f"diffusion1d: IMEX and explicit agree at rtol 1e-10, max |de| = {d:.2e} < 1e-8")
    else:
        check(False, "diffusion1d tight runs" + tail(ri) + tail(re_))

    # 3b. Snapshots at exact times and a restart from one (the scene scoring the restarted run)
    #     reach the straight run's error (measured 3.4748e-5 for all three).
    st = run("diffusion1d", folder=os.path.join(tmp, "st"))
    sg = run("diffusion1d", "-snapshot_dt", "0.2", folder=os.path.join(tmp, "sg"))
    rs = run("diffusion1d", "-i", os.path.join(tmp, "sg", "diffusion1d_0001.hdf5"), "-scene", "diffusion1d",
             folder=os.path.join(tmp, "rs"))
    e_st, e_sg, e_rs = (last(x, "L1(e)/A") for x in (st, sg, rs))
    check(all(x["rc"] == 0 for x in (st, sg, rs)) and abs(e_sg - e_st) < 0.02 * e_st
          and abs(e_rs - e_st) < 0.02 * e_st,
          f"diffusion1d: straight {e_st:.5g}, with snapshots {e_sg:.5g}, restarted {e_rs:.5g} agree" + tail(rs))

    # 4. Diffusion 2-D, 24^2 (measured L1 4.5e-4).
    r2 = run("diffusion2d", "-scene_n", "24", folder=os.path.join(tmp, "d2"))
    l2 = last(r2, "L1(e)/A")
    check(r2["rc"] == 0 and l2 < 6e-4, f"diffusion2d 24^2: L1(e)/A = {l2:.3g} < 6e-4" + tail(r2))

    # 5. Shear wave 24^2, nu = 1: decay rate within 2% of nu k^2 (measured -0.88%), energy kept
    #    (viscous heating), and IMEX = explicit at tight tolerance in a moving medium.
    s = run("shearwave2d", "-scene_n", "24", folder=os.path.join(tmp, "sw"))
    rate = last(s, "decay_rate_rel")
    check(s["rc"] == 0 and abs(rate) < 0.02, f"shearwave2d 24^2: decay rate {rate:+.4f} within 2% of nu k^2" + tail(s))
    check(abs(s["energy"]) < 1e-8, f"shearwave2d: energy conserved with the heating, {s['energy']:.2e}")
    tight = ["-scene_n", "16", "-ts_rtol", "1e-10", "-ts_atol", "1e-13"]
    si = run("shearwave2d", *tight, folder=os.path.join(tmp, "si"))
    se = run("shearwave2d", *tight, "-arkode_imex", "0", folder=os.path.join(tmp, "se"))
    if si["rc"] == 0 and se["rc"] == 0:
        vi = final_snapshot(os.path.join(tmp, "si"), "shearwave2d")[0]
        ve = final_snapshot(os.path.join(tmp, "se"), "shearwave2d")[0]
        d = float(np.abs(vi - ve).max() / np.abs(ve).max())
        check(d < 1e-8, f"shearwave2d: IMEX and explicit agree at rtol 1e-10, {d:.2e} < 1e-8 relative")
    else:
        check(False, "shearwave2d tight runs" + tail(si) + tail(se))

    # 5b. A moving medium: Sod with conduction. With the geometry of the evaluated state
    #     (default) the IMEX time error follows the tolerance (measured 1.9e-6 at rtol 1e-6);
    #     with the last explicit evaluation's (frozen) it lags the motion (2.3e-5).
    sod = ["-sph_conductivity", "0.002", "-scene_n", "450"]
    ref = run("sod1d", *sod, "-arkode_imex", "0", "-ts_rtol", "1e-10", "-ts_atol", "1e-10",
              folder=os.path.join(tmp, "sref"))
    cur = run("sod1d", *sod, "-ts_rtol", "1e-6", "-ts_atol", "1e-6", folder=os.path.join(tmp, "scur"))
    frz = run("sod1d", *sod, "-ts_rtol", "1e-6", "-ts_atol", "1e-6", "-sph_implicit_geometry", "frozen",
              folder=os.path.join(tmp, "sfrz"))
    if all(x["rc"] == 0 for x in (ref, cur, frz)):
        vr = final_snapshot(os.path.join(tmp, "sref"), "sod1d")[0][:, 0]
        ec = float(np.abs(final_snapshot(os.path.join(tmp, "scur"), "sod1d")[0][:, 0] - vr).mean())
        ef = float(np.abs(final_snapshot(os.path.join(tmp, "sfrz"), "sod1d")[0][:, 0] - vr).mean())
        check(ec < 5e-6 and ec < 0.3 * ef,
              f"sod1d + conduction IMEX: time error {ec:.2e} < 5e-6 (current geometry), frozen {ef:.2e}")
    else:
        check(False, "sod1d + conduction runs" + tail(ref) + tail(cur) + tail(frz))

    # 6. Cooling: adaptive IMEX to 1e-6 (measured 4.6e-8); fixed-step order of the ARK pairs from 16
    #    to 32 steps (measured 2.75, 3.83, 4.81 for ARK324L2SA, ARK436L2SA, ARK548L2SA).
    c = run("cooling", folder=os.path.join(tmp, "c"))
    ec = last(c, "e_rel")
    check(c["rc"] == 0 and ec < 1e-6, f"cooling adaptive IMEX: e_rel = {ec:.3g} < 1e-6" + tail(c))
    for table, order in [("ARK324L2SA", 2.5), ("ARK436L2SA", 3.5), ("ARK548L2SA", 4.3)]:
        errs = []
        for nsteps in (16, 32):
            f = run("cooling", "-arkode_ark_table", table, "-arkode_fixed_dt", repr(0.006 / nsteps),
                    "-ts_rtol", "1e-12", "-ts_atol", "1e-14", "-arkode_max_nonlin_iters", "20",
                    folder=os.path.join(tmp, "c" + table + str(nsteps)))
            errs.append(last(f, "e_rel") if f["rc"] == 0 else math.nan)
        p = math.log2(errs[0] / errs[1]) if all(e > 0 for e in errs) else math.nan
        check(p > order, f"cooling {table}: observed order {p:.2f} > {order} ({errs[0]:.3g} -> {errs[1]:.3g})")

    # 7. Bad input: a clear message and a non-zero exit, no hang.
    for scene, args, needle in [
            ("sod1d", ["-arkode_imex"], "no implicit physics is on"),
            ("sod1d", ["-ts_type", "arkimex"], "no implicit physics is on"),
            ("cooling", ["-sph_cooling_rate", "1e6", "-arkode_max_nonlin_iters", "1",
                         "-arkode_max_conv_fails", "1"], "Newton-Krylov solve failed"),
            ("cooling", ["-arkode_ark_table", "FOO"], "Unknown ARKODE IMEX pair"),
            ("cooling", ["-sph_cooling_beta", "0.5"], "must be >= 1"),
            ("cooling", ["-arkode_erk_table", "ARKODE_HEUN_EULER_2_1_2"], "-arkode_ark_table"),
            ("diffusion1d", ["-sph_static", "0"], "needs -sph_static"),
            ("diffusion1d", ["-sph_conductivity", "-1"], "must be >= 0"),
            ("shearwave2d", ["-sph_eos", "isothermal", "-sph_conductivity", "1"], "-sph_eos ideal")]:
        b = run(scene, *args, folder=os.path.join(tmp, "bad"), timeout=60)
        check(b["rc"] != 0 and needle in b["log"] and "Traceback" not in b["log"],
              f"{scene} {' '.join(args)}: exit {b['rc']}, says '{needle}'"
              + ("" if needle in b["log"] else ": " + b["log"][-300:]))

checks.finish()
