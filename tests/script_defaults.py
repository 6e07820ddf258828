#!/usr/bin/python3
"""The shipped integrator defaults keep the time-integration error a small fraction of the
spatial error (docs/performance.md, "Shipped defaults").

For each case the options file is run as shipped, and again with a tight reference integrator
(Dormand-Prince 5(4) at rtol = atol = 1e-8, CFL 0.3) from the same initial condition. The time
error is the mean |q - q_ref| over the scored particles, the spatial error the reference's error
against the exact solution in the same norm; the bound is the documented criterion, 10%.
Measured ratios: Sod 1-D N 900 0.027, Sod 3-D nL 12 0.072 (CFL 0.7, eta 2.4; 0.056 at nL 24,
bench/defaults_study.py), sound 2-D 32^2 0.044 in rho and 0.07 in v (CFL 0.5).
A change of the scheme that moves these is a reason to measure the defaults again.

Usage: script_defaults.py SPHARK_EXE SOURCE_DIR
"""
import os
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks, SceneRunner, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)
REFERENCE = ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5",
             "-ts_rtol", "1e-8", "-ts_atol", "1e-8", "-sph_cfl", "0.3"]
FRACTION = 0.1


def final_field(folder, name):
    snap = sorted(f for f in os.listdir(folder) if f.endswith(".hdf5"))[-1]
    with h5py.File(os.path.join(folder, snap), "r") as f:
        order = np.argsort(f["PartType0/ParticleIDs"][:])
        x = f["PartType0/Coordinates"][:, 0][order]
        q = f["PartType0/" + name][:][order]
    return x, (q[:, 0] if q.ndim == 2 else q)  # vectors: the x component


def sod_window(x):
    return np.abs(x - 1.0) < 0.5


def everywhere(x):
    return np.ones(len(x), bool)


CASES = [
    # name, scene, resolution, field, norm of the exact error, scale of the field, selection
    ("Sod 1-D N 900", "sod1d", ["-scene_n", "900"], "Density", "L1(rho)", 1.0, sod_window),
    ("Sod 3-D nL 12", "sod3d", ["-scene_nl", "12"], "Density", "L1(rho)", 1.0, sod_window),
    # The sound wave's density perturbation is A = 1e-4: errors in units of A.
    ("sound 2-D 32^2, rho", "soundwave2d", [], "Density", "L1(rho)/A", 1e4, everywhere),
    ("sound 2-D 32^2, v", "soundwave2d", [], "Velocities", "L1(v)/cA", 1e4, everywhere),
]

with tempfile.TemporaryDirectory() as tmp:
    for name, scene, res, field, norm, scale, select in CASES:
        shipped = run(scene, *res, folder=os.path.join(tmp, "shipped"))
        ref = run(scene, *res, *REFERENCE, folder=os.path.join(tmp, "ref"))
        if not check(shipped["rc"] == 0 and ref["rc"] == 0, f"{name}: both runs complete"
                     + why(shipped) + why(ref)):
            continue
        x, q = final_field(os.path.join(tmp, "shipped"), field)
        _, q_ref = final_field(os.path.join(tmp, "ref"), field)
        sel = select(x)
        e_time = float(np.mean(np.abs(q[sel] - q_ref[sel]))) * scale
        e_space = ref["final"][norm]
        print(f"     {name}: {shipped['fevals']} F (reference {ref['fevals']}), time error {e_time:.3g}, "
              f"spatial error {e_space:.4g}, ratio {e_time / e_space:.3f}")
        check(e_time <= FRACTION * e_space,
              f"{name}: time error {e_time:.3g} <= {FRACTION:g} x spatial error {e_space:.4g}")
        check(shipped["fevals"] < ref["fevals"] / 3,
              f"{name}: the shipped defaults spend under a third of the reference's F "
              f"({shipped['fevals']} vs {ref['fevals']})")

checks.finish()
