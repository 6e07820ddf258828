#!/usr/bin/python3
"""Multirate benchmark: individual time steps by rate class (-ts_type mri, docs/multirate.md)
against the single-rate default (-ts_type arkode) on blast problems where most of the gas is
cold, with SWIFT's figures on the same Sedov problem as reference constants.

Cases (by default only the first; --all runs every one, --case NAME one of them, --threads sets
OMP_NUM_THREADS):
  sedov32   Sedov 3-D, 32^3 particles, gamma = 1.4, t = 0.05 (options/sedov3d.opts)
  sedov48   the same at 48^3
  noh3d     Noh 3-D (options/noh3d.opts)
  blob3d    the blob test (Agertz et al. 2007; options/blob3d.opts): a cloud of radius
            R = 0.15, 10 times denser than the gas around it, in pressure equilibrium, in a
            Mach 2.7 wind; box 1 x 1 x 2, ambient spacing 1/20 (15864 ambient, 1088 cloud
            particles), gamma = 5/3, t = 2 tau_cr = 0.544. No exact solution: the retained cloud
            mass fraction at the end instead of L1, and |dp|/|p| (src/scenes/blob.cpp).
For each: wall time (sphark's own, from its Done line, and the whole process as this script
times it), particle updates (arkode: F evaluations x N; mri, mprk: rows of F computed,
the per-step classifications included), slow steps, redone steps, mean fast class, steps per
level (mri: steps of each class, slowest first; kdkbins: particle steps begun on each level
L, step T / 2^L), the scene's L1 errors against the exact solution where it has one (Sedov:
inside the shock radius, and over all particles as SWIFT reports it), and the relative energy
change. Each
case runs single-rate and multirate one after the other on the same machine state; quote the
ratios, not the wall times, when others share the machine. Writes multirate.csv in OUTDIR.

Methods: arkode (single rate, the shipped default), mri (two classes, MRIStep; and nested
classes, -mr_classes), kdkbins (the SWIFT-style KDK leapfrog on time bins, the baseline) and
mprk (PETSc's TSMPRK 2a22 on two classes fixed at the start; its updates are the rows of its
split functions, without the full density and signal pass of its CFL limit at every step).

Every row also prints the load average before and after it (os.getloadavg: wall times are only
comparable at the same load) and, for kdkbins, the work behind the updates: h solves (the due
particles and their neighbours) per update, list entries visited per update, list builds.
--callgrind runs each method under valgrind --tool=callgrind on one thread and prints its
instruction count, a figure that does not depend on the load (about 40 times slower).

--rule measures the -ts_type auto rule (docs/multirate.md, "Defaults"): for each case its
spread of stable steps at the start (max/min of h/v_sig, and the work ratio), then the options
file as shipped, its single-rate integrator and kdkbins at CFL 0.3 and 0.2, with the scene's
errors against the exact solution. Cases sod3d, sound3d, kh2d (the options files as shipped)
are for this.

Usage: bench/multirate.py [--all | --case NAME] [--rule] [--methods SUB[,SUB...]] [--threads N] [--callgrind]
                          [EXE] [OUTDIR]
(from the repository root; --methods runs only the methods whose name contains one of the
comma-separated SUBs)
"""
import csv
import os
import re
import subprocess
import sys
import tempfile
import time

# SWIFT 0.9 on the same Sedov 3-D problem (32^3 lattice in a periodic unit box, E = 1,
# rho0 = 1, P0 = 1e-6, gamma = 1.4, t = 0.05, 48 neighbours), on this project's machine with 2
# threads, from the same particles as sphark: the measurement that opened the work on
# individual time steps. L1(rho) there is over all particles.
SWIFT_SEDOV32 = {
    "time bins + limiter": {"wall_s": (4.1, 5.0), "updates": 0.55e6, "L1_rho_all": 0.163, "dE_E": 2.2e-3},
    "time bins, no limiter": {"wall_s": (4.0, 4.4), "updates": 0.59e6, "L1_rho_all": 0.241, "dE_E": 0.45},
}
# The targets: on Sedov 3-D 32^3, updates <= 1.5 x SWIFT's, wall <= 0.5 x SWIFT's, at
# L1(rho) <= 0.165 and |dE/E| <= 1e-3.
TARGET = {"updates": 1.5 * 0.55e6, "wall_s": 2.1, "L1_rho": 0.165, "dE_E": 1e-3}

args = [a for a in sys.argv[1:]]
if "-h" in args or "--help" in args or "-help" in args:
    print(__doc__)
    sys.exit(0)
