#!/usr/bin/python3
"""The Python module through examples/python/sod.py under Debian's python3: the Sod tube run from
Python on a petsc4py TS reproduces `sphark run`'s L1 errors to 1e-12 for several -ts_type (the
reference: the same library error norms of the last snapshot `sphark run` wrote), and draws its
picture.

Usage: python_sod.py SPHARK_EXE SOURCE_DIR MODULE_DIR
"""
import os
import re
import subprocess
import sys
import tempfile

from sphark_testing import Checks

EXE, SRC, MODULE = sys.argv[1:4]
SOD = os.path.join(SRC, "examples", "python", "sod.py")
ENV = dict(os.environ, PYTHONPATH=MODULE, OMP_NUM_THREADS="1")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable


def l1(out):
    m = re.search(r"L1 errors at t = (\S+): (.*)", out)
    if not m:
        return None, {}
    return float(m.group(1)), {k: float(v) for k, v in re.findall(r"(L1\(\w+\)) (\S+)", m.group(2))}


def run(cmd, cwd):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=ENV, cwd=cwd)
    return p.returncode, p.stdout + p.stderr


def main():
    checks = Checks()
    rc, out = run([PY, "-c", "import sphark; print(sphark.version_line())"], None)
    checks.check(rc == 0 and out.startswith("sphark "), f"import sphark: {out.strip()[:200]}")
    for ts_type in ("arkode", "rk", "basicsymplectic", "cvode"):
        opts = ["-scene_n", "450", "-ts_type", ts_type]
        with tempfile.TemporaryDirectory() as tmp:
            rc, out = run([EXE, "run", "-options_file", os.path.join(SRC, "options", "sod1d.opts"), *opts,
                           "-snapshot_dt", "0", "-sph_progress", "0", "-snapshot_dir", tmp], tmp)
            if not checks.check(rc == 0, f"sphark run {' '.join(opts)}" + ("" if rc == 0 else ":\n" + out[-2000:])):
                continue
            last = sorted(f for f in os.listdir(tmp) if re.match(r"sod1d_\d{4}\.hdf5$", f))[-1]
            rc_ref, out_ref = run([PY, SOD, *opts, "-score", os.path.join(tmp, last)], tmp)
            t_ref, ref = l1(out_ref)
            plot = ["-plot", "sod.png"] if ts_type == "arkode" else []
            rc_py, out_py = run([PY, SOD, *opts, *plot], tmp)
            t_py, got = l1(out_py)
            ok = rc_ref == 0 and rc_py == 0 and ref and set(ref) == set(got) and t_ref == t_py
            diff = max((abs(got[k] - ref[k]) for k in ref), default=float("nan")) if ok else float("nan")
            checks.check(ok and diff <= 1e-12,
                         f"sod.py -ts_type {ts_type}: L1 {got} vs sphark run's {ref}, max difference {diff:.2g}" +
                         ("" if ok else f"\n{out_ref[-1500:]}\n{out_py[-1500:]}"))
            if plot:
                checks.check(os.path.getsize(os.path.join(tmp, "sod.png")) > 10000 if os.path.exists(
                    os.path.join(tmp, "sod.png")) else False, "sod.py -plot wrote its picture")
    checks.finish()


if __name__ == "__main__":
    main()
