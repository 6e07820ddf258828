#!/usr/bin/python3
"""Runs the 1-D Sod tube with each integrator family and prints a table: L1 errors against the
exact solution, steps, rejected steps, F evaluations, energy change and wall time.

Usage: sod_integrators.py [SPHARK_EXE] [extra sphark options...]
       (default executable: build/sphark; run from the repository root)
"""
import os
import re
import subprocess
import sys
import tempfile

exe = sys.argv[1] if len(sys.argv) > 1 else "build/sphark"
extra = sys.argv[2:]
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
families = [
    ("arkode (BS 3(2), default)", []),
    ("arkode DP 5(4)", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5"]),
    ("cvode (Adams)", ["-ts_type", "cvode"]),
    ("PETSc rk 3bs", ["-ts_type", "rk"]),
    ("PETSc ssp", ["-ts_type", "ssp"]),
    ("leapfrog (basicsymplectic)", ["-ts_type", "basicsymplectic"]),
]
print("| integrator | L1(rho) | L1(v) | L1(P) | steps | rejected | F evals | dE/E | wall [s] |")
print("|---|---|---|---|---|---|---|---|---|")
with tempfile.TemporaryDirectory() as tmp:
    for name, args in families:
        cmd = [exe, "run", "-options_file", os.path.join(root, "options", "sod1d.opts"),
               "-snapshot_dir", tmp, "-sph_progress", "0", "-snapshot_overwrite", *args, *extra]
        out = subprocess.run(cmd, capture_output=True, text=True).stdout
        l1 = re.findall(r"L1\(rho\) (\S+)\s+L1\(v\) (\S+)\s+L1\(P\) (\S+)", out)[-1]
        done = re.search(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, relative energy "
                         r"change (\S+), wall time (\S+) s", out)
        s, rej, fe, de, wall = done.groups()
        print(f"| {name} | {float(l1[0]):.5f} | {float(l1[1]):.5f} | {float(l1[2]):.5f} | {s} | {rej} | {fe} "
              f"| {float(de):.1e} | {float(wall):.2f} |", flush=True)
