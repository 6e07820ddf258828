#!/usr/bin/python3
"""-ts_type auto (docs/multirate.md, "Defaults: -ts_type auto"): the options files' choice
between single rate and kdkbins from the spread of the stable steps at the start.

- The uniform scenes keep single rate: 3-D Sod (spread 2.2 at the shipped resolution) and the
  3-D sound wave (1.0) run their options file's single-rate type; the test fails if the rule
  gives them kdkbins.
- The blob 3-D (spread 7.1) keeps single rate too.
- Noh 3-D as shipped (spread 24) runs kdkbins, as does Sedov 3-D (spread 3e4), which runs it
  at the file's -ts_auto_cfl; the choice and its reason are printed at the start and head
  -ts_view.
- An explicit -ts_type is honoured; a bad -ts_auto_spread is refused; -help lists the options.
- The issue's target on Sedov 3-D 32^3 at gamma 1.4 with the shipped options: particle updates
  <= 1.5 x SWIFT's 0.55 M, L1(rho, all) <= 0.165, |dE/E| <= 1e-3 (measured 0.62 M, 0.1619,
  8.6e-4). Its wall-time target is a figure of bench/multirate.py, not a test.

Usage: script_ts_auto.py SPHARK_EXE SOURCE_DIR   (about 15 s on one thread)
"""
import os
import re
import subprocess
import sys
import tempfile

from sphark_testing import Checks, SceneRunner, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)
START = ("-ts_max_time", "0", "-ts_view")  # the choice only: no steps


def chosen(r):
    m = re.search(r"Integrator: (\S+) at CFL (\S+), chosen by -ts_type auto: (.*)", r["log"])
    return (m.group(1), float(m.group(2)), m.group(3)) if m else (None, None, "")


with tempfile.TemporaryDirectory() as tmp:
    for scene, single in (("sod3d", "arkode"), ("soundwave3d", "arkode"), ("blob3d", "arkode")):
        r = run(scene, *START, folder=os.path.join(tmp, scene))
        kind, cfl, reason = chosen(r)
        check(r["rc"] == 0 and kind == single and "type: kdkbins" not in r["log"],
              f"{scene} as shipped keeps single rate ({single}): chose {kind} ({reason})" + why(r))

    r = run("sedov3d", *START, folder=os.path.join(tmp, "sedov"))
    kind, cfl, reason = chosen(r)
    check(r["rc"] == 0 and kind == "kdkbins" and cfl == 0.2,
          f"sedov3d as shipped runs kdkbins at CFL 0.2: chose {kind} at {cfl} ({reason})" + why(r))
    m = re.search(r"span a factor (\S+)", reason)
    check(m and float(m.group(1)) > 1e3, f"sedov3d: the stable steps span more than 1e3 ({reason})")
    # Noh 3-D as shipped: spread 24 at the start, above the threshold 16 by a thin margin; a
    # change of its resolution, CFL or the rule that loses kdkbins fails here.
    r = run("noh3d", *START, folder=os.path.join(tmp, "noh"))
    kind, cfl, reason = chosen(r)
    m = re.search(r"span a factor (\S+)", reason)
    check(r["rc"] == 0 and kind == "kdkbins" and m and float(m.group(1)) > 16,
          f"noh3d as shipped runs kdkbins (spread above 16): chose {kind} ({reason})" + why(r))
    SHORT = ("-scene_n", "8", "-ts_max_time", "0.001", "-ts_view")  # a few steps, for -ts_view
    r = run("sedov3d", *SHORT, folder=os.path.join(tmp, "view"))
    check(re.search(r"TS Object: kdkbins at CFL 0.2, chosen by -ts_type auto: the stable steps", r["log"]) is not None
          and "type: kdkbins" in r["log"], "-ts_view names the choice and its reason" + why(r))

    for explicit in ("cvode", "arkode"):
        r = run("sedov3d", *SHORT, "-ts_type", explicit, folder=os.path.join(tmp, "explicit"))
        check(r["rc"] == 0 and chosen(r)[0] is None and f"type: {explicit}" in r["log"],
              f"sedov3d with -ts_type {explicit} runs {explicit}" + why(r))

    r = run("sedov3d", *START, "-ts_auto_spread", "0.5", folder=os.path.join(tmp, "bad"))
    check(r["rc"] != 0 and "-ts_auto_spread 0.5 is below 1" in r["log"], "-ts_auto_spread 0.5 is refused: "
          + r["log"].strip()[-200:])

    p = subprocess.run([EXE, "run", "-options_file", os.path.join(SRC, "options", "sedov3d.opts"), "-help"],
                       capture_output=True, text=True, timeout=300)
    check(all(o in p.stdout for o in ("-ts_auto_spread", "-ts_auto_single", "-ts_auto_cfl")),
          "-help lists -ts_auto_spread, -ts_auto_single and -ts_auto_cfl")

    # The target, with the shipped options.
    r = run("sedov3d", "-scene_n", "32", "-sph_gamma", "1.4", folder=os.path.join(tmp, "target"))
    m = re.search(r"Time bins: (\d+) particle updates", r["log"])
    l1 = re.findall(r"L1\(rho,all\) (\S+)", r["log"])
    if check(r["rc"] == 0 and m and l1, "sedov3d 32^3 gamma 1.4 as shipped runs kdkbins" + why(r)):
        updates, l1_all = int(m.group(1)), float(l1[-1])
        check(updates <= 1.5 * 0.55e6, f"particle updates {updates / 1e6:.3f} M <= 1.5 x SWIFT's 0.55 M (measured 0.62 M)")
        check(l1_all <= 0.165, f"L1(rho, all) {l1_all:.4f} <= 0.165 (measured 0.1619)")
        check(abs(r["energy"]) <= 1e-3, f"|dE/E| {abs(r['energy']):.2e} <= 1e-3 (measured 8.6e-4)")

checks.finish()
