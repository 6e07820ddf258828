#!/usr/bin/python3
"""MPI ranks against threads, and the ghost exchange, on the 3-D Sod tube (options/sod3d.opts).

  1. 1 rank x 2 threads against 2 ranks x 1 thread at nL = 32 (73 728 particles): wall time,
     CPU time of all processes, F evaluations, and from -log_view the time in F
     (TSFunctionEval), in the ghost exchange (SPHGhostExchange: the PetscSF broadcasts) and in
     pattern builds (SPHGhostPattern), per F.
  2. 2 and 4 ranks: the measured ghost count and bytes per F against the cost model of
     docs/parallel.md (the particles within the layer radius of each rank's bounding box, at
     the tube's initial number density, less its own), evaluated on every rank's box and layer
     radius as the run prints them (-parallel_view_ranks).
  3. 4 and 8 ranks, oversubscribed, at nL = 16: correctness only (energy and L1 errors against
     the one-rank run's; the speed of an oversubscribed run means nothing).

  With --callgrind, only: the instructions (valgrind --tool=callgrind, every process, the
     whole run) of 1 rank x 1 thread against 2 ranks x 1 thread at nL = NL: the extra work the
     two ranks do, independent of the machine's load (slow: ~50x the run).

Usage: bench/parallel.py [EXE] [--t=T] [--nl=NL] [--t3=T3] [--repeat=R] [--callgrind]   (from the
       repository root; T = 0.05 and NL = 32 by default: a short stretch of the tube's evolution,
       enough for the per-F figures; T3 = 0.1 for part 3; R = 1 pairs of runs in part 1)
Figures, not a test: the machine may be shared, so read the ratios of one pair of runs (each
pair back to back), their median over R pairs, and the CPU times; the load average is printed.
"""
import os
import re
import resource
import subprocess
import sys
import tempfile

args = [a for a in sys.argv[1:] if not a.startswith("--")]
opts = dict(a[2:].split("=", 1) for a in sys.argv[1:] if a.startswith("--") and "=" in a)
EXE = os.path.abspath(args[0] if args else "build/sphark")
T = float(opts.get("t", "0.05"))
NL = int(opts.get("nl", "32"))
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OPTS = os.path.join(ROOT, "options", "sod3d.opts")
BS = 7          # values per particle in 3-D: r, v, e
AUX = 3         # h, rho, Omega after the density pass (no Balsara factor in sod3d.opts)


