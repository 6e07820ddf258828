#!/usr/bin/python3
"""Work-precision benchmark: for the Sod tube (1-D, and 3-D with 3,888 particles in SWIFT's
geometry) and the linear sound wave (1-D), a sweep
over integrators and tolerances, and over CFL numbers for the leapfrog and for ARKODE's
Bogacki-Shampine pair at rtol 1e-2. For each run: wall time,
F evaluations, steps, rejected steps, L1 error against the exact solution, the time-integration
error alone (mean |v - v_ref| against a reference run at -ts_rtol 1e-11 with Dormand-Prince),
and the energy error. Writes work_precision.csv and work_precision.png. Figures, not a test.

Usage: bench/work_precision.py [EXE] [OUTDIR]      (run from the repository root)
"""
import csv
import os
import re
import subprocess
import sys
import tempfile

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

exe = sys.argv[1] if len(sys.argv) > 1 else "build/sphark"
out = sys.argv[2] if len(sys.argv) > 2 else "out/work_precision"
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.makedirs(out, exist_ok=True)

SCENES = [("Sod 1-D", "sod1d.opts", "L1(rho)", []),
          ("Sod 3-D", "sod3d.opts", "L1(rho)", ["-scene_nl", "12"]),
          ("sound wave 1-D", "soundwave1d.opts", "L1(v)/cA", ["-scene_n", "64"])]
TOLS = ["1e-2", "1e-4", "1e-6", "1e-8"]
ADAPTIVE = [
    ("ARKODE order 2 (Heun-Euler)", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_HEUN_EULER_2_1_2"]),
    ("ARKODE order 3 (Bogacki-Shampine)", ["-ts_type", "arkode"]),
    ("ARKODE order 4 (Zonneveld)", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_ZONNEVELD_5_3_4"]),
    ("ARKODE order 5 (Dormand-Prince)", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5"]),
    ("CVODE Adams", ["-ts_type", "cvode"]),
    ("PETSc rk 3bs", ["-ts_type", "rk"]),
    ("PETSc ssp", ["-ts_type", "ssp"]),
]
LEAPFROG_CFL = ["0.05", "0.1", "0.2", "0.3"]
BS3_CFL = ["0.3", "0.45", "0.6", "0.8"]


def run(opts, args, folder):
    cmd = [exe, "run", "-options_file", os.path.join(root, "options", opts), "-snapshot_dir",
           folder, "-sph_progress", "0", "-snapshot_overwrite", *args]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode:
        raise RuntimeError(" ".join(cmd) + "\n" + p.stdout[-600:] + p.stderr[-600:])
    errs = dict(re.findall(r"(\S+) ([-+0-9.eE]+)",
                           [l for l in p.stdout.splitlines() if "exact solution:" in l][-1].split(":", 1)[1]))
    m = re.search(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, relative energy change (\S+), "
                  r"wall time (\S+) s", p.stdout)
    snap = sorted(f for f in os.listdir(folder) if f.endswith(".hdf5"))[-1]
    with h5py.File(os.path.join(folder, snap), "r") as f:
        v = f["PartType0/Velocities"][:, 0]
    return {k: float(x) for k, x in errs.items()}, [int(m.group(i)) for i in (1, 2, 3)], \
        abs(float(m.group(4).rstrip(","))), float(m.group(5)), v


rows = []
fig, axes = plt.subplots(1, len(SCENES), figsize=(6.5 * len(SCENES), 5.5))
for ax, (scene, opts, key, extra) in zip(axes, SCENES):
    with tempfile.TemporaryDirectory() as tmp:
        _, _, _, _, v_ref = run(opts, [*extra, "-ts_type", "arkode", "-arkode_erk_table",
                                       "ARKODE_DORMAND_PRINCE_7_4_5", "-ts_rtol", "1e-11",
                                       "-ts_atol", "1e-11"], os.path.join(tmp, "ref"))
        sweeps = [(name, [[*a, "-ts_rtol", t, "-ts_atol", t] for t in TOLS], TOLS) for name, a in ADAPTIVE]
        sweeps.append(("leapfrog (basicsymplectic) at CFL", [["-ts_type", "basicsymplectic", "-sph_cfl", c]
                                                          for c in LEAPFROG_CFL], LEAPFROG_CFL))
        # An adaptive method is not bound to the leapfrog's CFL number: its error controller
        # guards the accuracy, so the CFL number is a parameter of the sweep too.
        sweeps.append(("ARKODE BS3 at rtol 1e-2 and CFL", [["-ts_type", "arkode", "-ts_rtol", "1e-2", "-ts_atol",
                                                          "1e-2", "-sph_cfl", c] for c in BS3_CFL], BS3_CFL))
        for name, arglists, labels in sweeps:
            walls, terr = [], []
            for args, label in zip(arglists, labels):
                folder = os.path.join(tmp, "run")
                for f in os.listdir(folder) if os.path.isdir(folder) else []:
                    os.remove(os.path.join(folder, f))
                errs, (steps, rej, fe), de, wall, v = run(opts, [*extra, *args], folder)
                time_err = float(np.mean(np.abs(v - v_ref)))
                rows.append({"scene": scene, "integrator": name, "setting": label, key: errs[key],
                             "time_error": time_err, "energy_error": de, "steps": steps, "rejected": rej,
                             "F_evals": fe, "wall_s": wall})
                walls.append(wall)
                terr.append(max(time_err, 1e-17))
                print(f"{scene:14s} {name:34s} {label:>5s}: {key} {errs[key]:.5f}  time error {time_err:.2e}  "
                      f"|dE/E| {de:.1e}  {steps} steps ({rej} rejected), {fe} F, {wall:.2f} s", flush=True)
            style = "s--k" if "leapfrog" in name else ("D:r" if "CFL" in name else "o-")
            ax.loglog(terr, walls, style, label=name)
    ax.set(xlabel="time-integration error: mean |v - v_ref| at t_end", ylabel="wall time [s]",
           title=f"{scene}: work against precision")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(os.path.join(out, "work_precision.png"), dpi=110)
with open(os.path.join(out, "work_precision.csv"), "w", newline="") as f:
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99)
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)
print(f"Wrote {out}/work_precision.csv and work_precision.png")
