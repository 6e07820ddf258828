#!/usr/bin/python3
"""Snapshots that the field's tools read: the SWIFT layout (header arrays, Units, HydroScheme,
unit attributes, names and dtypes), yt on 1-, 2- and 3-D runs (domain, code units, density,
pictures), the XDMF sidecars and the temporal collection through the XDMF 3 library, the unit
system option, and reading older sphark files.

Usage: script_formats.py SPHARK_EXE SOURCE_DIR   (environment: SPHARK_XDMF_CHECK, the checker)
"""
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks, SceneRunner, why

EXE, SRC = sys.argv[1], sys.argv[2]
XDMF_CHECK = os.environ.get("SPHARK_XDMF_CHECK", "")
checks = Checks()
check = checks.check
run = SceneRunner(EXE, SRC)

# yt in a fresh interpreter: "stock" is yt alone, "sphark" imports examples/sphark_yt.py first.
YT_PROBE = r'''
import sys, json, numpy as np
if sys.argv[2] == "sphark":
    sys.path.insert(0, sys.argv[3]); import sphark_yt
import yt, h5py
yt.set_log_level(40)
ds = yt.load(sys.argv[1])
rho = ds.all_data()["gas", "density"]
with h5py.File(sys.argv[1], "r") as f:
    ref = f["PartType0/Density"][:]
    x = f["PartType0/Coordinates"][:]
    h = f["PartType0/SmoothingLength"][:]
s = yt.SlicePlot(ds, "z", ("gas", "density"))
img = np.asarray(s.frb["gas", "density"])
frb = s.frb
# pixel centres of the slice, and whether a particle's kernel covers each
nx, ny = img.shape[1], img.shape[0]
xb, yb = np.asarray(frb.bounds[0:2], float), np.asarray(frb.bounds[2:4], float)
px = xb[0] + (np.arange(nx) + 0.5) * (xb[1] - xb[0]) / nx
py = yb[0] + (np.arange(ny) + 0.5) * (yb[1] - yb[0]) / ny
p = yt.ProjectionPlot(ds, "z", ("gas", "density"))
pimg = np.asarray(p.frb["gas", "density"])
row = img[np.argmin(np.abs(py - 0.0)), :] if ds.dimensionality == 1 else None
print(json.dumps({
    "type": type(ds).__name__, "dim": int(ds.dimensionality),
    "left": ds.domain_left_edge.to("code_length").d.tolist(),
    "width": ds.domain_width.to("code_length").d.tolist(),
    "length_unit": float(ds.length_unit.to("cm")), "mass_unit": float(ds.mass_unit.to("g")),
    "time_unit": float(ds.time_unit.to("s")), "time": float(ds.current_time.to("code_time")),
    "rho_match": bool(np.allclose(np.sort(rho.to("code_mass/code_length**3").d), np.sort(ref), rtol=1e-12)),
    "rho_cgs_max": float(rho.to("g/cm**3").max()),
    "slice_nonzero": float(np.count_nonzero(img) / img.size),
    "proj_nonzero": float(np.count_nonzero(pimg) / pimg.size),
    "row_nonzero": None if row is None else float(np.count_nonzero(row) / row.size),
    "far_row_zero": None if row is None else bool(np.all(img[np.abs(py) > 2 * h.max(), :] == 0)),
}))
'''


def yt_probe(path, mode):
    p = subprocess.run([sys.executable, "-c", YT_PROBE, path, mode, os.path.join(SRC, "examples")],
                       capture_output=True, text=True, timeout=600)
    import json
    try:
        return json.loads(p.stdout.strip().splitlines()[-1])
    except Exception:
        return {"error": (p.stdout + p.stderr)[-800:]}


def xdmf(path, cwd):
    if not XDMF_CHECK:
        return None, "no XDMF checker (install libxdmf-dev and reconfigure)"
    p = subprocess.run([XDMF_CHECK, path], capture_output=True, text=True, cwd=cwd, timeout=120)
    grids = []
    for line in p.stdout.splitlines():
        words = line.split()  # "domain|collection grid NAME time T topology TYPE ..."
        if len(words) > 2 and words[1] == "grid":
            grids.append(dict(zip(words[1::2], words[2::2])))
    return (grids if p.returncode == 0 else None), p.stdout + p.stderr