def run(ranks, threads, nl, t, extra=()):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMPI_MCA_mpi_yield_when_idle="1")
    out = tempfile.mkdtemp(prefix="sphark_parallel_")
    cmd = [EXE, "run", "-options_file", OPTS, "-scene_nl", str(nl), "-ts_max_time", str(t),
           "-snapshot_dir", out, "-log_view", "-sph_progress", "0"] + list(extra)
    if ranks > 1:
        cmd = ["mpiexec", "-n", str(ranks)] + (["--oversubscribe"] if ranks > 2 else []) + cmd
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit("failed: %s\n%s\n%s" % (" ".join(cmd), p.stdout[-3000:], p.stderr[-3000:]))
    text = p.stdout
    r = {"cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}
    m = re.search(r"Done: (\d+) steps, \d+ rejected, (\d+) F evaluations.*wall time ([\d.]+) s", text)
    r["steps"], r["F"], r["wall"] = int(m.group(1)), int(m.group(2)), float(m.group(3))

    def event(name):  # (count, max time over ranks)
        m = re.search(r"^%s\s+(\d+)\s+[\d.]+\s+([\d.e+-]+)" % name, text, re.M)
        return (int(m.group(1)), float(m.group(2))) if m else (0, 0.0)
    r["f_time"] = event("TSFunctionEval")[1]
    r["exchange"] = event("SPHGhostExchange")
    r["pattern"] = event("SPHGhostPattern")
    m = re.search(r"parallel: \d+ ranks, owned \S+, ghosts \S+ \((\d+) in all.*?(\d+) ghost pattern builds, "
                  r"([\d.e+]+) bytes", text)
    r["ghosts"], r["builds"], r["bytes"] = (int(m.group(1)), int(m.group(2)), float(m.group(3))) if m else (0, 0, 0.0)
    r["ranks"] = [dict(owned=int(a), ghosts=int(b), lo=[float(x) for x in lo.split()],
                       hi=[float(x) for x in hi.split()], layer=float(layer), smallest=float(small))
                  for a, b, lo, hi, layer, small in re.findall(
                      r"rank \d+: owned (\d+) ghosts (\d+) box \[([^\]]+)\] - \[([^\]]+)\] layer (\S+) "
                      r"\(smallest (\S+)\)", text)]
    energies = re.findall(r"^t = \S+\s+mass \S+\s+momentum .*?energy (\S+)", text, re.M)
    r["energy"] = float(energies[-1]) if energies else float("nan")
    r["errors"] = [float(x) for x in re.findall(r"L1\(\w+\) (\S+)", text.split("Done:")[0])[-3:]]
    return r


def particles_in_x(a, b, nl):
    """Particles of the tube's initial lattices (x in [0, 1): 8 nL^3 per unit volume, x in
    [1, 2): nL^3, periodic with period 2) per unit cross-section area, for x in [a, b]."""
    def cumulative(x):  # from 0 to x, x any real
        periods, r = divmod(x, 2.0)
        return periods * 9 * nl ** 3 + 8 * nl ** 3 * min(r, 1.0) + nl ** 3 * max(r - 1.0, 0.0)
    return cumulative(b) - cumulative(a)


def model(ranks, nl, box_len=(2.0, 0.5, 0.5)):
    """The ghosts of rank r are the other ranks' particles within the layer radius of its
    region. The layer follows the local radius (the pattern tests each particle against boxes
    of the owner's particles, each with its own largest radius): R_dense, the smallest radius
    of any rank, in the dense half of the tube (x in [0, 1) modulo 2), R_sparse, the largest,
    in the other; across a face the larger of the two sides' radii (a pair is within the larger
    h). The rank's bounding box is grown on its low and high x faces by those widths (and on
    the y and z faces by the larger, an axis then spanned whole counting once); the particles
    in it at the tube's number density, less the rank's own, are its ghosts."""
    r_dense = min(r["smallest"] for r in ranks)
    r_sparse = max(r["layer"] for r in ranks)

    def radius_at(x):
        return r_dense if x % 2.0 < 1.0 else r_sparse
    step = 1.0 / nl  # the sparse lattice's spacing: the nearest particle across a face
    total = 0.0
    for r in ranks:
        w_lo = max(radius_at(r["lo"][0]), radius_at(r["lo"][0] - step))
        w_hi = max(radius_at(r["hi"][0]), radius_at(r["hi"][0] + step))
        area = 1.0
        for k in (1, 2):
            area *= min(r["hi"][k] - r["lo"][k] + 2 * max(w_lo, w_hi), box_len[k])
        lo, hi = r["lo"][0] - w_lo, r["hi"][0] + w_hi
        if hi - lo >= box_len[0]:
            lo, hi = 0.0, box_len[0]
        total += area * particles_in_x(lo, hi, nl) - r["owned"]
    return total


def instructions(ranks, nl, t):
    """Instructions of every process of one run under callgrind (1 thread each), summed."""
    out = tempfile.mkdtemp(prefix="sphark_parallel_cg_")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=" + os.path.join(out, "cg.%p"),
           EXE, "run", "-options_file", OPTS, "-scene_nl", str(nl), "-ts_max_time", str(t),
           "-snapshot_dir", os.path.join(out, "snap"), "-sph_progress", "0"]
    if ranks > 1:
        cmd = ["mpiexec", "-n", str(ranks)] + cmd
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), p.stderr[-3000:]))
    refs = [int(x.replace(",", "")) for x in re.findall(r"I\s+refs:\s+([\d,]+)", p.stderr)]
    return sum(refs), len(refs)


