#!/usr/bin/python3
"""Whole-process thread speed-up of one run: 1 against 2 OpenMP threads, back to back.

Runs `sphark run -options_file FILE [OPTIONS]` alternately on 1 and 2 threads, PAIRS times
(each run in a fresh empty directory, as a user would run it), and prints for each run the
whole-process wall time, sphark's own wall time (its "wall time" line: from the first step to
the last), the user CPU time, F evaluations, L1(rho) and the 1-minute load average just
before it; then each pair's speed-up (whole process and own) and the medians. On a shared
machine the load column says which pairs mean something: with another job on a core, the
2-thread run is paced by the slower share.

Usage: bench/thread_speedup.py [EXE] [OPTIONS_FILE] [PAIRS] [-- OPTIONS...]
       (defaults build/sphark, options/sod3d.opts, 3)
"""
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time


def one_run(exe, opts, threads, extra):
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        load = os.getloadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        run = subprocess.run([exe, "run", "-options_file", opts] + extra, env=env, cwd=tmp,
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if run.returncode != 0:
        sys.exit(f"thread_speedup: the run failed:\n{run.stderr[-2000:]}")
    own = re.search(r"wall time ([\d.]+) s", run.stdout)
    # The closing "Done:" line (the progress lines before it also count F, so far).
    nf = re.search(r"^Done:.*?(\d+) F evaluations", run.stdout, re.M)
    l1 = re.findall(r"L1\(rho\) ([\d.eE+-]+)", run.stdout)
    return {"threads": threads, "load": load, "wall": wall,
            "own": float(own.group(1)) if own else float("nan"),
            "user": after.ru_utime - before.ru_utime,
            "F": int(nf.group(1)) if nf else -1, "L1": l1[-1] if l1 else "-"}


def main():
    args = sys.argv[1:]
    if args and args[0] in ("-h", "--help"):
        print(__doc__)
        return
    extra = []
    if "--" in args:
        extra = args[args.index("--") + 1:]
        args = args[:args.index("--")]
    exe = os.path.abspath(args[0] if args else "build/sphark")
    opts = os.path.abspath(args[1] if len(args) > 1 else "options/sod3d.opts")
    pairs = int(args[2]) if len(args) > 2 else 3
    for f in (exe, opts):
        if not os.path.exists(f):
            sys.exit(f"thread_speedup: {f} does not exist")
    print(f"{'pair':>4} {'threads':>7} {'load':>5} {'wall s':>7} {'own s':>7} {'user s':>7} {'F':>4} {'L1(rho)':>9}")
    speedups, own_speedups = [], []
    for p in range(pairs):
        r = {}
        for threads in (1, 2):
            r[threads] = one_run(exe, opts, threads, extra)
            x = r[threads]
            print(f"{p + 1:>4} {threads:>7} {x['load']:>5.2f} {x['wall']:>7.2f} {x['own']:>7.2f} "
                  f"{x['user']:>7.2f} {x['F']:>4} {x['L1']:>9}", flush=True)
        speedups.append(r[1]["wall"] / r[2]["wall"])
        own_speedups.append(r[1]["own"] / r[2]["own"])
        print(f"     speed-up: whole process {speedups[-1]:.3f}x, own wall time {own_speedups[-1]:.3f}x, "
              f"2-thread user CPU / 1-thread {r[2]['user'] / r[1]['user']:.3f}", flush=True)
    print(f"median speed-up over {pairs} pairs: whole process {statistics.median(speedups):.3f}x, "
          f"own wall time {statistics.median(own_speedups):.3f}x")


if __name__ == "__main__":
    main()
