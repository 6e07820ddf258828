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

checks.finish()
