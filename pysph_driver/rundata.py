"""A run's records in memory, on a uniform time grid: :func:`load_run` reads a ``run.h5``
(layout in :mod:`pysph_driver.output`) into a :class:`RunData`.

Every time series is resampled onto the uniform grid ``k dt`` (``dt = time.probe_interval``):
the probes sample at the first step after each ``k dt``, so the raw times jitter by up to one
time step.
"""
from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)


def _resample(t: np.ndarray, Y: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows of Y sampled at times t (jittered, possibly unsorted or repeated) -> the uniform
    grid k dt inside [t_first, t_last], by linear interpolation between finite samples.
    Grid points in a gap of missing (non-finite) samples longer than 2.5 dt stay NaN."""
    t = np.asarray(t, float).ravel()
    Y = np.atleast_2d(np.asarray(Y, float))
    n = min(t.size, Y.shape[-1])
    t, Y = t[:n], Y[:, :n]
    ok = np.isfinite(t)
    t, Y = t[ok], Y[:, ok]
    if t.size < 2:
        return np.zeros(0), np.zeros((Y.shape[0], 0))
    order = np.argsort(t, kind="stable")
    t, Y = t[order], Y[:, order]
    last = np.r_[t[1:] > t[:-1], True]          # repeated times (a restart): keep the last
    t, Y = t[last], Y[:, last]
    k0 = math.ceil(t[0] / dt - 1e-6)
    k1 = math.floor(t[-1] / dt + 1e-6)
    if k1 < k0:
        return np.zeros(0), np.zeros((Y.shape[0], 0))
    tg = np.arange(k0, k1 + 1) * dt
    out = np.full((Y.shape[0], tg.size), np.nan)
    for r in range(Y.shape[0]):
        f = np.isfinite(Y[r])
        if np.count_nonzero(f) < 2:
            continue
        tf, yf = t[f], Y[r, f]
        yi = np.interp(tg, tf, yf)
        j = np.clip(np.searchsorted(tf, tg), 1, tf.size - 1)
        gap = (tf[j] - tf[j - 1] > 2.5 * dt) | (tg < tf[0] - 0.5 * dt) | (tg > tf[-1] + 0.5 * dt)
        yi[gap] = np.nan
        out[r] = yi
    return tg, out


@dataclass
class RunData:
    """A run's time series on the uniform probe grid, and what the analysis needs of its case.

    ``gauges``: (t, x, eta[ng, nt]); ``paddle``: dict of 1-D arrays ("time", "x", "u",
    "u_target", "eta_target", "eta_measured", "eta_reflected") or {}; ``force``: (t, names,
    fx[nf, nt]) or None.  Times in s, elevations in m, forces in N/m.  The figures in
    :mod:`pysph_driver.plots` read these attributes.
    """

    path: Path
    label: str
    case: object
    attrs: dict
    info: dict
    control: str
    dt: float
    period: float
    height: float
    gauges: tuple
    paddle: dict
    force: tuple | None
    snapshot_times: np.ndarray
    # the force's largest value over the steps of each probe interval (nf, nt), on force's
    # time grid; None for a run.h5 recorded before the step statistics
    force_step_max: np.ndarray | None = None
    # the run's monitors (run.h5 /monitors, raw sample times): time, inside_solids, ...
    monitors: dict = field(default_factory=dict)
    window: tuple[float, float] | None = None     # set by analyse()
    notes: list[str] = field(default_factory=list)

    @property
    def t_end(self) -> float:
        ends = []
        if self.gauges[0].size:
            ends.append(self.gauges[0][-1])
        if self.paddle.get("time", np.zeros(0)).size:
            ends.append(self.paddle["time"][-1])
        if self.force is not None and self.force[0].size:
            ends.append(self.force[0][-1])
        return float(min(ends)) if ends else float("nan")

    @property
    def t_start(self) -> float:
        starts = []
        if self.gauges[0].size:
            starts.append(self.gauges[0][0])
        if self.paddle.get("time", np.zeros(0)).size:
            starts.append(self.paddle["time"][0])
        if self.force is not None and self.force[0].size:
            starts.append(self.force[0][0])
        return float(max(starts)) if starts else float("nan")

    def target_wave(self):
        from .paddle import target_wave
        try:
            return target_wave(self.case)
        except Exception as exc:  # noqa: BLE001 - a wave the theory refuses: no target
            log.debug("no target wave: %s", exc)
            return None

    def wall_x(self) -> float:
        """x of the structure (the right end wall or the first recorded wall/obstacle)."""
        fl = self.case.flume
        names = list(self.case.probes.forces)
        for w in fl.walls:
            if w.name in names:
                return float(w.x)
        for o in fl.obstacles:
            if o.name in names:
                return float(min(p[0] for p in o.points))
        return float(fl.bed[-1][0])


def load_run(path, label: str | None = None) -> RunData:
    """Read a run.h5 (or its directory) into memory (snapshots are read on demand)."""
    from .case import case_from_dict, stored_case, upgrade_stored
    from .errors import InputError
    from .output import RunFile
    path = Path(path)
    if path.is_dir():
        path = path / "run.h5"
    with RunFile(path) as rf:
        attrs = {k: rf.h5.attrs[k] for k in rf.h5.attrs}
        try:
            case = stored_case(str(attrs["case_toml"]), str(path))
        except (KeyError, InputError) as exc:
            if "case" not in attrs:
                raise InputError(f"the run file holds no case ({exc})", str(path)) from None
            case = case_from_dict(upgrade_stored(json.loads(attrs["case"])), str(path))
        info = rf.run_info()
        dt = float(case.time.probe_interval)
        g = rf.series("gauges")
        tgr = g.get("time", np.zeros(0))
        if tgr.size > 2:
            med = float(np.median(np.diff(np.sort(tgr))))
            if med > 0 and abs(med / dt - 1.0) > 0.2:
                log.warning("%s: probe times are %.4g s apart, not probe_interval = %.4g s; using %.4g s",
                            path, med, dt, med)
                dt = med
        gx = np.asarray(g.get("x", np.zeros(0)), float)
        tg, eta = _resample(tgr, g.get("eta", np.zeros((gx.size, 0))), dt)
        if eta.shape[0] != gx.size:
            eta = np.zeros((gx.size, 0))
        paddle: dict = {}
        control = str(case.paddle.control) if case.paddle.type != "none" else "no paddle"
        p = rf.series("paddle")
        if p and p.get("time", np.zeros(0)).size:
            names = [k for k in p if k != "time"]
            tp, vals = _resample(p["time"], np.vstack([p[k] for k in names]), dt)
            paddle = {"time": tp, **{k: vals[i] for i, k in enumerate(names)}}
            if "control" in rf.h5["paddle"].attrs:
                control = str(rf.h5["paddle"].attrs["control"])
        force = step_max = None
        fr = rf.series("force")
        if fr and fr.get("time", np.zeros(0)).size:
            tf, fx = _resample(fr["time"], fr["fx"], dt)
            force = (tf, rf.force_names(), fx)
            if "fx_max" in fr:
                step_max = _resample(fr["time"], fr["fx_max"], dt)[1]
        monitors = rf.series("monitors")
        try:
            snap_t = rf.snapshot_times()
        except KeyError:
            snap_t = np.zeros(0)
    wv = case.wave
    period = float(wv.tp if wv.type == "irregular" else wv.period)
    height = float(wv.hs if wv.type == "irregular" else wv.height)
    if label is None:
        label = (path.parent.name or path.stem) if path.name == "run.h5" else path.stem
    return RunData(path=path, label=label, case=case, attrs=attrs, info=info, control=control,
                   dt=dt, period=period, height=height, gauges=(tg, gx, eta), paddle=paddle,
                   force=force, snapshot_times=snap_t, force_step_max=step_max, monitors=monitors)
