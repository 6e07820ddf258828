#!/usr/bin/python3
"""Runs `sphark run` from two builds on the same cases and compares the results bit for bit: every
dataset and attribute of every snapshot and checkpoint, and the printed lines (wall times and
paths masked). For refactoring: F is a pure function of Y, so a change that only moves code
leaves every number unchanged.

Usage: compare_builds.py REFERENCE_EXE NEW_EXE SOURCE_DIR [CASE ...]
(cases by name; all by default). Exit status 1 if any case differs.
"""
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

# name -> (options file, extra options). Small resolutions: each runs in a few seconds.
CASES = {
    "sod_arkode": ("sod1d", ["-scene_n", "450", "-snapshot_dt", "0.05"]),
    "sod_leapfrog": ("sod1d", ["-scene_n", "450", "-ts_type", "basicsymplectic"]),
    "sod_cvode": ("sod1d", ["-scene_n", "450", "-ts_type", "cvode"]),
    "sod_rk": ("sod1d", ["-scene_n", "450", "-ts_type", "rk", "-snapshot_dt", "0.1"]),
    "sod_continuity_atol": ("sod1d", ["-scene_n", "450", "-sph_density", "continuity",
                                      "-sph_atol_v", "1e-7", "-sph_atol_e", "1e-7"]),
    "sod_beuler_mf": ("sod1d", ["-scene_n", "198", "-ts_type", "beuler", "-ts_max_time", "0.05"]),
    "sod_beuler_coloring": ("sod1d", ["-scene_n", "198", "-ts_type", "beuler", "-ts_max_time",
                                      "0.02", "-sph_implicit_jacobian", "coloring"]),
    "sod_max_steps": ("sod1d", ["-scene_n", "450", "-ts_max_steps", "40"]),
    "sod3d": ("sod3d", ["-scene_nl", "12", "-ts_max_time", "0.02"]),
    "sedov2d": ("sedov2d", ["-scene_n", "24", "-ts_max_time", "0.03"]),
    "gresho_balsara": ("gresho", ["-scene_n", "16", "-ts_max_time", "0.1", "-sph_av_switch", "balsara"]),
    "diffusion_imex": ("diffusion1d", ["-scene_n", "100"]),
    "diffusion_arkimex": ("diffusion1d", ["-scene_n", "100", "-ts_type", "arkimex"]),
    "diffusion_explicit": ("diffusion1d", ["-scene_n", "100", "-arkode_imex", "0"]),
    "shearwave_imex": ("shearwave2d", ["-scene_n", "12", "-ts_max_time", "0.005"]),
    "cooling_imex": ("cooling", []),
}
# Runs that continue another case's output (resume from its last snapshot, in its folder).
RESUMES = {"sod_max_steps": ["-ts_max_steps", "80"]}

MASK = [(re.compile(r"wall time [0-9.]+ s"), "wall time X s"),
        (re.compile(r"Snapshot date.*"), "")]


def run(exe, src, name, folder):
    scene, extra = CASES[name]
    cmd = [exe, "run", "-options_file", os.path.join(src, "options", scene + ".opts"),
           "-snapshot_dir", folder, "-sph_progress", "0", *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    out = p.stdout + p.stderr
    if name in RESUMES:
        snaps = sorted(f for f in os.listdir(folder) if re.match(r".*_\d{4}\.hdf5$", f))
        cmd = [exe, "run", "-options_file", os.path.join(src, "options", scene + ".opts"),
               "-snapshot_dir", folder, "-sph_progress", "0", *extra, *RESUMES[name],
               "-restart", os.path.join(folder, snaps[-1])]
        q = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
        out += "--- resume\n" + q.stdout + q.stderr
    out = out.replace(folder, "DIR")
    for pat, rep in MASK:
        out = pat.sub(rep, out)
    return p.returncode, out


def same_value(a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        if a.dtype.kind in "fc":
            return a.tobytes() == b.tobytes()
        return bool(np.array_equal(a, b))
    return a == b


def compare_files(fa, fb, dir_a, dir_b):
    """The first difference between two HDF5 files, or ''."""
    diffs = []

    def attrs(name, oa, ob):
        ka, kb = set(oa.attrs), set(ob.attrs)
        if ka != kb:
            diffs.append(f"{name}: attributes {sorted(ka ^ kb)}")
            return
        for k in ka:
            if k in ("Snapshot date",):
                continue
            va, vb = oa.attrs[k], ob.attrs[k]
            if isinstance(va, bytes):
                va, vb = va.replace(dir_a.encode(), b"DIR"), vb.replace(dir_b.encode(), b"DIR")
            if isinstance(va, str):
                va, vb = va.replace(dir_a, "DIR"), vb.replace(dir_b, "DIR")
            if not same_value(va, vb):
                diffs.append(f"{name}@{k}: {va!r} vs {vb!r}")

    def visit(name, oa):
        ob = fb.get(name)
        if ob is None:
            diffs.append(f"{name} missing in the new file")
            return
        attrs(name, oa, ob)
        if isinstance(oa, h5py.Dataset):
            if not same_value(oa[()], ob[()]):
                da, db = np.asarray(oa[()]), np.asarray(ob[()])
                extra = ""
                if da.shape == db.shape and da.dtype.kind == "f":
                    extra = f" (max |difference| {np.max(np.abs(da - db)):.3g})"
                diffs.append(f"{name} differs{extra}")

    attrs("/", fa, fb)
    fa.visititems(visit)
    names_b = []
    fb.visit(names_b.append)
    for n in names_b:
        if n not in fa:
            diffs.append(f"{n} only in the new file")
    return "; ".join(diffs[:3])


def compare_case(ref, new, src, name):
    with tempfile.TemporaryDirectory() as ta, tempfile.TemporaryDirectory() as tb:
        ra, oa = run(ref, src, name, ta)
        rb, ob = run(new, src, name, tb)
        problems = []
        if ra != rb:
            problems.append(f"exit status {ra} vs {rb}")
        if oa != ob:
            la, lb = oa.splitlines(), ob.splitlines()
            for i in range(max(len(la), len(lb))):
                x = la[i] if i < len(la) else "<none>"
                y = lb[i] if i < len(lb) else "<none>"
                if x != y:
                    problems.append(f"output line {i + 1}: {x!r} vs {y!r}")
                    break
        files_a = sorted(f for f in os.listdir(ta) if f.endswith(".hdf5"))
        files_b = sorted(f for f in os.listdir(tb) if f.endswith(".hdf5"))
        if files_a != files_b:
            problems.append(f"files {files_a} vs {files_b}")
        for f in files_a:
            if f not in files_b:
                continue
            with h5py.File(os.path.join(ta, f), "r") as fa, h5py.File(os.path.join(tb, f), "r") as fb:
                d = compare_files(fa, fb, ta, tb)
                if d:
                    problems.append(f"{f}: {d}")
        return ra, len(files_a), problems


def main():
    ref, new, src = sys.argv[1:4]
    names = sys.argv[4:] or list(CASES)
    bad = 0
    for name in names:
        rc, nfiles, problems = compare_case(ref, new, src, name)
        if problems:
            bad += 1
            print(f"DIFF {name}: " + " | ".join(problems), flush=True)
        else:
            print(f"same {name} (exit {rc}, {nfiles} HDF5 files, output identical)", flush=True)
    print(f"{len(names) - bad} of {len(names)} cases bit-identical")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
