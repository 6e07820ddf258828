#!/usr/bin/python3
"""`sphark density` end to end: the snapshot layout, reading it back (ours, GADGET- and
SWIFT-style files), yt opening the output, and every kind of bad input failing cleanly.

Usage: script_density_io.py SPHARK_EXE SOURCE_DIR
"""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from sphark_testing import Checks

EXE = sys.argv[1]
checks = Checks()
check = checks.check


def run(*args):
    p = subprocess.run([EXE, "density", *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout + p.stderr


def write_gadget(path, pos, mass=None, masstable=0.0, boxsize=1.0, dim=3, periodic=None,
                 extra=None, header=True, gas=True):
    with h5py.File(path, "w") as f:
        if header:
            h = f.create_group("Header")
            h.attrs["BoxSize"] = boxsize
            h.attrs["NumPart_ThisFile"] = np.array([len(pos), 0, 0, 0, 0, 0], dtype=np.uint32)
            h.attrs["NumPart_Total"] = np.array([len(pos), 0, 0, 0, 0, 0], dtype=np.uint32)
            h.attrs["MassTable"] = np.array([masstable, 0, 0, 0, 0, 0], dtype=np.float64)
            h.attrs["Time"] = 0.0
            h.attrs["NumFilesPerSnapshot"] = 1
            h.attrs["Dimension"] = dim
            if periodic is not None:
                h.attrs["Periodic"] = np.array(periodic, dtype=np.int32)
        if gas:
            g = f.create_group("PartType0")
            g["Coordinates"] = pos
            if mass is not None:
                g["Masses"] = mass
            g["ParticleIDs"] = np.arange(1, len(pos) + 1, dtype=np.uint64)
            for k, v in (extra or {}).items():
                g[k] = v


def no_output_left(folder, name):
    left = [f for f in os.listdir(folder) if f.startswith(name)]
    return left == []


with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "lattice.hdf5")
    rc, log = run("-ic", "lattice", "-ic_n", "4096", "-o", out)
    check(rc == 0, f"lattice run succeeds (rc={rc})")
    with h5py.File(out, "r") as f:
        h = f["Header"].attrs
        for name in ["BoxSize", "NumPart_ThisFile", "NumPart_Total", "MassTable", "Time",
                     "NumFilesPerSnapshot", "Dimension"]:
            check(name in h, f"Header has {name}")
        check(h["NumPart_ThisFile"][0] == 4096 and h["NumPart_Total"][0] == 4096, "NumPart = 4096")
        check(h["NumFilesPerSnapshot"] == 1 and h["Dimension"] == 3, "NumFilesPerSnapshot 1, Dimension 3")
        g = f["PartType0"]
        check(g["Coordinates"].shape == (4096, 3), "Coordinates is N x 3")
        for name in ["Masses", "ParticleIDs", "SmoothingLength", "Density", "Density_cubic",
                     "Density_tophat"]:
            check(name in g and g[name].shape == (4096,), f"PartType0/{name} has N values")
        check(np.array_equal(g["Density"][:], g["Density_cubic"][:]), "Density is the main (first) kernel's")
        rho = g["Density_cubic"][:]
        check(np.all(np.abs(rho - 1) < 0.01), f"lattice cubic density within 1% of 1 (max dev {np.abs(rho-1).max():.2e})")
        ref = rho.copy()
    check(no_output_left(tmp, "lattice.hdf5.tmp"), "no temporary file left after success")

    # yt opens the output through its SWIFT frontend (Header/Code "SWIFT", the Units group).
    try:
        import yt

        yt.set_log_level(40)
        ds = yt.load(out)
        check(type(ds).__name__ == "SwiftDataset", f"yt sees a SwiftDataset ({type(ds).__name__})")
        check(float(ds.length_unit.to("cm")) == 1.0 and float(ds.mass_unit.to("g")) == 1.0,
              f"yt's code units are the file's (cgs): {ds.length_unit}, {ds.mass_unit}")
        ad = ds.all_data()
        m = ad["PartType0", "Mass"].to("code_mass").d  # the SWIFT frontend names Masses "Mass"
        check(len(m) == 4096 and abs(m.sum() - 1.0) < 1e-9, f"yt reads 4096 PartType0 masses summing to 1 ({m.sum():.12f})")
        dens_yt = np.sort(ad["PartType0", "Density"].to("code_mass/code_length**3").d)
        check(np.allclose(dens_yt, np.sort(ref), rtol=1e-9, atol=0), "yt's Density equals the file's values")
    except ImportError:
        check(False, "python3-yt is installed")

    # Reading our own output back gives the same density.
    out2 = os.path.join(tmp, "again.hdf5")
    rc, log = run("-i", out, "-o", out2)
    check(rc == 0, f"reading our own snapshot back works (rc={rc}) {log[-300:] if rc else ''}")
    if rc == 0:
        with h5py.File(out2, "r") as f:
            check(np.array_equal(f["PartType0/Density_cubic"][:], ref), "read-back density identical")

    # A GADGET-style file: masses from MassTable, scalar BoxSize, no Periodic attribute.
    n1 = 16
    grid = (np.indices((n1, n1, n1)).reshape(3, -1).T + 0.5) / n1 * 2.0
    gfile = os.path.join(tmp, "gadget_ic.hdf5")
    write_gadget(gfile, grid, masstable=8.0 / len(grid), boxsize=2.0)
    rc, log = run("-i", gfile, "-o", os.path.join(tmp, "g.hdf5"))
    check(rc == 0, "a GADGET-style file (MassTable, scalar BoxSize) loads")
    if rc == 0:
        with h5py.File(os.path.join(tmp, "g.hdf5"), "r") as f:
            r = f["PartType0/Density"][:]
            check(np.all(np.abs(r - 1) < 0.01), "GADGET-style lattice of density 1 gives 1 within 1%")

    # A SWIFT-style file: BoxSize a 3-vector, 2-D.
    n2 = 40
    grid2 = np.zeros((n2 * n2, 3))
    grid2[:, :2] = (np.indices((n2, n2)).reshape(2, -1).T + 0.5) / n2
    sfile = os.path.join(tmp, "swift_ic.hdf5")
    write_gadget(sfile, grid2, mass=np.full(n2 * n2, 1.0 / n2**2), boxsize=np.array([1.0, 1.0, 0.0]), dim=2)
    rc, log = run("-i", sfile, "-o", os.path.join(tmp, "s.hdf5"))
    check(rc == 0, f"a SWIFT-style 2-D file (BoxSize vector) loads {log[-300:] if rc else ''}")
    if rc == 0:
        with h5py.File(os.path.join(tmp, "s.hdf5"), "r") as f:
            check(f["Header"].attrs["Dimension"] == 2, "2-D output says Dimension 2")
            r = f["PartType0/Density"][:]
            check(np.all(np.abs(r - 1) < 0.02), f"2-D lattice density near 1 (max dev {np.abs(r-1).max():.3e})")

    # Bad input: each must fail with a message naming the problem and leave no output.
    pos = np.random.default_rng(1).random((200, 3))
    m = np.full(200, 1 / 200)
    cases = []

    def bad_file(name, **kw):
        path = os.path.join(tmp, name + ".hdf5")
        write_gadget(path, **kw)
        return path

    cases.append(("missing file", ["-i", os.path.join(tmp, "nope.hdf5")], "does not exist"))
    txt = os.path.join(tmp, "text.hdf5")
    with open(txt, "w") as f:
        f.write("not hdf5\n")
    cases.append(("not an HDF5 file", ["-i", txt], "not an HDF5 file"))
    cases.append(("no PartType0", ["-i", bad_file("nogas", pos=pos, mass=m, gas=False)], "PartType0"))
    cases.append(("Coordinates N x 2 in 3-D", ["-i", bad_file("shape", pos=pos[:, :2], mass=m)], "shape"))
    cases.append(("Masses of wrong length", ["-i", bad_file("mlen", pos=pos, mass=m[:150])], "Masses"))
    nanpos = pos.copy()
    nanpos[17, 1] = np.nan
    cases.append(("NaN coordinate", ["-i", bad_file("nan", pos=nanpos, mass=m)], "non-finite"))
    zm = m.copy()
    zm[5] = 0
    cases.append(("zero mass", ["-i", bad_file("zero", pos=pos, mass=zm)], "mass"))
    nm = m.copy()
    nm[9] = -1
    cases.append(("negative mass", ["-i", bad_file("neg", pos=pos, mass=nm)], "mass"))
    cases.append(("no masses at all", ["-i", bad_file("nomass", pos=pos)], "Masses"))
    cases.append(("fewer particles than k", ["-i", bad_file("few", pos=pos[:20], mass=m[:20])], "only 20 particles"))
    cases.append(("unknown kernel", ["-ic", "uniform", "-ic_n", "500", "-density_kernels", "cubic,bogus"], "Unknown kernel"))
    cases.append(("unknown -sph_kernel", ["-ic", "uniform", "-ic_n", "500", "-sph_kernel", "bogus"], "Unknown kernel"))
    cases.append(("k < 2", ["-ic", "uniform", "-ic_n", "500", "-density_knn", "1"], "at least 2"))
    cases.append(("misspelled option", ["-ic", "uniform", "-ic_n", "500", "-density_kn", "8"], "density_kn"))
    cases.append(("unknown -ic", ["-ic", "bogus"], "bogus"))
    cases.append(("Plummer not 3-D", ["-ic", "plummer", "-ic_dim", "2"], "3-D"))
    for what, args, needle in cases:
        target = os.path.join(tmp, "bad_out.hdf5")
        rc, log = run(*args, "-o", target)
        ok = rc != 0 and needle.lower() in log.lower() and "Segmentation" not in log
        check(ok and no_output_left(tmp, "bad_out"), f"bad input: {what} -> exit {rc}, says '{needle}'"
              + ("" if ok else f"\n      output was: {log.strip()[:400]}"))
    # Unwritable / missing output folder.
    rc, log = run("-ic", "uniform", "-ic_n", "500", "-o", os.path.join(tmp, "no_such_dir", "x.hdf5"))
    check(rc != 0 and "does not exist" in log, "missing output folder -> clear error")
    if os.getuid() != 0:
        ro = os.path.join(tmp, "ro")
        os.mkdir(ro, 0o500)
        rc, log = run("-ic", "uniform", "-ic_n", "500", "-o", os.path.join(ro, "x.hdf5"))
        check(rc != 0 and "not writable" in log, "unwritable output folder -> clear error")
    # An existing output is not damaged by a failed run.
    keep = os.path.join(tmp, "keep.hdf5")
    with open(keep, "wb") as f:
        f.write(b"precious")
    rc, log = run("-ic", "uniform", "-ic_n", "500", "-density_knn", "1", "-o", keep)
    check(rc != 0 and open(keep, "rb").read() == b"precious", "a failed run leaves an existing output untouched")
    # -help lists every option and the kernel names, and does not run.
    rc, log = run("-help")
    check(rc == 0 and all(o in log for o in ["-density_knn", "-density_kernels", "-ic_n", "-ic_dim",
                                              "-ic_seed", "-i ", "-o ", "wendland4", "gaussian"]),
          "-help lists the options and kernel names")

checks.finish()
