"""Run output: one HDF5 file per run (``DIR/run.h5``), the resolved case (``DIR/case.toml``),
optional SPHysics-format files, and CSV export.

HDF5 layout::

    /                       attrs: case (JSON), case_toml, version, dp, h, n_particles, ...
    /snapshots/NNNNN/       x z u w rho p kind (original particle order), attr time
    /gauges/time (nt)  /gauges/x (ng)  /gauges/eta (ng, nt)
    /paddle/time x u u_target eta_target eta_measured eta_reflected   (nt each)
    /force/time (nt)  /force/fx, fz, fx_mean, fx_max (nf, nt)   N/m, attr names
                            (fx, fz at the sample time; fx_mean, fx_max over the steps
                            since the previous sample)
    /pressure/time (nt)  /pressure/points (np, 2)  /pressure/p (np, nt)
    /overtopping/time (nt)  /overtopping/x, z_crest (no)
    /overtopping/discharge, volume, volume_beyond (no, nt)   m^2/s, m^2, m^2
    /monitors/time (nt)  /monitors/inside_solids, fluid_volume, mean_level, paddle_drift (nt)
                            particles, m^2, m, m
    /run/                   attrs: status, message, steps, wall_time, dropped, inside_solids_max ...

Time series are appended and the file is flushed at every snapshot, so a run that is
killed leaves a readable file with every record up to the last flush.
"""
from __future__ import annotations

import csv
import json
import logging
import re
import sys
from pathlib import Path

import numpy as np

from .case import Case, to_dict, to_toml
from .errors import InputError, OutputError
from .probes import FORCE_FIELDS, MONITOR_FIELDS, MONITOR_UNITS, PADDLE_FIELDS, ProbeSampler
from .provenance import code_version, cpu_model

log = logging.getLogger(__name__)


_E_WIDTH = 16          # SPHysics writes PART files in Fortran's E16.8
_E_DIGITS = 8


