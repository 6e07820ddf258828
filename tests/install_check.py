#!/usr/bin/python3
"""The installed sphark as a user meets it: `cmake --install` into a fresh prefix, the files a
program needs are there, and the embedding examples (examples/embed, as installed under
PREFIX/share/sphark/examples) configure against the prefix with find_package(sphark), build, run
and pass their own checks; one example is built again with nothing but
`pkg-config --cflags --libs sphark`.

Usage: install_check.py BUILD_DIR [EXAMPLE ...]   (all examples by default)
"""
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

from sphark_testing import Checks

# example -> runs (options), each of which must exit 0 and print a line starting with PASS.
EXAMPLES = {
    "ode_arkode": [["-ts_type", "arkode"],
                   ["-ts_type", "cvode"], ["-ts_type", "rk"],
                   ["-ts_type", "arkode", "-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5"]],
    "custom_scene": [[], ["-ts_type", "rk"], ["-ts_type", "basicsymplectic", "-sph_cfl", "0.2", "-energy_tol", "4e-3"]],
    "coupled": [[], ["-ts_type", "rk", "-g", "2", "-tau", "0.05"], ["-ts_type", "cvode"]],
}


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    return p.returncode, p.stdout + p.stderr


def main():
    build = os.path.abspath(sys.argv[1])
    names = sys.argv[2:] or list(EXAMPLES)
    checks = Checks()
    env = dict(os.environ, OMP_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:
        prefix = os.path.join(tmp, "prefix")
        rc, out = run(["cmake", "--install", build, "--prefix", prefix])
        if not checks.check(rc == 0, "cmake --install into a fresh prefix" + ("" if rc == 0 else ":\n" + out)):
            checks.finish()

        # The install tree.
        libs = glob.glob(os.path.join(prefix, "lib*", "libsphark.*"))
        checks.check(len(libs) > 0, f"the library is installed ({[os.path.basename(l) for l in libs]})")
        for h in ("integrators.hpp", "problem.hpp", "version.hpp", "hydro.hpp", "scene.hpp"):
            checks.check(os.path.isfile(os.path.join(prefix, "include", "sphark", h)),
                         f"include/sphark/{h} is installed")
        cfg = glob.glob(os.path.join(prefix, "lib*", "cmake", "sphark", "spharkConfig.cmake"))
        ver = glob.glob(os.path.join(prefix, "lib*", "cmake", "sphark", "spharkConfigVersion.cmake"))
        pcs = glob.glob(os.path.join(prefix, "lib*", "pkgconfig", "sphark.pc"))
        checks.check(len(cfg) == 1 and len(ver) == 1, "spharkConfig.cmake and spharkConfigVersion.cmake")
        checks.check(len(pcs) == 1, "sphark.pc")
        # Nothing of the build tree leaks into the installed package files.
        for f in cfg + glob.glob(os.path.join(prefix, "lib*", "cmake", "sphark", "*.cmake")) + pcs:
            with open(f) as fh:
                checks.check(build not in fh.read(), f"{os.path.basename(f)} names no build-tree path")
        exe = os.path.join(prefix, "bin", "sphark")
        rc, out = run([exe, "--version"], env=env)
        checks.check(rc == 0 and re.match(r"sphark \d+\.\d+\.\d+ \(PETSc 3\.\d+\.\d+, SUNDIALS \d+\.\d+\.\d+\)", out),
                     f"installed sphark --version: {out.strip()!r}")

        # The Python module from the prefix, with the installed Python example beside it.
        mods = glob.glob(os.path.join(prefix, "lib*", "python3", "dist-packages", "sphark*.so"))
        if mods:
            pyenv = dict(env, PYTHONPATH=os.path.dirname(mods[0]))
            rc, out = run(["/usr/bin/python3", "-c", "import sphark; print(sphark.version_line())"], env=pyenv)
            checks.check(rc == 0 and out.startswith("sphark "), f"the installed Python module imports: {out.strip()[:200]}")
            checks.check(os.path.isfile(os.path.join(prefix, "share", "sphark", "examples", "python", "sod.py")),
                         "examples/python/sod.py is installed")

        # The examples, as a project of their own against the prefix.
        src = os.path.join(prefix, "share", "sphark", "examples", "embed")
        bdir = os.path.join(tmp, "build-embed")
        launcher = ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"] if shutil.which("ccache") else []
        rc, out = run(["cmake", "-S", src, "-B", bdir, "-DCMAKE_BUILD_TYPE=Release",
                       "-DCMAKE_PREFIX_PATH=" + prefix, *launcher])
        checks.check(rc == 0 and "sphark 0." in out,
                     "examples/embed configures with find_package(sphark) from the prefix" +
                     ("" if rc == 0 else ":\n" + out[-3000:]))
        rc, out = run(["cmake", "--build", bdir, "-j2", "--target", *names])
        checks.check(rc == 0, "the examples build" + ("" if rc == 0 else ":\n" + out[-3000:]))
        for name in names:
            for opts in EXAMPLES[name]:
                with tempfile.TemporaryDirectory() as work:
                    rc, out = run([os.path.join(bdir, name), *opts], env=env, cwd=work)
                ok = rc == 0 and re.search(r"^PASS", out, re.M) is not None
                checks.check(ok, f"{name} {' '.join(opts)}: " +
                             (" / ".join(out.strip().splitlines()[-2:]) if ok
                              else f"exit {rc}:\n{out[-3000:]}"))

        # pkg-config alone: one compiler line.
        penv = dict(env, PKG_CONFIG_PATH=os.path.dirname(pcs[0]) if pcs else "")
        rc, flags = run(["pkg-config", "--cflags", "--libs", "sphark"], env=penv)
        checks.check(rc == 0, f"pkg-config --cflags --libs sphark: {flags.strip()[:200]}")
        pc_exe = os.path.join(tmp, "ode_arkode_pc")
        cxx = os.environ.get("CXX", "c++")
        cmd = [cxx, "-O2", os.path.join(src, "ode_arkode.cpp"), "-o", pc_exe, *flags.split()]
        rc, out = run(cmd, env=penv)
        checks.check(rc == 0, "ode_arkode builds with `c++ ode_arkode.cpp $(pkg-config --cflags --libs sphark)`" +
                     ("" if rc == 0 else ":\n" + " ".join(cmd) + "\n" + out[-3000:]))
        if rc == 0:
            # A shared libsphark is found through LD_LIBRARY_PATH (sphark.pc sets no run path).
            libdir = os.path.dirname(os.path.dirname(pcs[0]))
            renv = dict(env, LD_LIBRARY_PATH=libdir + os.pathsep + env.get("LD_LIBRARY_PATH", ""))
            rc, out = run([pc_exe, "-ts_type", "arkode"], env=renv)
            checks.check(rc == 0 and "PASS" in out, "the pkg-config build runs: " + out.strip()[-300:])
    checks.finish()


if __name__ == "__main__":
    main()
