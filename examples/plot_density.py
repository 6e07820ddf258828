#!/usr/bin/python3
"""Picture of `sphark density` on a Plummer sphere: density against radius for each kernel over
the analytic profile rho(r) = 3M/(4 pi a^3) (1 + r^2/a^2)^(-5/2), the ratio to it, and a map of
each kernel's density in a thin slice through the centre, side by side.

Usage: plot_density.py SNAPSHOT.hdf5 [OUT.png] [--tolerance T]

Prints, for each kernel, the median |rho/rho_exact - 1| and the median bias inside the
half-mass radius. Random (Poisson) sampling predicts the bias: with h the distance to the
(k-1)-th other particle, E[rho_est]/rho = (sigma_d V_d + k - 2)/(k - 1), the particle's own
term W(0, h) = sigma_d/h^d being the excess (docs/density.md). The script exits with status 1
if a kernel's median bias is further than --tolerance (0.05) from that prediction: a picture
that is wrong should fail.
"""
import argparse
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plummer_density(r, mass, a):
    return 3 * mass / (4 * np.pi * a**3) * (1 + (r / a) ** 2) ** -2.5


def read(path):
    with h5py.File(path, "r") as f:
        gas = f["PartType0"]
        pos = gas["Coordinates"][:]
        dens = {k[len("Density_"):]: gas[k][:] for k in gas if k.startswith("Density_")}
        par = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in f["Parameters"].attrs.items()}
        h = f["Header"].attrs
        box = h["BoxSizeVector"] if "BoxSizeVector" in h else np.broadcast_to(h["BoxSize"], (3,))  # older files
        origin = f["Header"].attrs.get("BoxOrigin", np.zeros(3))
    if par.get("ic") != "plummer":
        sys.exit(f"{path}: not a Plummer sphere from `sphark density -ic plummer`")
    order = par["density_kernels"].split(",")
    return pos, {k: dens[k] for k in order}, par, origin + 0.5 * box


def binned(r, y, edges):
    idx = np.digitize(r, edges) - 1
    mid, lo, md, hi = [], [], [], []
    for i in range(len(edges) - 1):
        sel = y[idx == i]
        if sel.size >= 20:
            mid.append(np.sqrt(edges[i] * edges[i + 1]))
            q = np.percentile(sel, [16, 50, 84])
            lo.append(q[0]), md.append(q[1]), hi.append(q[2])
    return map(np.array, (mid, lo, md, hi))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("snapshot")
    ap.add_argument("png", nargs="?", default=None)
    ap.add_argument("--tolerance", type=float, default=0.05)
    args = ap.parse_args()
    png = args.png or args.snapshot.rsplit(".", 1)[0] + ".png"

    pos, dens, par, centre = read(args.snapshot)
    a, mass = float(par["ic_plummer_a"]), float(par["ic_plummer_mass"])
    d = pos - centre
    r = np.sqrt((d**2).sum(axis=1))
    exact = plummer_density(r, mass, a)
    r_half = a / np.sqrt(2 ** (2 / 3) - 1)
    inside = r < r_half

    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig = plt.figure(figsize=(5 * max(3, len(dens) + 1), 9), constrained_layout=True)
    gs = fig.add_gridspec(2, max(3, len(dens) + 1))
    ax_prof = fig.add_subplot(gs[0, : gs.ncols // 2 + 1])
    ax_ratio = fig.add_subplot(gs[0, gs.ncols // 2 + 1:])
    edges = np.logspace(np.log10(0.02 * a), np.log10(min(15 * a, r.max())), 40)
    failed = False
    n = len(r)
    k = par["density_knn"]
    print(f"Plummer sphere, N = {n}, k = {k}: median |rho/rho_exact - 1| inside r_half = {r_half:.3f}")
    for i, (name, rho) in enumerate(dens.items()):
        c = colours[i % len(colours)]
        err = np.median(np.abs(rho[inside] / exact[inside] - 1))
        bias = np.median(rho[inside] / exact[inside] - 1)
        sigma = float(par[f"kernel_sigma_{name}"])
        predicted = (sigma * 4 * np.pi / 3 + int(k) - 2) / (int(k) - 1)
        print(f"  {name:10s} {err:.4f}   median bias {bias:+.4f}, Poisson prediction {predicted - 1:+.4f}")
        failed |= not (abs(bias + 1 - predicted) <= args.tolerance)
        mid, lo, md, hi = binned(r, rho, edges)
        ax_prof.fill_between(mid, lo, hi, color=c, alpha=0.25, lw=0)
        ax_prof.plot(mid, md, color=c, label=f"{name}: median error {err:.3f}")
        mid, lo, md, hi = binned(r, rho / exact, edges)
        ax_ratio.fill_between(mid, lo, hi, color=c, alpha=0.25, lw=0)
        ax_ratio.plot(mid, md, color=c, label=name)
        ax_ratio.axhline(predicted, color=c, ls=":", lw=1)
    rr = np.logspace(np.log10(edges[0]), np.log10(edges[-1]), 200)
    ax_prof.plot(rr, plummer_density(rr, mass, a), "k--", label="Plummer (exact)")
    ax_prof.axvline(r_half, color="0.6", lw=0.8)
    ax_prof.set(xscale="log", yscale="log", xlabel="r / a", ylabel=r"$\rho$",
                title=f"Density against radius (median and 16-84% band), N = {n}, k = {k}")
    ax_prof.legend()
    ax_ratio.axhline(1, color="k", ls="--")
    ax_ratio.axvline(r_half, color="0.6", lw=0.8)
    ax_ratio.set(xscale="log", xlabel="r / a", ylabel=r"$\rho / \rho_{exact}$",
                 title=r"Ratio to the exact profile (dotted: Poisson prediction; grey: $r_{1/2}$)", ylim=(0.4, 1.6))
    ax_ratio.legend()

    # Maps: particles in the slice |z| < 0.1 a, coloured by log10 rho on a common scale.
    sl = np.abs(d[:, 2]) < 0.1 * a
    sl &= (np.abs(d[:, 0]) < 3 * a) & (np.abs(d[:, 1]) < 3 * a)
    maps = list(dens.items()) + [("exact", exact)]
    vmin, vmax = np.percentile(np.log10(exact[sl]), [1, 100])
    for i, (name, rho) in enumerate(maps):
        ax = fig.add_subplot(gs[1, i])
        im = ax.scatter(d[sl, 0] / a, d[sl, 1] / a, c=np.log10(rho[sl]), s=3, cmap="viridis",
                        vmin=vmin, vmax=vmax, lw=0)
        ax.set(aspect="equal", xlabel="x / a", ylabel="y / a", xlim=(-3, 3), ylim=(-3, 3),
               title=f"{name}: slice |z| < 0.1 a")
    fig.colorbar(im, ax=ax, label=r"log$_{10}\,\rho$")

    tmp = png + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    import os

    os.replace(tmp, png)
    print(f"Wrote {png}")
    if failed:
        print(f"FAILED: a median bias is more than {args.tolerance} from its prediction", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
