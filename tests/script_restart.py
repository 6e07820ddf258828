#!/usr/bin/python3
"""Checkpoints and restarts of `sphark run`, end to end: a run is stopped by SIGTERM mid-way,
resumed with the command it prints, and compared with the same run uninterrupted; the snapshot
history must stay intact, and nothing an earlier run wrote may be replaced silently.

Resume bounds checked (max over particles and fields of |a - b| / max |b|, final snapshot):
  bit for bit   arkode (adaptive, its default PI controller), arkode -arkode_fixed_dt,
                basicsymplectic (the leapfrog)
  1e-10         arkode -arkode_imex (the preconditioner is rebuilt at the resume point;
                measured 2e-12); PETSc rk 3bs with the basic adaptor (first same as last: the
                uninterrupted run reuses the last stage's F, the resumed one evaluates F at the
                step's solution, which PETSc sums in another order than the stage; 0 at most
                signal times, 3e-13 to 5.6e-11 at some)
  1e-2          cvode at rtol = atol = 1e-6, CFL 0.3 (CVODE's Nordsieck history cannot be
                restored: it restarts at order 1; measured 2e-3 at the shock of the Sod tube),
                and its L1 errors within 2 %

Usage: script_restart.py SPHARK_EXE SOURCE_DIR
"""
import hashlib
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

from sphark_testing import Checks, parse_run

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check


def command(scene, folder, *args):
    return [EXE, "run", "-options_file", os.path.join(SRC, "options", scene + ".opts"),
            "-snapshot_dir", folder, "-sph_progress", "0", *args]


