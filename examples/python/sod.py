#!/usr/bin/python3
"""The Sod shock tube from Python: sphark's SPH problem on a PETSc TS made with petsc4py.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/sod.py -ts_type rk -plot sod.png
    PYTHONPATH=PREFIX/lib/python3/dist-packages /usr/bin/python3 sod.py -ts_type basicsymplectic

Every argument is a PETSc option (-ts_type, -ts_rtol, -scene_n, -sph_*, ...); the scene's options
file (options/sod1d.opts of the source tree, share/sphark/options of an install) is read first,
so the command line overrides it. Extra options of this script:
    -plot FILE      density, velocity and pressure against x (with the exact solution) as PNG
    -score FILE     no integration: the error norms of the state in a snapshot (for example the
                    last one `sphark run` wrote), computed by the same library function
Prints the scene's L1 errors against the exact solution at the end time, to 17 digits.
"""
import os
import sys

import petsc4py

import sphark

HERE = os.path.dirname(os.path.abspath(__file__))
# options/ of the source tree, or share/sphark/options beside share/sphark/examples of an install.
OPTIONS = os.path.join(HERE, "..", "..", "options", "sod1d.opts")


def options_file():
    return os.path.normpath(OPTIONS) if os.path.isfile(OPTIONS) else None


def main():
    sphark.prepare_mpi()  # before MPI starts: a singleton without mpiexec
    opts_file = options_file()
    args = [sys.argv[0]] + (["-options_file", opts_file] if opts_file else []) + sys.argv[1:]
    petsc4py.init(args)
    from petsc4py import PETSc

    sphark.register_ts_types()
    opts = PETSc.Options()
    plot = opts.getString("plot", "")
    score = opts.getString("score", "")
    scene = opts.getString("scene", "sod1d")

    problem = sphark.Problem()
    problem.set_from_options()
    problem.set_physics_from_options()
    problem.set_scene(scene)
    if score:
        problem.set_particles_from_snapshot(score)
    else:
        problem.set_particles_from_scene()
    problem.set_up()
    Y = problem.create_state()

    if score:
        t, ts_type = problem.start_time, "(snapshot)"
    else:
        ts = PETSc.TS().create()
        problem.set_up_ts(ts, Y)        # F, CFL limit, splits, domain check, tolerances
        ts.setFromOptions()             # -ts_type from the command line
        ts.solve(Y)
        t, ts_type = ts.getSolveTime(), ts.getType()
        print(f"{scene}: {problem.size} particles, TS {ts_type}, t = {t:.10g}, "
              f"{ts.getStepNumber()} steps, {problem.rhs_calls} F evaluations")
    errors = problem.errors(Y, t)
    print("L1 errors at t = %.10g:" % t, "  ".join(f"{k} {v:.17g}" for k, v in errors.items()))

    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        s = problem.view_state(Y)
        x = s["x"][:, 0]
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
        exact = None
        try:  # the exact solution of examples/plot_sod.py, when it is beside this folder
            sys.path.insert(0, os.path.join(HERE, ".."))
            from plot_sod import SOD_DEFAULTS, exact_tube
            sod = dict(SOD_DEFAULTS, gamma=opts.getReal("sph_gamma", 1.4))
            xs = __import__("numpy").linspace(0, 2, 801)
            exact = (xs, exact_tube(xs, t, sod, 0.0, 2.0))
        except ImportError:
            pass
        for ax, key, label, k in zip(axes, ("rho", "v", "P"), ("density", "velocity", "pressure"), (0, 1, 2)):
            y = s[key][:, 0] if key == "v" else s[key]
            ax.plot(x, y, ".", ms=2, label="SPH")
            if exact is not None:
                ax.plot(exact[0], exact[1][k], "k-", lw=0.8, label="exact")
            ax.set_xlabel("x")
            ax.set_title(label)
        axes[0].legend()
        fig.suptitle(f"Sod from Python, TS {ts_type}, t = {t:.3g}: " +
                     ", ".join(f"{k} {v:.3g}" for k, v in errors.items()))
        fig.tight_layout()
        fig.savefig(plot, dpi=120)
        print("wrote", plot)


if __name__ == "__main__":
    main()
