"""The wave maker's calibration from a run: the gains that make an irregular sea's incident
spectrum the target's (``pysph-driver calibrate``), and the paddle's measured wave at its
absorption gauge against linear theory (``pysph-driver paddle-response``), from which the
dispersive absorber is fitted."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .analysis import PaddleResponse, calibration_gains, paddle_response
from .case import bed_height
from .errors import InputError
from .output import RunFile
from .paddle import target_wave


@dataclass
class Calibration:
    gains: list          # [[f (Hz), gain], ...] for wave.gains
    gauges: list         # x of the separation gauges used (m)
    end: float           # end of the window (s)


def run_calibration(run: Path, start: float, periods: int, max_gain: float) -> Calibration:
    """Calibration gains of an irregular wave with wave.repeat_period, from the incident
    spectrum at the run's three separation gauges over `periods` repeat periods from `start`."""
    with RunFile(run) as rf:
        case = rf.case()
        t, x, eta = rf.gauges()
    wv = case.wave
    if wv.type != "irregular" or wv.repeat_period is None:
        raise InputError("calibration needs an irregular wave with wave.repeat_period", str(run), key="wave")
    sep = list(case.probes.separation_gauges)
    if len(sep) < 3:
        raise InputError("calibration needs three separation gauges (probes.separation_gauges)", str(run))
    if periods < 1:
        raise InputError("--periods must be >= 1", "command line")
    dt = case.time.probe_interval
    n = int(round(periods * wv.repeat_period / dt))
    t1 = start + n * dt
    if start < t[0] or t1 > t[-1] + 1e-9:
        raise InputError(f"the window {start:g}-{t1:g} s is outside the record "
                         f"({t[0]:g}-{t[-1]:g} s)", "command line")
    tu = start + dt * np.arange(n)
    rows = [i for i, xx in enumerate(x) if any(abs(xx - s) < 1e-9 for s in sep)]
    E = np.vstack([np.interp(tu, t, eta[i]) for i in rows])
    try:
        depth = case.water.still_water_depth - bed_height(case.flume.bed, float(x[rows[0]]))
        gains = calibration_gains(E, np.asarray(x)[rows], dt, depth,
                                  target_wave(case), start, max_gain=max_gain, g=case.physics.g)
    except ValueError as e:
        raise InputError(str(e), str(run)) from None
    return Calibration(gains=list(gains), gauges=[float(x[i]) for i in rows], end=t1)


def first_reflector(case) -> float:
    """x of the nearest thing in front of the paddle that reflects waves."""
    fl, x0 = case.flume, case.paddle.x
    xs = [fl.bed[-1][0]] + [w.x for w in fl.walls if w.x > x0]
    xs += [min(p[0] for p in ob.points) for ob in fl.obstacles if min(p[0] for p in ob.points) > x0]
    slope0 = None
    for (xa, za), (xb, zb) in zip(fl.bed[:-1], fl.bed[1:]):
        if xb <= x0:
            continue
        slope = (zb - za) / (xb - xa)
        if slope0 is None:
            slope0 = slope
        elif abs(slope - slope0) > 1e-9:
            xs.append(xa)
            break
    return min(xs)


@dataclass
class MeasuredPaddle:
    response: PaddleResponse
    where: str           # the gauge (or strip) the response was read at, in words


def run_paddle_response(run: Path, band=None, bands: int = 5, window=None) -> MeasuredPaddle:
    """The piston's wave at its absorption gauge(s) over its stroke, against linear theory,
    in `bands` bands over `band` (Hz; default 0.5-1.5 times the wave's frequency), over
    `window` (default: from the start until the first reflection can be back at the gauge)."""
    with RunFile(run) as rf:
        case = rf.case()
        if case.paddle.type != "piston":
            raise InputError("the paddle response needs a piston run", str(run), key="paddle.type")
        p = rf.series("paddle")
    pa, dt = case.paddle, case.time.probe_interval
    depth = case.water.still_water_depth - bed_height(case.flume.bed, pa.x)
    offsets = np.asarray(pa.gauge_distances(case.particles.dp))   # a strip: its mean
    offset = float(offsets[0])
    f0 = 1.0 / (case.wave.tp if case.wave.type == "irregular" else case.wave.period)
    band = band or (0.5 * f0, 1.5 * f0)
    t, eta = np.asarray(p["time"]), np.asarray(p["eta_measured"])
    ok = np.isfinite(eta)
    if ok.sum() < 16:
        raise InputError("the paddle's gauge has no readings", str(run))
    # the first reflection back at the gauge, from the nearest of the bed's first change of slope,
    # a wall, an obstacle and the end, at the long-wave speed (the fastest)
    back = (2.0 * (first_reflector(case) - pa.x) - offset) / math.sqrt(case.physics.g * depth)
    window = window or (0.0, min(back, float(t[-1])))
    tu = dt * np.arange(int(math.floor(min(window[1], t[-1]) / dt)) + 1)
    try:
        r = paddle_response(np.interp(tu, t, p["x"]), np.interp(tu, t[ok], eta[ok]), dt, depth, offsets,
                            band, bands, window, g=case.physics.g)
    except ValueError as e:
        raise InputError(str(e), str(run)) from None
    where = f"{offset:g} m" if pa.gauge_count == 1 else f"mean of {pa.gauge_count} from {offset:g} to {offsets[-1]:g} m"
    return MeasuredPaddle(response=r, where=where)
