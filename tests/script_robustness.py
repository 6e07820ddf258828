#!/usr/bin/python3
"""Bad input and diagnoses of `sphark run` and `sphark density`, end to end: each case must end
with a non-zero exit, a message naming the problem, and no file created or changed (or, for a
warning, a correct run whose last line says what is wrong). The list is docs/robustness.md.

Usage: script_robustness.py SPHARK_EXE SOURCE_DIR
"""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check


def run(*args, timeout=600):
    p = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def scene(name, folder, *args):
    return ("run", "-options_file", os.path.join(SRC, "options", name + ".opts"), "-snapshot_dir", folder,
            "-sph_progress", "0", *args)


def refused(label, args, words, folder=None):
    """A non-zero exit, a one-line message with all `words`, and no output written."""
    rc, log = run(*args)
    errors = [line for line in log.splitlines() if line.startswith("sphark: error:")]
    ok = rc != 0 and len(errors) == 1 and all(w in errors[0] for w in words)
    ok = ok and (folder is None or not os.path.exists(folder) or not os.listdir(folder))
    check(ok, f"{label}: refused (rc={rc}) {errors[0] if errors else log.strip()[-300:]}")


with tempfile.TemporaryDirectory() as tmp:
    # Diagnoses: the energy warning.
    rc, log = run(*scene("sod1d", os.path.join(tmp, "e"), "-ts_type", "basicsymplectic", "-sph_cfl", "1"))
    lines = log.strip().splitlines()
    check(rc == 0 and lines[-1].startswith("WARNING: the total energy changed by") and "-sph_cfl" in lines[-1],
          f"leapfrog at CFL 1: the last line warns of the energy error: {lines[-1] if lines else ''}")
    rc, log = run(*scene("sod1d", os.path.join(tmp, "e2"), "-ts_max_time", "0.05"))
    check(rc == 0 and "WARNING" not in log, "an accurate run prints no energy warning")

    # Diagnoses instead of integrator codes.
    refused("a CFL number too large for the shock", scene("sod1d", os.path.join(tmp, "c5"), "-sph_cfl", "5"),
            ["particle", "internal energy became", "lower -sph_cfl (now 5"])
    refused("the top-hat kernel in run", scene("sod1d", os.path.join(tmp, "th"), "-sph_kernel", "tophat"),
            ["tophat has no gradient", "smooth kernel"], folder=os.path.join(tmp, "th"))
    refused("gamma = inf", scene("sod1d", os.path.join(tmp, "gi"), "-sph_gamma", "inf"),
            ["-sph_gamma", "finite"], folder=os.path.join(tmp, "gi"))
    refused("a tiny eta", scene("sod1d", os.path.join(tmp, "eta"), "-sph_eta", "0.3"),
            ["No smoothing length for particle", "-sph_eta 0.3", "neighbours"])

    # --- Options -----------------------------------------------------------------------------
    out = os.path.join(tmp, "d.hdf5")
    refused("-ic_n beyond 32 bits", ("density", "-ic", "lattice", "-ic_n", "4294967306", "-o", out),
            ["-ic_n 4294967306", "out of range"])
    check(not os.path.exists(out), "... no output written")
    refused("-ic_n needing more memory than the machine has",
            ("density", "-ic", "uniform", "-ic_n", "900000000", "-o", out), ["GB", "fewer particles"])
    refused("-scene_n needing more memory than the machine has",
            scene("sod1d", os.path.join(tmp, "m"), "-scene_n", "900000000"), ["GB", "fewer particles"],
            folder=os.path.join(tmp, "m"))
    refused("-ts_max_time before the start", scene("sod1d", os.path.join(tmp, "t"), "-ts_max_time", "-1"),
            ["-ts_max_time", "before the start"], folder=os.path.join(tmp, "t"))
    rc, log = run(*scene("sod1d", os.path.join(tmp, "t0"), "-ts_max_time", "0"))
    files = sorted(os.listdir(os.path.join(tmp, "t0"))) if os.path.isdir(os.path.join(tmp, "t0")) else []
    check(rc == 0 and "Done: 0 steps" in log and "sod1d_0000.hdf5" in files and "sod1d_0001.hdf5" not in files,
          f"-ts_max_time at the start time: the initial snapshot only (rc={rc}, files {files}) {log.strip()[-200:]}")
    refused("-ts_init_time after the end", scene("sod1d", os.path.join(tmp, "t"), "-ts_init_time", "0.5"),
            ["-ts_init_time"], folder=os.path.join(tmp, "t"))
    refused("a missing -options_file", ("run", "-options_file", os.path.join(tmp, "none.opts")),
            ["-options_file", "no such"])
    refused("-snapshot_dt negative", scene("sod1d", os.path.join(tmp, "t"), "-snapshot_dt", "-1"), ["-snapshot_dt"])
    refused("-checkpoint_wall negative", scene("sod1d", os.path.join(tmp, "t"), "-checkpoint_wall", "-1"),
            ["-checkpoint_wall"])

    # --- Input files ---------------------------------------------------------------------------
    def ics(path, n=64, dim=1, drop=(), time=0.0, extra=None, pos=None, box=1.0, periodic=1, numpart=None):
        x = np.zeros((n, 3))
        x[:, 0] = (np.arange(n) + 0.5) / n
        if pos is not None:
            x = pos
            n = len(x)
        with h5py.File(path, "w") as f:
            h = f.create_group("Header")
            h.attrs["BoxSize"] = box
            h.attrs["Dimension"] = dim
            h.attrs["Time"] = time
            h.attrs["Periodic"] = np.array([periodic] * 3, dtype=np.int32)
            h.attrs["NumPart_ThisFile"] = np.array([numpart or n, 0, 0, 0, 0, 0], dtype=np.uint32)
            g = f.create_group("PartType0")
            fields = {"Coordinates": x, "Masses": np.full(n, 1.0 / n), "Velocities": np.zeros((n, 3)),
                      "InternalEnergy": np.full(n, 1.0), "Density": np.ones(n)}
            fields.update(extra or {})
            for k, v in fields.items():
                if k not in drop:
                    g[k] = v
        return path

    def run_from(label, path, words, *args):
        refused(label, scene("sod1d", os.path.join(tmp, "r"), "-i", path, "-ts_max_time", "0.01", *args), words,
                folder=os.path.join(tmp, "r"))

    good = ics(os.path.join(tmp, "good.hdf5"))
    rc, log = run(*scene("sod1d", os.path.join(tmp, "g"), "-i", good, "-ts_max_time", "0.01"))
    check(rc == 0, f"a valid 1-D input file runs (rc={rc}) {log[-200:]}")
    run_from("a Density shorter than N (continuity)", ics(os.path.join(tmp, "short.hdf5"), extra={"Density": np.ones(5)}),
             ["Density has 5 values", "expected 64"], "-sph_density", "continuity")
    run_from("no Velocities", ics(os.path.join(tmp, "nov.hdf5"), drop=("Velocities",)), ["no PartType0/Velocities"])
    run_from("zero internal energy (ideal gas)", ics(os.path.join(tmp, "e0.hdf5"), extra={"InternalEnergy": np.zeros(64)}),
             ["internal energy 0", "positive"])
    run_from("Header/Time NaN", ics(os.path.join(tmp, "nan.hdf5"), time=float("nan")), ["Header/Time", "finite"])
    run_from("string-typed dataset", ics(os.path.join(tmp, "str.hdf5"), extra={"InternalEnergy": np.array([b"x"] * 64)}),
             ["InternalEnergy holds strings"])
    run_from("NumPart_ThisFile disagreeing with the datasets", ics(os.path.join(tmp, "np.hdf5"), numpart=65),
             ["NumPart_ThisFile", "inconsistent"])
    x = np.zeros((64, 3))
    x[:, 0] = (np.arange(64) + 0.5) / 64
    x[10] = x[11]
    run_from("coincident particles", ics(os.path.join(tmp, "co.hdf5"), pos=x), ["same position", "particles 10 and 11"])
    run_from("fewer particles than the kernel's neighbours",
             ics(os.path.join(tmp, "few.hdf5"), n=3, dim=3, pos=np.array([[0.1, 0.2, 0.3], [0.5, 0.1, 0.9], [0.7, 0.8, 0.2]])),
             ["only 3 particles"])
    rng = np.random.default_rng(1)
    flat = rng.random((200, 3))
    flat[:, 2] = 0.5
    run_from("a 3-D set on a plane", ics(os.path.join(tmp, "flat.hdf5"), dim=3, pos=flat), ["lie on a plane"])
    wide = x.copy()
    wide[:, 0] *= 2  # particles up to x = 2 in a periodic box of 1
    run_from("a periodic box smaller than the particles' extent", ics(os.path.join(tmp, "wide.hdf5"), pos=wide),
             ["outside the periodic box", "BoxSize"])
    refused("density: coincident particles (would give NaN densities)",
            ("density", "-i", ics(os.path.join(tmp, "co3.hdf5"), dim=3, pos=np.repeat(rng.random((40, 3)), 2, axis=0)),
             "-o", out), ["same position"])
    refused("density: a periodic box smaller than the particles' extent",
            ("density", "-i", ics(os.path.join(tmp, "wide3.hdf5"), dim=3, pos=2 * rng.random((100, 3))), "-o", out),
            ["outside the periodic box"])
    trunc = os.path.join(tmp, "trunc.hdf5")
    with open(good, "rb") as f:
        data = f.read()
    with open(trunc, "wb") as f:
        f.write(data[: len(data) // 2])
    run_from("a truncated HDF5 file", trunc, ["truncated"])
    check(not os.path.exists(out), "density: no output written by any refused case")

    # --- Options a scene cannot honour are refused; those it honours are recorded --------------
    rc, log = run(*scene("sod1d", os.path.join(tmp, "rho"), "-scene_rho_r", "0.5", "-scene_p_r", "0.5"))
    with h5py.File(os.path.join(tmp, "rho", "sod1d_0000.hdf5"), "r") as f:
        m = f["PartType0/Masses"][:]
        rho_r = f["Parameters"].attrs["scene_rho_r"]
    ratio = m[-1] / m[0]
    check(rc == 0 and abs(ratio - 4.0) < 1e-12 and float(rho_r) == 0.5,
          f"Sod -scene_rho_r 0.5 is the problem run: right/left mass ratio {ratio:.6g} = 0.5 x 8, recorded {rho_r}")

checks.finish()