run_all = "--all" in args
threads = "2"
if "--threads" in args:
    i = args.index("--threads")
    threads = args[i + 1]
    del args[i:i + 2]
only = None
if "--case" in args:
    i = args.index("--case")
    only = args[i + 1]
    del args[i:i + 2]
methods_like = None
if "--methods" in args:
    i = args.index("--methods")
    methods_like = args[i + 1]
    del args[i:i + 2]
callgrind = "--callgrind" in args
rule_mode = "--rule" in args
args = [a for a in args if a not in ("--all", "--callgrind", "--rule")]
exe = args[0] if args else "build/sphark"
out = args[1] if len(args) > 1 else "out/multirate"
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.makedirs(out, exist_ok=True)

CASES = {
    "sedov32": ("sedov3d.opts", ["-scene_n", "32", "-sph_gamma", "1.4"], 32 ** 3),
    "sedov48": ("sedov3d.opts", ["-scene_n", "48", "-sph_gamma", "1.4"], 48 ** 3),
    "noh3d": ("noh3d.opts", [], None),
    "blob3d": ("blob3d.opts", ["-scene_n", "20", "-scene_r", "0.15", "-scene_length", "2"], None),
    # The scenes of the -ts_type auto rule's evidence (docs/multirate.md, "Defaults"), as shipped.
    "sod3d": ("sod3d.opts", [], None),
    "sound3d": ("soundwave3d.opts", [], None),
    "kh2d": ("kh2d.opts", [], None),
}
# Every method at the settings its figures in docs/multirate.md were taken with (the issue's
# "shipped options": arkode at rtol = atol = 1e-6, CFL 0.3), not the scene file's own integrator
# defaults (cvode at 1e-3, CFL 0.8), which a leapfrog on time bins cannot take.
METHODS = {"arkode (single rate)": ["-ts_type", "arkode", "-ts_rtol", "1e-6", "-ts_atol", "1e-6", "-sph_cfl", "0.3"],
           "mri (two classes)": ["-ts_type", "mri", "-sph_cfl", "0.3"],
           "mri 3 classes, ratio 3": ["-ts_type", "mri", "-sph_cfl", "0.3", "-mr_classes", "3", "-mr_ratio", "3"],
           "mri 4 classes, ratio 3": ["-ts_type", "mri", "-sph_cfl", "0.3", "-mr_classes", "4", "-mr_ratio", "3"],
           "kdkbins (time bins)": ["-ts_type", "kdkbins", "-sph_cfl", "0.3"],
           "kdkbins -sph_cfl 0.1": ["-ts_type", "kdkbins", "-sph_cfl", "0.1"],
           # SPHENIX's two switches (SWIFT's scheme in the reference run) at the step
           # fraction chosen by the scan in docs/multirate.md
           "kdkbins switches, CFL 0.17": ["-ts_type", "kdkbins", "-sph_cfl", "0.17", "-sph_av_switch",
                                          "cullen-dehnen", "-sph_ac_switch", "sphenix"],
           # SPHENIX's conductivity switch alone, with its pressure-weighted pair mean of alpha_u
           # (docs/multirate.md, "The L1 target")
           "kdkbins conduction switch, CFL 0.2": ["-ts_type", "kdkbins", "-sph_cfl", "0.2",
                                                  "-sph_ac_switch", "sphenix"],
           # PETSc's TSMPRK on two classes fixed at the start, at its fixed step h = ratio x the
           # smallest stable step (docs/multirate.md, "PETSc TSMPRK")
           "mprk 2a22 (two classes)": ["-ts_type", "mprk", "-sph_cfl", "0.3"],
           "options file (as shipped)": []}
# The blob has no earlier measurement to repeat: the single-rate runs at the options file's own
# settings (arkode at 1e-2, CFL 0.8) and at the tight reference (1e-6, CFL 0.3).
CASE_METHODS = {"blob3d": {"arkode (options file)": ["-ts_type", "arkode"],
                           "arkode (single rate)": METHODS["arkode (single rate)"],
                           "mri (two classes)": METHODS["mri (two classes)"],
                           "mri 3 classes, ratio 3": METHODS["mri 3 classes, ratio 3"],
                           "kdkbins (time bins)": METHODS["kdkbins (time bins)"],
                           "kdkbins -sph_cfl 0.1": METHODS["kdkbins -sph_cfl 0.1"],
                           "mprk 2a22 (two classes)": METHODS["mprk 2a22 (two classes)"]}}
