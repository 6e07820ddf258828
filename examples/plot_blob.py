#!/usr/bin/python3
"""Blob test (blob2d, blob3d; Agertz et al. 2007): density map of the last snapshot given (3-D: the
slab |x - 1/2| < dx/2 through the cloud's axis), and the retained cloud mass fraction against
t / tau_cr over all the snapshots given, computed here from the snapshots with the definition of
src/scenes/blob.cpp (mass with rho > 0.64 rho_cloud and e < 0.9 e_ambient, over the initial cloud
mass; e_ambient = P / ((gamma - 1) rho_ambient), rho_ambient = 1).

Usage: plot_blob.py SNAPSHOT.hdf5 [SNAPSHOT.hdf5 ...] [--out OUT.png] [--min-frac X] [--max-frac Y]

Prints t / tau_cr and the fraction of every snapshot; exits 1 if the last one lies outside
[--min-frac, --max-frac] (default: no check).
"""
import argparse
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    with h5py.File(path, "r") as f:
        t = float(f["Header"].attrs["Time"])
        g = f["PartType0"]
        order = np.argsort(g["ParticleIDs"][:])
        d = {k: g[k][:][order] for k in ("Coordinates", "Density", "InternalEnergy", "Masses")}
        par = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in f["Parameters"].attrs.items()}
    return t, d, par


def retained_fraction(d, par):
    chi, p, gamma = float(par["scene_chi"]), float(par["scene_p"]), float(par["sph_gamma"])
    e_a = p / (gamma - 1)
    n_cloud = int(par["scene_n_cloud"])
    m = d["Masses"]
    keep = (d["Density"] > 0.64 * chi) & (d["InternalEnergy"] < 0.9 * e_a)
    return m[keep].sum() / m[:n_cloud].sum()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("snapshots", nargs="+")
    ap.add_argument("--out", default="blob.png")
    ap.add_argument("--min-frac", type=float, default=None)
    ap.add_argument("--max-frac", type=float, default=None)
    args = ap.parse_args()
    times, fracs = [], []
    for path in args.snapshots:
        t, d, par = read(path)
        tcr = float(par["scene_tau_cr"])
        times.append(t / tcr)
        fracs.append(retained_fraction(d, par))
        print(f"t = {t:.6g} (t/tau_cr = {t / tcr:.3f}): cloud_frac = {fracs[-1]:.5f}")
    x = d["Coordinates"]
    dim = 3 if par["scene"] == "blob3d" else 2
    n = int(par["scene_n"])
    if dim == 3:
        sel = np.abs(x[:, 0] - 0.5) < 0.5 / n
        u, w = x[sel, 1], x[sel, 2]
        rho = d["Density"][sel]
    else:
        u, w, rho = x[:, 0], x[:, 1], d["Density"]
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.2), gridspec_kw={"width_ratios": [2.4, 1]})
    order = np.argsort(rho)
    sc = ax0.scatter(w[order], u[order], c=np.log10(rho[order]), s=4 if dim == 2 else 8, cmap="viridis",
                     vmin=-0.2, vmax=1.05)
    fig.colorbar(sc, ax=ax0, label=r"$\log_{10}\rho$", shrink=0.6)
    ax0.set_aspect("equal")
    ax0.set_xlabel("z (wind)" if dim == 3 else "y (wind)")
    ax0.set_ylabel("y" if dim == 3 else "x")
    ax0.set_title(f"{par['scene']} n = {n}, t = {times[-1]:.2f} " + r"$\tau_{cr}$")
    ax1.plot(times, fracs, "o-")
    ax1.set_xlabel(r"$t / \tau_{cr}$")
    ax1.set_ylabel(r"retained cloud mass ($\rho > 0.64\,\rho_c$, $T < 0.9\,T_a$)")
    ax1.set_ylim(0, 1.05)
    ax1.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    last = fracs[-1]
    if args.min_frac is not None and last < args.min_frac:
        print(f"FAIL: cloud_frac {last:.5f} < {args.min_frac}")
        return 1
    if args.max_frac is not None and last > args.max_frac:
        print(f"FAIL: cloud_frac {last:.5f} > {args.max_frac}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
