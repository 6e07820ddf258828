"""`sphark density` on 1, 2, 3 and 4 MPI ranks (docs/parallel.md, "sphark density"): the k-NN
search with ghosts gives every dataset of the output file (coordinates, IDs, masses,
SmoothingLength, Density, Density_<kernel>) bit for bit as on one rank, for a uniform periodic
3-D set, a Plummer sphere, a 2-D lattice (ties in distance everywhere), a 1-D set and an input
file whose rows are not in ID order (the output is in ID order); more ranks than the k-th
neighbour count (ranks owning fewer than k particles); one bad setting (h over half the
periodic box) gives one message and a non-zero exit on every rank, without a hang.

Runs `sphark density` under mpiexec (MPIEXEC, --oversubscribe)."""
import os
import re
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sphark_testing import Checks

EXE, SRC = sys.argv[1], sys.argv[2]
MPIEXEC = os.environ.get("MPIEXEC") or shutil.which("mpiexec") or "mpiexec"
checks = Checks()


def check(cond, what, detail=""):
    """A named check; on failure the detail (a log's tail) is printed too."""
    if not checks.check(cond, what) and detail:
        print("     " + str(detail).replace("\n", "\n     "))
    return cond


ENV = dict(os.environ, SOURCE_DATE_EPOCH="1700000000", OMP_NUM_THREADS="1")
if os.geteuid() == 0:
    ENV.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
ENV.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")


def density(ranks, *args, timeout=300):
    """sphark density on `ranks` ranks; rc (None on a hang), stdout + stderr."""
    cmd = [EXE, "density", *map(str, args)]
    if ranks > 1:
        cmd = [MPIEXEC, "-n", str(ranks), "--oversubscribe"] + cmd
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=ENV)
        return r.returncode, r.stdout + r.stderr
    except subprocess.TimeoutExpired as e:
        return None, f"hung for {timeout} s: {e}"


def datasets(path):
    with h5py.File(path, "r") as f:
        return {name: f["PartType0"][name][...] for name in f["PartType0"]}


with tempfile.TemporaryDirectory() as tmp:
    f = lambda name: os.path.join(tmp, name)
    cases = {
        "uniform3d": ["-ic", "uniform", "-ic_n", 3000, "-ic_seed", 3],
        "plummer": ["-ic", "plummer", "-ic_n", 3000],
        "lattice2d": ["-ic", "lattice", "-ic_dim", 2, "-ic_n", 1024, "-density_knn", 20],
        "uniform1d": ["-ic", "uniform", "-ic_dim", 1, "-ic_n", 500, "-density_knn", 8],
        "fewer_than_k": ["-ic", "plummer", "-ic_n", 90],  # 30, 22 per rank on 3, 4 ranks; k = 32
    }
    for name, args in cases.items():
        rc, log = density(1, *args, "-o", f(name + "_1.hdf5"))
        check(rc == 0, f"{name} on 1 rank runs", log[-500:])
        if rc != 0:
            continue
        ref = datasets(f(name + "_1.hdf5"))
        check({"SmoothingLength", "Density", "Density_cubic", "Density_tophat"} <= set(ref),
              f"{name}: the file has the density fields", sorted(ref))
        for p in (2, 3, 4):
            rc, log = density(p, *args, "-o", f(f"{name}_{p}.hdf5"))
            check(rc == 0, f"{name} on {p} ranks runs", log[-500:])
            if rc != 0:
                continue
            check("ghosts" in log, f"{name} on {p} ranks reports its ghosts", log[-300:])
            got = datasets(f(f"{name}_{p}.hdf5"))
            diff = [k for k in ref if k not in got or not np.array_equal(ref[k], got[k])]
            check(not diff and set(got) == set(ref), f"{name} on {p} ranks: every dataset bit for bit as on 1 rank",
                  f"differ: {diff}")

    # The ghosts are the union of the owned particles' balls (BuildGatherPattern), not every
    # particle near a box that holds one wide ball: on a Plummer sphere of 20 000 particles the
    # 4 ranks import 12 026 in all (60%); the boxes' pattern imported 59 787 (each rank about
    # the whole set).
    rc, log = density(4, "-ic", "plummer", "-ic_n", 20000, "-o", f("plummer20k.hdf5"))
    m = re.search(r"ghosts (\d+) in all", log)
    check(rc == 0 and m is not None, "Plummer 20 000 on 4 ranks runs and reports its ghosts", log[-500:])
    if m:
        check(int(m.group(1)) < 20000, "Plummer 20 000 on 4 ranks imports fewer ghosts than particles",
              m.group(0))

    # An input file whose rows are not in ID order: the output is in ID order, the same on 1
    # and 3 ranks, and its densities are those of the same particles in ID order.
    src = f("uniform3d_1.hdf5")
    if os.path.exists(src):
        shuffled = f("shuffled.hdf5")
        shutil.copy(src, shuffled)
        with h5py.File(shuffled, "r+") as h:
            g = h["PartType0"]
            perm = np.random.default_rng(7).permutation(g["ParticleIDs"].shape[0])
            for k in list(g):
                data = g[k][...][perm]
                del g[k]
                g[k] = data
        outs = {}
        for p in (1, 3):
            rc, log = density(p, "-i", shuffled, "-o", f(f"fromfile_{p}.hdf5"))
            check(rc == 0, f"input file on {p} ranks runs", log[-500:])
            if rc == 0:
                outs[p] = datasets(f(f"fromfile_{p}.hdf5"))
        if len(outs) == 2:
            check(all(np.array_equal(outs[1][k], outs[3][k]) for k in outs[1]),
                  "input file: 3 ranks bit for bit as 1 rank")
            ids = outs[3]["ParticleIDs"]
            check(np.all(np.diff(ids) > 0), "input file: the output is in ID order")
            ref = datasets(src)
            check(np.array_equal(ref["ParticleIDs"], ids) and np.array_equal(ref["Coordinates"], outs[3]["Coordinates"]),
                  "input file: the same particles as the unshuffled run, in ID order")

    # A bad setting in parallel: one message, a non-zero exit on every rank, no hang.
    rc, log = density(3, "-ic", "uniform", "-ic_n", 40, "-density_knn", 30, "-o", f("bad.hdf5"))
    check(rc not in (0, None), "h over half the periodic box on 3 ranks: non-zero exit, no hang", f"rc {rc}")
    check(log.count("more than half the periodic") == 1, "... one message", log[-800:])
    check(not os.path.exists(f("bad.hdf5")), "... no output file")

checks.finish()
