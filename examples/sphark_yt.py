"""yt support for sphark snapshots: `import sphark_yt` before `yt.load(...)`.

sphark writes SWIFT's snapshot layout (Header/Code "SWIFT", a Units group, ...), so yt's SWIFT
frontend reads the units, the box size and the fields. Two things yt 4.1's SWIFT frontend
cannot take from a SWIFT file: a box whose lower corner is not at the origin (it puts the domain
at [0, BoxSize]), and a 1-D or 2-D run (its particle index needs three periodicity flags and
fails on Dimension 1 or 2). Importing this module registers `SpharkDataset`, a subclass of yt's
`SwiftDataset` that yt.load then picks for files whose /Code/Code is "sphark": it takes the domain
from Header/BoxOrigin and BoxSize (the unused axes of a 1-D or 2-D box are centred on the
particles' plane) and the periodicity per axis from Header/Periodic. Everything else (units,
fields, smoothing lengths, SPH slices and projections) is yt's SWIFT frontend.

    import sys; sys.path.insert(0, "examples")
    import sphark_yt, yt
    ds = yt.load("out/sedov2d_0001.hdf5")
    yt.SlicePlot(ds, "z", ("gas", "density")).save("sedov2d_density.png")
"""
import numpy as np
from yt.frontends.swift.data_structures import SwiftDataset
from yt.utilities.on_demand_imports import _h5py as h5py


def _text(value):
    return value.decode("utf-8") if isinstance(value, (bytes, np.bytes_)) else str(value)


class SpharkDataset(SwiftDataset):
    """A sphark snapshot: yt's SWIFT dataset with the box's origin and per-axis periodicity."""

    @classmethod
    def _is_valid(cls, filename, *args, **kwargs):
        try:
            with h5py.File(filename, mode="r") as f:
                return (_text(f["Code"].attrs["Code"]) == "sphark" and "Units" in f
                        and "BoxOrigin" in f["Header"].attrs)
        except Exception:
            return False

    def _parse_parameter_file(self):
        super()._parse_parameter_file()
        header = self.parameters["header"]
        dim = int(np.ravel(header["Dimension"])[0])
        size = np.asarray(header["BoxSize"], dtype="float64").ravel()
        origin = np.asarray(header["BoxOrigin"], dtype="float64").ravel()
        periodic = np.ravel(header.get("Periodic", np.zeros(3)))
        self.dimensionality = dim
        self.domain_left_edge = origin.copy()
        self.domain_right_edge = origin + size
        self._periodicity = tuple(bool(periodic[k]) if k < dim else False for k in range(3))
        self.current_time = float(np.ravel(header["Time"])[0])
