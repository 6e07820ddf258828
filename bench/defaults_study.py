#!/usr/bin/python3
"""The study behind the shipped integrator defaults: for each explicit scene at production
resolution, candidate integrators (method, tolerance, CFL number) against a reference run, and
for each the F evaluations, the spatial error (against the exact solution) and the
time-integration error alone (against the reference run, in the same norm).

The criterion for a default: the fewest F for which the time-integration error stays at most
10% of the spatial error at every resolution of the study.

Problems (the options files in options/, at the resolutions given):
  Sod 1-D     N = 900, 3600      L1(rho) over |x - 1| < 0.5
  Sod 3-D     nL = 24, 32, 40    L1(rho) over |x - 1| < 0.5
  Sedov 3-D   n = 32, 48         L1(rho) over all particles
  sound 3-D   n = 32             L1(v_x) / (c A) over all particles
  KH 2-D      n = 128            relative error of the mode amplitude at t = 1.5
  and, at their shipped resolutions, the sound wave in 1-D and 2-D, Noh in 1-D, 2-D and 3-D,
  Sedov 2-D, the Gresho vortex (L1(v_phi)) and the square (edge_rms).
The reference is ARKODE's Bogacki-Shampine pair at rtol = atol = 1e-6 and CFL 0.3 (the defaults
before this study; its own time error is checked against Dormand-Prince at rtol 1e-8 at the
smallest Sod resolution). Wall times are printed but are not the criterion: runs may share the
machine.

Usage: bench/defaults_study.py [EXE] [OUTDIR] [--quick] [--only=NAME ...] [--candidates=NAME ...] [-- OPTIONS...]   (from the repository root;
       --only=Sedov runs the problems whose name contains "Sedov";
       --candidates=BS3 the candidates whose name contains "BS3"; options after "--" go to every
       run, e.g. -- -sph_eta 2.4)
Writes OUTDIR/defaults_study.csv. Figures, not a test.
"""
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

argv = sys.argv[1:]
common = argv[argv.index("--") + 1:] if "--" in argv else []  # options for every run
argv = argv[:argv.index("--")] if "--" in argv else argv
args = [a for a in argv if not a.startswith("--")]
exe = args[0] if args else "build/sphark"
out = args[1] if len(args) > 1 else "out/defaults_study"
quick = "--quick" in argv
only = [a.split("=", 1)[1] for a in argv if a.startswith("--only=")]
cands_only = [a.split("=", 1)[1] for a in argv if a.startswith("--candidates=")]
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.makedirs(out, exist_ok=True)

