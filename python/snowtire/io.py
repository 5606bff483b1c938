"""Writers.  Each format has one job:

* :class:`HistoryWriter` — an HDF5 time series of scalar histories, a ``unit``
  attribute on every dataset and the run config as a JSON attribute; appended
  and flushed as the run goes, so a crash loses nothing already written.
* :class:`ParticleSeriesWriter` — one VTU file per frame (meshio) plus a
  ParaView ``.pvd`` index rewritten atomically after every frame: particles
  move every step, so points are written per frame (ARCHITECTURE.md traps).
"""
from __future__ import annotations

import os
from pathlib import Path

import h5py
import meshio
import numpy as np

#: particle fields written by default: attribute of SnowView -> (VTU name, unit)
PARTICLE_FIELDS = {
    "velocities": ("velocity", "m/s"),
    "stress": ("stress", "Pa"),
    "density": ("density", "kg/m^3"),
    "plastic_strain": ("plastic_strain", "-"),
    "smoothing_length": ("smoothing_length", "m"),
    "id": ("id", "-"),
}


class ParticleSeriesWriter:
    """Particle fields as a ParaView time series: <dir>/<prefix>_NNNNN.vtu + <prefix>.pvd.

    Field names carry their unit ("velocity[m/s]"); stress is Voigt
    xx,yy,zz,xy,yz,zx, tension positive.
    """

    def __init__(self, directory, prefix: str = "snow", fields=None, body: str = "snow"):
        self.body = body
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.prefix = prefix
        self.fields = dict(PARTICLE_FIELDS if fields is None else fields)
        self.frames: list[tuple[float, str]] = []

    @property
    def pvd_path(self) -> Path:
        return self.directory / f"{self.prefix}.pvd"

    def write(self, sim) -> Path:
        """Write one frame of the SPH body ``self.body`` of ``sim``; returns its path."""
        snow = sim.bodies[self.body].view
        pts = np.array(snow.positions)
        point_data = {}
        for attr, (name, unit) in self.fields.items():
            arr = np.array(getattr(snow, attr))
            if arr.dtype.kind in "iu":
                arr = arr.astype(np.int64)
            point_data[f"{name}[{unit}]"] = arr
        point_data["pressure[Pa]"] = snow.pressure()
        cells = [("vertex", np.arange(pts.shape[0]).reshape(-1, 1))]
        fname = f"{self.prefix}_{len(self.frames):05d}.vtu"
        meshio.write(self.directory / fname, meshio.Mesh(pts, cells, point_data=point_data))
        self.frames.append((sim.time, fname))
        self._write_pvd()
        return self.directory / fname

    def _write_pvd(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <!-- timestep unit: s -->", "  <Collection>"]
        lines += [f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{f}"/>'
                  for t, f in self.frames]
        lines += ["  </Collection>", "</VTKFile>", ""]
        tmp = self.pvd_path.with_suffix(".pvd.tmp")
        tmp.write_text("\n".join(lines))
        os.replace(tmp, self.pvd_path)


class MeshSeriesWriter:
    """An FE body's contact surface as a ParaView time series:
    <dir>/<prefix>_NNNNN.vtu (quads, current positions) + <prefix>.pvd, with
    point data displacement[m] and velocity[m/s]."""

    def __init__(self, directory, handle, prefix: str | None = None):
        self.handle = handle
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.prefix = prefix or handle.name
        self.frames: list[tuple[float, str]] = []
        faces = np.asarray(handle.surface, dtype=np.int64)
        self.nodes, inv = np.unique(faces.ravel(), return_inverse=True)
        self.quads = inv.reshape(-1, 4)

    pvd_path = ParticleSeriesWriter.pvd_path
    _write_pvd = ParticleSeriesWriter._write_pvd

    def write(self, sim) -> Path:
        """Write one frame; returns its path."""
        c = self.handle.core
        x = np.asarray(c.x)[self.nodes]
        point_data = {"displacement[m]": x - np.asarray(c.x0)[self.nodes],
                      "velocity[m/s]": np.array(np.asarray(c.v)[self.nodes])}
        fname = f"{self.prefix}_{len(self.frames):05d}.vtu"
        meshio.write(self.directory / fname,
                     meshio.Mesh(np.array(x), [("quad", self.quads)], point_data=point_data))
        self.frames.append((sim.time, fname))
        self._write_pvd()
        return self.directory / fname


class HistoryWriter:
    """Append the simulation's histories to an HDF5 file as the run goes.

    Layout: /history/<series> (1D, resizable, attr ``unit``); root attrs
    ``config`` (JSON of the run, rewritten on every write) and ``units_note``.
    Series that appear later (a wall added after the writer) are created when
    first seen; their earlier records are NaN.  Every write opens, appends,
    flushes and closes the file, so a crash loses nothing already written.
    """

    def __init__(self, path, sim):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._n_written = 0
        with h5py.File(self.path, "w") as f:
            f.attrs["config"] = sim.config_json()
            f.attrs["units_note"] = "SI units; stresses tension-positive"
            f.create_group("history")

    def write(self, sim) -> None:
        """Append the records not yet written."""
        n = len(sim.history["time"])
        if n <= self._n_written:
            return
        with h5py.File(self.path, "a") as f:
            g = f["history"]
            for name, values in sim.history.items():
                if name not in g:
                    d = g.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8",
                                         chunks=(256,))
                    d.attrs["unit"] = sim.history_units.get(name, "")
                    start = 0
                else:
                    d = g[name]
                    start = self._n_written
                d.resize((n,))
                d[start:n] = np.asarray(values[start:n], dtype=float)
            f.attrs["config"] = sim.config_json()
            f.flush()
        self._n_written = n


def read_history(path) -> tuple[dict[str, np.ndarray], dict[str, str], dict]:
    """Read an HDF5 history: (arrays, units, config)."""
    import json
    with h5py.File(path, "r") as f:
        g = f["history"]
        arrays = {k: g[k][()] for k in g}
        units = {k: g[k].attrs["unit"] for k in g}
        cfg = json.loads(f.attrs["config"])
    return arrays, units, cfg
