#!/usr/bin/python3
"""Picture of an SPH Sod shock tube over the exact solution: density, velocity v_x, pressure and
specific internal energy against x, the particles as dots and the exact solution as a line (in
3-D also the median of the particles in bins of x).

Usage: plot_sod.py SNAPSHOT.hdf5 [OUT.png] [--max-l1 X]

The snapshot is GADGET/SWIFT-like HDF5: /Header (Time, Dimension, BoxSize, optional
BoxOrigin), /PartType0 (Coordinates, Velocities, Density, Pressure, InternalEnergy, Masses) and
/Parameters (string attributes: sph_gamma, scene, scene_rho_l, scene_p_l, scene_rho_r,
scene_p_r, scene_x0, sph_kernel, ts_type; the Sod defaults rho = 1, P = 1 | rho = 0.125,
P = 0.1, x0 = 1, gamma = 1.4 when absent). The tube is periodic in x (the SWIFT SodShock
layout: left state on [lo, x0), right state on [x0, lo + L)), so a mirrored Riemann problem
also starts at x = lo = lo + L; the exact line includes it, valid until the two wave fans meet.

The exact solution is this script's own small solver (Toro 2009, "Riemann Solvers and
Numerical Methods for Fluid Dynamics", ch. 4): p* from f_L(p) + f_R(p) + u_R - u_L = 0 (eqs.
4.5-4.8) by bisection to machine precision rather than the Newton iteration of the C++ solver
(src/scenes/riemann_exact.cpp), u* (eq. 4.9) and the sampling of section 4.5 (eqs. 4.50-4.63).
The solver is first checked against tests/data/sod_exact_t0.2.csv of the checkout (written in
50-digit arithmetic by tests/data/make_sod_reference.py), and the script fails if it disagrees
by more than 1e-12.

Prints the L1 errors, mean over the particles with |x - x0| < 0.5 of |q_i - q_exact(x_i)|, of
rho, v_x, P and u, and exits with status 1 if L1(rho) exceeds --max-l1 (0.01): a wrong picture
must fail.
"""
import argparse
import os
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SOD_DEFAULTS = {"rho_l": 1.0, "p_l": 1.0, "rho_r": 0.125, "p_r": 0.1, "x0": 1.0, "gamma": 1.4}
REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REFERENCE = os.path.join(REPO_ROOT, "tests", "data", "sod_exact_t0.2.csv")


# --- Exact Riemann solver (Toro 2009, chapter 4) ---------------------------------------------

def pressure_function(p, rho, pk, gamma):
    """f_K(p) for one side (eqs. 4.6-4.8): shock branch for p > p_K, rarefaction otherwise."""
    a = np.sqrt(gamma * pk / rho)
    if p > pk:
        ak, bk = 2 / ((gamma + 1) * rho), (gamma - 1) / (gamma + 1) * pk
        return (p - pk) * np.sqrt(ak / (p + bk))
    return 2 * a / (gamma - 1) * ((p / pk) ** ((gamma - 1) / (2 * gamma)) - 1)


def star_state(left, right, gamma):
    """(p*, u*, rho*_L, rho*_R) for primitive states (rho, u, p) on either side."""
    (rl, ul, pl), (rr, ur, pr) = left, right
    if not (gamma > 1 and rl > 0 and rr > 0 and pl > 0 and pr > 0):
        raise ValueError(f"invalid Riemann data {left}, {right}, gamma = {gamma}")
    al, ar = np.sqrt(gamma * pl / rl), np.sqrt(gamma * pr / rr)
    # Pressure positivity, eq. 4.40.
    if 2 * (al + ar) / (gamma - 1) <= ur - ul:
        raise ValueError("the Riemann data generates a vacuum (Toro eq. 4.40)")

    def f(p):
        return pressure_function(p, rl, pl, gamma) + pressure_function(p, rr, pr, gamma) + ur - ul

    # f is increasing with f(0) < 0: bracket the root, then bisect to adjacent doubles.
    lo, hi = 0.0, max(pl, pr)
    while f(hi) < 0:
        lo, hi = hi, 2 * hi
    for _ in range(2000):
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            break
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    p = lo if abs(f(lo)) <= abs(f(hi)) else hi
    # u* (eq. 4.9); star densities behind a shock (4.50, 4.57) or a rarefaction (4.53, 4.60).
    u = 0.5 * (ul + ur) + 0.5 * (pressure_function(p, rr, pr, gamma) - pressure_function(p, rl, pl, gamma))
    g6 = (gamma - 1) / (gamma + 1)

    def rho_star(rho, pk):
        q = p / pk
        return rho * (q + g6) / (g6 * q + 1) if p > pk else rho * q ** (1 / gamma)

    return p, u, rho_star(rl, pl), rho_star(rr, pr)


