#!/usr/bin/python3
"""Writes the exact Sod shock-tube solution used by the tests (tests/data/sod_exact_t0.2.csv).

An independent method from the C++ solver (src/scenes/riemann_exact.cpp, Newton iteration in
double precision) and from examples/plot_sod.py (bisection in double precision): the star
pressure is found by mpmath's findroot (secant iteration) at 50 significant digits on Toro
(2009, "Riemann Solvers and Numerical Methods for Fluid Dynamics") eqs. 4.5-4.8, u* from eq. 4.9,
and the solution is sampled with eqs. 4.50-4.63 (shock on the right, rarefaction on the left),
all in 50-digit arithmetic, then printed with 14 decimals.

Sod (1978): gamma = 1.4, left rho = 1, P = 1, right rho = 0.125, P = 0.1, v = 0, interface at
x = 1, t = 0.2; 201 points x = 0.5, 0.505, ..., 1.5.

Usage: make_sod_reference.py [OUT.csv]    (stdout without an argument)
       make_sod_reference.py --check FILE (exit 1 unless FILE is what this script writes)
"""
import sys

import mpmath as mp

mp.mp.dps = 50

GAMMA = mp.mpf("1.4")
LEFT = (mp.mpf(1), mp.mpf(0), mp.mpf(1))          # rho, u, p
RIGHT = (mp.mpf("0.125"), mp.mpf(0), mp.mpf("0.1"))
X0, T = mp.mpf(1), mp.mpf("0.2")


def f_side(p, rho, pk):
    """Toro eqs. 4.6-4.8: shock branch for p > p_K, rarefaction branch otherwise."""
    g = GAMMA
    if p > pk:
        a, b = 2 / ((g + 1) * rho), (g - 1) / (g + 1) * pk
        return (p - pk) * mp.sqrt(a / (p + b))
    c = mp.sqrt(g * pk / rho)
    return 2 * c / (g - 1) * ((p / pk) ** ((g - 1) / (2 * g)) - 1)


def star():
    (rl, ul, pl), (rr, ur, pr) = LEFT, RIGHT
    p = mp.findroot(lambda q: f_side(q, rl, pl) + f_side(q, rr, pr) + ur - ul, (mp.mpf("0.2"), mp.mpf("0.4")),
                    solver="secant", tol=mp.mpf(10) ** -45)
    u = (ul + ur) / 2 + (f_side(p, rr, pr) - f_side(p, rl, pl)) / 2
    return p, u


def sample(x, p, u):
    """Sod's wave pattern: left rarefaction, contact, right shock (Toro §4.5)."""
    g = GAMMA
    (rl, ul, pl), (rr, ur, pr) = LEFT, RIGHT
    s = (x - X0) / T
    al = mp.sqrt(g * pl / rl)
    if s <= u:  # left of the contact
        head = ul - al
        a_star = al * (p / pl) ** ((g - 1) / (2 * g))
        tail = u - a_star
        if s <= head:
            return rl, ul, pl
        if s >= tail:
            return rl * (p / pl) ** (1 / g), u, p
        c = 2 / (g + 1) + (g - 1) / ((g + 1) * al) * (ul - s)  # eq. 4.56
        return rl * c ** (2 / (g - 1)), 2 / (g + 1) * (al + (g - 1) / 2 * ul + s), pl * c ** (2 * g / (g - 1))
    ar = mp.sqrt(g * pr / rr)
    ratio = p / pr
    shock = ur + ar * mp.sqrt((g + 1) / (2 * g) * ratio + (g - 1) / (2 * g))  # eq. 4.59
    if s >= shock:
        return rr, ur, pr
    g6 = (g - 1) / (g + 1)
    return rr * (ratio + g6) / (g6 * ratio + 1), u, p  # eq. 4.57


def render():
    p, u = star()
    out = []
    rho_l = LEFT[0] * (p / LEFT[2]) ** (1 / GAMMA)
    g6 = (GAMMA - 1) / (GAMMA + 1)
    ratio = p / RIGHT[2]
    rho_r = RIGHT[0] * (ratio + g6) / (g6 * ratio + 1)
    out.append("# Exact solution of the Sod shock tube (gamma=1.4; left rho=1,P=1; right rho=0.125,P=0.1; v=0),")
    out.append(f"# interface at x=1, t=0.2. Star state: p*={mp.nstr(p, 20)} u*={mp.nstr(u, 20)} "
               f"rho*L={mp.nstr(rho_l, 20)} rho*R={mp.nstr(rho_r, 20)}. Columns: x, rho, v, P")
    out.append("# Written by tests/data/make_sod_reference.py (mpmath findroot and sampling at 50 digits).")
    for i in range(201):
        x = mp.mpf("0.5") + mp.mpf(i) / 200
        vals = sample(x, p, u)
        out.append(",".join([format_fixed(x, 6)] +
                            [format_fixed(q, 14) for q in vals]))
    return "\n".join(out) + "\n"


def format_fixed(q, decimals):
    """q rounded to `decimals` decimals (half away from zero), in fixed notation."""
    scaled = mp.nint(q * mp.mpf(10) ** decimals)
    sign = "-" if scaled < 0 else ""
    digits = str(int(abs(scaled))).rjust(decimals + 1, "0")
    return f"{sign}{digits[:-decimals]}.{digits[-decimals:]}"


def main():
    text = render()
    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        with open(sys.argv[2]) as f:
            same = f.read() == text
        print(f"{sys.argv[2]}: {'matches' if same else 'DIFFERS FROM'} the 50-digit solution")
        return 0 if same else 1
    if len(sys.argv) == 2:
        with open(sys.argv[1], "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
