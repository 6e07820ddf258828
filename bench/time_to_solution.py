#!/usr/bin/python3
"""Time to solution with the shipped options files, against SWIFT's figures on the same problems.

Runs, one after another, each as a user would (`sphark run -options_file options/X.opts`, nothing
else but the resolution and the snapshot folder):
  Sod 3-D    nL = 16, 24, 32    2 threads   L1(rho) over |x - 1| < 0.5, t = 0.2
  Sedov 3-D  n = 32, gamma 1.4  2 threads   L1(rho) over all particles, t = 0.05
  Sod 1-D    N = 900, 3600      1 thread    L1(rho) over |x - 1| < 0.5, t = 0.2
and prints for each: whole-process wall time (measured here, start-up included), sphark's own
wall time (its "Done" line), CPU time, F evaluations, particle evaluations (F x N, or the
particle updates that individual time steps count and print), steps, L1, the energy error, and the ratios to SWIFT's wall time and work. Draws wall time against L1 with
SWIFT's points (time_to_solution.png) and writes time_to_solution.csv.

Extra sphark options go after "--" and apply to every run (for example `-- -sph_eta 2.6`).
Figures, not a test: the machine may be shared, so quote ratios from one run of this script.

Usage: bench/time_to_solution.py [EXE] [OUTDIR] [--quick] [--only=NAME ...] [-- OPTIONS...]
       (from the repository root; --quick runs Sod 3-D nL 16 and Sod 1-D N 900 only)
"""
import csv
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter  # noqa: E402

argv = sys.argv[1:]
extra = argv[argv.index("--") + 1:] if "--" in argv else []
argv = argv[:argv.index("--")] if "--" in argv else argv
args = [a for a in argv if not a.startswith("--")]
exe = args[0] if args else "build/sphark"
out = args[1] if len(args) > 1 else "out/time_to_solution"
quick = "--quick" in argv
only = [a.split("=", 1)[1] for a in argv if a.startswith("--only=")]
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.makedirs(out, exist_ok=True)

# SWIFT 0.9 (SPHENIX, leapfrog on time bins, CFL 0.1), whole-process wall time on the 2-core
# machine where sphark's figures in docs/performance.md were taken, from the same initial
# conditions; measured by hand when the performance work was planned (one run per case; the 3-D
# Sod took 22.9 s on an earlier day). Particle updates are SWIFT's own count.
SWIFT = {
    "Sod 3-D nL 32": {"wall": 28.4, "updates": 8.17e6, "steps": 128, "L1": 0.0312, "threads": 2},
    # Sedov: 4.1-5.0 s over repeated runs, with its time-step limiter; L1(rho) 0.163 over all
    # particles, the norm the scene prints as L1(rho,all).
    "Sedov 3-D n 32": {"wall": 4.1, "updates": 0.55e6, "L1": 0.163, "threads": 2},
    "Sod 1-D N 900": {"wall": 0.88, "L1": 0.00315, "threads": 1},
    "Sod 1-D N 3600": {"wall": 11.5, "L1": 0.00110, "threads": 1},
}