def sample(left, right, gamma, star, s):
    """(rho, u, p) arrays on the rays s = (x - x0)/t (section 4.5, Fig. 4.14)."""
    s = np.asarray(s, dtype=float)
    p_s, u_s, rho_sl, rho_sr = star
    g1, g2 = (gamma - 1) / (2 * gamma), (gamma + 1) / (2 * gamma)
    rho, u, p = np.empty_like(s), np.empty_like(s), np.empty_like(s)
    for side, (rk, uk, pk), rho_star, mask in ((-1, left, rho_sl, s <= u_s), (1, right, rho_sr, s > u_s)):
        ak = np.sqrt(gamma * pk / rk)
        ss = s[mask]
        if p_s > pk:
            # Shock at S_K = u_K -+ a_K sqrt(g2 p*/p_K + g1) (eqs. 4.52, 4.59).
            shock = uk + side * ak * np.sqrt(g2 * p_s / pk + g1)
            data = side * (ss - shock) >= 0
            r = np.where(data, rk, rho_star)
            v = np.where(data, uk, u_s)
            q = np.where(data, pk, p_s)
        else:
            # Rarefaction: head u_K -+ a_K, tail u* -+ a*_K (eqs. 4.54-4.55, 4.61-4.62).
            head = uk + side * ak
            tail = u_s + side * ak * (p_s / pk) ** g1
            c = 2 / (gamma + 1) + side * (gamma - 1) / ((gamma + 1) * ak) * (ss - uk)
            c = np.clip(c, 0, None)
            # Fan (eqs. 4.56, 4.63).
            r = np.where(side * (ss - tail) < 0, rho_star, rk * c ** (2 / (gamma - 1)))
            v = np.where(side * (ss - tail) < 0, u_s,
                         2 / (gamma + 1) * (side * -ak + 0.5 * (gamma - 1) * uk + ss))
            q = np.where(side * (ss - tail) < 0, p_s, pk * c ** (2 * gamma / (gamma - 1)))
            data = side * (ss - head) >= 0
            r, v, q = np.where(data, rk, r), np.where(data, uk, v), np.where(data, pk, q)
        rho[mask], u[mask], p[mask] = r, v, q
    return rho, u, p


def exact_tube(x, t, sod, lo, length):
    """Exact (rho, v, P, u) at x for the periodic tube: the Sod problem at x0 and its mirror
    image at lo = lo + L, each used on its half of the box (midpoints between interfaces)."""
    x = np.asarray(x, dtype=float)
    g, x0 = sod["gamma"], sod["x0"]
    left, right = (sod["rho_l"], 0.0, sod["p_l"]), (sod["rho_r"], 0.0, sod["p_r"])
    if t <= 0:
        inside = (x >= lo) & (x < x0)
        rho = np.where(inside, left[0], right[0])
        p = np.where(inside, left[2], right[2])
        return rho, np.zeros_like(x), p, p / ((g - 1) * rho)
    main = star_state(left, right, g)
    rho, v, p = sample(left, right, g, main, (x - x0) / t)
    if lo < x0 < lo + length:
        # The second interface: right state below lo + L, left state above lo.
        mirror = star_state(right, left, g)
        near_lo = x < 0.5 * (lo + x0)
        near_hi = x >= 0.5 * (x0 + lo + length)
        for sel, xi in ((near_lo, lo), (near_hi, lo + length)):
            if sel.any():
                r2, v2, p2 = sample(right, left, g, mirror, (x[sel] - xi) / t)
                rho[sel], v[sel], p[sel] = r2, v2, p2
    return rho, v, p, p / ((g - 1) * rho)


