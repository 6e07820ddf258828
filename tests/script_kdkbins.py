#!/usr/bin/python3
"""`sphark run -ts_type kdkbins` (the KDK leapfrog on time bins, docs/multirate.md) on Sedov 3-D at
16^3 (gamma = 1.4, -sph_cfl 0.1): the energy error of the start of the time line, with every
particle on the finest level at the first step (-kdk_fine_start, the default) and without.

Without it the initial levels let each ring of cold particles around the hot core step 4 times
longer than the ring inside it, while the core's pressure switches their force on within that
step; no wake-up fires (the levels never change), and by t = 0.0025 (8 ticks) the energy is off
by 2.0e-3. With it: 6.9e-4. To t = 0.05: 7.1e-4 against 9.5e-4.

SPHENIX's two switches (-sph_av_switch cullen-dehnen: the neighbours' accelerations from their
last kick; -sph_ac_switch sphenix) at -sph_cfl 0.17 to t = 0.05: L1(rho, all) 0.1247 against
0.1568 without them, and within 0.6% of the single-rate run with them (the options file's
single-rate cvode, 0.12395); |dE/E| 2.6e-4.

Usage: script_kdkbins.py SPHARK_EXE SOURCE_DIR   (about 20 s on two threads)
"""
import os
import re
import sys
import tempfile

from sphark_testing import Checks, SceneRunner, why

EXE, SRC = sys.argv[1], sys.argv[2]
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)
# The options file ships the conductivity switch (and -ts_type auto): these runs set their own.
BASE = ("-scene_n", "16", "-sph_gamma", "1.4", "-sph_ac_switch", "none", "-ts_type", "kdkbins", "-sph_cfl", "0.1")

with tempfile.TemporaryDirectory() as tmp:
    de = {}
    for t_end in ("0.0025", "0.05"):
        for fine in ("1", "0"):
            r = run("sedov3d", *BASE, "-ts_max_time", t_end, "-kdk_fine_start", fine,
                    folder=os.path.join(tmp, f"s{t_end}{fine}"))
            ok = check(r["rc"] == 0, f"sedov3d 16^3 kdkbins to t = {t_end}, -kdk_fine_start {fine} runs" + why(r))
            de[t_end, fine] = abs(r["energy"]) if ok else float("nan")
            m = re.search(r"Time bins: \d+ particle updates, (\d+) ticks, (\d+) wake-ups", r["log"])
            if t_end == "0.0025" and fine == "0" and m:
                # The wake-up reaches 1.3 h (include/sphark/active_physics.hpp): it fires in these
                # ticks (it did not when it reached the pairs only) and the error stays (below).
                check(int(m.group(2)) > 0, f"the first {m.group(1)} ticks wake some particles ({m.group(2)} wake-ups; measured 96)")
    check(de["0.0025", "0"] > 1.5e-3, f"without the fine start the energy is off by {de['0.0025', '0']:.2e} > 1.5e-3 "
          "after 8 ticks (measured 2.0e-3)")
    check(de["0.0025", "1"] < 1e-3, f"with it by {de['0.0025', '1']:.2e} < 1e-3 (measured 6.9e-4)")
    check(de["0.05", "1"] < 8e-4 and de["0.05", "1"] < de["0.05", "0"],
          f"to t = 0.05: |dE/E| {de['0.05', '1']:.2e} < 8e-4 (measured 7.1e-4), below "
          f"{de['0.05', '0']:.2e} without (measured 9.5e-4)")

    # The switches on the due particles' F.
    SWITCHES = ("-sph_av_switch", "cullen-dehnen", "-sph_ac_switch", "sphenix")
    l1 = {}
    for name, args in (("kdkbins", BASE[:-1] + ("0.17",)), ("kdkbins switches", BASE[:-1] + ("0.17",) + SWITCHES),
                       ("single rate switches", ("-scene_n", "16", "-sph_gamma", "1.4", "-ts_type", "cvode") + SWITCHES)):
        r = run("sedov3d", *args, folder=os.path.join(tmp, name.replace(" ", "_")))
        ok = check(r["rc"] == 0, f"sedov3d 16^3 {name} runs" + why(r))
        m = re.findall(r"L1\(rho,all\) (\S+)", r["log"]) if ok else []
        l1[name] = float(m[-1]) if m else float("nan")
        if name == "kdkbins switches" and ok:
            check(abs(r["energy"]) < 1e-3, f"kdkbins with the switches: |dE/E| {abs(r['energy']):.2e} < 1e-3 (measured 2.6e-4)")
    check(l1["kdkbins switches"] < 0.9 * l1["kdkbins"],
          f"the switches lower L1(rho, all) of kdkbins: {l1['kdkbins switches']:.4f} < 0.9 x {l1['kdkbins']:.4f} "
          "(measured 0.1247 against 0.1568)")
    check(abs(l1["kdkbins switches"] / l1["single rate switches"] - 1) < 0.02,
          f"kdkbins with the switches within 2% of single rate with them: {l1['kdkbins switches']:.4f} against "
          f"{l1['single rate switches']:.4f} (measured 0.1247, 0.12395)")

checks.finish()