# The evidence of the -ts_type auto rule: each scene's options file as shipped (its -ts_type,
# auto where the file says so), its single-rate integrator, and kdkbins at CFL 0.3 and 0.2.
RULE_METHODS = {"options file (as shipped)": [],
                "single rate (-ts_auto_single)": ["-ts_type", "SINGLE"],
                "kdkbins (time bins)": METHODS["kdkbins (time bins)"],
                "kdkbins -sph_cfl 0.2": ["-ts_type", "kdkbins", "-sph_cfl", "0.2"]}
for case in ("sod3d", "sound3d", "kh2d", "noh3d", "blob3d", "sedov32"):
    CASE_METHODS.setdefault("rule " + case, RULE_METHODS)


def single_type(opts):
    """The single-rate type an options file names: -ts_auto_single with -ts_type auto, else -ts_type."""
    words = open(os.path.join(root, "options", opts)).read().split()
    for key in ("-ts_auto_single", "-ts_type"):
        if key in words and words[words.index(key) + 1] != "auto":
            return words[words.index(key) + 1]
    return "arkode"


def spread(opts, extra):
    """The line -ts_type auto prints at the start (no steps: -ts_max_time 0)."""
    with tempfile.TemporaryDirectory() as folder:
        p = subprocess.run([exe, "run", "-options_file", os.path.join(root, "options", opts), *extra, "-ts_type",
                            "auto", "-ts_max_time", "0", "-snapshot_dir", folder, "-sph_progress", "0"],
                           capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS=threads))
    m = re.search(r"span a factor (\S+) \(work ratio (\S+)\)", p.stdout)
    return (float(m.group(1)), float(m.group(2))) if m else (float("nan"), float("nan"))


def run(opts, extra, method):
    with tempfile.TemporaryDirectory() as folder:
        cmd = [exe, "run", "-options_file", os.path.join(root, "options", opts), *extra, *method,
               "-snapshot_dir", folder, "-sph_progress", "0"]
        if callgrind:
            cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=" + os.path.join(folder, "cg.out")] + cmd
        load = os.getloadavg()[0]
        start = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True,
                           env=dict(os.environ, OMP_NUM_THREADS="1" if callgrind else threads))
        process_s = time.perf_counter() - start
        load_after = os.getloadavg()[0]
    if p.returncode:
        raise RuntimeError(" ".join(cmd) + "\n" + p.stdout[-800:] + p.stderr[-800:])
    o = p.stdout
    done = re.search(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, relative energy "
                     r"change (\S+), wall time (\S+) s", o)
    n = int(re.findall(r"(\d+) particles", o)[0]) if re.search(r"(\d+) particles", o) else None
    row = {"steps": int(done.group(1)), "rejected": int(done.group(2)),
           "F": int(done.group(3)), "dE_E": float(done.group(4)), "wall_s": float(done.group(5)),
           "process_s": process_s, "load": f"{load:.1f}-{load_after:.1f}"}
    ir = re.search(r"Collected : (\d+)", p.stderr)
    row["instructions"] = int(ir.group(1)) if ir else float("nan")
    wk = re.search(r"Time bins, work: (\d+) h solves \((\S+) per update\), (\d+) list entries \((\S+) per update\), (\d+) list builds", o)
    if wk:
        row.update(solves_per_update=float(wk.group(2)), entries_per_update=float(wk.group(4)),
                   list_builds=int(wk.group(5)))
    l1 = re.findall(r"L1\(rho\) (\S+)", o)
    row["L1_rho_inside"] = float(l1[-1]) if l1 else float("nan")
    l1a = re.findall(r"L1\(rho,all\) (\S+)", o)
    row["L1_rho_all"] = float(l1a[-1]) if l1a else float("nan")
    err = re.findall(r"errors against the exact solution:\s+(.*)", o)
    row["errors"] = " ".join(err[-1].split()) if err else ""
    ch = re.search(r"Integrator: (\S+) at CFL (\S+), chosen by -ts_type auto", o)
    row["chosen"] = f"{ch.group(1)} at CFL {ch.group(2)}" if ch else ""
    for key in ("cloud_frac", "dp_rel"):
        found = re.findall(key + r" (\S+)", o)
        row[key] = float(found[-1]) if found else float("nan")
    lv = re.search(r"Multirate classes \(slowest first\): steps ([\d ]+),", o) or \
        re.search(r"Time bins, particle steps per level \(level:steps\): (.*)", o)
    row["levels"] = lv.group(1).strip() if lv else ""
    kb = re.search(r"Time bins: (\d+) particle updates, (\d+) ticks, (\d+) wake-ups", o)
    if kb:
        row.update(updates=int(kb.group(1)), slow_steps=int(kb.group(2)), redone=0,
                   fast_steps=0, mean_fast=float("nan"), woken=int(kb.group(3)))
    mr = re.search(r"Multirate: (\d+) particle updates, (\d+) slow steps \((\d+) redone\), (\d+) "
                   r"fast steps, mean fast class (\S+) particles", o)
    if mr:
        row.update(updates=int(mr.group(1)), slow_steps=int(mr.group(2)),
                   redone=int(mr.group(3)), fast_steps=int(mr.group(4)),
                   mean_fast=float(mr.group(5)))
    mp = re.search(r"MPRK: (\d+) particle updates", o)
    if mp:
        row["updates"] = int(mp.group(1))
    return row, n