def _fortran_e_bytes(v: np.ndarray) -> np.ndarray:
    """Fortran E16.8 of every value of v (0.ddddddddE+xx, right-aligned in 16 characters),
    as an (n, 16) array of ASCII codes built with whole-column arithmetic: a snapshot's PART
    file has 7 values per particle, and formatted one by one they cost more than the time
    steps between two snapshots of a small deck.  Non-finite values read NaN; exponents
    beyond two digits are formatted one by one."""
    v = np.asarray(v, dtype=float).ravel()
    out = np.full((v.size, _E_WIDTH), ord(" "), dtype=np.uint8)
    finite = np.isfinite(v)
    a = np.where(finite, np.abs(v), 0.0)
    nz = a != 0.0
    with np.errstate(divide="ignore"):
        exp = np.where(nz, np.floor(np.log10(np.where(nz, a, 1.0))) + 1, 0).astype(np.int64)
    mant = np.where(nz, a / 10.0 ** exp, 0.0)
    over = nz & (np.round(mant, _E_DIGITS) >= 1.0)      # 0.999999999 rounds up to 0.1E+1
    mant = np.where(over, mant / 10.0, mant)
    exp = exp + over
    dig = np.rint(mant * 10 ** _E_DIGITS).astype(np.int64)
    w = _E_WIDTH
    for k in range(_E_DIGITS):                               # the mantissa's digits
        out[:, w - 4 - _E_DIGITS + k] = ord("0") + (dig // 10 ** (_E_DIGITS - 1 - k)) % 10
    out[:, w - 6 - _E_DIGITS] = ord("0")
    out[:, w - 5 - _E_DIGITS] = ord(".")
    out[:, w - 4] = ord("E")
    out[:, w - 3] = np.where(exp >= 0, ord("+"), ord("-"))
    ae = np.abs(exp)
    out[:, w - 2] = ord("0") + (ae // 10) % 10
    out[:, w - 1] = ord("0") + ae % 10
    out[:, w - 7 - _E_DIGITS] = np.where(finite & (v < 0) & (dig > 0), ord("-"), ord(" "))
    out[~finite] = np.frombuffer(f"{'NaN':>{w}}".encode(), dtype=np.uint8)
    for i in np.flatnonzero(finite & (ae > 99)):           # three-digit exponents
        e = int(exp[i])
        text = f"{'-' if v[i] < 0 else ''}0.{int(dig[i]):0{_E_DIGITS}d}E{e:+03d}"
        out[i] = np.frombuffer(text.rjust(w)[-w:].encode(), dtype=np.uint8)
    return out


# the units of every dataset of run.h5 (its "units" attribute), by name within its group
UNITS = {"time": "s", "x": "m", "z": "m", "u": "m/s", "w": "m/s", "rho": "kg/m^3", "p": "Pa", "mass": "kg/m",
         "kind": "0 fluid, 1 fixed boundary, 2 moving boundary, -1 inactive", "id": "index",
         "index": "particle index (0-based, the generated order)", "eta": "m", "u_target": "m/s",
         "eta_target": "m", "eta_measured": "m", "eta_reflected": "m", "points": "m", "z_crest": "m",
         "group": "boundary group"}
PADDLE_UNITS = {"x": "m (displacement from rest)"}


def _set_units(group, overrides: dict | None = None) -> None:
    """The units attribute of every dataset of an HDF5 group that lacks one."""
    for name, ds in group.items():
        if hasattr(ds, "shape") and "units" not in ds.attrs:
            unit = (overrides or {}).get(name, UNITS.get(name))
            if unit is not None:
                ds.attrs["units"] = unit


# what the flume writes into a run directory: its records, case, checkpoints (the rolling one
# and those kept at output.checkpoint_at times, checkpoint_t<T>.npz), lock and SPHysics files,
# and the folders its own commands fill with figures and tables (analyse --figures, export-csv,
# export-vtk, animate)
RUN_FILES = re.compile(r"^(run\.h5|case\.toml|checkpoint(_t[0-9.eE+-]+)?\.npz(\.tmp)?|run\.lock|IPART|EPART|DT|PART_\d{4})$")
LOCK_NAME = "run.lock"


class RunLock:
    """An exclusive lock on a run directory (DIR/run.lock, flock): one run writes into a
    directory at a time.  Held until released or the process ends (the system drops it
    then, so a killed run leaves no stale lock)."""

    def __init__(self, out_dir: Path):
        import fcntl
        import os
        self.path = Path(out_dir) / LOCK_NAME
        self.created = not self.path.exists()
        self._fh = open(self.path, "a+")
        try:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._fh.seek(0)
            who = self._fh.read().strip()
            self._fh.close()
            raise InputError(f"another run is writing into this directory{f' (process {who})' if who else ''}",
                             str(out_dir)) from None
        self._fh.seek(0)
        self._fh.truncate()
        self._fh.write(f"{os.getpid()}\n")
        self._fh.flush()

    def release(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def abandon(self) -> None:
        """Release, and remove the lock file if this lock made it (nothing written)."""
        self.release()
        if self.created:
            self.path.unlink(missing_ok=True)


def empty_locked_directory(out_dir: Path, lock: RunLock | None = None) -> RunLock:
    """Lock out_dir (unless the caller holds its lock already) and remove everything in it but
    the lock file; returns the lock, for the run that writes there next.  A run that replaces a
    directory keeps it locked throughout, so that no other run can take it between the removal
    and the new run's start (removing the lock file would let one lock a new file of the same
    name while this one writes, both into one run.h5)."""
    import shutil
    lock = lock if lock is not None else RunLock(out_dir)
    for entry in Path(out_dir).iterdir():
        if entry == lock.path:
            continue
        shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()
    return lock


PRODUCT_SUFFIXES = {".png", ".csv", ".gif", ".mp4", ".vtu", ".vtk", ".pvd"}


def foreign_entries(out_dir: Path) -> list[str]:
    """What in out_dir the flume did not write (empty: a run directory of the flume's own,
    which --overwrite may replace).  A run directory holds run.h5 or case.toml; besides its
    files it may hold folders of figures and tables the flume's commands wrote."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        return [out_dir.name]
    entries = sorted(p for p in out_dir.iterdir() if p.name != LOCK_NAME)
    if not any(p.name in ("run.h5", "case.toml") for p in entries):
        return [p.name for p in entries]        # a lock alone: a run emptied its directory and ended
    foreign = []
    for p in entries:
        if p.is_file() and RUN_FILES.match(p.name):
            continue
        if p.is_dir() and not p.is_symlink() and all(
                f.is_file() and f.suffix.lower() in PRODUCT_SUFFIXES for f in p.rglob("*") if not f.is_dir()):
            continue
        foreign.append(p.name)
    return foreign


def write_part_file(path: Path, snap: dict[str, np.ndarray]) -> None:
    """SPHysics PART/IPART/EPART: one particle a line, boundary particles first,
    7 columns E16.8: x z u w rho p mass."""
    kind = snap["kind"]
    order = np.concatenate([np.flatnonzero(kind != 0), np.flatnonzero(kind == 0)])
    fields = ("x", "z", "u", "w", "rho", "p", "mass")
    lines = np.empty((order.size, len(fields) * _E_WIDTH + 1), dtype=np.uint8)
    for k, name in enumerate(fields):
        lines[:, k * _E_WIDTH:(k + 1) * _E_WIDTH] = _fortran_e_bytes(snap[name][order])
    lines[:, -1] = ord("\n")
    with open(path, "wb") as fh:
        fh.write(lines.tobytes())


def read_part_file(path: Path) -> np.ndarray:
    """Read a PART/IPART file (plain or .gz): array (n, 7) of x z u w rho p mass."""
    import gzip
    path = Path(path)
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt") as fh:
        rows = []
        for line in fh:
            line = line.rstrip("\n")
            if not line.strip():
                continue
            # fixed-width E16.8 fields (values may touch each other)
            if len(line) >= 7 * 16 and " " not in line[1:16].strip():
                rows.append([float(line[16 * k:16 * (k + 1)]) for k in range(7)])
            else:
                rows.append([float(v) for v in line.split()[:7]])
    return np.array(rows, float).reshape(-1, 7)


class _h5_write:
    """Writes into a run file: a failure (OSError, or the RuntimeError h5py raises for a
    failed write) marks the writer failed, lets go of the file and raises one OutputError.
    While writing, h5py's complaints from releasing objects of a file whose writes fail (it
    tries to flush them again) are held back, and shown only if the write succeeds."""

    hooks: tuple
    held: list

    def __init__(self, writer):
        self.writer = writer

    def __enter__(self):
        # Cython's __dealloc__ reports through sys.excepthook (the traceback) and then
        # sys.unraisablehook: both are held
        self.hooks, self.held = (sys.excepthook, sys.unraisablehook), []
        sys.excepthook = lambda *exc_info: self.held.append(("except", exc_info))
        sys.unraisablehook = lambda u: self.held.append(("unraisable", u))
        return self

    def _restore(self, show: bool) -> None:
        sys.excepthook, sys.unraisablehook = self.hooks
        for kind, what in self.held if show else ():
            sys.excepthook(*what) if kind == "except" else sys.unraisablehook(what)

    def __exit__(self, kind, exc, tb):
        w = self.writer
        if exc is not None and isinstance(exc, (OSError, RuntimeError)):
            w.failed = True
            try:
                w.h5.close()
            except Exception:  # noqa: BLE001 - its writes fail; nothing more can be saved
                pass
            import gc
            gc.collect()
            self._restore(show=False)
            w.lock.release()
            raise OutputError(f"writing failed ({_write_failure(exc)}); the records up to t = "
                              f"{w.flushed_time:.4f} s are kept", str(w.path)) from None
        self._restore(show=True)
        return False


def _write_failure(exc: Exception) -> str:
    """The system's reason for a failed write, from an OSError or from the text of the
    RuntimeError h5py raises ("... errno = 28, error message = 'No space left on device'")."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    m = re.search(r"error message = '([^']*)'", str(exc))
    return m.group(1) if m else " ".join(str(exc).split())[:120]


