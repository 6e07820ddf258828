"""What the end-to-end test scripts (tests/script_*.py) share: a list of named checks, and running
`sphark run` on a scene's options file with its printed figures parsed.

    from sphark_testing import Checks, SceneRunner
    checks = Checks()
    run = SceneRunner(EXE, SRC)
    r = run("sod1d", "-scene_n", "400", folder=tmp)
    checks.check(r["rc"] == 0 and r["final"]["L1(rho)"] < 0.004, "Sod L1(rho)" + why(r))
    checks.finish()
"""
import math
import os
import re
import subprocess
import sys

_DONE = re.compile(r"Done: (\d+) steps, (\d+) rejected, (\d+) F evaluations, relative energy change "
                   r"(\S+), wall time (\S+) s")


class Checks:
    """Named pass/fail checks, printed as they happen; finish() exits 1 if any failed."""

    def __init__(self):
        self.failures = []

    def check(self, cond, what):
        print(("ok   " if cond else "FAIL ") + what, flush=True)
        if not cond:
            self.failures.append(what)
        return cond

    def finish(self):
        if self.failures:
            print(f"{len(self.failures)} check(s) failed")
            sys.exit(1)
        print("all checks passed")
        sys.exit(0)


def parse_run(returncode, out):
    """The figures a `sphark run` prints: per-snapshot error norms, the final statistics."""
    res = {"rc": returncode, "log": out, "errors": []}
    for line in re.findall(r"errors against the exact solution:(.*)", out):
        pairs = re.findall(r"(\S+) ([-+0-9.eEnaif]+)(?=\s|$)", line)
        res["errors"].append({k: float(v) for k, v in pairs})
    res["final"] = res["errors"][-1] if res["errors"] else {}
    res["first"] = res["errors"][0] if res["errors"] else {}
    m = _DONE.search(out)
    res["steps"], res["rejected"], res["fevals"] = (int(m.group(i)) for i in (1, 2, 3)) if m else (-1, -1, -1)
    res["energy"] = float(m.group(4)) if m else math.nan
    res["wall"] = float(m.group(5)) if m else math.nan
    limit = re.search(r"the explicit limit (\S+)", out)
    res["explicit_limit"] = float(limit.group(1)) if limit else math.nan
    return res


# The integrator settings of a run without an options file (the code's defaults): tests that
# compare integrator families, or whose bounds were measured at a small time error, run at these
# rather than at the options files' settings (tuned for ARKODE's default pair).
CODE_DEFAULTS = ("-ts_rtol", "1e-6", "-ts_atol", "1e-6", "-sph_cfl", "0.3")


class SceneRunner:
    """run(scene, *args, folder=..., timeout=...) runs `sphark run -options_file options/SCENE.opts`;
    `base` options (e.g. CODE_DEFAULTS) go before each run's own, for the scenes in `scenes`
    (every scene if None)."""

    def __init__(self, exe, src, base=(), scenes=None):
        self.exe, self.src, self.base, self.scenes = exe, src, tuple(base), scenes

    def __call__(self, scene, *args, folder, timeout=600):
        base = self.base if self.scenes is None or scene in self.scenes else ()
        cmd = [self.exe, "run", "-options_file", os.path.join(self.src, "options", scene + ".opts"),
               "-snapshot_dir", folder, "-sph_progress", "0", "-snapshot_overwrite", *base, *args]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        return parse_run(p.returncode, p.stdout + p.stderr)


def last(res, name):
    """The named error norm of the last snapshot (NaN if absent)."""
    return res["final"].get(name, math.nan)


def why(res, chars=400):
    """'' for a run that succeeded, else its exit code and the end of its output."""
    return "" if res["rc"] == 0 else ": exit %d, %s" % (res["rc"], res["log"].strip()[-chars:])