REFERENCE = ["-ts_type", "arkode", "-ts_rtol", "1e-6", "-ts_atol", "1e-6", "-sph_cfl", "0.3"]
CANDIDATES = [
    # Fixed steps at the CFL limit.
    ("leapfrog CFL 0.3", ["-ts_type", "basicsymplectic", "-sph_cfl", "0.3"]),
    ("RK4 CFL 1.2", ["-ts_type", "rk", "-ts_rk_type", "4", "-sph_cfl", "1.2"]),
    ("RK4 CFL 1.5", ["-ts_type", "rk", "-ts_rk_type", "4", "-sph_cfl", "1.5"]),
    ("SSP RK(10,4) CFL 2", ["-ts_type", "ssp", "-ts_ssp_type", "rk104", "-sph_cfl", "2"]),
    # Error-controlled steps with the CFL limit as a cap.
    ("BS3 rtol 1e-2 CFL 0.5", ["-ts_type", "arkode", "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "0.5"]),
    ("BS3 rtol 1e-2 CFL 0.6", ["-ts_type", "arkode", "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "0.6"]),
    ("BS3 rtol 1e-2 CFL 0.8", ["-ts_type", "arkode", "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "0.8"]),
    ("BS3 rtol 1e-2 CFL 0.7", ["-ts_type", "arkode", "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "0.7"]),
    ("BS3 rtol 1e-2 CFL 1.0", ["-ts_type", "arkode", "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "1.0"]),
    ("BS3 rtol 1e-3 CFL 0.8", ["-ts_type", "arkode", "-ts_rtol", "1e-3", "-ts_atol", "1e-3", "-sph_cfl", "0.8"]),
    ("CVODE rtol 1e-3 CFL 0.6", ["-ts_type", "cvode", "-ts_rtol", "1e-3", "-ts_atol", "1e-3", "-sph_cfl", "0.6"]),
    ("Zonneveld 4(3) rtol 1e-2 CFL 2", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_ZONNEVELD_5_3_4",
                                        "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "2"]),
    ("Zonneveld 4(3) rtol 1e-3 CFL 2", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_ZONNEVELD_5_3_4",
                                        "-ts_rtol", "1e-3", "-ts_atol", "1e-3", "-sph_cfl", "2"]),
    ("DP5 rtol 1e-2 CFL 2.5", ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5",
                               "-ts_rtol", "1e-2", "-ts_atol", "1e-2", "-sph_cfl", "2.5"]),
]


def sod_window(f):
    return np.abs(f["PartType0/Coordinates"][:, 0] - 1.0) < 0.5


PROBLEMS = [
    # name, options file, extra args, exact-error key, field, component, selection, scale
    ("Sod 1-D N 900", "sod1d.opts", ["-scene_n", "900"], "L1(rho)", "Density", None, sod_window),
    ("Sod 1-D N 3600", "sod1d.opts", ["-scene_n", "3600"], "L1(rho)", "Density", None, sod_window),
    ("Sod 3-D nL 24", "sod3d.opts", ["-scene_nl", "24"], "L1(rho)", "Density", None, sod_window),
    ("Sod 3-D nL 32", "sod3d.opts", ["-scene_nl", "32"], "L1(rho)", "Density", None, sod_window),
    ("Sod 3-D nL 40", "sod3d.opts", ["-scene_nl", "40"], "L1(rho)", "Density", None, sod_window),
    ("Sedov 3-D n 32", "sedov3d.opts", ["-scene_n", "32"], "L1(rho)", "Density", None, None),
    ("Sedov 3-D n 48", "sedov3d.opts", ["-scene_n", "48"], "L1(rho)", "Density", None, None),
    ("sound 3-D n 32", "soundwave3d.opts", ["-scene_n", "32"], "L1(v)/cA", "Velocities", 0, None),
    ("KH 2-D n 128", "kh2d.opts", ["-scene_n", "128"], "mode_amplitude", None, None, None),
    # The other explicit scenes, at their shipped resolutions.
    ("sound 1-D", "soundwave1d.opts", [], "L1(v)/cA", "Velocities", 0, None),
    ("sound 2-D", "soundwave2d.opts", [], "L1(v)/cA", "Velocities", 0, None),
    ("Noh 1-D", "noh1d.opts", [], "L1(rho)", "Density", None, None),
    ("Noh 2-D", "noh2d.opts", [], "L1(rho)", "Density", None, None),
    ("Noh 3-D", "noh3d.opts", [], "L1(rho)", "Density", None, None),
    ("Sedov 2-D", "sedov2d.opts", [], "L1(rho)", "Density", None, None),
    ("Gresho 2-D", "gresho.opts", [], "L1(v_phi)", "Velocities", None, None),
    ("square 2-D", "square2d.opts", [], "edge_rms", "Density", None, None),
]
if only:
    PROBLEMS = [p for p in PROBLEMS if any(o in p[0] for o in only)]
if quick:
    PROBLEMS = [("Sod 3-D nL 12", "sod3d.opts", ["-scene_nl", "12"], "L1(rho)", "Density", None, sod_window)]

DONE = re.compile(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, relative energy change "
                  r"(\S+), wall time (\S+) s")


def run(opts, extra, folder):
    shutil.rmtree(folder, ignore_errors=True)  # a fresh folder: only this run's snapshots
    cmd = [exe, "run", "-options_file", os.path.join(root, "options", opts), "-snapshot_dir", folder,
           "-sph_progress", "0", *common, *extra]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode:
        return None, " ".join(cmd) + "\n" + (p.stdout + p.stderr)[-800:]
    line = [l for l in p.stdout.splitlines() if "exact solution:" in l][-1]
    errs = {k: float(v) for k, v in re.findall(r"(\S+) ([-+0-9.eEnaif]+)(?=\s|$)", line.split(":", 1)[1])}
    m = DONE.search(p.stdout)
    snap = sorted(f for f in os.listdir(folder) if f.endswith(".hdf5"))[-1]
    return {"errors": errs, "steps": int(m.group(1)), "rejected": int(m.group(2)),
            "F": int(m.group(3)), "energy": float(m.group(4).rstrip(",")), "wall": float(m.group(5)),
            "snapshot": os.path.join(folder, snap)}, None


def field(path, name, comp, select):
    with h5py.File(path, "r") as f:
        ids = f["PartType0/ParticleIDs"][:]
        q = f["PartType0/" + name][:]
        if comp is not None:
            q = q[:, comp]
        sel = select(f) if select else np.ones(len(q), bool)
    order = np.argsort(ids)
    return q[order], sel[order]


def scaled(cargs, key):
    """The sound wave's amplitude is 1e-4: its absolute tolerances are scaled by it (as its
    options file does), or they would not constrain the wave at all."""
    if key != "L1(v)/cA":
        return cargs
    a = list(cargs)
    if "-ts_atol" in a:
        i = a.index("-ts_atol") + 1
        a[i] = "%g" % (float(a[i]) * 1e-4)
    return a


def reference(key):
    return scaled(REFERENCE, key)


rows = []
with tempfile.TemporaryDirectory() as tmp:
    for pname, opts, extra, key, fname, comp, select in PROBLEMS:
        ref, err = run(opts, [*extra, *reference(key)], os.path.join(tmp, "ref"))
        if ref is None:
            sys.exit(err)
        e_space = abs(ref["errors"][key])
        # The sound wave's velocities are c A = 1e-4: its time error in units of c A, like its
        # spatial error.
        scale = 1e4 if key == "L1(v)/cA" else 1.0
        if fname:
            q_ref, sel = field(ref["snapshot"], fname, comp, select)
        print(f"\n{pname}: reference {ref['F']} F, {ref['steps']} steps, {key} = {e_space:.4g}, "
              f"|dE/E| {abs(ref['energy']):.2g}, wall {ref['wall']:.1f} s", flush=True)
        cands = [c for c in CANDIDATES if not cands_only or any(o in c[0] for o in cands_only)]
        if pname == PROBLEMS[0][0]:
            cands.append(("DP5 rtol 1e-8 CFL 0.3 (checks the reference)",
                          ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5",
                           "-ts_rtol", "1e-8", "-ts_atol", "1e-8", "-sph_cfl", "0.3"]))
        for cname, cargs in cands:
            res, err = run(opts, [*extra, *scaled(cargs, key)], os.path.join(tmp, "c"))
            if res is None:
                print(f"  {cname:34s} FAILED: {err.splitlines()[-1][:200]}", flush=True)
                rows.append([pname, cname, "failed", "", "", "", "", "", "", ""])
                continue
            if fname:
                q, _ = field(res["snapshot"], fname, comp, select)
                e_time = float(np.mean(np.abs(q[sel] - q_ref[sel]))) * scale
            else:  # KH: the mode amplitude itself
                e_time = abs(res["errors"][key] - ref["errors"][key])
            ratio = e_time / e_space
            ok = "yes" if ratio <= 0.1 else "no"
            print(f"  {cname:34s} {res['F']:5d} F {res['steps']:4d} steps  {key} {res['errors'][key]:.4g}  "
                  f"time error {e_time:.3g} = {ratio:.3f} of spatial ({ok})  |dE/E| {abs(res['energy']):.2g}  "
                  f"wall {res['wall']:.1f} s", flush=True)
            rows.append([pname, cname, res["F"], res["steps"], res["rejected"], res["errors"][key],
                         e_time, ratio, abs(res["energy"]), res["wall"]])
        rows.append([pname, "reference BS3 rtol 1e-6 CFL 0.3", ref["F"], ref["steps"], ref["rejected"],
                     ref["errors"][key], 0.0, 0.0, abs(ref["energy"]), ref["wall"]])

with open(os.path.join(out, "defaults_study.csv"), "a" if only else "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["problem", "run", "F", "steps", "rejected", "spatial_error", "time_error",
                "time_over_spatial", "energy_error", "wall_s"])
    w.writerows(rows)
print(f"\nwrote {os.path.join(out, 'defaults_study.csv')}")