class RunWriter:
    """Writes run.h5 (and the legacy files) for one run directory."""

    def __init__(self, out_dir: Path, case: Case, engine, probes: ProbeSampler, legacy: bool = False,
                 resume: bool = False, extra_attrs: dict | None = None, lock: RunLock | None = None):
        import h5py
        self.dir = Path(out_dir)
        # before anything in it is touched (or held already by the caller that emptied it)
        self.lock = lock if lock is not None else RunLock(self.dir)
        self.case = case
        self.engine = engine
        self.probes = probes
        self.legacy = legacy
        self.path = self.dir / "run.h5"
        self.failed = False                    # a write failed: the file is left as it was
        self.flushed_time = 0.0                # simulated time of the last flush
        mode = "a" if resume else "w"
        try:
            self.h5 = h5py.File(self.path, mode)
        except OSError as exc:
            self.lock.release()
            reason = " ".join(str(exc).split())[:120]
            if resume:
                raise InputError(f"the run file to continue is damaged ({reason}); start the run again",
                                 str(self.path)) from None
            raise InputError(f"cannot create the run file ({reason})", str(self.path)) from None
        self.n_snap = 0
        if not resume:
            (self.dir / "case.toml").write_text(to_toml(case))
            a = self.h5.attrs
            a["case"] = json.dumps(to_dict(case))
            a["case_toml"] = to_toml(case)
            a["format"] = "pysph-driver run 1"
            from . import __version__
            a["version"] = __version__
            a["code_version"] = code_version()     # the commit that made this run
            a["cpu"] = cpu_model()
            a["dp"] = case.particles.dp
            a["h"] = case.h
            a["c0"] = case.c0
            a["still_water_depth"] = case.water.still_water_depth
            a["n_particles"] = engine.particles.n
            a["n_fluid"] = engine.particles.n_fluid
            for k, v in (extra_attrs or {}).items():
                a[k] = v
            self.h5.create_group("snapshots")
            # particle masses once (original particle order, like the snapshots): energies
            # and the SPHysics comparison need them, snapshots need not repeat them
            self.h5.create_dataset("particles/mass", data=engine.snapshot(("mass",))["mass"])
            self.h5["particles/mass"].attrs["units"] = "kg/m (per unit width, the generated order)"
            self._create_series()
            if legacy:
                self._dt_file = open(self.dir / "DT", "w")
                self._dt_file.write(" time dt1 dt2 dt_new\n")
        else:
            self.n_snap = len(self.h5["snapshots"])
            if legacy:
                self._dt_file = open(self.dir / "DT", "a")
        self.h5.flush()

    def truncate(self, n_snap: int, flushed: dict[str, int]) -> None:
        """Cut the file back to a checkpoint: n_snap snapshots and `flushed` samples per
        series (records written after the checkpoint are recomputed by the restarted run)."""
        h = self.h5
        for key in sorted(h["snapshots"]):
            if int(key) >= n_snap:
                del h["snapshots"][key]
        self.n_snap = n_snap
        sizes = {"gauges": ("time", "eta"), "paddle": ("time",) + PADDLE_FIELDS,
                 "force": ("time",) + FORCE_FIELDS, "pressure": ("time", "p"),
                 "overtopping": ("time", "discharge", "volume", "volume_beyond"),
                 "monitors": ("time",) + MONITOR_FIELDS}
        for group, names in sizes.items():
            if group not in h:
                continue
            n = flushed.get("forces" if group == "force" else "paddle" if group == "paddle" else group, 0)
            for name in names:
                if name not in h[group]:
                    continue
                ds = h[group][name]
                if ds.ndim == 1:
                    ds.resize((n,))
                else:
                    ds.resize((ds.shape[0], n))
        if self.legacy:
            for p in self.dir.glob("PART_[0-9][0-9][0-9][0-9]"):
                if int(p.name[5:]) >= n_snap:
                    p.unlink()
            self._dt_file.close()
            lines = (self.dir / "DT").read_text().splitlines(keepends=True)[: 1 + n_snap]
            (self.dir / "DT").write_text("".join(lines))
            self._dt_file = open(self.dir / "DT", "a")
        h.flush()

    def _create_series(self) -> None:
        h = self.h5
        p = self.probes
        ng = p.gauge_x.size
        if ng:
            g = h.create_group("gauges")
            g.create_dataset("x", data=p.gauge_x)
            g.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            g.create_dataset("eta", shape=(ng, 0), maxshape=(ng, None), dtype="f8", chunks=(ng, 1024))
            g.attrs["zero"] = p.gauge_zero
            g["eta"].attrs["units"] = "m (from the still-water level, or the level at t = 0: attribute zero)"
            _set_units(g)
        if p.paddle is not None:
            g = h.create_group("paddle")
            for k in ("time",) + PADDLE_FIELDS:
                g.create_dataset(k, shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            g.attrs["x_rest"] = self.case.paddle.x
            # the absorption gauges' distances in front of the paddle (m)
            g.attrs["gauge_offset"] = self.case.paddle.gauge_distances(self.case.particles.dp)[0]
            g.attrs["gauge_count"] = self.case.paddle.gauge_count
            g.attrs["gauge_spacing"] = self.case.paddle.strip_spacing(self.case.particles.dp)
            g.attrs["zero"] = p.paddle_zero
            g.attrs["control"] = self.case.paddle.control
            _set_units(g, PADDLE_UNITS)
        nf = len(p.force_names)
        if nf:
            g = h.create_group("force")
            g.attrs["names"] = json.dumps(p.force_names)
            g.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            for k in FORCE_FIELDS:
                g.create_dataset(k, shape=(nf, 0), maxshape=(nf, None), dtype="f8", chunks=(nf, 1024))
                g[k].attrs["units"] = "N/m"
            g["fx_mean"].attrs["method"] = "time mean of fx over the steps since the previous sample"
            g["fx_max"].attrs["method"] = "largest fx of the steps since the previous sample"
            _set_units(g)
        npp = len(p.pressure_points)
        if npp:
            g = h.create_group("pressure")
            g.create_dataset("points", data=p.pressure_points)
            g.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            g.create_dataset("p", shape=(npp, 0), maxshape=(npp, None), dtype="f8", chunks=(npp, 1024))
            _set_units(g)
        no = p.overtopping_x.size
        if no:
            g = h.create_group("overtopping")
            g.create_dataset("x", data=p.overtopping_x)
            g.create_dataset("z_crest", data=p.overtopping_crest)
            g.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            for k in ("discharge", "volume", "volume_beyond"):
                g.create_dataset(k, shape=(no, 0), maxshape=(no, None), dtype="f8", chunks=(no, 1024))
            g["discharge"].attrs["units"] = "m^2/s"
            g["volume"].attrs["units"] = "m^2"
            g["volume"].attrs["method"] = "time integral of the discharge (trapezoid rule, every step)"
            g["volume_beyond"].attrs["units"] = "m^2"
            _set_units(g)
            g["volume_beyond"].attrs["method"] = "fluid volume beyond x minus that at t = 0 (particle bookkeeping)"
        g = h.create_group("monitors")
        g.attrs["inside_solids"] = ("fluid particles beyond the bed, the end walls or a piston's face by more "
                                    "than half a particle spacing")
        for k in ("time",) + MONITOR_FIELDS:
            g.create_dataset(k, shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
            g[k].attrs["units"] = MONITOR_UNITS.get(k, "s")
        h.create_group("run")

    @staticmethod
    def _append(ds, values: np.ndarray, axis: int = 0) -> None:
        n = ds.shape[axis]
        m = values.shape[axis]
        if m == 0:
            return
        new = list(ds.shape)
        new[axis] = n + m
        ds.resize(tuple(new))
        if axis == 0:
            ds[n:] = values
        else:
            ds[:, n:] = values

    def flush_series(self) -> None:
        p, h = self.probes, self.h5
        t, v = p.gauges.pending()
        if "gauges" in h and t.size:
            self._append(h["gauges/time"], t)
            self._append(h["gauges/eta"], v.T, axis=1)
        p.gauges.mark_flushed()
        t, v = p.paddle_series.pending()
        if "paddle" in h and t.size:
            self._append(h["paddle/time"], t)
            for k, name in enumerate(PADDLE_FIELDS):
                self._append(h[f"paddle/{name}"], v[:, k])
        p.paddle_series.mark_flushed()
        t, v = p.forces.pending()
        if "force" in h and t.size:
            self._append(h["force/time"], t)
            for k, name in enumerate(FORCE_FIELDS):
                if name in h["force"]:          # a run.h5 older than the step statistics
                    self._append(h[f"force/{name}"], v[:, k::len(FORCE_FIELDS)].T, axis=1)
        p.forces.mark_flushed()
        t, v = p.pressure.pending()
        if "pressure" in h and t.size:
            self._append(h["pressure/time"], t)
            self._append(h["pressure/p"], v.T, axis=1)
        p.pressure.mark_flushed()
        t, v = p.overtopping.pending()
        if "overtopping" in h and t.size:
            no = p.overtopping_x.size
            self._append(h["overtopping/time"], t)
            for k, name in enumerate(("discharge", "volume", "volume_beyond")):
                self._append(h[f"overtopping/{name}"], v[:, k * no:(k + 1) * no].T, axis=1)
        p.overtopping.mark_flushed()
        t, v = p.monitors.pending()
        if "monitors" in h and t.size:
            self._append(h["monitors/time"], t)
            for k, name in enumerate(MONITOR_FIELDS):
                self._append(h[f"monitors/{name}"], v[:, k])
        p.monitors.mark_flushed()

    def snapshot(self, t: float, dt: float) -> None:
        fields = list(self.case.output.fields)
        need = set(fields) | {"kind"}
        if self.legacy:
            need |= {"x", "z", "u", "w", "rho", "p", "mass"}
        snap = self.engine.snapshot(tuple(sorted(need)))
        keep = slice(None)
        win = self.case.output.snapshot_window
        if win:
            keep = (snap["x"] >= win[0]) & (snap["x"] <= win[1]) if "x" in snap else slice(None)
        g = self.h5["snapshots"].create_group(f"{self.n_snap:05d}")
        g.attrs["time"] = t
        g.attrs["dt"] = dt
        for f in fields:
            data = snap[f][keep]
            g.create_dataset(f, data=data, compression="gzip", compression_opts=1, shuffle=True)
        if win:
            g.create_dataset("index", data=np.flatnonzero(keep).astype(np.int32), compression="gzip")
        _set_units(g)
        if self.legacy:
            name = "IPART" if self.n_snap == 0 else f"PART_{self.n_snap:04d}"
            write_part_file(self.dir / name, snap)
            st = self.engine.statistics()
            self._dt_file.write(f"{t:16.8E}{st.dt_force:16.8E}{st.dt_sound:16.8E}{dt:16.8E}\n")
            self._dt_file.flush()
        self.n_snap += 1

    def flush(self) -> None:
        """The pending time series to run.h5, and the file to disk.  A write that fails
        (disk full, file-size limit) stops the run with an OutputError; the file is then
        left as its last flush had it, and nothing more is written into it."""
        if self.failed:
            raise OutputError("an earlier write failed", str(self.path))
        with _h5_write(self):
            self.flush_series()
            self.h5.flush()
        self.flushed_time = float(self.engine.time)

    def write_snapshot(self, t: float, dt: float) -> None:
        """A snapshot and the time series up to it, flushed to disk together."""
        if self.failed:
            raise OutputError("an earlier write failed", str(self.path))
        with _h5_write(self):
            self.snapshot(t, dt)
            self.flush_series()
            self.h5.flush()
        self.flushed_time = float(self.engine.time)

    def finish(self, status: str, message: str, stats: dict) -> None:
        if self.failed:
            return
        self.flush()
        with _h5_write(self):
            r = self.h5["run"].attrs
            r["status"] = status
            r["message"] = message
            for k, v in stats.items():
                r[k] = v
            if self.legacy:
                snap = self.engine.snapshot(("x", "z", "u", "w", "rho", "p", "mass", "kind"))
                write_part_file(self.dir / "EPART", snap)
                self._dt_file.close()
            self.h5.flush()
            self.h5.close()
        self.lock.release()                    # the run is done writing: the directory is free

    def close(self) -> None:
        try:
            self.h5.close()
        except Exception:  # noqa: BLE001 - closing an already broken file
            pass
        self.lock.release()


# ---------------------------------------------------------------------------------------
# reading results


class RunFile:
    """Convenient read access to a run.h5 file (numpy arrays)."""

    # the time-series groups, and their datasets that do not run along the time axis
    SERIES = {"gauges": ("x",), "paddle": (), "force": (), "pressure": ("points",),
              "overtopping": ("x", "z_crest"), "monitors": ()}

    def __init__(self, path: str | Path):
        import h5py
        path = Path(path)
        if path.is_dir():
            path = path / "run.h5"
        self.path = path
        if not path.is_file():
            raise InputError("no such run file", str(path))
        try:
            self.h5 = h5py.File(path, "r")
        except OSError as exc:
            raise InputError(f"not a readable run file ({' '.join(str(exc).split())[:100]})", str(path)) from None
        self._snapshot_keys: list[str] | None = None
        try:
            self._check()
        except BaseException:
            self.h5.close()
            raise

    def _damaged(self, what: str) -> InputError:
        return InputError(f"damaged run file: {what}", str(self.path))

    def _check(self) -> None:
        """The layout the readers rely on, checked once on opening, so that a damaged or
        foreign file gives one line naming what is wrong instead of failing deep in the
        analysis: every time series numeric and as long as its time, the force names (the
        case text is checked where it is read, by case())."""
        h = self.h5
        try:
            if "case_toml" in h.attrs and not isinstance(h.attrs["case_toml"], str):
                raise self._damaged("the case_toml attribute is not text")
            for group, static in self.SERIES.items():
                if group not in h:
                    continue
                g = h[group]
                if "time" not in g or g["time"].ndim != 1 or g["time"].dtype.kind != "f":
                    raise self._damaged(f"{group}/time missing or not a series of times")
                nt = g["time"].shape[0]
                for name in g:
                    ds = g[name]
                    if not hasattr(ds, "dtype") or ds.dtype.kind not in "fiu":
                        raise self._damaged(f"{group}/{name} is not numeric")
                    if name not in static and name != "time" and (ds.ndim == 0 or ds.shape[-1] != nt):
                        raise self._damaged(f"{group}/{name} has {ds.shape[-1] if ds.ndim else 0} samples, "
                                            f"{group}/time {nt}")
                if group == "gauges" and "eta" in g and ("x" not in g or g["eta"].shape[0] != g["x"].shape[0]):
                    raise self._damaged("gauges/eta does not have one row per gauge of gauges/x")
            if "force" in h:
                try:
                    names = json.loads(h["force"].attrs["names"])
                except (KeyError, ValueError, TypeError):
                    raise self._damaged("force: the names attribute is not a JSON list") from None
                if not isinstance(names, list) or any(ds.ndim != 2 or ds.shape[0] != len(names)
                                                      for k, ds in h["force"].items() if k != "time"):
                    raise self._damaged("force: not one row per name of its names attribute")
        except (OSError, RuntimeError, KeyError) as exc:
            raise self._damaged(f"unreadable ({' '.join(str(exc).split())[:100]})") from None

    def _read(self, what: str, fn):
        """fn() with a read error of a damaged file (a truncated chunk) as one InputError."""
        try:
            return fn()
        except (OSError, RuntimeError, KeyError, ValueError) as exc:
            raise self._damaged(f"cannot read {what} ({' '.join(str(exc).split())[:100]})") from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.h5.close()

    @property
    def case_dict(self) -> dict:
        return json.loads(self.h5.attrs["case"])

    def case(self) -> Case:
        from .case import stored_case
        if "case_toml" not in self.h5.attrs:
            raise InputError("not a run file of the flume (no case_toml attribute)", str(self.path))
        return stored_case(str(self.h5.attrs["case_toml"]), str(self.path))

    def series(self, group: str) -> dict[str, np.ndarray]:
        if group not in self.h5:
            return {}
        return self._read(group, lambda: {k: self.h5[group][k][()] for k in self.h5[group]})

    def gauges(self):
        g = self.series("gauges")
        return g.get("time", np.zeros(0)), g.get("x", np.zeros(0)), g.get("eta", np.zeros((0, 0)))

    def force_names(self) -> list[str]:
        if "force" not in self.h5:
            return []
        return json.loads(self.h5["force"].attrs["names"])

    def snapshot_keys(self) -> list[str]:
        """The snapshots' group names, in order, up to the first that cannot be read (a run
        stopped by a failed write or a kill while writing it; said once in the log)."""
        if self._snapshot_keys is None:
            s = self.h5["snapshots"] if "snapshots" in self.h5 else {}
            keys, fields = [], None
            for k in sorted(s):
                try:
                    g = s[k]
                    float(g.attrs["time"])
                    names = set(g)
                    fields = names if fields is None else fields
                    if names != fields:             # a field the first snapshot has is missing
                        raise KeyError(k)
                    for name in g:
                        g[name].shape  # noqa: B018 - opening the dataset is the check
                except (KeyError, OSError, RuntimeError, TypeError, ValueError):
                    log.warning("%s: snapshot %s and those after it cannot be read (the run stopped while "
                                "writing it, or the file is damaged); %d snapshot(s) read", self.path, k, len(keys))
                    break
                keys.append(k)
            self._snapshot_keys = keys
        return self._snapshot_keys

    def snapshot_times(self) -> np.ndarray:
        s = self.h5["snapshots"]
        return np.array([s[k].attrs["time"] for k in self.snapshot_keys()])

    def snapshot(self, index: int) -> dict[str, np.ndarray]:
        s = self.h5["snapshots"]
        key = self.snapshot_keys()[index]

        def read():
            out = {k: s[key][k][()] for k in s[key]}
            out["time"] = float(s[key].attrs["time"])
            if "mass" not in out and "particles/mass" in self.h5:
                m = self.h5["particles/mass"][()]
                out["mass"] = m[out["index"]] if "index" in out else m
            return out
        return self._read(f"snapshot {key}", read)

    def run_info(self) -> dict:
        return dict(self.h5["run"].attrs) if "run" in self.h5 else {}

    def close(self) -> None:
        self.h5.close()


# the paddle CSV columns: name and unit
PADDLE_CSV = {"x": "x_m", "u": "u_m_per_s", "u_target": "u_target_m_per_s", "eta_target": "eta_target_m",
              "eta_measured": "eta_measured_m", "eta_reflected": "eta_reflected_m"}


def _num(v: float) -> str:
    """One number format in every CSV file; a value not recorded is an empty cell."""
    return f"{v:.6e}" if np.isfinite(v) else ""


def export_records(run_path: str | Path, out_dir: str | Path) -> Path:
    """A run's records without its snapshots, for sharing and for re-analysis: out_dir/run.h5
    with the root attributes, /run, /particles and every time series (gauges, paddle, force,
    pressure, overtopping, monitors) compressed, and an empty /snapshots; out_dir/case.toml.
    `pysph-driver analyse` reads it as it reads the run (the snapshot figures are skipped)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dst, tmp = out / "run.h5", out / "run.h5.tmp"
    try:
        _copy_records(run_path, tmp, out / "case.toml")
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    tmp.replace(dst)
    return dst


def _copy_records(run_path, tmp: Path, case_file: Path) -> None:
    import h5py
    with RunFile(run_path) as rf, h5py.File(tmp, "w") as fo:
        src = rf.h5
        for k, v in src.attrs.items():
            fo.attrs[k] = v
        fo.attrs["records_of"] = str(Path(rf.path).resolve())
        fo.attrs["snapshots_left_out"] = len(rf.snapshot_keys())

        def copy(name, obj):
            if name == "snapshots" or name.startswith("snapshots/"):
                return
            if isinstance(obj, h5py.Group):
                g = fo.require_group(name)
                for k, v in obj.attrs.items():
                    g.attrs[k] = v
                return
            data = rf._read(name, lambda: obj[()])
            big = data.size > 256
            ds = fo.create_dataset(name, data=data, compression="gzip" if big else None,
                                   compression_opts=6 if big else None, shuffle=big,
                                   maxshape=obj.maxshape if obj.chunks else None)
            for k, v in obj.attrs.items():
                ds.attrs[k] = v
        src.visititems(copy)
        fo.create_group("snapshots")
        if "case_toml" in src.attrs:
            case_file.write_text(str(src.attrs["case_toml"]))


def export_csv(run_path: str | Path, out_dir: str | Path) -> list[Path]:
    """Write gauges.csv, paddle.csv, force.csv, pressure.csv, overtopping.csv next to each other.

    Every file's first column is time_s, the time of the step at which each sample was taken
    (the first step at or after each multiple of time.probe_interval: the times are exact, not
    a uniform grid); every other column's name ends with its unit; gauges are in the order of
    x; every number is written as %.6e, time as %.6f; a value not recorded is an empty cell."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with RunFile(run_path) as rf:
        t, x, eta = rf.gauges()
        if t.size:
            p = out_dir / "gauges.csv"
            with open(p, "w", newline="") as fh:
                w = csv.writer(fh)
                order = np.argsort(x, kind="stable")
                w.writerow(["time_s"] + [f"eta_x{x[i]:g}_m" for i in order])
                for k in range(t.size):
                    w.writerow([f"{t[k]:.6f}"] + [_num(eta[i, k]) for i in order])
            written.append(p)
        pad = rf.series("paddle")
        if pad:
            p = out_dir / "paddle.csv"
            with open(p, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["time_s"] + [PADDLE_CSV[c] for c in PADDLE_FIELDS])
                for k in range(pad["time"].size):
                    w.writerow([f"{pad['time'][k]:.6f}"] + [_num(pad[c][k]) for c in PADDLE_FIELDS])
            written.append(p)
        frc = rf.series("force")
        if frc:
            names = rf.force_names()
            fields = [k for k in FORCE_FIELDS if k in frc]
            p = out_dir / "force.csv"
            with open(p, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["time_s"] + [f"{k}_{n}_N_per_m" for n in names for k in fields])
                for k in range(frc["time"].size):
                    row = [f"{frc['time'][k]:.6f}"]
                    for j in range(len(names)):
                        row += [_num(frc[f][j, k]) for f in fields]
                    w.writerow(row)
            written.append(p)
        prs = rf.series("pressure")
        if prs:
            p = out_dir / "pressure.csv"
            with open(p, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["time_s"] + [f"p_x{a:g}_z{b:g}_Pa" for a, b in prs["points"]])
                for k in range(prs["time"].size):
                    w.writerow([f"{prs['time'][k]:.6f}"] + [_num(v) for v in prs["p"][:, k]])
            written.append(p)
        ovt = rf.series("overtopping")
        if ovt:
            p = out_dir / "overtopping.csv"
            cols = (("discharge", "m2_per_s"), ("volume", "m2"), ("volume_beyond", "m2"))
            with open(p, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["time_s"] + [f"{c}_x{xx:g}_{u}" for c, u in cols for xx in ovt["x"]])
                for k in range(ovt["time"].size):
                    w.writerow([f"{ovt['time'][k]:.6f}"] + [_num(ovt[c][j, k]) for c, _ in cols
                                                             for j in range(len(ovt["x"]))])
            written.append(p)
    return written


def open_run(path: str | Path) -> Path:
    """The run.h5 of ``path`` (a file or a run directory), checked to be a run file;
    an :class:`InputError` otherwise."""
    p = Path(path)
    if p.is_dir():
        p = p / "run.h5"
    if not p.exists():
        raise InputError("no such run file", str(p))
    import h5py
    try:
        with h5py.File(p, "r") as fh:
            if "snapshots" not in fh:
                raise InputError("not a pysph-driver run file (no /snapshots)", str(p))
    except OSError:
        raise InputError("not a readable HDF5 file", str(p)) from None
    return p