CASES = [  # name, options file, resolution options, threads, N
    ("Sod 3-D nL 16", "sod3d.opts", ["-scene_nl", "16"], 2, 2 * 16**3 + 16**3 // 4),
    ("Sod 3-D nL 24", "sod3d.opts", ["-scene_nl", "24"], 2, 2 * 24**3 + 24**3 // 4),
    ("Sod 3-D nL 32", "sod3d.opts", ["-scene_nl", "32"], 2, 2 * 32**3 + 32**3 // 4),
    ("Sedov 3-D n 32", "sedov3d.opts", ["-scene_n", "32", "-sph_gamma", "1.4"], 2, 32**3),
    ("Sod 1-D N 900", "sod1d.opts", ["-scene_n", "900"], 1, 900),
    ("Sod 1-D N 3600", "sod1d.opts", ["-scene_n", "3600"], 1, 3600),
]
if quick:
    CASES = [c for c in CASES if c[0] in ("Sod 3-D nL 16", "Sod 1-D N 900")]
if only:
    CASES = [c for c in CASES if any(o in c[0] for o in only)]

DONE = re.compile(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, relative energy change "
                  r"(\S+), wall time (\S+) s")


def run(opts, res, threads, folder):
    cmd = [exe, "run", "-options_file", os.path.join(root, "options", opts), *res,
           "-snapshot_dir", folder, "-snapshot_overwrite", *extra]
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode:
        sys.exit(" ".join(cmd) + "\n" + (p.stdout + p.stderr)[-1500:])
    line = [l for l in p.stdout.splitlines() if "exact solution:" in l][-1]
    errs = dict(re.findall(r"(\S+) ([-+0-9.eE]+)(?=\s|$)", line.split(":", 1)[1]))
    m = DONE.search(p.stdout)
    # Individual time steps (kdkbins, mri) print their own count of particle updates; an F
    # there computes only the particles that are due, so F x N would overstate the work.
    upd = re.search(r"(\d+) particle updates", p.stdout)
    return {"updates": int(upd.group(1)) if upd else None,
            "wall": wall, "own": float(m.group(5)), "cpu": after.ru_utime - before.ru_utime,
            "steps": int(m.group(1)), "F": int(m.group(3)), "energy": float(m.group(4).rstrip(",")),
            # Sedov's all-particle norm (SWIFT's), where the scene prints it.
            "L1": float(errs.get("L1(rho,all)", errs["L1(rho)"]))}


rows = []
print(f"{'case':16s} {'thr':>3s} {'wall':>7s} {'own':>7s} {'CPU':>7s} {'F':>5s} {'updates':>9s} "
      f"{'steps':>5s} {'L1(rho)':>8s} {'dE/E':>9s} {'us/part/F':>9s}  vs SWIFT", flush=True)
with tempfile.TemporaryDirectory() as tmp:
    for name, opts, res, threads, n in CASES:
        r = run(opts, res, threads, os.path.join(tmp, "run"))
        evals = r["updates"] if r["updates"] is not None else r["F"] * n
        # Core time per particle per F: the CPU time of the whole process over F x N (start-up
        # and snapshots included, so an upper bound on F's own cost).
        us = 1e6 * r["cpu"] / evals
        ref = SWIFT.get(name)
        vs = ""
        if ref:
            vs = f"wall {r['wall'] / ref['wall']:.2f}x SWIFT's {ref['wall']} s"
            if ref["L1"]:
                vs += f", L1 {ref['L1']}"
            if "updates" in ref:
                vs += f", work {evals / ref['updates']:.2f}x its {ref['updates'] / 1e6:.2f} M updates"
        print(f"{name:16s} {threads:3d} {r['wall']:7.2f} {r['own']:7.2f} {r['cpu']:7.2f} {r['F']:5d} "
              f"{evals:9.3g} {r['steps']:5d} {r['L1']:8.4g} {r['energy']:9.2e} {us:9.2f}  {vs}",
              flush=True)
        rows.append([name, threads, n, r["wall"], r["own"], r["cpu"], r["F"], evals, r["steps"],
                     r["L1"], r["energy"], us, ref["wall"] if ref else "", (ref["L1"] or "") if ref else ""])

with open(os.path.join(out, "time_to_solution.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["case", "threads", "N", "wall_s", "own_wall_s", "cpu_s", "F", "particle_evals",
                "steps", "L1_rho", "energy_error", "cpu_us_per_particle_per_F", "swift_wall_s",
                "swift_L1"])
    w.writerows(rows)

# Wall time against L1, one panel per problem, SWIFT's point beside sphark's.
groups = [("Sod 3-D (2 threads)", "Sod 3-D"), ("Sedov 3-D, all particles (2 threads)", "Sedov 3-D"),
          ("Sod 1-D (1 thread)", "Sod 1-D")]
groups = [g for g in groups if any(r[0].startswith(g[1]) for r in rows)]
if not groups:
    sys.exit(0)
fig, axes = plt.subplots(1, len(groups), figsize=(4.6 * len(groups), 4), squeeze=False)
for ax, (title, prefix) in zip(axes[0], groups):
    mine = [r for r in rows if r[0].startswith(prefix)]
    ax.loglog([r[9] for r in mine], [r[3] for r in mine], "o-", label="sphark, shipped options")
    for r in mine:
        ax.annotate(r[0].split()[-2] + " " + r[0].split()[-1], (r[9], r[3]), fontsize=7,
                    xytext=(4, 4), textcoords="offset points")
    for key, ref in SWIFT.items():
        if key.startswith(prefix) and ref["L1"]:
            ax.loglog([ref["L1"]], [ref["wall"]], "s", color="C3",
                      label="SWIFT 0.9 " + key.split()[-2] + " " + key.split()[-1])
    # Narrow ranges on log axes: a margin of 1.5 either side, and plain labels at 1, 2, 3, 5.
    xs = [r[9] for r in mine] + [ref["L1"] for k, ref in SWIFT.items() if k.startswith(prefix) and ref["L1"]]
    ys = [r[3] for r in mine] + [ref["wall"] for k, ref in SWIFT.items() if k.startswith(prefix) and ref["L1"]]
    ax.set_xlim(min(xs) / 1.5, max(xs) * 1.5)
    ax.set_ylim(min(ys) / 1.5, max(ys) * 1.5)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(base=10, subs=(1, 2, 3, 5)))
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("L1(rho) against the exact solution")
    ax.set_ylabel("whole-process wall time [s]")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(os.path.join(out, "time_to_solution.png"), dpi=110)
print(f"\nwrote {os.path.join(out, 'time_to_solution.csv')} and time_to_solution.png")