with tempfile.TemporaryDirectory() as tmp:
    runs = {
        "sod1d": ("sod1d", ["-scene_n", "198", "-ts_max_time", "0.1", "-snapshot_dt", "0.05"], 1,
                  [0.0], [2.0]),
        "sedov2d": ("sedov2d", ["-scene_n", "16", "-ts_max_time", "0.02"], 2, [-0.5, -0.5], [1.0, 1.0]),
        "sod3d": ("sod3d", ["-scene_nl", "12", "-ts_max_time", "0.01"], 3, [0, 0, 0], [2.0, 0.5, 0.5]),
    }
    files = {}
    for key, (scene, args, dim, lo, width) in runs.items():
        folder = os.path.join(tmp, key)
        r = run(scene, *args, folder=folder)
        check(r["rc"] == 0, f"{key} run" + why(r))
        snaps = sorted(f for f in os.listdir(folder) if re.fullmatch(scene + r"_\d{4}\.hdf5", f))
        files[key] = [os.path.join(folder, f) for f in snaps]

    # 1. The SWIFT layout.
    path = files["sod1d"][-1]
    with h5py.File(path, "r") as f:
        h = f["Header"].attrs
        check(h["BoxSize"].shape == (3,) and h["BoxSize"][0] == 2.0, f"Header/BoxSize is a 3-vector ({h['BoxSize']})")
        for name in ["Time", "Redshift", "Scale-factor", "Dimension", "NumFilesPerSnapshot"]:
            check(np.shape(h[name]) == (1,), f"Header/{name} is a 1-element array as SWIFT writes it")
        check(abs(h["Time"][0] - 0.1) < 1e-12, f"Header/Time = {h['Time'][0]}")
        for name, dtype in [("NumPart_ThisFile", np.int64), ("NumPart_Total", np.uint32),
                            ("NumPart_Total_HighWord", np.uint32), ("MassTable", np.float64)]:
            check(h[name].shape == (7,) and h[name].dtype == dtype, f"Header/{name}: 7 x {np.dtype(dtype).name}")
        check(h["NumPart_ThisFile"][0] == 198 and h["NumPart_Total"][0] == 198, "NumPart = 198 gas particles")
        check(h["Code"] == b"SWIFT" and f["Code"].attrs["Code"] == b"sphark", "Header/Code names the format (SWIFT), /Code the program (sphark)")
        u = f["Units"].attrs
        check(sorted(u.keys()) == sorted(["Unit mass in cgs (U_M)", "Unit length in cgs (U_L)", "Unit time in cgs (U_t)",
                                          "Unit current in cgs (U_I)", "Unit temperature in cgs (U_T)"]),
              "Units has exactly SWIFT's five attributes (swiftsimio maps every one)")
        check(all(np.shape(v) == (1,) and v[0] == 1.0 for v in u.values()), "default units: cgs (all 1)")
        check(abs(f["HydroScheme"].attrs["Adiabatic index"][0] - 1.4) < 1e-6, "HydroScheme records gamma = 1.4")
        check(f["Cosmology"].attrs["Cosmological run"][0] == 0 and f["Policy"].attrs["cosmological integration"][0] == 0,
              "Cosmology / Policy: not a cosmological run")
        check(f["RuntimePars"].attrs["PeriodicBoundariesOn"][0] == 1, "RuntimePars/PeriodicBoundariesOn = 1 (periodic tube)")
        g = f["PartType0"]
        check(g["Coordinates"].dtype == np.float64 and g["Coordinates"].shape == (198, 3), "Coordinates N x 3 double")
        check(g["ParticleIDs"].dtype == np.uint64, f"ParticleIDs uint64 ({g['ParticleIDs'].dtype})")
        dims = {"Coordinates": (0, 1, 0), "Velocities": (0, 1, -1), "Masses": (1, 0, 0), "Density": (1, -3, 0),
                "Pressure": (1, -1, -2), "InternalEnergy": (0, 2, -2), "SmoothingLength": (0, 1, 0)}
        for name, (m, l, t) in dims.items():
            a = g[name].attrs
            got = tuple(float(a[k][0]) for k in ["U_M exponent", "U_L exponent", "U_t exponent"])
            check(got == (m, l, t) and "Description" in a and "a-scale exponent" in a
                  and "Conversion factor to CGS (not including cosmological corrections)" in a,
                  f"PartType0/{name} carries SWIFT's unit attributes, M^{m} L^{l} t^{t} (got {got})")
    # The unit system option.
    folder = os.path.join(tmp, "si")
    r = run("sod1d", "-scene_n", "198", "-ts_max_time", "0.01", "-units", "si", folder=folder)
    check(r["rc"] == 0, "-units si" + why(r))
    if r["rc"] == 0:
        with h5py.File(os.path.join(folder, "sod1d_0001.hdf5"), "r") as f:
            u = f["Units"].attrs
            c = f["PartType0/Density"].attrs["Conversion factor to CGS (not including cosmological corrections)"][0]
            check(u["Unit mass in cgs (U_M)"][0] == 1e3 and u["Unit length in cgs (U_L)"][0] == 1e2
                  and u["Unit time in cgs (U_t)"][0] == 1.0, "-units si: 1 kg, 1 m, 1 s")
            check(abs(c - 1e-3) < 1e-15, f"density's conversion factor to cgs in SI units = 1e-3 ({c})")
        p = yt_probe(os.path.join(folder, "sod1d_0001.hdf5"), "sphark")
        check(abs(p.get("length_unit", 0) - 100) < 1e-9 and abs(p.get("mass_unit", 0) - 1e3) < 1e-6,
              f"yt's code units are the run's (1 m, 1 kg): {p.get('length_unit')} cm, {p.get('mass_unit')} g")
    r = run("sod1d", "-scene_n", "198", "-units_length_in_cgs", "-1", folder=os.path.join(tmp, "bad"))
    check(r["rc"] != 0 and "units" in r["log"] and "Segmentation" not in r["log"], "a negative unit is refused with a message")

    # 2. yt: domain, code units, density, pictures.
    for key, (scene, args, dim, lo, width) in runs.items():
        p = yt_probe(files[key][-1], "sphark")
        if "error" in p:
            check(False, f"yt loads {key} with sphark_yt: {p['error']}")
            continue
        check(p["type"] == "SpharkDataset" and p["dim"] == dim, f"yt: {key} is a {dim}-D SpharkDataset ({p['type']}, {p['dim']})")
        check(np.allclose(p["left"][:dim], lo) and np.allclose(p["width"][:dim], width),
              f"yt: {key} domain_left_edge {p['left'][:dim]} and domain_width {p['width'][:dim]} equal the box {lo} + {width}")
        check(p["length_unit"] == 1.0 and p["mass_unit"] == 1.0 and p["time_unit"] == 1.0,
              f"yt: code units are the run's (cgs): {p['length_unit']} cm, {p['mass_unit']} g, {p['time_unit']} s")
        check(p["rho_match"], f"yt: {key} density in code units equals the file's")
        check(p["slice_nonzero"] > 0 and p["proj_nonzero"] > 0,
              f"yt: {key} default slice / projection of density show data ({100 * p['slice_nonzero']:.0f}% / {100 * p['proj_nonzero']:.0f}% of pixels)")
        if dim == 1:
            check(p["row_nonzero"] == 1.0 and p["far_row_zero"],
                  f"yt: 1-D slice is non-zero along the particles' line and zero beyond 2 h of it")
        elif dim >= 2:
            check(p["slice_nonzero"] > 0.99, f"yt: {key} slice covers the box ({100 * p['slice_nonzero']:.1f}%)")
    p = yt_probe(files["sod3d"][-1], "stock")
    check(p.get("type") == "SwiftDataset" and np.allclose(p.get("width", [0]), [2, 0.5, 0.5])
          and p.get("rho_match") and p.get("slice_nonzero", 0) > 0.99,
          f"yt without sphark_yt reads the 3-D box through its SWIFT frontend: {p}")
    r = subprocess.run([sys.executable, os.path.join(SRC, "examples", "plot_yt.py"), files["sedov2d"][-1],
                        os.path.join(tmp, "sedov_yt.png")], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0 and os.path.getsize(os.path.join(tmp, "sedov_yt.png")) > 10000,
          "examples/plot_yt.py draws the 2-D Sedov density" + ("" if r.returncode == 0 else ": " + r.stderr[-400:]))

    # 3. XDMF: every sidecar, from another working directory; the temporal collection.
    for key in runs:
        for path in files[key]:
            grids, log = xdmf(path[:-5] + ".xmf", cwd="/")
            with h5py.File(path, "r") as f:
                n, t = int(f["Header"].attrs["NumPart_ThisFile"][0]), float(f["Header"].attrs["Time"][0])
            ok = grids is not None and len(grids) == 1 and int(grids[0]["elements"]) == n \
                and int(grids[0]["connectivity"]) == n and int(grids[0]["points"]) == n \
                and grids[0]["topology"] == "Polyvertex" and abs(float(grids[0]["time"]) - t) < 1e-14
            check(ok, f"XDMF {os.path.basename(path)[:-5]}.xmf (read from /): Polyvertex, cells = points = {n}, time {t}"
                  + ("" if ok else ": " + log[-400:]))
    grids, log = xdmf(os.path.join(tmp, "sod1d", "sod1d.xmf"), cwd=tmp)
    times = [float(g["time"]) for g in grids] if grids else []
    check(grids is not None and "Temporal" in log and np.allclose(times, [0, 0.05, 0.1])
          and all(int(g["elements"]) == 198 == int(g["points"]) for g in grids),
          f"temporal collection sod1d.xmf lists every snapshot with its time {times}" + ("" if grids else ": " + log[-300:]))

    # 4. Reading: our new files restart a run; an old-layout file (scalar BoxSize with
    # BoxSizeVector, BoxOrigin, scalar Time) still reads.
    r = run("sedov2d", "-scene_n", "16", "-i", files["sedov2d"][-1], "-ts_max_time", "0.03",
            folder=os.path.join(tmp, "restart"))
    check(r["rc"] == 0 and "t = 0.02 " in r["log"], "a run restarts from a new snapshot at its time" + why(r))
    old = os.path.join(tmp, "old.hdf5")
    n2 = 24
    grid = np.zeros((n2 * n2, 3))
    grid[:, :2] = (np.indices((n2, n2)).reshape(2, -1).T + 0.5) / n2 - 0.5
    with h5py.File(old, "w") as f:
        h = f.create_group("Header")
        h.attrs["BoxSize"] = 1.0
        h.attrs["BoxSizeVector"] = np.array([1.0, 1.0, 0.0])
        h.attrs["BoxOrigin"] = np.array([-0.5, -0.5, 0.0])
        h.attrs["Periodic"] = np.array([1, 1, 0], dtype=np.int32)
        h.attrs["Time"] = 0.0
        h.attrs["Dimension"] = 2
        h.attrs["NumPart_ThisFile"] = np.array([n2 * n2, 0, 0, 0, 0, 0], dtype=np.uint32)
        g = f.create_group("PartType0")
        g["Coordinates"] = grid
        g["Masses"] = np.full(n2 * n2, 1.0 / n2**2)
        g["ParticleIDs"] = np.arange(1, n2 * n2 + 1, dtype=np.int64)
    p = subprocess.run([EXE, "density", "-i", old, "-o", os.path.join(tmp, "old_rho.hdf5")],
                       capture_output=True, text=True, timeout=300)
    ok = p.returncode == 0
    if ok:
        with h5py.File(os.path.join(tmp, "old_rho.hdf5"), "r") as f:
            rho = f["PartType0/Density"][:]
            ok = np.all(np.abs(rho - 1) < 0.02) and np.allclose(f["Header"].attrs["BoxOrigin"][:2], [-0.5, -0.5])
    check(ok, "an older sphark file (scalar BoxSize + BoxSizeVector, BoxOrigin) reads: periodic lattice density 1"
          + ("" if p.returncode == 0 else ": " + p.stderr[-300:]))

checks.finish()
