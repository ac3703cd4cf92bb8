"""Probe records: free-surface gauges, the paddle, forces on structures, pressure points
and overtopping gauges.

Monitors (every sample): the fluid particles inside a solid (beyond the bed, the end walls
or a piston's face by more than half a particle spacing: a wall that leaks) and the fluid's
volume (sum of m/rho, m^2 per metre of flume).

Overtopping gauges integrate their discharge every time step (trapezoid rule), not at the
sampling interval: an overtopping tongue crosses the gauge in a few hundredths of a second.

Samples are taken every ``time.probe_interval`` and buffered in memory until the output
writer flushes them (every snapshot interval), so that a killed run keeps everything up to
the last flush.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .geometry import LAYERED_WALLS, face_offset


@dataclass
class Series:
    """A growing time series of fixed-width samples, flushed in chunks."""
    name: str
    width: int
    _rows: list = field(default_factory=list)
    flushed: int = 0

    def append(self, t: float, values) -> None:
        self._rows.append((t, np.asarray(values, float).ravel()))

    def pending(self) -> tuple[np.ndarray, np.ndarray]:
        """Samples not yet flushed: (times, values[n, width])."""
        if not self._rows:
            return np.zeros(0), np.zeros((0, self.width))
        t = np.array([r[0] for r in self._rows])
        v = np.vstack([r[1] for r in self._rows])
        return t, v

    def mark_flushed(self) -> None:
        self.flushed += len(self._rows)
        self._rows.clear()

    def state(self) -> dict:
        t, v = self.pending()
        return {"t": t, "v": v, "flushed": self.flushed}

    def restore(self, state: dict) -> None:
        self._rows = [(float(t), np.asarray(v)) for t, v in zip(state["t"], state["v"])]
        self.flushed = int(state["flushed"])


PADDLE_FIELDS = ("x", "u", "u_target", "eta_target", "eta_measured", "eta_reflected")
# whether a long run is still physical: fluid particles inside a solid (by the structure's
# geometry), the fluid's volume, its mean level along the flume (against the still-water
# level; only the water the paddle displaces should move it) and the paddle's mean
# displacement from its target motion over the last wave period (its drift)
MONITOR_FIELDS = ("inside_solids", "fluid_volume", "mean_level", "paddle_drift")
# per force group and sample: the force at the sample time, and over the steps since the
# previous sample its time mean and its largest value, so that a record's peaks and means
# do not depend on the probe interval (Didier & Neves's wall force has impact peaks of a
# few hundredths of a second)
FORCE_FIELDS = ("fx", "fz", "fx_mean", "fx_max")
# the [checks] key of each monitor's limit (checks.max_...)
_LIMIT_KEYS = {"inside_solids": "inside_solids", "fluid_volume": "volume_change", "mean_level": "level_change",
               "paddle_drift": "paddle_drift"}
MONITOR_UNITS = {"inside_solids": "particles", "fluid_volume": "m^2", "mean_level": "m", "paddle_drift": "m"}


class ProbeSampler:
    """Samples the engine at a fixed interval."""

    def __init__(self, engine, case, controllers: dict, gauge_zero: dict | None = None):
        self.engine = engine
        self.case = case
        pr = case.probes
        self.gauge_x = np.array(list(pr.gauges) + [x for x in pr.separation_gauges if x not in pr.gauges], float)
        self.force_names = list(pr.forces)
        self.force_index = [engine.particles.group_index(n) for n in self.force_names]
        self.pressure_points = np.array(pr.pressure_points, float).reshape(-1, 2)
        self.controllers = controllers
        self.paddle = controllers.get("paddle")
        self.still_level = case.water.still_water_depth
        # zero of each gauge: the still water level, or the level measured at t = 0
        self.gauge_zero = np.full(self.gauge_x.size, self.still_level)
        self.paddle_zero = self.still_level
        if gauge_zero is not None:
            self.gauge_zero = np.asarray(gauge_zero["gauges"], float)
            self.paddle_zero = float(gauge_zero["paddle"])
        elif pr.gauge_zero == "initial":
            if self.gauge_x.size:
                lev = engine.free_surface(self.gauge_x)
                self.gauge_zero = np.where(np.isfinite(lev), lev, self.still_level)
            xs = self._paddle_gauges()
            if xs is not None:
                lev = float(np.mean(engine.free_surface(xs)))
                self.paddle_zero = lev if math.isfinite(lev) else self.still_level
        self.gauges = Series("gauges", self.gauge_x.size)
        self.paddle_series = Series("paddle", len(PADDLE_FIELDS))
        self.forces = Series("forces", len(FORCE_FIELDS) * len(self.force_names))
        self._force_stats()
        self.pressure = Series("pressure", len(self.pressure_points))
        ov = np.array(pr.overtopping, float).reshape(-1, 2)
        self.overtopping_x, self.overtopping_crest = ov[:, 0].copy(), ov[:, 1].copy()
        # per gauge: discharge q (m^2/s), volume carried across (m^2), fluid volume beyond x
        self.overtopping = Series("overtopping", 3 * ov.shape[0])
        self.overtopping_q = np.zeros(ov.shape[0])
        self.overtopping_volume = np.zeros(ov.shape[0])
        if ov.shape[0]:
            self.overtopping_q = engine.overtopping_flux(self.overtopping_x, self.overtopping_crest)
            self.volume_beyond_0 = engine.volume_beyond(self.overtopping_x)
        else:
            self.volume_beyond_0 = np.zeros(0)
        self.monitors = Series("monitors", len(MONITOR_FIELDS))
        self.inside_solids_max = 0
        self.volume_0 = None                    # the fluid's volume at the first sample
        self.extremes: dict[str, float] = {}    # the largest volume and level changes so far
        self.breached: set[str] = set()
        self.level_x = self._level_points(case)
        wv = case.wave
        self.drift_period = float(wv.tp if wv.type == "irregular" else wv.period) if case.paddle.type != "none" else 1.0
        self._paddle_hist: list = []            # (t, x) over the last wave period
        self._solids = self._solid_lines(case)
        self.next_time = 0.0
        self.n_samples = 0

    @staticmethod
    def _level_points(case) -> np.ndarray:
        """x every 0.25 m along the flume where the bed lies below the still water, 0.3 m
        from the paddle and 0.1 m from the end (the mean level monitor)."""
        from .case import bed_height
        bed = np.asarray(case.flume.bed, float)
        x0 = (case.paddle.x if case.paddle.type != "none" else bed[0, 0]) + 0.3
        xs = np.arange(x0, bed[-1, 0] - 0.1, 0.25)
        swl = case.water.still_water_depth
        return np.array([x for x in xs if bed_height(case.flume.bed, float(x)) < swl - 2 * case.particles.dp])

    def mean_level(self) -> float:
        """Mean free-surface elevation over the flume (m, against the still-water level)."""
        if not self.level_x.size:
            return math.nan
        lev = self.engine.free_surface(self.level_x)
        ok = np.isfinite(lev)
        return float(np.mean(lev[ok]) - self.still_level) if ok.any() else math.nan

    def paddle_drift(self, t: float) -> float:
        """The paddle's mean displacement from its target motion (Eq. 11) over the last wave
        period (m): the drift of an absorbing paddle, zero for a paddle that follows its target."""
        if self.paddle is None or not hasattr(self.paddle, "x"):
            return math.nan
        wave = getattr(self.paddle, "wave", None)
        target = float(wave.paddle_position(t)) if wave is not None and hasattr(wave, "paddle_position") else 0.0
        self._paddle_hist.append((t, float(self.paddle.x) - target))
        full = t >= self.drift_period - 1e-9         # a whole period recorded
        while self._paddle_hist and self._paddle_hist[0][0] < t - self.drift_period + 1e-9:
            self._paddle_hist.pop(0)
        return float(np.mean([x for _, x in self._paddle_hist])) if full else math.nan

    @staticmethod
    def _solid_lines(case) -> dict:
        """The lines behind which a fluid particle is inside a solid, and by how much it may
        cross them (the wall's face, plus half a particle spacing)."""
        fl, dp = case.flume, case.particles.dp
        s = case.particles.boundary_spacing * dp
        bed = np.asarray(fl.bed, float)
        # the bed and end walls by their lines, the moving piston by its first layer
        layered = case.physics.boundary in LAYERED_WALLS
        piston_face = 0.5 * s if layered else 0.0
        # an end wall is solid from its line to its back, up to its top: past its back or over
        # its top is water that went over it (geometry drops it once past the back's layer)
        thickness = (case.particles.wall_layers or 2) * s if layered else 0.5 * s
        return {"bed_x": bed[:, 0], "bed_z": bed[:, 1], "margin": 0.5 * dp - face_offset(case),
                "piston_margin": 0.5 * dp - piston_face, "wall_top": fl.height, "wall_thickness": thickness,
                "left": bed[0, 0] if fl.left_wall else None, "right": bed[-1, 0] if fl.right_wall else None,
                "piston": case.paddle.type == "piston"}

    def inside_solids(self) -> int:
        """Fluid particles beyond the bed, the end walls (between their faces and backs, below
        their tops: water over a wall or behind it has gone over it) or the piston's face by
        more than half a particle spacing."""
        e, g = self.engine, self._solids
        f = e.kind == 0
        x, z = e.x[f], e.z[f]
        m = g["margin"]
        inside = z < np.interp(x, g["bed_x"], g["bed_z"]) - m
        below_top, thick = z < g["wall_top"], g["wall_thickness"]
        if g["left"] is not None:
            inside &= x > g["left"] - thick             # behind the wall: not under the bed
            inside |= (x < g["left"] - m) & (x > g["left"] - thick) & below_top
        if g["right"] is not None:
            inside &= x < g["right"] + thick
            inside |= (x > g["right"] + m) & (x < g["right"] + thick) & below_top
        if g["piston"] and self.paddle is not None:
            paddle = e.kind == 2
            if paddle.any():
                inside |= x < float(e.x[paddle].max()) - g["piston_margin"]
        return int(np.count_nonzero(inside))

    def fluid_volume(self) -> float:
        f = self.engine.kind == 0
        return float(np.sum(self.engine.mass[f] / self.engine.rho[f]))

    def zero_state(self) -> dict:
        return {"gauges": self.gauge_zero.tolist(), "paddle": self.paddle_zero}

    def paddle_eta(self) -> float:
        """Elevation at the paddle gauge now (NaN if the gauge is dry or there is no paddle)."""
        xs = self._paddle_gauges()
        if xs is None:
            return math.nan
        if isinstance(xs, float):        # one gauge: the time loop's case, without numpy
            return self.engine.free_surface_at(xs) - self.paddle_zero
        # a strip of gauges: their mean (NaN if one is dry: the absorber then holds its last eta_R)
        return float(np.mean(self.engine.free_surface(xs))) - self.paddle_zero

    def _paddle_gauges(self) -> np.ndarray | float | None:
        """x of the paddle's absorption gauge(s) now: None without a gauge (gauge_position()
        None, as a flap's), else the strip of gauge_positions() if the controller has one
        (a float for one gauge), else its one gauge_position()."""
        xg = None if self.paddle is None else self.paddle.gauge_position()
        if xg is None:
            return None
        strip = getattr(self.paddle, "gauge_positions", None)
        if strip is None:
            return float(xg)
        xs = strip()
        return float(xs) if isinstance(xs, float) else np.asarray(xs, dtype=float)

    def _force_stats(self) -> None:
        """Start the force statistics of a new probe interval."""
        nf = len(self.force_names)
        self.force_impulse = np.zeros(nf)          # int F_x dt since the last sample (N s/m)
        self.force_span = 0.0
        self.force_max = np.full(nf, -np.inf)

    def _group_fx(self) -> np.ndarray:
        fx, _ = self.engine.group_forces()
        return np.array([fx[gi - 1] for gi in self.force_index])

    def after_step(self, dt: float) -> None:
        """Integrate the overtopping discharge and the forces over the step just taken."""
        if self.force_names:
            fx = self._group_fx()
            self.force_impulse = self.force_impulse + fx * dt
            self.force_span += dt
            self.force_max = np.maximum(self.force_max, fx)
        if self.overtopping_x.size:
            q = self.engine.overtopping_flux(self.overtopping_x, self.overtopping_crest)
            self.overtopping_volume = self.overtopping_volume + 0.5 * (q + self.overtopping_q) * dt
            self.overtopping_q = q

    def due(self, t: float) -> bool:
        return t >= self.next_time - 1e-12

    def sample(self, t: float, force_time: float | None = None) -> None:
        e = self.engine
        if self.gauge_x.size:
            self.gauges.append(t, e.free_surface(self.gauge_x) - self.gauge_zero)
        if self.paddle is not None:
            if self.n_samples == 0:
                # the start's record: the stateless controllers observe, the absorbing one only
                # records (its observe would start correcting)
                start = getattr(self.paddle, "initial_record", None) or getattr(self.paddle, "observe", None)
                if start is not None:
                    start(t, self.paddle_eta())
            rec = self.paddle.record()
            self.paddle_series.append(t, [rec.get(k, math.nan) for k in PADDLE_FIELDS])
        if self.force_names:
            fx, fz = e.group_forces()
            vals = []
            for n, gi in enumerate(self.force_index):
                now = fx[gi - 1]
                mean = self.force_impulse[n] / self.force_span if self.force_span > 0.0 else now
                peak = self.force_max[n] if self.force_span > 0.0 else now
                vals += [now, fz[gi - 1], mean, peak]
            self.forces.append(force_time if force_time is not None else t, vals)
            self._force_stats()
        if len(self.pressure_points):
            self.pressure.append(t, e.point_pressure(self.pressure_points))
        if self.overtopping_x.size:
            beyond = e.volume_beyond(self.overtopping_x) - self.volume_beyond_0
            self.overtopping.append(t, np.concatenate([self.overtopping_q, self.overtopping_volume, beyond]))
        inside = self.inside_solids()
        self.inside_solids_max = max(self.inside_solids_max, inside)
        self.last_monitors = dict(zip(MONITOR_FIELDS, [inside, self.fluid_volume(), self.mean_level(),
                                                       self.paddle_drift(t)]))
        if self.volume_0 is None:
            self.volume_0 = self.last_monitors["fluid_volume"]
        self.monitors.append(t, list(self.last_monitors.values()))
        m = self.last_monitors
        for key, value in (("volume_change", abs(m["fluid_volume"] / self.volume_0 - 1.0) if self.volume_0 else 0.0),
                           ("level_change", abs(m["mean_level"]))):
            if math.isfinite(value):
                self.extremes[key] = max(self.extremes.get(key, 0.0), value)
        self.n_samples += 1
        self.next_time = self.n_samples * self.case.time.probe_interval

    def monitor_summary(self) -> str:
        """One line on the monitors over the run so far."""
        m = getattr(self, "last_monitors", {})
        drift = m.get("paddle_drift", math.nan)
        return (f"monitors: at most {self.inside_solids_max} fluid particles inside solids; fluid volume within "
                f"{100 * self.extremes.get('volume_change', 0.0):.2f} %; mean level within "
                f"{1000 * self.extremes.get('level_change', 0.0):.1f} mm of still water"
                + (f"; the paddle's mean drift from its target over the last period {1000 * drift:+.1f} mm"
                   if math.isfinite(drift) else ""))

    def breaches(self) -> list[str]:
        """The monitors beyond the limits of [checks] at the last sample, each named once."""
        ck, m = self.case.checks, getattr(self, "last_monitors", None)
        if m is None:
            return []
        found = []
        vol = abs(m["fluid_volume"] / self.volume_0 - 1.0) if self.volume_0 else math.nan
        for name, value, limit, text in (
                ("inside_solids", m["inside_solids"], ck.max_inside_solids, "fluid particles inside a solid"),
                ("fluid_volume", vol, ck.max_volume_change, "relative change of the fluid's volume"),
                ("mean_level", abs(m["mean_level"]), ck.max_level_change, "change of the mean level (m)"),
                ("paddle_drift", abs(m["paddle_drift"]), ck.max_paddle_drift, "mean paddle drift from its target (m)")):
            if limit is None or name in self.breached or not (value > limit):
                continue
            self.breached.add(name)
            found.append(f"monitor {name}: {text} {value:.4g} beyond checks.max_{_LIMIT_KEYS[name]} = {limit:g}")
        return found

    def all_series(self) -> list[Series]:
        return [self.gauges, self.paddle_series, self.forces, self.pressure, self.overtopping, self.monitors]

    def state(self) -> dict:
        return {"next_time": self.next_time, "n_samples": self.n_samples, "inside_solids_max": self.inside_solids_max,
                "zero": self.zero_state(), "series": {s.name: s.state() for s in self.all_series()},
                "force_stats": {"impulse": self.force_impulse.tolist(), "time": self.force_span,
                                "max": self.force_max.tolist()},
                "paddle_history": [list(h) for h in self._paddle_hist],
                "volume_0": self.volume_0, "breached": sorted(self.breached), "extremes": dict(self.extremes),
                "overtopping": {"q": self.overtopping_q.tolist(), "volume": self.overtopping_volume.tolist(),
                                "beyond_0": self.volume_beyond_0.tolist()}}

    def restore(self, state: dict) -> None:
        self.next_time = float(state["next_time"])
        self.n_samples = int(state["n_samples"])
        self.inside_solids_max = int(state.get("inside_solids_max", 0))
        zero = state.get("zero")
        if zero is not None:
            self.gauge_zero = np.asarray(zero["gauges"], float)
            self.paddle_zero = float(zero["paddle"])
        for s in self.all_series():
            if s.name in state["series"]:
                s.restore(state["series"][s.name])
        self._paddle_hist = [(float(a), float(b)) for a, b in state.get("paddle_history", [])]
        self.volume_0 = state.get("volume_0")
        self.breached = set(state.get("breached", []))
        self.extremes = {k: float(v) for k, v in state.get("extremes", {}).items()}
        fs = state.get("force_stats")
        if fs is not None and self.force_names:
            self.force_impulse = np.asarray(fs["impulse"], float)
            self.force_span = float(fs["time"])
            self.force_max = np.asarray(fs["max"], float)
        ov = state.get("overtopping")
        if ov is not None and self.overtopping_x.size:
            self.overtopping_q = np.asarray(ov["q"], float)
            self.overtopping_volume = np.asarray(ov["volume"], float)
            self.volume_beyond_0 = np.asarray(ov["beyond_0"], float)
