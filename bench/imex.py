#!/usr/bin/python3
"""IMEX benchmark: explicit ERK against IMEX ARK on the diffusion of a Gaussian pulse
(options/diffusion1d.opts; a static medium, 600 particles, sigma0 = 14 h), with the diffusion
number chi dt_CFL / h^2 (h the support radius) swept from 0.1 to 1000 by the conductivity. The run
always lasts until the pulse's variance quadruples, t_end = 1.5 sigma0^2 / chi.

For each diffusion number:
  explicit   arkode -arkode_imex 0 (Bogacki-Shampine 3(2)), steps bounded by the CFL and the
             explicit diffusion limit, -ts_rtol 1e-6;
  IMEX       arkode (ARK3(2)4L[2]SA, conduction implicit, Newton-Krylov) at -ts_rtol 1e-3 ... 1e-6,
             and PETSc arkimex (ARKIMEX3) at 1e-6.
Per run: wall time, steps, F_E (hydro) and F_I evaluations, Newton and Krylov iterations, L1(e)/A.
Two speed-ups: at equal tolerance (rtol 1e-6 for both), and "to the explicit error": the
fastest IMEX run whose L1 is within 10% of the explicit run's. Writes imex.csv and imex.png.
Figures, not a test (about 3 minutes on one thread).

Usage: bench/imex.py [EXE] [OUTDIR]      (run from the repository root)
"""
import csv
import os
import re
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

exe = sys.argv[1] if len(sys.argv) > 1 else "build/sphark"
out = sys.argv[2] if len(sys.argv) > 2 else "out/imex"
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.makedirs(out, exist_ok=True)

N = "600"
NUMBERS = [0.1, 0.3, 1, 3, 10, 30, 100, 300, 1000]
IMEX_TOLS = ["1e-3", "1e-4", "1e-5", "1e-6"]


def run(args, folder):
    cmd = [exe, "run", "-options_file", os.path.join(root, "options", "diffusion1d.opts"),
           "-scene_n", N, "-snapshot_dir", folder, "-sph_progress", "0", "-snapshot_overwrite", *args]
    p = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    if p.returncode:
        raise RuntimeError(" ".join(cmd) + "\n" + p.stdout[-600:] + p.stderr[-600:])
    o = p.stdout
    l1 = float(re.findall(r"L1\(e\)/A (\S+)", o)[-1])
    m = re.search(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, .* wall time (\S+) s", o)
    imex = re.search(r"IMEX: (\d+) F_I evaluations, (-?\d+) nonlinear iterations \((-?\d+) "
                     r"convergence failures\), (-?\d+) linear iterations", o)
    number = float(re.search(r"diffusion number chi dt_CFL/h\^2 = (\S+),", o).group(1))
    return {"steps": int(m.group(1)), "rejected": int(m.group(2)), "F_E": int(m.group(3)),
            "wall": float(m.group(4)), "L1": l1, "number": number,
            "F_I": int(imex.group(1)) if imex else 0,
            "newton": int(imex.group(2)) if imex else 0,
            "krylov": int(imex.group(4)) if imex else 0}


rows = []
with tempfile.TemporaryDirectory() as tmp:
    # The diffusion number is proportional to kappa: calibrate once.
    unit = run(["-sph_conductivity", "1", "-ts_max_time", "1e-9"], tmp)["number"]
    for target in NUMBERS:
        kappa = target / unit
        base = ["-sph_conductivity", repr(kappa)]
        runs = [("explicit ERK", "1e-6", base + ["-arkode_imex", "0", "-ts_rtol", "1e-6"])]
        runs += [("IMEX ARK324", tol, base + ["-ts_rtol", tol]) for tol in IMEX_TOLS]
        runs += [("PETSc arkimex", "1e-6", base + ["-ts_type", "arkimex", "-ts_rtol", "1e-6"])]
        for method, tol, args in runs:
            r = run(args, tmp)
            r.update(method=method, rtol=tol, kappa=kappa, target=target)
            rows.append(r)
            print(f"D = {r['number']:8.3g}  {method:14s} rtol {tol:5s}  wall {r['wall']:7.3f} s  "
                  f"steps {r['steps']:6d} ({r['rejected']} rej)  F_E {r['F_E']:6d}  F_I {r['F_I']:6d}  "
                  f"Krylov {r['krylov']:6d}  L1 {r['L1']:.3e}", flush=True)

fields = ["target", "number", "kappa", "method", "rtol", "wall", "steps", "rejected", "F_E", "F_I",
          "newton", "krylov", "L1"]
with open(os.path.join(out, "imex.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)

# Speed-ups per diffusion number.
summary = []
print("\n  D        explicit s  IMEX@1e-6 s  speed-up  | to explicit error: IMEX s (rtol)  speed-up")
for target in NUMBERS:
    sel = [r for r in rows if r["target"] == target]
    ex = next(r for r in sel if r["method"] == "explicit ERK")
    eq = next(r for r in sel if r["method"] == "IMEX ARK324" and r["rtol"] == "1e-6")
    ok = [r for r in sel if r["method"] == "IMEX ARK324" and r["L1"] <= 1.1 * ex["L1"]]
    best = min(ok, key=lambda r: r["wall"]) if ok else None
    summary.append((ex["number"], ex["wall"], eq["wall"], best["wall"] if best else float("nan")))
    print(f"  {ex['number']:<8.3g} {ex['wall']:10.3f}  {eq['wall']:11.3f}  {ex['wall'] / eq['wall']:8.2f}  | "
          + (f"{best['wall']:.3f} ({best['rtol']})  {ex['wall'] / best['wall']:8.2f}" if best else "none within 10%"))

fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
D = [s[0] for s in summary]
ax[0].loglog(D, [s[1] for s in summary], "o-", label="explicit ERK (BS3), rtol 1e-6")
ax[0].loglog(D, [s[2] for s in summary], "s-", label="IMEX ARK324, rtol 1e-6")
ax[0].loglog(D, [s[3] for s in summary], "^--", label="IMEX ARK324, fastest within 10% of explicit L1")
arkimex = [r for r in rows if r["method"] == "PETSc arkimex"]
ax[0].loglog([r["number"] for r in arkimex], [r["wall"] for r in arkimex], "x:", label="PETSc arkimex, rtol 1e-6")
ax[0].set_xlabel(r"diffusion number $\chi\,\Delta t_{CFL}/h^2$")
ax[0].set_ylabel("wall time [s]")
ax[0].set_title(f"Gaussian diffusion, {N} particles, one thread")
ax[0].legend(fontsize=8)
ax[1].semilogx(D, [s[1] / s[2] for s in summary], "s-", label="equal tolerance")
ax[1].semilogx(D, [s[1] / s[3] for s in summary], "^--", label="to the explicit error")
ax[1].axhline(1, color="k", lw=0.5)
ax[1].axhline(10, color="r", lw=0.5, ls=":")
ax[1].set_xlabel(r"diffusion number $\chi\,\Delta t_{CFL}/h^2$")
ax[1].set_ylabel("speed-up of IMEX over explicit")
ax[1].legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(out, "imex.png"), dpi=110)
print("wrote", os.path.join(out, "imex.csv"), "and", os.path.join(out, "imex.png"))