def check_reference(path):
    """Max difference of this solver from the reference table (Sod, gamma = 1.4, t = 0.2)."""
    data = np.loadtxt(path, delimiter=",", comments="#")
    x = data[:, 0]
    star = star_state((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4)
    rho, u, p = sample((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4, star, (x - 1.0) / 0.2)
    err = max(np.abs(rho - data[:, 1]).max(), np.abs(u - data[:, 2]).max(), np.abs(p - data[:, 3]).max())
    with open(path) as f:
        header = "".join(line for line in f if line.startswith("#"))
    for key, value in (("p", star[0]), ("u", star[1])):
        m = re.search(key + r"\*\s*=\s*([-+0-9.eE]*[0-9])", header)
        if m:
            err = max(err, abs(value - float(m.group(1))))
    return err, star, len(x)


# --- Snapshot -------------------------------------------------------------------------------

def read(path):
    with h5py.File(path, "r") as f:
        head = f["Header"].attrs
        gas = f["PartType0"]
        snap = {k: gas[k][:] for k in ("Coordinates", "Velocities", "Density", "Pressure", "InternalEnergy")}
        time = float(head["Time"])
        dim = int(head["Dimension"])
        box = np.broadcast_to(np.asarray(head["BoxSizeVector"] if "BoxSizeVector" in head  # older files
                                         else head["BoxSize"], dtype=float), (3,))
        origin = np.asarray(head.get("BoxOrigin", np.zeros(3)), dtype=float)
        par = {}
        if "Parameters" in f:
            for k, v in f["Parameters"].attrs.items():
                par[k] = v.decode() if isinstance(v, bytes) else str(v)
    return snap, time, dim, box, origin, par


def sod_parameters(par):
    sod = dict(SOD_DEFAULTS)
    for key in ("rho_l", "p_l", "rho_r", "p_r", "x0"):
        if f"scene_{key}" in par:
            sod[key] = float(par[f"scene_{key}"])
    if "sph_gamma" in par:
        sod["gamma"] = float(par["sph_gamma"])
    return sod


def binned_median(x, y, edges):
    idx = np.digitize(x, edges) - 1
    mid, med = [], []
    for i in range(len(edges) - 1):
        sel = y[idx == i]
        if sel.size:
            mid.append(0.5 * (edges[i] + edges[i + 1]))
            med.append(np.median(sel))
    return np.array(mid), np.array(med)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("snapshot")
    ap.add_argument("png", nargs="?", default=None)
    ap.add_argument("--max-l1", type=float, default=0.01, help="largest acceptable L1(rho)")
    args = ap.parse_args()
    png = args.png or args.snapshot.rsplit(".", 1)[0] + ".png"

    failed = False
    shown = os.path.relpath(REFERENCE, REPO_ROOT)  # a path inside the checkout
    if os.path.exists(REFERENCE):
        err, star, n = check_reference(REFERENCE)
        print(f"Exact solver vs {shown} ({n} points): max |difference| = {err:.2e}"
              f"  (p* = {star[0]:.14f}, u* = {star[1]:.14f})")
        if not err <= 1e-12:
            print("FAILED: the exact solver disagrees with the reference table", file=sys.stderr)
            failed = True
    else:
        print(f"FAILED: the reference table {shown} is missing from the checkout", file=sys.stderr)
        failed = True

    snap, time, dim, box, origin, par = read(args.snapshot)
    sod = sod_parameters(par)
    x = snap["Coordinates"][:, 0]
    fields = {
        "rho": snap["Density"],
        "v_x": snap["Velocities"][:, 0],
        "P": snap["Pressure"],
        "u": snap["InternalEnergy"],
    }
    n = len(x)
    exact = dict(zip(fields, exact_tube(x, time, sod, origin[0], box[0])))
    star = star_state((sod["rho_l"], 0.0, sod["p_l"]), (sod["rho_r"], 0.0, sod["p_r"]), sod["gamma"])

    window = np.abs(x - sod["x0"]) < 0.5
    if not window.any():
        sys.exit(f"{args.snapshot}: no particles within 0.5 of x0 = {sod['x0']}")
    l1 = {k: float(np.mean(np.abs(fields[k][window] - exact[k][window]))) for k in fields}
    print(f"Sod ({par.get('scene', 'sod')}, {dim}-D), N = {n}, t = {time:.6g}, gamma = {sod['gamma']}: "
          f"p* = {star[0]:.8f}, u* = {star[1]:.8f}")
    print(f"L1 over |x - x0| < 0.5 ({int(window.sum())} particles): "
          + "  ".join(f"{k} {v:.3e}" for k, v in l1.items()))
    if not l1["rho"] <= args.max_l1:
        print(f"FAILED: L1(rho) = {l1['rho']:.4g} exceeds --max-l1 {args.max_l1}", file=sys.stderr)
        failed = True

    # Picture: four panels against x.
    xs = np.linspace(origin[0], origin[0] + box[0], 4001)
    line = dict(zip(fields, exact_tube(xs, time, sod, origin[0], box[0])))
    labels = {"rho": r"density $\rho$", "v_x": r"velocity $v_x$", "P": "pressure $P$",
              "u": "specific internal energy $u$"}
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True, constrained_layout=True)
    edges = np.linspace(origin[0], origin[0] + box[0], 401)
    for ax, k in zip(axes.flat, fields):
        if dim == 1:
            ax.plot(x, fields[k], ".", ms=2.5, color="C0", label="SPH particles")
        else:
            ax.plot(x, fields[k], ".", ms=1.5, color="C0", alpha=0.25, rasterized=True, label="SPH particles")
            mid, med = binned_median(x, fields[k], edges)
            ax.plot(mid, med, "-", color="C1", lw=1.2, label="binned median")
        ax.plot(xs, line[k], "k-", lw=1, label="exact")
        ax.axvspan(sod["x0"] - 0.5, sod["x0"] + 0.5, color="0.93", zorder=-1, lw=0)
        ax.set(ylabel=labels[k], title=f"{labels[k]}: L1 = {l1[k]:.2e}")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("x")
    axes[0, 0].legend(loc="upper right", fontsize=8, markerscale=4)
    extra = ", ".join(f"{name} {par[key]}" for key, name in (("sph_kernel", "kernel"), ("ts_type", "integrator"))
                      if key in par)
    fig.suptitle(f"Sod shock tube ({dim}-D): N = {n}, t = {time:.4g}" + (f", {extra}" if extra else "")
                 + f"  (shaded: L1 window |x - x0| < 0.5; exact p* = {star[0]:.5f})")
    tmp = png + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, png)
    print(f"Wrote {png}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
