#!/usr/bin/python3
"""Every TS type PETSc registers (as `sphark run -help` lists them) on the 1-D Sod tube to
t = 0.2 (198 particles): it either reaches an L1(rho) within 20% of the default integrator's,
with the options docs/integrators.md gives for it, or stops at once with a clear message; none
crashes or hangs. Also the PETSc conventions at the edges: -ts_max_steps stops normally with a
snapshot at that step, -ts_adapt_monitor reports the SUNDIALS types' steps, -vec_view writes the
final state, -ts_monitor_solution_vtk is refused, and the progress line's percentage and ETA.

Usage: script_ts_types.py SPHARK_EXE SOURCE_DIR
"""
import os
import re
import subprocess
import sys
import tempfile

import h5py

from sphark_testing import CODE_DEFAULTS, Checks, SceneRunner, last, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
# The Sod tube at the code's integrator settings (its bounds were measured there), not at its
# options file's, which are tuned for ARKODE's default pair.
run = SceneRunner(EXE, SRC, base=CODE_DEFAULTS, scenes={"sod1d"})
N = ["-scene_n", "198"]

# Options a type needs here (documented in docs/integrators.md), and the types that must refuse.
OPTIONS = {"euler": ["-sph_cfl", "0.1"]}  # first order: the CFL-limited step is too long
REFUSED = {"alpha2", "discgrad", "mimex", "irk", "rosw", "eimex"}
NEEDS_IMPLICIT_PHYSICS = {"arkimex"}

