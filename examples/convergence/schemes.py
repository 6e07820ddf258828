#!/usr/bin/python3
"""The schemes study: a table of schemes x scenes. Every scene of the verification table at two
or three resolutions, for today's defaults and for the options that change the scheme; prints
each figure, its fitted order (L1 figures) and the cost (F evaluations, CPU seconds of the run,
one thread).
Writes schemes.csv, schemes.md (the table as docs/verification.md shows it) and schemes.png
(error against resolution per scene) in the output folder.

Schemes (SCHEMES below: a name and the options it adds, per dimension):
    classic   -sph_scheme classic with the scene file's kernel and switch (cubic spline, alpha = 1
              or the scene's own switch; gresho.opts and kh2d.opts ship the IAD scheme, which
              this turns off; their kernel and switch settings stay)
    +CD10     -sph_av_switch cullen-dehnen (time-dependent viscosity, docs/hydro.md)
    +C4       +CD10 with the Wendland C4 kernel at its default eta
    +C4 N200  +CD10 with Wendland C4 at Dehnen & Aly's neighbour numbers: N_H 200 in 3-D, 60 in
              2-D (eta 4.37), eta 4.37 in 1-D
    IAD       linearly exact gradients with the reconstructed viscosity (-sph_scheme iad
              -sph_av_reconstruct -sph_av_switch none: the limiter replaces the switch), the
              scene's own kernel
    IAD C4    IAD with Wendland C4 at N_H 60 in 2-D, 100 in 3-D, the default eta in 1-D
Scenes (SCENES below): name, options file, resolution flag, resolutions, dimension, the figure
the scene prints, and the integrator options (pinned tight so that the errors are the
schemes'; the Kelvin-Helmholtz scene keeps its leapfrog). To add a scheme or a scene, add a row.

Usage: /usr/bin/python3 examples/convergence/schemes.py [EXE] [OUTDIR] [--only=SCENE,...]
           [--schemes=NAME,...] [--jobs=J]
"""
import csv
import os
import sys
from concurrent.futures import ThreadPoolExecutor

from common import fit_order, run

args = [a for a in sys.argv[1:] if not a.startswith("--")]
flags = dict(a[2:].split("=", 1) for a in sys.argv[1:] if a.startswith("--") and "=" in a)
exe = args[0] if args else "build/sphark"
out = args[1] if len(args) > 1 else "out/convergence"
os.makedirs(out, exist_ok=True)

CLASSIC = ["-sph_scheme", "classic", "-sph_av_reconstruct", "false"]
CD = CLASSIC + ["-sph_av_switch", "cullen-dehnen"]
# The limiter is the switch: no Balsara or time-dependent factor on top.
IAD = ["-sph_scheme", "iad", "-sph_av_reconstruct", "-sph_av_switch", "none"]
C4 = ["-sph_kernel", "wendland4"]


def neighbours(n1, n2, n3):
    """-sph_neighbours per dimension (None: the kernel's default eta)."""
    return lambda d: [] if {1: n1, 2: n2, 3: n3}[d] is None else ["-sph_neighbours", str({1: n1, 2: n2, 3: n3}[d])]


SCHEMES = {
    "classic": lambda d: CLASSIC,
    "+CD10": lambda d: CD,
    "+C4": lambda d: CD + C4,
    "+C4 N200": lambda d: CD + C4 + neighbours(8.74, 60, 200)(d),
    "IAD": lambda d: IAD,
    "IAD C4": lambda d: IAD + C4 + neighbours(None, 60, 100)(d),
}
TIGHT = ["-ts_type", "arkode", "-ts_rtol", "1e-6", "-ts_atol", "1e-6", "-sph_cfl", "0.3"]
WAVE = ["-ts_type", "arkode", "-ts_rtol", "1e-8", "-ts_atol", "1e-10", "-sph_cfl", "0.3"]
# The options files that ship another scheme (gresho.opts: IAD, Wendland C4 at 60 neighbours;
# soundwave3d.opts: IAD, Wendland C4 at 100) are taken back to the study's baseline (the cubic
# spline at its default eta, gresho with the Balsara switch) before each column's options.
GRESHO_BASE = ["-sph_kernel", "cubic", "-sph_neighbours", "0", "-sph_av_switch", "balsara"]
SOUND3D_BASE = ["-sph_kernel", "cubic", "-sph_neighbours", "0"]
# (name, options file, resolution flag, resolutions, dimension, figures printed by the scene
#  (the first is the one fitted), integrator options and baseline resets)
SCENES = [
    ("sod1d", "sod1d.opts", "-scene_n", [450, 900], 1, ["L1(rho)"], TIGHT),
    ("soundwave1d", "soundwave1d.opts", "-scene_n", [32, 64], 1, ["L1(v)/cA", "c_fit/c-1"], WAVE),
    ("gresho", "gresho.opts", "-scene_n", [32, 48, 64], 2, ["L1(v_phi)"], TIGHT + GRESHO_BASE),
    ("noh2d", "noh2d.opts", "-scene_n", [32, 48], 2, ["rho_post"], TIGHT),
    ("sedov2d", "sedov2d.opts", "-scene_n", [32, 64], 2, ["L1(rho)", "rho_max"], TIGHT),
    ("kh2d", "kh2d.opts", "-scene_n", [64, 128], 2, ["mode_amplitude"], []),
    ("soundwave3d", "soundwave3d.opts", "-scene_n", [12, 16], 3, ["L1(v)/cA", "c_fit/c-1"], WAVE + SOUND3D_BASE),
    ("sod3d", "sod3d.opts", "-scene_nl", [16, 24], 3, ["L1(rho)"], TIGHT),
    # Glass starts (relaxed in each run with its kernel and eta), the 3-D wave speed on a glass,
    # and Lecoanet et al.'s Kelvin-Helmholtz mode amplitude at t = 1.
    ("gresho_glass", "gresho.opts", "-scene_n", [24, 32, 48], 2, ["L1(v_phi)"], TIGHT + GRESHO_BASE + ["-scene_ic", "glass"]),
    ("soundwave3d_glass", "soundwave3d.opts", "-scene_n", [12, 16], 3, ["c_fit/c-1"],
     WAVE + SOUND3D_BASE + ["-scene_ic", "glass", "-scene_amplitude", "1e-2"]),
    ("kh_lecoanet", "kh_lecoanet.opts", "-scene_n", [32, 64], 2, ["mode_amplitude"], TIGHT + ["-ts_max_time", "1"]),
]
only = flags.get("only", "").split(",") if flags.get("only") else None
names = flags.get("schemes", "").split(",") if flags.get("schemes") else list(SCHEMES)
jobs = int(flags.get("jobs", "1"))


