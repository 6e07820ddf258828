#!/usr/bin/python3
"""`sphark run` on the Sedov-Taylor blast, Kelvin-Helmholtz and square scenes end to end, at small
resolutions (the whole script takes well under 3 minutes on one thread).

Usage: script_scenes_b.py SPHARK_EXE SOURCE_DIR
"""
import math
import os
import re
import subprocess
import sys
import tempfile

from sphark_testing import Checks, SceneRunner, last

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)

with tempfile.TemporaryDirectory() as tmp:
    # 1. Sedov 2-D, 32^2 particles, t = 0.1: shock radius (centre of the densest radial bin)
    #    within 5% of R(t) (measured -1.5%), L1(rho) inside R (measured 0.496).
    r = run("sedov2d", "-scene_n", "32", folder=os.path.join(tmp, "sedov"))
    check(r["rc"] == 0 and r["errors"], "sedov2d 32^2 runs" + ("" if r["rc"] == 0 else ": " + r["log"][-400:]))
    e = last(r, "R_peak_rel")
    check(abs(e) < 0.05, f"sedov2d 32^2: |R_peak/R - 1| = {abs(e):.4f} < 0.05")
    l1 = last(r, "L1(rho)")
    check(l1 < 0.55, f"sedov2d 32^2: L1(rho) inside R = {l1:.4f} < 0.55 (measured 0.496)")
    hm = last(r, "R_shock_rel")
    check(0 < hm < 0.12, f"sedov2d 32^2: half-maximum radius {hm:+.4f} ahead of R by < 12% (measured +8.4%)")
    snap = os.path.join(tmp, "sedov", "sedov2d_0001.hdf5")
    p = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "examples", "plot_sedov.py"), snap,
                        os.path.join(tmp, "sedov.png")], capture_output=True, text=True, timeout=300)
    check(p.returncode == 0 and "xi0 = 1.1537" in p.stdout,
          f"plot_sedov.py agrees (exit {p.returncode}): {p.stdout.strip()[:200]}")
    # The all-particle L1 (SWIFT's norm) as the run prints it, against plot_sedov.py's own from
    # the snapshot (its exact profile is tabulated independently).
    l1_all = last(r, "L1(rho,all)")
    m = re.search(r"all particles (\S+)", p.stdout)
    check(m is not None and abs(float(m.group(1)) - l1_all) < 2e-3 * max(l1_all, 1e-3),
          f"sedov2d 32^2: L1(rho, all particles) {l1_all:.4f} as printed, "
          f"{m.group(1) if m else '?'} from the snapshot")

    # 2. Square test, -scene_n 16 (256 particles in the square, 192 outside), t = 0.5: without
    #    conductivity the corners round off (corner_rel measured -0.153), with -sph_ac_alpha 1
    #    they do not (measured +0.052).
    no_ac = run("square2d", "-scene_n", "16", "-ts_max_time", "0.5", "-sph_ac_alpha", "0",
                folder=os.path.join(tmp, "sq0"))
    ac = run("square2d", "-scene_n", "16", "-ts_max_time", "0.5", "-sph_ac_alpha", "1",
             folder=os.path.join(tmp, "sq1"))
    c0, c1 = last(no_ac, "corner_rel"), last(ac, "corner_rel")
    check(no_ac["rc"] == 0 and c0 < -0.12, f"square2d no AC: corners round off, corner_rel {c0:+.4f} < -0.12")
    check(ac["rc"] == 0 and c1 > -0.03, f"square2d AC: corners kept, corner_rel {c1:+.4f} > -0.03")

    # 3. Kelvin-Helmholtz 32^2 with options/kh2d.opts (IAD with the reconstructed viscosity,
    #    quintic, Balsara, ARKODE BS3 at 1e-2), t = 1: M(0) is the seed 0.01; after the initial
    #    transient (minimum near t = 0.4) the mode grows at every snapshot, the fitted rate over
    #    [0.5, 1] exceeds 1.6 (measured 2.11; the former classic default's was 1.67, bound 1.2) and
    #    M(1) > 0.016 (measured 0.0197; classic 0.0164, bound 0.013); with the classic scheme and
    #    no Balsara switch the viscosity damps it (M(1) measured 0.0038: asserted < 0.008).
    def kh_series(*args, name):
        r = run("kh2d", "-scene_n", "32", "-ts_max_time", "1", "-snapshot_dt", "0.1", *args,
                folder=os.path.join(tmp, name))
        return r, [s.get("mode_amplitude", float("nan")) for s in r["errors"]]

    kh, amps = kh_series(name="kh")
    check(kh["rc"] == 0 and len(amps) == 11 and all(math.isfinite(a) for a in amps),
          f"kh2d 32^2 runs, 11 finite mode amplitudes ({len(amps)})")
    if len(amps) == 11:
        check(abs(amps[0] - 0.01) < 1e-4, f"kh2d: M(0) = {amps[0]:.5f} = 0.01 (the seeded vy amplitude)")
        grows = all(b > a for a, b in zip(amps[4:], amps[5:]))
        check(grows, "kh2d: M grows at every snapshot from t = 0.4 to 1: " + " ".join(f"{a:.4f}" for a in amps[4:]))
        rate = (math.log(amps[10]) - math.log(amps[5])) / 0.5
        check(rate > 1.6, f"kh2d: growth rate over [0.5, 1] = {rate:.3f} > 1.6 (measured 2.11)")
        check(amps[10] > 0.016, f"kh2d: M(1) = {amps[10]:.5f} > 0.016 (measured 0.0197)")
    kh0, amps0 = kh_series("-sph_scheme", "classic", "-sph_av_reconstruct", "false", "-sph_av_switch", "none",
                           name="kh0")
    check(kh0["rc"] == 0 and len(amps0) == 11 and amps0[-1] < 0.008,
          f"kh2d, classic scheme without the Balsara switch: M(1) = {amps0[-1] if amps0 else float('nan'):.5f} < 0.008 (viscosity damps the mode)")

    # 3b. The equal-mass hexagonal lattice (-scene_lattice hex -scene_masses equal), n = 32, at
    #     t = 0: one mass, total mass 3/2, summation density within 3% of rho(y) (measured 2.7%),
    #     M(0) = 0.01.
    r = run("kh2d", "-scene_n", "32", "-scene_lattice", "hex", "-scene_masses", "equal",
            "-ts_max_time", "1e-6", folder=os.path.join(tmp, "khhex"))
    check(r["rc"] == 0, "kh2d hex/equal runs" + ("" if r["rc"] == 0 else ": " + r["log"][-300:]))
    if r["rc"] == 0:
        import h5py
        import numpy as np
        with h5py.File(os.path.join(tmp, "khhex", "kh2d_0000.hdf5"), "r") as f:
            g = f["PartType0"]
            y, m, rho = g["Coordinates"][:, 1], g["Masses"][:], g["Density"][:]
        yy = np.where(y < 0.5, y, 1 - y)
        prof = np.where(yy < 0.25, 1 + 0.5 * np.exp((yy - 0.25) / 0.025), 2 - 0.5 * np.exp((0.25 - yy) / 0.025))
        check(m.max() == m.min() and abs(m.sum() - 1.5) < 1e-12,
              f"kh2d hex/equal: {len(m)} equal masses, total {m.sum():.15f} = 1.5")
        dev = float(np.max(np.abs(rho / prof - 1)))
        check(dev < 0.03, f"kh2d hex/equal: max |rho_SPH / rho(y) - 1| = {dev:.4f} < 0.03 (measured 0.0266)")
        m0 = r["errors"][0].get("mode_amplitude", float("nan")) if r["errors"] else float("nan")
        check(abs(m0 - 0.01) < 1e-4, f"kh2d hex/equal: M(0) = {m0:.5f} = 0.01")

    # 4. Bad input.
    for scene, args, needle in [("square2d", ["-scene_n", "10"], "multiple of 4"),
                                ("sedov2d", ["-scene_e", "-1"], "positive"),
                                ("kh2d", ["-scene_n", "4"], "at least 8")]:
        r = run(scene, *args, folder=os.path.join(tmp, "bad"))
        check(r["rc"] != 0 and needle in r["log"], f"{scene} {' '.join(args)}: exit {r['rc']}, says '{needle}'")

checks.finish()