rows = []
for name, (opts, extra, npart) in CASES.items():
    if (only and name != only) or (not only and not run_all and name != "sedov32"):
        continue
    if rule_mode:
        sp, wr = spread(opts, extra)
        print(f"{name:8s} stable steps at the start: max/min {sp:.3g}, work ratio {wr:.3g}", flush=True)
    for method, margs in CASE_METHODS.get(("rule " if rule_mode else "") + name, METHODS).items():
        if methods_like and not any(m in method for m in methods_like.split(",")):
            continue
        margs = [single_type(opts) if a == "SINGLE" else a for a in margs]
        row, n = run(opts, extra, margs)
        npart = npart or n
        if "updates" not in row and npart:
            row["updates"] = row["F"] * npart
        row.update(case=name, method=method)
        rows.append(row)
        print(f"{name:8s} {method:22s} wall {row['wall_s']:7.2f} s (process {row['process_s']:.2f} s)  updates {row.get('updates', 0) / 1e6:7.2f} M"
              f"  steps {row['steps']:5d}  L1(rho, r<R) {row['L1_rho_inside']:.4f}  L1(rho, all) {row['L1_rho_all']:.4f}"
              f"  dE/E {row['dE_E']:+.2e}"
              + (f"  redone {row['redone']}  mean fast {row['mean_fast']:.0f}" if "redone" in row else "")
              + (f"  cloud_frac {row['cloud_frac']:.4f}  dp_rel {row['dp_rel']:.1e}" if name.startswith("blob") else "")
              + (f"  errors: {row['errors']}" if row["errors"] and rule_mode else "")
              + (f"  chosen: {row['chosen']}" if row["chosen"] else "")
              + (f"  steps per level {row['levels']}" if row["levels"] else "")
              + (f"  h solves/update {row['solves_per_update']:.2f}  list entries/update {row['entries_per_update']:.0f}"
                 f"  list builds {row['list_builds']}" if "list_builds" in row else "")
              + (f"  instructions {row['instructions'] / 1e9:.2f} G" if callgrind else "")
              + f"  (load {row['load']})",
              flush=True)

print("\nSWIFT 0.9 on Sedov 3-D 32^3 (reference constants, 2 threads):")
for k, v in SWIFT_SEDOV32.items():
    print(f"  {k:22s} wall {v['wall_s'][0]}-{v['wall_s'][1]} s  updates {v['updates'] / 1e6:.2f} M"
          f"  L1(rho, all) {v['L1_rho_all']}  dE/E {v['dE_E']:+.1e}")
for r in rows:
    if r["case"] == "sedov32" and (r["method"].startswith(("mri", "kdkbins")) or r.get("chosen", "").startswith("kdkbins")):
        print(f"\n{r['method']} on sedov32 against the targets: updates {r['updates'] / 0.55e6:.2f} x SWIFT's"
              f" (target <= 1.5), wall {r['wall_s']:.2f} s, whole process {r['process_s']:.2f} s{' under valgrind' if callgrind else ''} (target <= 2.1), L1(rho, all) {r['L1_rho_all']:.4f}"
              f" (target <= 0.165), |dE/E| {abs(r['dE_E']):.1e} (target <= 1e-3)")
with open(os.path.join(out, "multirate.csv"), "w", newline="") as f:
    keys = ["case", "method", "wall_s", "process_s", "updates", "steps", "rejected", "F", "slow_steps", "redone",
            "fast_steps", "mean_fast", "levels", "L1_rho_inside", "L1_rho_all", "cloud_frac", "dp_rel", "dE_E",
            "errors", "chosen", "solves_per_update", "entries_per_update", "list_builds", "instructions", "load"]
    w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow(r)
print(f"wrote {os.path.join(out, 'multirate.csv')}")
