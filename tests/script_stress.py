#!/usr/bin/python3
"""Stress tests of `sphark run` (ctest label "stress"): hard problems at small sizes, each of
which must run to its end time with finite values everywhere and a total-energy error below the
bound stated with it (the run's own "relative energy change"). The figures printed are the
measured ones.

  Sod 1000:1      rho 1 | 0.001, P 1 | 0.001 (unequal masses), 900 particles     |dE/E| < 1e-4
  Sedov 1e6       blast energy over the background's internal energy >= 1e6 (-scene_p0 1e-7), 2-D, |dE/E| < 1e-3
  Noh 1/2/3-D     the implosion, 1-D 100, 2-D 24^2, 3-D 10^3 particles           |dE/E| < 1e-2
  KH Mach 1.4     -scene_p 0.3 (shear 1 against c = 0.71 in the light layer)     |dE/E| < 1e-3
  jitter          Sod, sound wave 2-D, Gresho with -scene_jitter 0.3             |dE/E| < 1e-3
  tolerances      Sod at -ts_rtol = -ts_atol = 1e-1, 1e-4, 1e-8, 1e-12           |dE/E| < 2e-2

Usage: script_stress.py SPHARK_EXE SOURCE_DIR
"""
import math
import os
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks, SceneRunner, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
runner = SceneRunner(EXE, SRC)


def finite_everywhere(folder):
    """All datasets of every snapshot finite; the number of snapshots."""
    names = sorted(f for f in os.listdir(folder) if f.endswith(".hdf5"))
    for name in names:
        with h5py.File(os.path.join(folder, name), "r") as f:
            for k, d in f["PartType0"].items():
                if d.dtype.kind == "f" and not np.all(np.isfinite(d[:])):
                    return False, name + "/" + k
    return True, len(names)


def stress(tmp, label, scene, bound, *args):
    folder = os.path.join(tmp, label.replace(" ", "_"))
    r = runner(scene, *args, folder=folder)
    ok, detail = finite_everywhere(folder) if r["rc"] == 0 else (False, "no run")
    energy = abs(r["energy"])
    check(r["rc"] == 0 and ok and energy < bound,
          f"{label}: ran to the end, all values finite ({detail}), |dE/E| = {energy:.3g} < {bound:g}, "
          f"{r['steps']} steps{why(r)}")
    return r, folder


with tempfile.TemporaryDirectory() as tmp:
    stress(tmp, "Sod 1000:1", "sod1d", 1e-4, "-scene_rho_r", "0.001", "-scene_p_r", "0.001")
    r, folder = stress(tmp, "Sedov 1e6 contrast", "sedov2d", 1e-3, "-scene_n", "32", "-scene_p0", "1e-7")
    with h5py.File(os.path.join(folder, "sedov2d_0000.hdf5"), "r") as f:
        m, e = f["PartType0/Masses"][:], f["PartType0/InternalEnergy"][:]
    contrast = (m * e).sum() / (m * e.min()).sum()
    check(contrast >= 1e6, f"Sedov: blast energy / background internal energy = {contrast:.3g} >= 1e6")
    stress(tmp, "Noh 1-D", "noh1d", 1e-2)
    stress(tmp, "Noh 2-D", "noh2d", 1e-2, "-scene_n", "24")
    stress(tmp, "Noh 3-D", "noh3d", 1e-2, "-scene_n", "10", "-ts_max_time", "0.3")
    stress(tmp, "KH Mach 1.4", "kh2d", 1e-3, "-scene_n", "32", "-scene_p", "0.3", "-ts_max_time", "0.5")
    for scene, extra in (("sod1d", ()), ("soundwave2d", ("-scene_n", "16")), ("gresho", ("-scene_n", "16"))):
        stress(tmp, f"jitter {scene}", scene, 1e-3, "-scene_jitter", "0.3", *extra)
    for tol in ("1e-1", "1e-4", "1e-8", "1e-12"):
        stress(tmp, f"Sod rtol {tol}", "sod1d", 2e-2, "-scene_n", "450", "-ts_rtol", tol, "-ts_atol", tol)

checks.finish()
