#!/usr/bin/python3
"""Draw a sphark snapshot with yt: a slice (or projection) of the gas density.

Usage: plot_yt.py SNAPSHOT.hdf5 OUT.png [--projection] [--field NAME] [--axis x|y|z]

yt reads sphark's snapshots through its SWIFT frontend; `sphark_yt` (beside this script) adds the
box origin and 1-D/2-D runs (see its docstring). Prints the domain, the units and the field's
range, and exits non-zero if the picture is empty (no pixel where the particles are).
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sphark_yt  # noqa: E402,F401  (registers SpharkDataset with yt)
import yt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("png")
    ap.add_argument("--projection", action="store_true", help="column density instead of a slice")
    ap.add_argument("--field", default="density", help="gas field (default density)")
    ap.add_argument("--axis", default="z", help="axis normal to the picture (default z)")
    a = ap.parse_args()
    yt.set_log_level(40)
    ds = yt.load(a.snapshot)
    field = ("gas", a.field)
    print(f"{a.snapshot}: {type(ds).__name__}, {ds.dimensionality}-D, t = {float(ds.current_time):g} "
          f"code_time, domain {ds.domain_left_edge.d} + {ds.domain_width.d} code_length, "
          f"1 code_length = {ds.length_unit}, 1 code_mass = {ds.mass_unit}")
    values = ds.all_data()[field]
    print(f"{a.field}: {float(values.min()):.6g} .. {float(values.max()):.6g} {values.units}")
    plot = (yt.ProjectionPlot if a.projection else yt.SlicePlot)(ds, a.axis, field)
    plot.save(a.png)
    image = np.asarray(plot.frb[field])
    covered = np.count_nonzero(np.isfinite(image) & (image != 0)) / image.size
    print(f"wrote {a.png}: {100 * covered:.1f}% of the pixels show the field")
    if covered == 0:
        print("the picture is empty", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
