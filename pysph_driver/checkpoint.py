"""Checkpoints: the full state of a run in one file, written atomically.

A checkpoint holds every particle array of the core (in its current, cell-sorted order),
the positions at the last neighbour sort (so the restarted run re-sorts at exactly the same
steps), the core's counters, the time, dt and step, the paddle controllers' state, the
probe buffers not yet flushed to run.h5, and the counters of the output writer.  A run
restarted from it continues bitwise identically to an uninterrupted run (same thread
count).  Files are written to ``NAME.tmp`` and renamed, so a crash while writing never
leaves a broken checkpoint.  A checkpoint names the code that wrote it, and a restart with
other code is refused: a run's results always come from one version of the code.
"""
from __future__ import annotations

import json
import logging
import os
import zipfile
from pathlib import Path

import numpy as np

from .engine import particle_fields
from .errors import InputError
from .provenance import code_version

log = logging.getLogger(__name__)

FORMAT = "pysph-driver checkpoint 1"

# A checkpoint holds every particle array of the core, by the names of its table of fields
# (fortran/sph_fields.fypp, read through engine.particle_fields).
# Fields that never change in a run, which checkpoints written before they existed lack: on
# restart they come from the particles the case builds (in the checkpoint's order, by id)
FROM_GEOMETRY = ("wall_depth",)


def save(run, path: str | Path) -> Path:
    """Write the checkpoint of `run` to `path` atomically."""
    from .case import to_toml
    path = Path(path)
    eng = run.engine
    core, arrays = eng.get_state()
    probes = run.probes.state()
    series_meta = {}
    for name, s in probes.pop("series").items():
        arrays[f"series_{name}_t"] = np.asarray(s["t"], float)
        arrays[f"series_{name}_v"] = np.asarray(s["v"], float)
        series_meta[name] = s["flushed"]
    state = {
        "format": FORMAT,
        "code_version": code_version(),
        "case_toml": to_toml(run.case),
        "time": core["time"], "step": core["step"], "dt": run.dt,
        "next_snapshot": run.next_snapshot, "n_snapshots": run.n_snapshots,
        "settle_elapsed": run.settle_elapsed,
        "engine": core["engine"],
        "controllers": {k: _jsonable(c.state()) for k, c in run.controllers.items()},
        "probes": _jsonable(probes), "series_flushed": series_meta,
        "writer": {"n_snap": run.writer.n_snap if run.writer is not None else 0},
        "n_particles": int(eng.ps.n),
        "wall_time": run.wall_time(),
    }
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, state=np.frombuffer(json.dumps(state).encode(), dtype=np.uint8), **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    log.info("checkpoint written: %s (t = %.5f s, step %d)", path, eng.time, eng.step_number)
    return path


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def load(path: str | Path) -> tuple[dict, dict[str, np.ndarray]]:
    """Read a checkpoint: (state, arrays).  Raises InputError for anything unreadable."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise InputError(f"not a readable checkpoint ({exc})", str(path)) from None
    if "state" not in arrays:
        raise InputError("not a pysph-driver checkpoint", str(path))
    try:
        state = json.loads(arrays.pop("state").tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise InputError("corrupt checkpoint state", str(path)) from None
    if state.get("format") != FORMAT:
        raise InputError("not a pysph-driver checkpoint (unknown format)", str(path))
    missing = [n for n in particle_fields() if "ps_" + n not in arrays and n not in FROM_GEOMETRY]
    missing += [n for n in ("grid_xs", "grid_zs", "grid_ks") if n not in arrays]
    if missing:
        raise InputError(f"checkpoint lacks the arrays {', '.join(missing)}", str(path))
    check_code_version(state.get("code_version"), str(path))
    return state, arrays


def check_code_version(saved: str | None, source: str) -> None:
    """Refuse to continue a run with code other than the one that wrote its checkpoint, so
    that no result mixes two versions of the code.  A tree with uncommitted changes to the
    code (``+modified``) cannot be told from another such tree: the restart is allowed, and
    Run.from_checkpoint warns once everything else has been checked."""
    now = code_version()
    if saved is None:
        raise InputError(f"the checkpoint does not name the code that wrote it; this is {now}: "
                         "start the run again", source)
    if saved != now:
        raise InputError(f"the checkpoint was written by code {saved}, this is {now}: continue it "
                         f"with a checkout of {saved.split('+')[0]}, or start the run again", source)


def restore(run, state: dict, arrays: dict[str, np.ndarray]) -> None:
    """Put a freshly built Run (same case) into the checkpointed state."""
    eng = run.engine
    if int(state["n_particles"]) != eng.ps.n:
        raise InputError(f"the checkpoint has {state['n_particles']} particles, the case builds {eng.ps.n}",
                         "checkpoint")
    missing = {name: getattr(run.particles, name)[arrays["ps_id"]] for name in FROM_GEOMETRY
               if "ps_" + name not in arrays}
    eng.set_state(state, arrays, missing)
    run.dt = float(state["dt"])
    run.next_snapshot = float(state["next_snapshot"])
    run.n_snapshots = int(state["n_snapshots"])
    # written while the case settled (before t = 0): the settling goes on from there.
    # Checkpoints without the key were all written after it.
    elapsed = state.get("settle_elapsed")
    run.settle_elapsed = None if elapsed is None else float(elapsed)
    run.wall_before = float(state.get("wall_time", 0.0))
    for name, ctl in run.controllers.items():
        ctl.restore(state["controllers"].get(name, {}))
    probes = dict(state["probes"])
    probes["series"] = {}
    for name, flushed in state["series_flushed"].items():
        probes["series"][name] = {"t": arrays[f"series_{name}_t"], "v": arrays[f"series_{name}_v"],
                                  "flushed": flushed}
    run.probes.restore(probes)
