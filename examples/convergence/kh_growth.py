#!/usr/bin/python3
"""Kelvin-Helmholtz growth study (McNally, Lyra & Passy 2012, ApJS 201, 18): the y-velocity mode
amplitude M(t) of their eqs. for s, c, d (as in src/scenes/kelvin_helmholtz.cpp and
examples/plot_kh.py) over t in [0, 1.5] at two resolutions, the linear-phase growth rate
d ln M / dt fitted over --fit T0 T1 (default 0.5 1.0) at each, and the density map at t = 1.5 of
the finer run.

Writes, in OUTDIR: kh_growth.csv (t, M per resolution), kh_growth.png (M(t), both
resolutions, with the fits), kh_density.png (density map of the finer run at t = 1.5: the
particles' densities interpolated linearly on their Delaunay triangles).

Usage: examples/convergence/kh_growth.py [EXE] [OUTDIR] [--n 64 128] [--fit 0.5 1.0]
           [--min-rate R] [--reuse] [-- extra sphark options]

The default physics is the one docs/verification.md reports: -options_file options/kh2d.opts
(hexagonal lattice, equal masses, quintic kernel, Balsara switch, leapfrog). Snapshots are kept
in OUTDIR/kh_N; --reuse plots existing ones instead of running. Exits 1 if the growth rate of the
finer run is below --min-rate (default 1.0: the mode grows e-fold per unit time at least; the
McNally et al. reference grows about 2.6 times faster).
"""
import argparse
import csv
import glob
import os
import subprocess
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "examples"))
from plot_kh import mode_amplitude  # noqa: E402


def series(folder):
    ts, ms, last = [], [], None
    for fn in sorted(glob.glob(os.path.join(folder, "kh2d_*.hdf5"))):
        with h5py.File(fn, "r") as f:
            g = f["PartType0"]
            x = g["Coordinates"][:]
            ts.append(float(f["Header"].attrs["Time"]))
            ms.append(mode_amplitude(x[:, 0], x[:, 1], g["Velocities"][:, 1], g["SmoothingLength"][:]))
            last = (ts[-1], x, g["Density"][:], len(x))
    return np.array(ts), np.array(ms), last


def fit(ts, ms, t0, t1):
    sel = (ts >= t0 - 1e-9) & (ts <= t1 + 1e-9)
    if np.count_nonzero(sel) < 2:
        return float("nan"), None
    p = np.polyfit(ts[sel], np.log(ms[sel]), 1)
    return p[0], p


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("exe", nargs="?", default="build/sphark")
    ap.add_argument("out", nargs="?", default="out/convergence")
    ap.add_argument("--n", nargs=2, type=int, default=[64, 128])
    ap.add_argument("--fit", nargs=2, type=float, default=[0.5, 1.0])
    ap.add_argument("--min-rate", type=float, default=1.0)
    ap.add_argument("--reuse", action="store_true")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    results = {}
    for n in a.n:
        folder = os.path.join(a.out, f"kh_{n}")
        if not a.reuse:
            cmd = [a.exe, "run", "-options_file", os.path.join(ROOT, "options", "kh2d.opts"),
                   "-scene_n", str(n), "-snapshot_dt", "0.05", "-snapshot_dir", folder,
                   "-sph_progress", "60", "-snapshot_overwrite", *extra]
            print(" ".join(cmd), flush=True)
            p = subprocess.run(cmd, capture_output=True, text=True)
            done = [l for l in p.stdout.splitlines() if l.startswith("Done")]
            print(done[0] if done else p.stdout[-500:] + p.stderr[-500:], flush=True)
            if p.returncode != 0:
                sys.exit(f"kh_growth.py: the run at n = {n} failed")
        ts, ms, last = series(folder)
        if len(ts) == 0:
            sys.exit(f"kh_growth.py: no kh2d_*.hdf5 in {folder}")
        rate, poly = fit(ts, ms, *a.fit)
        results[n] = (ts, ms, last, rate, poly)
        print(f"n = {n} ({last[3]} particles): M(0) = {ms[0]:.5f}, M(1) = "
              f"{np.interp(1.0, ts, ms):.5f}, M(1.5) = {ms[-1]:.5f} at t = {ts[-1]:g}; growth rate "
              f"over [{a.fit[0]}, {a.fit[1]}] = {rate:.3f}", flush=True)
    # CSV: one row per snapshot time, one column per resolution.
    with open(os.path.join(a.out, "kh_growth.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t"] + [f"M_n{n}" for n in a.n])
        t_ref = results[a.n[0]][0]
        for i, t in enumerate(t_ref):
            w.writerow([f"{t:.6g}"] + [f"{np.interp(t, results[n][0], results[n][1]):.6e}" for n in a.n])
        w.writerow([f"rate[{a.fit[0]},{a.fit[1]}]"] + [f"{results[n][3]:.4f}" for n in a.n])
    fig, ax = plt.subplots(figsize=(7, 5))
    for n in a.n:
        ts, ms, last, rate, poly = results[n]
        line, = ax.semilogy(ts, ms, "o-", ms=3, label=f"n = {n} ({last[3]} particles)")
        if poly is not None:
            tt = np.array(a.fit)
            ax.semilogy(tt, np.exp(np.polyval(poly, tt)), "--", color=line.get_color(),
                        label=f"fit over [{a.fit[0]:g}, {a.fit[1]:g}]: rate {rate:.2f}")
    ax.set(xlabel="t", ylabel="mode amplitude M (McNally et al. 2012)", xlim=(0, 1.5),
           title="Kelvin-Helmholtz (McNally et al. 2012 initial conditions)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "kh_growth.png"), dpi=110)
    t_last, x, rho, npart = results[a.n[-1]][2]
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    # The particles' summation densities, linearly interpolated on their Delaunay triangles.
    sc = ax.tripcolor(x[:, 0], x[:, 1], rho, shading="gouraud", cmap="viridis", vmin=0.9, vmax=2.1)
    fig.colorbar(sc, ax=ax, label=r"$\rho$")
    ax.set(aspect="equal", xlim=(0, 1), ylim=(0, 1), xlabel="x", ylabel="y",
           title=f"density, t = {t_last:g}, n = {a.n[-1]} ({npart} particles)")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "kh_density.png"), dpi=110)
    print(f"wrote {a.out}/kh_growth.csv, kh_growth.png, kh_density.png")
    rate = results[a.n[-1]][3]
    if not rate >= a.min_rate:
        print(f"FAIL: growth rate {rate:.3f} at n = {a.n[-1]} is below {a.min_rate}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
