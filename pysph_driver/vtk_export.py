"""``pysph-driver export-vtk RUN DIR``: the particle snapshots of a run as VTK files for ParaView.

One VTK XML unstructured-grid file (``.vtu``) per snapshot, each particle a vertex cell,
and a ParaView collection (``.pvd``) that lists every file with its time, so ParaView
opens the whole run as one time series (File > Open ``DIR/particles.pvd``).

Files are written with `meshio <https://github.com/nschloe/meshio>`_ (maintained, pure
Python over numpy, and it reads its own ``.vtu`` files back, which the tests use).  The
``.pvd`` collection is a few lines of XML that meshio does not write, so it is written here.

What each ``.vtu`` holds (point data; every field that the snapshot has):

==============  ======================================================================
``velocity``    vector (u, 0, w) [m/s]
``pressure``    p [Pa]
``density``     rho [kg/m^3]
``kind``        0 fluid, 1 fixed boundary, 2 moving boundary (paddle, gate), -1 dropped
``mass``        [kg/m] (from the masses stored once per run in run.h5)
``id``          particle id (only if listed in ``output.fields``)
``index``       original particle index (only when ``output.snapshot_window`` is set: the
                snapshot then holds the particles inside the window, so the number of
                points changes from file to file and ``index`` ties them together)
==============  ======================================================================

Points are (x, 0, z): the flume's vertical z stays vertical in ParaView (look along -y,
e.g. the "-Y" camera button).  The snapshot times are in the ``.pvd``.
"""
from __future__ import annotations

import logging
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .errors import FlumeError, InputError

log = logging.getLogger(__name__)

#: snapshot dataset -> (point-data name, dtype)
SCALARS = {"p": ("pressure", np.float64), "rho": ("density", np.float64),
           "kind": ("kind", np.int32), "mass": ("mass", np.float64), "id": ("id", np.int32),
           "index": ("index", np.int32)}


def _meshio():
    try:
        import meshio
    except ImportError:
        raise FlumeError("pysph-driver export-vtk needs meshio: pip install meshio") from None
    return meshio


def snapshot_mesh(snap: dict):
    """A :class:`meshio.Mesh` of one snapshot (dict of arrays as :meth:`RunFile.snapshot`
    returns): points (x, 0, z), vertex cells, point data as in the module docstring."""
    meshio = _meshio()
    if "x" not in snap or "z" not in snap:
        raise InputError("the snapshot has no particle positions (x, z): add them to output.fields")
    x = np.asarray(snap["x"], np.float64)
    z = np.asarray(snap["z"], np.float64)
    n = x.size
    points = np.column_stack([x, np.zeros(n), z])
    data: dict[str, np.ndarray] = {}
    if "u" in snap or "w" in snap:
        u = np.asarray(snap.get("u", np.zeros(n)), np.float64)
        w = np.asarray(snap.get("w", np.zeros(n)), np.float64)
        data["velocity"] = np.column_stack([u, np.zeros(n), w])
    for key, (name, dtype) in SCALARS.items():
        if key in snap:
            data[name] = np.asarray(snap[key]).astype(dtype)
    # meshio cannot write a vertex block of length 0: an empty window gives an empty piece
    cells = [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))] if n else []
    return meshio.Mesh(points, cells, point_data=data)


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> Path:
    """A ParaView collection file listing (time, relative file name) entries."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, name in entries:
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines))
    return path


def export_vtk(run_path: str | Path, out_dir: str | Path, prefix: str = "particles",
               every: int = 1, binary: bool = True) -> tuple[list[Path], Path]:
    """Write ``DIR/PREFIX_NNNNN.vtu`` for every ``every``-th snapshot of a run and
    ``DIR/PREFIX.pvd``; returns (the .vtu paths, the .pvd path)."""
    meshio = _meshio()
    from .output import RunFile, open_run
    run_path = open_run(run_path)
    if every < 1:
        raise InputError(f"--every must be >= 1, got {every}", "command line")
    if not prefix or any(c in prefix for c in "/\\"):
        raise InputError(f"bad file prefix {prefix!r}", "command line")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", str(out))
    with RunFile(run_path) as rf:
        times = rf.snapshot_times()
        if times.size == 0:
            raise InputError("the run holds no snapshots", str(run_path))
        out.mkdir(parents=True, exist_ok=True)
        written: list[Path] = []
        entries: list[tuple[float, str]] = []
        for i in range(0, times.size, every):
            snap = rf.snapshot(i)
            t = float(snap.pop("time"))
            mesh = snapshot_mesh(snap)
            path = out / f"{prefix}_{i:05d}.vtu"
            meshio.write(path, mesh, file_format="vtu", binary=binary)
            written.append(path)
            entries.append((t, path.name))
    pvd = write_pvd(out / f"{prefix}.pvd", entries)
    log.info("%d snapshot(s) written to %s; open %s in ParaView", len(written), out, pvd)
    return written, pvd