if "--callgrind" in sys.argv[1:]:
    print("Sod 3-D, nL = %d, t in [0, %g] (%s): instructions under callgrind, 1 thread per rank" % (NL, T, EXE))
    one, _ = instructions(1, NL, T)
    two, procs = instructions(2, NL, T)
    print("   1 rank : %.4g instructions" % one)
    print("   2 ranks: %.4g instructions (%d processes), %.3f x the one rank's" % (two, procs, two / one))
    sys.exit(0)

print("Sod 3-D, nL = %d, t in [0, %g] (%s)" % (NL, T, EXE))
REPEAT = int(opts.get("repeat", "1"))
print("load average before: %.2f %.2f %.2f" % os.getloadavg())
pairs = []
for _ in range(REPEAT):  # each pair back to back
    pairs.append((run(1, 2, NL, T), run(2, 1, NL, T, ["-parallel_view_ranks"])))
a, b = pairs[0]
print("\n1. ranks x threads       wall s   CPU s   steps     F   F time s  exchange s (calls)  exchange/F  pattern builds")
for name, r in (("1 rank  x 2 threads", a), ("2 ranks x 1 thread ", b)):
    ex = r["exchange"]
    print("   %s  %7.2f %7.2f %7d %5d %9.2f  %9.3f (%5d)   %8.1f%%  %5d" % (
        name, r["wall"], r["cpu"], r["steps"], r["F"], r["f_time"], ex[1], ex[0],
        100 * ex[1] / r["f_time"] if r["f_time"] else 0, r["builds"]))
ratios = sorted(q["wall"] / p["wall"] for p, q in pairs)
cpu_ratios = sorted(q["cpu"] / p["cpu"] for p, q in pairs)
print("   wall time ratio (2 ranks x 1 thread) / (1 rank x 2 threads): %.3f (target <= 1.1)" % (b["wall"] / a["wall"]))
if REPEAT > 1:
    print("   over %d pairs: wall ratios %s, median %.3f; CPU ratios median %.3f" % (
        REPEAT, " ".join("%.3f" % x for x in ratios), ratios[len(ratios) // 2], cpu_ratios[len(cpu_ratios) // 2]))
print("   ghost exchange / F time on 2 ranks: %.1f%% (target <= 10%%)" % (100 * b["exchange"][1] / b["f_time"]))

print("\n2. ranks  ghosts measured  model   model/measured  bytes per F measured  model")
c = run(4, 1, NL, T, ["-parallel_view_ranks"])
for r, p in ((b, 2), (c, 4)):
    g = model(r["ranks"], NL)
    print("   %d     %9d      %9.0f   %.3f          %12.4g        %.4g" % (
        p, r["ghosts"], g, g / max(r["ghosts"], 1), r["bytes"], g * 8 * (BS + AUX)))

print("\n3. correctness at nL = 16, t in [0, %g] (oversubscribed; speed not meaningful)" % float(opts.get("t3", "0.1")))
T3 = float(opts.get("t3", "0.1"))
ref = run(1, 1, 16, T3)
print("   1 rank : energy %.15g  L1 errors %s" % (ref["energy"], ref["errors"]))
for p in (4, 8):
    r = run(p, 1, 16, T3)
    de = abs(r["energy"] - ref["energy"]) / abs(ref["energy"])
    dl = max((abs(x - y) / abs(y) for x, y in zip(r["errors"], ref["errors"])), default=float("nan"))
    print("   %d ranks: energy %.15g (rel. diff %.1e)  L1 errors %s (rel. diff %.1e), %d steps vs %d" % (
        p, r["energy"], de, r["errors"], dl, r["steps"], ref["steps"]))
print("load average after: %.2f %.2f %.2f" % os.getloadavg())