def one(scene, opts, flag, n, dim, integ, name):
    """One run: its figures, F evaluations and CPU time (of its own process)."""
    return run(exe, opts, flag, str(n), *integ, *SCHEMES[name](dim))


tasks = [(s, o, fl, n, d, keys, integ, name)
         for s, o, fl, ns, d, keys, integ in SCENES if not only or s in only
         for name in names for n in ns]
# --jobs runs side by side (each its own process, one thread: OMP_NUM_THREADS=1 is set); the
# CPU time is measured per process, so it is comparable whatever runs beside it.
os.environ["OMP_NUM_THREADS"] = "1"
results = {}
with ThreadPoolExecutor(max_workers=jobs) as pool:
    futures = [pool.submit(one, t[0], t[1], t[2], t[3], t[4], t[6], t[7]) for t in tasks]
    for t, fut in zip(tasks, futures):
        s, o, fl, n, d, keys, integ, name = t
        try:
            r = fut.result()
        except RuntimeError as e:
            print(f"{s:12s} {name:9s} N = {n:4d}: FAILED ({str(e).splitlines()[-1][:120]})", flush=True)
            results[(s, name, n)] = None
            continue
        results[(s, name, n)] = r
        cost = r["cpu"]
        figs = "  ".join(f"{k} = {r[k]:.4g}" for k in keys)
        print(f"{s:12s} {name:9s} N = {n:4d}: {figs}  ({r['fevals']} F, {cost:.1f} s)", flush=True)

rows, table = [], []
for s, o, fl, ns, d, keys, integ in SCENES:
    if only and s not in only:
        continue
    for name in names:
        rs = [results.get((s, name, n)) for n in ns]
        for n, r in zip(ns, rs):
            if r is None:
                continue
            rows.append({"scene": s, "scheme": name, "N": n, **{k: r[k] for k in keys},
                         "F_evals": r["fevals"], "cpu_s": round(r["cpu"], 2), "wall_s": r["wall"]})
        ok = [r for r in rs if r is not None]
        order = ""
        if len(ok) == len(ns) and len(ns) > 1 and keys[0].startswith("L1"):
            order = f", order {fit_order(ns, [r[keys[0]] for r in rs]):.2f}"
            print(f"{s:12s} {name:9s} fitted order{order[7:]}", flush=True)
        cell = " / ".join("failed" if r is None else "; ".join(f"{r[k]:.4g}" for k in keys) for r in rs)
        cost = "" if not ok else f" ({ok[-1]['fevals']} F, {ok[-1]['cpu']:.0f} s)"
        table.append((s, "/".join(map(str, ns)), ", ".join(keys), name, cell + order + cost))

fields = []
for r in rows:
    fields += [k for k in r if k not in fields]
with open(os.path.join(out, "schemes.csv"), "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=fields)
    w.writeheader()
    w.writerows(rows)
# The table: one row per scene, one column per scheme.
scenes_done = list(dict.fromkeys((s, ns, keys) for s, ns, keys, _, _ in table))
with open(os.path.join(out, "schemes.md"), "w") as fh:
    fh.write("| scene (figure) | N | " + " | ".join(names) + " |\n")
    fh.write("|---|---|" + "---|" * len(names) + "\n")
    for s, ns, keys in scenes_done:
        cells = {name: c for s2, _, _, name, c in table if s2 == s}
        fh.write(f"| {s} ({keys}) | {ns} | " + " | ".join(cells.get(n, "") for n in names) + " |\n")
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [(s, ns, d, keys) for s, o, fl, ns, d, keys, integ in SCENES if not only or s in only]
    fig, axes = plt.subplots(1, len(shown), figsize=(3.2 * len(shown), 3.2), squeeze=False)
    for ax, (s, ns, d, keys) in zip(axes[0], shown):
        for name in names:
            pts = [(n, results[(s, name, n)][keys[0]]) for n in ns if results.get((s, name, n))]
            if pts:
                ax.plot([p[0] for p in pts], [abs(p[1]) for p in pts], "o-", label=name)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{s}: {keys[0]}", fontsize=9)
        ax.set_xlabel("N per side")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "schemes.png"), dpi=110)
except ImportError:
    pass