def run(cmd, timeout=600):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def interrupted(cmd, first_snapshot, delay):
    """Starts cmd, sends SIGTERM `delay` seconds after its first snapshot appears."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.time()
    while not os.path.exists(first_snapshot) and p.poll() is None and time.time() - t0 < 120:
        time.sleep(0.01)
    time.sleep(delay)
    finished_first = p.poll() is not None
    if not finished_first:
        p.send_signal(signal.SIGTERM)
    out, _ = p.communicate(timeout=600)
    return p.returncode, out, finished_first


def resume_command(log):
    """The command the interrupted run printed, as an argument list (after 'cd DIR &&')."""
    line = log[log.index("Resume with: ") + len("Resume with: "):].splitlines()[0]
    folder, cmd = line.split(" && ", 1)
    return shlex.split(folder)[1], shlex.split(cmd)


def difference(a, b):
    m = 0.0
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for f in ("Coordinates", "Velocities", "InternalEnergy", "Density"):
            if f in fb["PartType0"]:
                x, y = fa["PartType0"][f][:], fb["PartType0"][f][:]
                m = max(m, float(np.abs(x - y).max() / max(np.abs(y).max(), 1e-300)))
    return m


def digest(folder):
    """File contents by name, without the run's XDMF time series (NAME.xmf, rewritten at every
    snapshot to list them all)."""
    out = {}
    for name in sorted(os.listdir(folder)):
        if name.endswith(".xmf") and "_" not in name:
            continue
        with open(os.path.join(folder, name), "rb") as f:
            out[name] = hashlib.sha256(f.read()).hexdigest()
    return out


def kill_and_resume(tmp, label, scene, args, bound, delay=0.3):
    """Interrupts a run, resumes it, compares every snapshot with the uninterrupted run."""
    a, b = os.path.join(tmp, label + "_a"), os.path.join(tmp, label + "_b")
    cmd = command(scene, a, *args)
    # On a fast machine the signal may land after the run ended, in its last step (which then
    # completes the run, exit 0: "received in the last step"), or after the run has restored the
    # default handlers on its way out (killed by SIGTERM after its "Done:" line, every file
    # written): try again sooner, up to 3 times.
    for attempt in range(4):
        if attempt:
            shutil.rmtree(a, ignore_errors=True)
        rc, log, too_fast = interrupted(cmd, os.path.join(a, scene + "_0000.hdf5"), delay)
        too_fast = (too_fast or (rc == 0 and "received in the last step" in log)
                    or (rc == -signal.SIGTERM and "Done:" in log))
        if not too_fast:
            break
        delay /= 4
    if too_fast:
        check(False, f"{label}: the run ended before the signal (raise its size)")
        return None
    check(rc != 0 and "Interrupted by SIGTERM" in log and "Resume with:" in log,
          f"{label}: SIGTERM ends the run with a non-zero exit and the resume command (rc={rc})")
    ckpt = os.path.join(a, scene + "_restart.hdf5")
    check(os.path.exists(ckpt), f"{label}: the checkpoint is written")
    check(not [f for f in os.listdir(a) if ".tmp." in f], f"{label}: no temporary file is left")
    before = digest(a)
    folder, cmd2 = resume_command(log)
    p = subprocess.run(cmd2, cwd=folder, capture_output=True, text=True, timeout=600)
    check(p.returncode == 0 and "resuming at t" in p.stdout,
          f"{label}: the printed command resumes the run (rc={p.returncode}) {p.stderr[-300:]}")
    after = digest(a)
    kept = all(after.get(k) == v for k, v in before.items() if not k.endswith("_restart.hdf5"))
    check(kept, f"{label}: the resumed run leaves the earlier snapshots untouched")
    rc, logb = run(command(scene, b, *args))
    check(rc == 0, f"{label}: the uninterrupted run succeeds")
    names = sorted(f for f in os.listdir(b) if f.endswith(".hdf5") and "_restart" not in f)
    check(names == sorted(f for f in os.listdir(a) if f.endswith(".hdf5") and "_restart" not in f),
          f"{label}: the same snapshots, numbered the same ({len(names)})")
    worst = max((difference(os.path.join(a, n), os.path.join(b, n)) for n in names
                 if os.path.exists(os.path.join(a, n))), default=float("inf"))
    check(worst <= bound, f"{label}: resumed vs uninterrupted, max relative difference {worst:.3g} <= {bound:g}")
    with h5py.File(os.path.join(a, names[-1]), "r") as fa, h5py.File(os.path.join(b, names[-1]), "r") as fb:
        check(float(fa["Header"].attrs["Time"].flat[0]) == float(fb["Header"].attrs["Time"].flat[0]),
              f"{label}: the last snapshot is at the same time")
    return parse_run(p.returncode, p.stdout + p.stderr), parse_run(rc, logb)


with tempfile.TemporaryDirectory() as tmp:
    sod = ("-scene_n", "1800", "-snapshot_dt", "0.05")
    loose = ("-sph_cfl", "2", "-ts_rtol", "1e-4", "-ts_atol", "1e-4")  # error control active
    kill_and_resume(tmp, "arkode", "sod1d", sod + loose, 0.0)
    kill_and_resume(tmp, "arkode_fixed", "sod1d", sod + ("-arkode_fixed_dt", "2e-4"), 0.0)
    kill_and_resume(tmp, "leapfrog", "sod1d", sod + ("-ts_type", "basicsymplectic", "-sph_cfl", "0.3"), 0.0)
    kill_and_resume(tmp, "rk", "sod1d", sod + loose + ("-ts_type", "rk"), 1e-10)
    res = kill_and_resume(tmp, "cvode", "sod1d", sod + ("-ts_type", "cvode", "-ts_rtol", "1e-6", "-ts_atol", "1e-6",
                                                         "-sph_cfl", "0.3"), 1e-2)
    if res:
        ra, rb = res
        ok = all(abs(ra["final"][k] - rb["final"][k]) <= 0.02 * rb["final"][k] for k in rb["final"])
        check(ok, f"cvode: L1 errors of the resumed run within 2 % ({ra['final']} vs {rb['final']})")
    kill_and_resume(tmp, "imex", "diffusion1d", ("-snapshot_dt", "0.02"), 1e-10, delay=0.2)

    # -i of a snapshot of sphark run into its own folder continues numbering and output times.
    c = os.path.join(tmp, "cont")
    rc, log = run(command("sod1d", c, "-snapshot_dt", "0.05", "-ts_max_time", "0.1"))
    check(rc == 0 and sorted(os.listdir(c))[-1] == "sod1d_0002.xmf", f"a run to t = 0.1 writes 0000-0002 (rc={rc})")
    before = digest(c)
    rc, log = run(command("sod1d", c, "-snapshot_dt", "0.05", "-i", os.path.join(c, "sod1d_0002.hdf5"),
                          "-ts_max_time", "0.2"))
    check(rc == 0 and "next snapshot" in log and os.path.exists(os.path.join(c, "sod1d_0004.hdf5")),
          f"-i of the last snapshot into its folder continues with 0003, 0004 (rc={rc}) {log[-300:]}")
    with h5py.File(os.path.join(c, "sod1d_0003.hdf5"), "r") as f:
        check(abs(float(f["Header"].attrs["Time"].flat[0]) - 0.15) < 1e-12, "... at the output time 0.15")
    check(all(digest(c)[k] == v for k, v in before.items()), "... without touching 0000-0002")

    # A new run into a folder with snapshots is refused, nothing changed; -snapshot_overwrite replaces.
    before = digest(c)
    rc, log = run(command("sod1d", c, "-snapshot_dt", "0.05"))
    check(rc != 0 and "exists" in log and "-snapshot_overwrite" in log and "-restart" in log,
          f"a new run into a used folder is refused (rc={rc}): {log.strip()[-200:]}")
    check(digest(c) == before, "... and no file is created or changed")
    rc, log = run(command("sod1d", c, "-scene_n", "900", "-snapshot_overwrite"))
    check(rc == 0, f"-snapshot_overwrite replaces them (rc={rc})")

    # -restart of a file that is not a sphark run snapshot, or with other settings.
    rc, log = run(command("sod1d", c, "-restart", os.path.join(c, "sod1d_0000.hdf5"), "-sph_kernel", "wendland2"))
    check(rc != 0 and "other settings" in log and "sph_kernel" in log,
          f"-restart with another kernel is refused, naming it (rc={rc}): {log.strip()[-160:]}")
    rc, log = run(command("sod1d", c, "-restart", os.path.join(c, "sod1d_0000.hdf5"), "-ts_type", "rk"))
    check(rc != 0 and "ts_type" in log, f"-restart with another -ts_type is refused (rc={rc})")
    rc, log = run(command("sod1d", c, "-restart", os.path.join(c, "sod1d_0000.hdf5"), "-snapshot_dt", "0.01"))
    check(rc != 0 and "-snapshot_dt" in log, f"-restart with another -snapshot_dt is refused (rc={rc})")
    rc, log = run(command("sod1d", c, "-restart", os.path.join(c, "sod1d_0001.hdf5")))
    check(rc != 0 and "nothing to resume" in log, f"-restart of a finished run says there is nothing to resume (rc={rc})")
    d = os.path.join(tmp, "dens.hdf5")
    subprocess.run([EXE, "density", "-ic", "lattice", "-ic_n", "64", "-ic_dim", "1", "-o", d], capture_output=True)
    rc, log = run(command("sod1d", os.path.join(tmp, "x"), "-restart", d))
    check(rc != 0 and "no restart record" in log and not os.path.exists(os.path.join(tmp, "x")),
          f"-restart of a file sphark run did not write is refused, no folder made (rc={rc})")
    rc, log = run(command("sod1d", c, "-restart", d, "-i", d))
    check(rc != 0 and "not both" in log, f"-restart with -i is refused (rc={rc})")

    # Stale temporaries of a killed writer are removed at start-up, a live process's kept.
    s = os.path.join(tmp, "stale")
    os.makedirs(s)
    dead = os.path.join(s, "sod1d_0003.hdf5.tmp.999999999")
    alive = os.path.join(s, "sod1d_0004.hdf5.tmp.%d" % os.getpid())
    for f in (dead, alive):
        open(f, "w").write("partial")
    rc, log = run(command("sod1d", s, "-ts_max_time", "0.01"))
    check(rc == 0 and not os.path.exists(dead) and "removed" in log, f"a stale temporary is removed (rc={rc})")
    check(os.path.exists(alive), "a running process's temporary is kept")

    # -checkpoint_wall writes checkpoints while the run goes on.
    w = os.path.join(tmp, "wall")
    rc, log = run(command("sod1d", w, "-scene_n", "900", "-checkpoint_wall", "0.05"))
    check(rc == 0 and log.count("checkpoint at t") >= 2 and os.path.exists(os.path.join(w, "sod1d_restart.hdf5")),
          f"-checkpoint_wall 0.05 writes checkpoints during the run ({log.count('checkpoint at t')})")

    # A second signal ends the process at once (sod3d at its default size: steps of ~0.1 s).
    q = os.path.join(tmp, "twice")
    p = subprocess.Popen(command("sod3d", q), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not os.path.exists(os.path.join(q, "sod3d_0000.hdf5")) and p.poll() is None and time.time() - t0 < 120:
        time.sleep(0.01)
    p.send_signal(signal.SIGTERM)
    seen = ""
    while "signal received" not in seen and p.poll() is None:
        seen += p.stderr.readline()
    t1 = time.time()
    p.send_signal(signal.SIGTERM)
    err = seen + p.stderr.read()
    p.wait(timeout=60)
    check(p.returncode == 128 + signal.SIGTERM and "second signal" in err and time.time() - t1 < 5,
          f"a second SIGTERM stops at once (rc={p.returncode}, {time.time() - t1:.2f} s)")

    # Output folder: empty, or a file, is refused before anything is written.
    rc, log = run(command("sod1d", "", "-ts_max_time", "0.01"))
    check(rc != 0 and "-snapshot_dir is empty" in log, f"-snapshot_dir '' is refused (rc={rc})")
    f = os.path.join(tmp, "afile")
    open(f, "w").write("x")
    rc, log = run(command("sod1d", f, "-ts_max_time", "0.01"))
    check(rc != 0 and "is a file, not a folder" in log and open(f).read() == "x",
          f"-snapshot_dir naming a file is refused, the file unchanged (rc={rc})")

checks.finish()