with tempfile.TemporaryDirectory() as tmp:
    p = subprocess.run([EXE, "run", "-help"], capture_output=True, text=True, timeout=120)
    m = re.search(r"-ts_type <[^>]*>: TS method \(one of\) ([^(]*)\(TSSetType\)", p.stdout)
    types = m.group(1).split() if m else []
    check(len(types) >= 20 and "bdf" in types and "arkode" in types,
          f"-help lists the TS types ({len(types)}: {' '.join(types)})")
    base = run("sod1d", *N, folder=os.path.join(tmp, "default"))
    l1 = last(base, "L1(rho)")
    check(base["rc"] == 0 and l1 < 0.012, f"default integrator: L1(rho) {l1:.5f}" + why(base))
    for t in types:
        r = run("sod1d", *N, "-ts_type", t, *OPTIONS.get(t, []), folder=os.path.join(tmp, t), timeout=300)
        crashed = r["rc"] < 0 or "Segmentation" in r["log"] or "PETSC ERROR" in r["log"]
        if t in REFUSED:
            check(r["rc"] == 1 and not crashed and f"-ts_type {t} is not supported by sphark" in r["log"],
                  f"{t}: refused with a message ({r['log'].strip().splitlines()[-1][:160] if r['log'].strip() else ''})")
        elif t in NEEDS_IMPLICIT_PHYSICS:
            check(r["rc"] == 1 and not crashed and "no implicit physics is on" in r["log"],
                  f"{t}: without implicit physics, a message saying what to turn on")
        else:
            got = last(r, "L1(rho)")
            check(r["rc"] == 0 and abs(got / l1 - 1) < 0.2,
                  f"{t} {' '.join(OPTIONS.get(t, []))}: L1(rho) {got:.5f} within 20% of {l1:.5f}, "
                  f"{r['steps']} steps, {r['fevals']} F" + why(r))
    # arkimex with implicit physics, and glee with an adaptor it cannot use.
    r = run("diffusion1d", "-ts_type", "arkimex", folder=os.path.join(tmp, "arkimex"))
    check(r["rc"] == 0 and last(r, "L1(e)/A") < 1e-4, f"arkimex on the diffusion scene: L1(e)/A {last(r, 'L1(e)/A'):.3g}" + why(r))
    r = run("sod1d", *N, "-ts_type", "glee", "-ts_adapt_type", "basic", folder=os.path.join(tmp, "glee"))
    check(r["rc"] == 1 and "-ts_adapt_type none" in r["log"], "glee with -ts_adapt_type basic: refused, says to use none")
    # The implicit types use a matrix-free Newton-Krylov solve unless told otherwise.
    r = run("sod1d", *N, "-ts_type", "beuler", "-ts_view", folder=os.path.join(tmp, "beuler"))
    check(r["rc"] == 0 and "mffd" in r["log"] and r["fevals"] < 60 * max(r["steps"], 1),
          f"beuler: matrix-free Jacobian (mffd), {r['fevals']} F for {r['steps']} steps")

    mf = r
    r = run("sod1d", *N, "-ts_type", "beuler", "-sph_implicit_jacobian", "coloring", folder=os.path.join(tmp, "color"))
    colours = re.findall(r"Coloured Jacobian: (\d+) evaluations, (\d+) colours", r["log"])
    check(r["rc"] == 0 and colours and abs(last(r, "L1(rho)") / last(mf, "L1(rho)") - 1) < 1e-3,
          f"beuler with the coloured Jacobian: the matrix-free run's L1 ({last(r, 'L1(rho)'):.5f}), "
          f"{r['fevals']} F, {colours[0][1] if colours else '?'} colours" + why(r))

    # -ts_max_steps: a normal stop with a snapshot at that step.
    folder = os.path.join(tmp, "steps")
    r = run("sod1d", *N, "-ts_max_steps", "10", "-ts_monitor", folder=folder)
    t10 = re.findall(r"^\s*10 TS dt \S+ time (\S+)", r["log"], re.M)
    snaps = sorted(f for f in os.listdir(folder) if f.endswith(".hdf5")) if os.path.isdir(folder) else []
    ok = r["rc"] == 0 and "Stopped at step 10 (-ts_max_steps 10)" in r["log"] and t10 and snaps
    if ok:
        with h5py.File(os.path.join(folder, snaps[-1]), "r") as f:
            tsnap = float(f["Header"].attrs["Time"][0])
        ok = abs(tsnap / float(t10[0]) - 1) < 1e-5 and r["steps"] == 10  # -ts_monitor prints 6 digits
    check(ok, f"-ts_max_steps 10: exit 0, message, last snapshot at step 10's time ({t10[:1]})" + why(r))
    r = run("sod1d", *N, "-ts_max_steps", "10", "-snapshot_dt", "0.001", folder=os.path.join(tmp, "steps2"))
    check(r["rc"] == 0 and r["steps"] == 10 and "Stopped at step 10" in r["log"],
          "-ts_max_steps 10 with -snapshot_dt counts the steps of every segment" + why(r))

    # -ts_adapt_monitor for the SUNDIALS types.
    for t in ["arkode", "cvode"]:
        r = run("sod1d", *N, "-ts_type", t, "-ts_adapt_monitor", "-ts_max_steps", "20", folder=os.path.join(tmp, "am" + t))
        lines = re.findall(rf"TSAdapt {t} {t}\s+\d+ accepted t=", r["log"])
        check(r["rc"] == 0 and len(lines) == 20, f"-ts_adapt_monitor with {t}: one line per step ({len(lines)} for 20)")
    # -vec_view writes the final state; -ts_monitor_solution_vtk is refused.
    out = os.path.join(tmp, "state.h5")
    r = run("sod1d", *N, "-ts_max_time", "0.01", "-vec_view", "hdf5:" + out, folder=os.path.join(tmp, "vv"))
    check(r["rc"] == 0 and os.path.exists(out), "-vec_view hdf5:FILE writes the final state vector")
    r = run("sod1d", *N, "-ts_monitor_solution_vtk", "sol-%03d.vts", folder=os.path.join(tmp, "vtk"))
    check(r["rc"] == 1 and "XDMF" in r["log"] and "not supported" in r["log"],
          "-ts_monitor_solution_vtk: refused, pointing to the XDMF files")
    # The progress line: percentage of the simulated time and an ETA.
    r = run("sod1d", "-sph_progress", "1e-9", "-ts_max_time", "0.02", folder=os.path.join(tmp, "progress"))
    lines = re.findall(r"\.\.\. t = .*: ([0-9.]+)% of t in \[0, 0.02\], ETA (\S+)", r["log"])
    pcts = [float(x[0]) for x in lines]
    check(r["rc"] == 0 and len(pcts) > 3 and pcts == sorted(pcts) and 0 < pcts[-1] <= 100,
          f"progress lines show the percentage of simulated time and an ETA ({lines[-1] if lines else None})")

checks.finish()
