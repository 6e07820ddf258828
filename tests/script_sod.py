#!/usr/bin/python3
"""`sphark run` on the Sod shock tube end to end: accuracy against the exact solution for every
integrator family, energy conservation following the tolerance, the other physics options,
snapshots and restarts, and bad input.

Usage: script_sod.py SPHARK_EXE SOURCE_DIR
"""
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks, SceneRunner

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check


def run(*args, folder):
    res = SceneRunner(EXE, SRC)("sod1d", *args, folder=folder)
    f = res["final"]
    if "L1(rho)" in f:
        res["l1_rho"], res["l1_v"], res["l1_p"] = f["L1(rho)"], f["L1(v)"], f["L1(P)"]
    if res["steps"] >= 0:
        res["dE"] = res["energy"]
    return res


def ok_run(res):
    return res["rc"] == 0 and "l1_rho" in res and np.isfinite(res["l1_rho"])


with tempfile.TemporaryDirectory() as tmp:
    # 1. The default integrator (arkode, adaptive 3rd order) at the default resolution.
    base = run(folder=tmp)
    check(ok_run(base), "default Sod run completes" + ("" if ok_run(base) else ": " + base["log"][-500:]))
    if not ok_run(base):
        sys.exit(1)
    print(f"     default: L1(rho) {base['l1_rho']:.5f}, L1(v) {base['l1_v']:.5f}, L1(P) {base['l1_p']:.5f}, "
          f"{base['steps']} steps, {base['fevals']} F evaluations")
    check(base["l1_rho"] < 0.004, f"L1(rho) = {base['l1_rho']:.5f} < 0.004 at t = 0.2, N = 900")

    # 2. Every integrator family within 20% of the default's L1, each at settings that make
    # its time error small (the options file's CFL 0.8 and rtol 1e-2 are measured for ARKODE's
    # default pair; the leapfrog is not stable at CFL 0.8, CVODE's error estimate too loose).
    tight = ["-ts_rtol", "1e-6", "-ts_atol", "1e-6", "-sph_cfl", "0.3"]
    for family in [["-ts_type", "cvode"], ["-ts_type", "rk"], ["-ts_type", "ssp"],
                   ["-ts_type", "basicsymplectic"], ["-ts_type", "arkode", "-arkode_order", "5"]]:
        r = run(*family, *tight, folder=tmp)
        good = ok_run(r) and abs(r["l1_rho"] / base["l1_rho"] - 1) < 0.2
        check(good, f"{' '.join(family)}: L1(rho) {r.get('l1_rho', float('nan')):.5f} within 20% of the default"
              + ("" if ok_run(r) else ": " + r["log"][-400:]))

    # 3. Energy conservation follows the tolerance.
    dE = {}
    for tol in ["1e-5", "1e-6", "1e-8"]:
        r = run("-ts_rtol", tol, "-ts_atol", tol, folder=tmp)
        dE[tol] = abs(r.get("dE", float("nan")))
        print(f"     rtol = atol = {tol}: |dE/E| = {dE[tol]:.3e}, {r.get('steps')} steps")
    check(dE["1e-6"] < 1e-4, f"|dE/E| = {dE['1e-6']:.2e} < 1e-4 at -ts_rtol 1e-6")
    check(dE["1e-8"] < dE["1e-5"], f"energy error smaller at 1e-8 ({dE['1e-8']:.2e}) than at 1e-5 ({dE['1e-5']:.2e})")

    # 4. The other physics options run to the end with bounded error.
    for extra in [["-sph_density", "continuity"], ["-sph_eos", "isothermal", "-sph_cs", "1"],
                  ["-sph_av_switch", "balsara"], ["-sph_av_switch", "none"], ["-sph_ac_alpha", "0"],
                  ["-sph_kernel", "quintic"]]:
        r = run(*extra, folder=tmp)
        bound = 0.05 if "isothermal" in extra else 0.004 if "quintic" in extra else 0.01
        # (the isothermal tube is scored against the adiabatic exact solution: only boundedness)
        good = ok_run(r) and r["l1_rho"] < bound
        check(good, f"{' '.join(extra)}: runs to t = 0.2, L1(rho) {r.get('l1_rho', float('nan')):.4f} < {bound}"
              + ("" if ok_run(r) else ": " + r["log"][-400:]))

    # 4b, 4c. The switches (a coefficient per particle in Y): each run's measured L1 with a margin,
    # at the default's cost (their own absolute tolerance), and the snapshot holding the
    # coefficient under SWIFT's name, within its bounds, and not the other switch's.
    def switch_run(option, l1_bound, field, other, upper, floor):
        r = run(*option, folder=tmp)
        good = ok_run(r) and r["l1_rho"] < l1_bound and r["fevals"] < 1.2 * base["fevals"]
        check(good, f"{' '.join(option)}: L1(rho) {r.get('l1_rho', float('nan')):.5f} < {l1_bound}, "
              f"{r.get('fevals')} F evaluations < 1.2 x the default's {base['fevals']}"
              + ("" if ok_run(r) else ": " + r["log"][-400:]))
        with h5py.File(os.path.join(tmp, "sod1d_0001.hdf5"), "r") as f:
            g = f["PartType0"]
            a = g[field][:] if field in g else np.array([])
            check(len(a) == 900 and a.min() >= 0 and a.max() <= upper and a.max() > floor and other not in g,
                  f"{' '.join(option)}: the snapshot holds its coefficient as {field}, in [0, {upper}] "
                  f"(max {a.max() if len(a) else float('nan'):.3f}), no {other}")

    # Viscosity: measured L1 0.00302, 706 F against 694; alpha up to 0.874 at t = 0.2.
    switch_run(["-sph_av_switch", "cullen-dehnen"], 0.0033, "ViscosityParameters", "DiffusionParameters", 2, 0.1)
    # Conductivity: measured L1 0.00234 (between the constant alpha_u = 1's 0.00262 and no
    # conductivity's 0.00231); alpha_u up to 0.073 at the contact at t = 0.2.
    switch_run(["-sph_ac_switch", "sphenix"], 0.0026, "DiffusionParameters", "ViscosityParameters", 1, 0.02)

    # 5. Snapshots: layout, XDMF sidecar, restart from the first snapshot reproduces the run.
    snap0 = os.path.join(tmp, "sod1d_0000.hdf5")
    snap1 = os.path.join(tmp, "sod1d_0001.hdf5")
    base = run(folder=tmp)
    with h5py.File(snap1, "r") as f:
        g = f["PartType0"]
        names = ["Coordinates", "Velocities", "Masses", "ParticleIDs", "Density", "InternalEnergy",
                 "Pressure", "SmoothingLength"]
        check(all(k in g for k in names), "snapshot has " + ", ".join(names))
        check(not any(k in g for k in ("ViscosityParameters", "DiffusionParameters")),
              "a run without switches writes no switch coefficients")
        check(g["Velocities"].shape == (900, 3), "Velocities is N x 3")
        check(abs(f["Header"].attrs["Time"] - 0.2) < 1e-12, "snapshot Time is 0.2")
        check(f["Parameters"].attrs["ts_type"] in (b"arkode", "arkode"), "Parameters record the TS type")
    check(os.path.exists(snap1[:-5] + ".xmf"), "XDMF sidecar written")
    restart = run("-i", snap0, folder=os.path.join(tmp, "restart"))
    check(ok_run(restart) and restart["l1_rho"] == base["l1_rho"],
          f"restart from the t = 0 snapshot reproduces L1(rho) ({restart.get('l1_rho')} vs {base['l1_rho']})")
    snaps = run("-snapshot_dt", "0.05", folder=os.path.join(tmp, "series"))
    files = sorted(os.listdir(os.path.join(tmp, "series")))
    check(ok_run(snaps) and len([f for f in files if f.endswith(".hdf5")]) == 5,
          f"-snapshot_dt 0.05 writes 5 snapshots ({files})")

    # 6. Bad input: a clear message, non-zero exit, no crash.
    bad_nan = os.path.join(tmp, "nan.hdf5")
    bad_neg = os.path.join(tmp, "neg.hdf5")
    for path, value in [(bad_nan, np.nan), (bad_neg, -1.0)]:
        with h5py.File(snap0, "r") as src, h5py.File(path, "w") as dst:
            for k in src:
                src.copy(k, dst)
            e = dst["PartType0/InternalEnergy"][:]
            e[10] = value
            dst["PartType0/InternalEnergy"][:] = e
    cases = [
        (["-ts_type", "bogus"], "bogus"),
        (["-arkode_erk_table", "ARKODE_NO_SUCH_TABLE"], "NO_SUCH_TABLE"),
        (["-scene", "nowhere"], "Unknown scene"),
        (["-sph_gamma", "1"], "greater than 1"),
        (["-sph_gamma", "0.5"], "greater than 1"),
        (["-ts_rtol", "-1e-6"], "negative"),
        (["-sph_atol_v", "-1"], "negative"),
        (["-i", bad_nan], "internal energy"),
        (["-i", bad_neg], "internal energy"),
        (["-i", os.path.join(tmp, "missing.hdf5")], "does not exist"),
        (["-sph_gama", "1.4"], "sph_gama"),
        (["-sph_density", "magic"], "magic"),
    ]
    for args, needle in cases:
        out = os.path.join(tmp, "bad")
        r = run(*args, folder=out)
        good = r["rc"] != 0 and needle.lower() in r["log"].lower() and "Segmentation" not in r["log"]
        left = os.path.isdir(out) and any(f.endswith(".tmp") or ".tmp." in f for f in os.listdir(out))
        check(good and not left, f"bad input {' '.join(args)} -> exit {r['rc']}, says '{needle}'"
              + ("" if good else "\n      output: " + r["log"].strip()[-300:]))
    r = run("-sph_gama", "1.4", "-options_left", folder=os.path.join(tmp, "bad"))
    check(r["rc"] != 0 and "sph_gama" in r["log"], "-options_left reports the misspelled option")
    r = subprocess.run([EXE, "run", "-help"], capture_output=True, text=True, timeout=120)
    needed = ["-scene", "-snapshot_dt", "-snapshot_dir", "-sph_kernel", "-sph_eta", "-sph_density",
              "-sph_gamma", "-sph_av_alpha", "-sph_av_switch", "-sph_ac_alpha", "-sph_cfl",
              "-sph_atol_v", "-ts_type", "-ts_max_time", "-arkode_erk_table", "-scene_n"]
    missing = [o for o in needed if o not in r.stdout]
    check(r.returncode == 0 and not missing, f"run -help lists every option (missing: {missing})")

checks.finish()
