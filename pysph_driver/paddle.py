"""Wave-maker control, applied between steps.

A controller supplies the rigid kinematics of its boundary group at the two stages of each
step, t + dt/2 and t + dt (:meth:`Controller.kinematics`), and is told the free surface
measured at its gauge after the step (:meth:`Controller.observe`).  Users can plug their
own controller: any object with those methods (see :class:`Controller`).

Controllers provided:

``PlainPiston``      X_b = A_b sin(wt), U_b = w A_b cos(wt) with the start-up ramp
                     (Didier & Neves 2012, Eqs. 11-12).
``AbsorbingPiston``  active absorption (Schaffer & Klopman 2000; Didier & Neves Eqs. 13-17):
                     eta_R = eta_target - eta_SPH, U_R = eta_R sqrt(g/d),
                     U_b(t+dt) = U_target(t+dt) + U_R,
                     X_b(t+dt) = X_b(t) + (U_b(t+dt) + U_b(t)) dt/2,
                     optionally with a drift correction -X_mean / tau that pulls the mean
                     paddle position back to rest.
``MultiFrequencyPiston``  SPHysics decks' piston with several frequencies blended by tanh.
``PrescribedMotion`` piston following a table (time, x, u), linear interpolation.
``Flap``             piston-flap hinged below the bed (SPHysics paddle type 2).
``GateMotion``        a wall lifted with constant velocity from a start time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from . import waves

Kinematics = tuple[float, float, float, float, float, float]   # X, Z, theta, U, W, omega


class Controller(Protocol):
    """What the run loop needs from a wave maker (or any moving boundary group)."""

    group: str

    def kinematics(self, t: float, dt: float) -> tuple[Kinematics, Kinematics]:
        """Kinematics at t + dt/2 and t + dt (called once per step, before it)."""

    def commit(self) -> None:
        """The step was taken: the end-of-step kinematics become the current state."""

    def observe(self, t: float, eta_measured: float) -> None:
        """Free-surface elevation measured at the paddle gauge after the step (time t)."""

    def gauge_position(self) -> float | None:
        """Absolute x of the paddle gauge now, or None if the controller has none."""

    def record(self) -> dict[str, float]:
        """Values stored in /paddle (x, u, u_target, eta_target, eta_measured, eta_reflected)."""

    def state(self) -> dict:
        """Everything needed to continue after a restart."""

    def restore(self, state: dict) -> None: ...


def piston(x: float, u: float) -> Kinematics:
    return (x, 0.0, 0.0, u, 0.0, 0.0)


@dataclass
class _PistonBase:
    """Common bookkeeping of piston-type controllers."""
    x_rest: float
    gauge_offset: float
    group: str = "paddle"
    x: float = 0.0          # displacement from rest now
    u: float = 0.0
    _next: tuple[float, float] = (0.0, 0.0)
    _rec: dict = field(default_factory=dict)

    gauge_count: int = 1       # a strip of gauges, gauge_spacing apart from gauge_offset on
    gauge_spacing: float = 0.0

    def gauge_position(self) -> float | None:
        return self.x_rest + self.x + self.gauge_offset

    def gauge_offsets(self) -> np.ndarray:
        """Distances of the absorption gauges in front of the paddle: one, or a strip whose
        mean elevation is what the controller is told (meant to average out a motion of the
        SPH surface next to the paddle that differs from column to column; in the validation
        flume it did not lower the wave the absorbing paddle sends out by itself:
        docs/validation.md, irregular waves)."""
        return self.gauge_offset + self.gauge_spacing * np.arange(self.gauge_count)

    def gauge_positions(self) -> np.ndarray | float:
        """x of the absorption gauge(s) now: a float for one gauge (the time loop asks every
        step, where a numpy array costs more than the rest of the controller), else the strip."""
        if self.gauge_count == 1:
            return self.x_rest + self.x + self.gauge_offset
        return self.x_rest + self.x + self.gauge_offsets()

    def _target_at_gauges(self, t: float) -> float:
        """The target elevation at the (moving) gauges, averaged as the measurement is."""
        if self.gauge_count == 1:
            return float(self.wave.elevation(self.x + self.gauge_offset, t))
        return float(np.mean(self.wave.elevation(self.x + self.gauge_offsets(), t)))

    def commit(self) -> None:
        self.x, self.u = self._next

    def record(self) -> dict[str, float]:
        out = {"x": self.x, "u": self.u, "u_target": math.nan, "eta_target": math.nan,
               "eta_measured": math.nan, "eta_reflected": math.nan}
        out.update(self._rec)
        return out

    def state(self) -> dict:
        return {"x": self.x, "u": self.u, "rec": dict(self._rec)}

    def restore(self, state: dict) -> None:
        self.x = float(state["x"])
        self.u = float(state["u"])
        self._rec = dict(state.get("rec", {}))


@dataclass
class PlainPiston(_PistonBase):
    """A piston following the target motion exactly (no absorption)."""
    wave: object = None

    def kinematics(self, t: float, dt: float):
        xm, um = float(self.wave.paddle_position(t + 0.5 * dt)), float(self.wave.paddle_velocity(t + 0.5 * dt))
        xe, ue = float(self.wave.paddle_position(t + dt)), float(self.wave.paddle_velocity(t + dt))
        self._next = (xe, ue)
        return piston(xm, um), piston(xe, ue)

    def observe(self, t: float, eta_measured: float) -> None:
        target = self._target_at_gauges(t)
        self._rec = {"u_target": float(self.wave.paddle_velocity(t)), "eta_target": target,
                     "eta_measured": eta_measured, "eta_reflected": target - eta_measured}


@dataclass
class AbsorbingPiston(_PistonBase):
    """Active absorption with the linear long-wave correction of Schaffer & Klopman (2000),
    as in Didier & Neves (2012), Eqs. 13-17."""
    wave: object = None
    depth: float = 1.0
    g: float = waves.G
    drift_correction: bool = False
    drift_time_constant: float = 20.0
    highpass_time_constant: float = 0.0
    eta_reflected: float = 0.0
    x_mean: float = 0.0     # low-pass filtered paddle drift (displacement minus target)
    eta_r_mean: float = 0.0  # low-pass filtered eta_R (the slow part the high-pass removes)
    delay: float = 0.0      # s: eta_R is used this long after it was measured (absorber_delay)
    shelf_level: float = 1.0  # dispersive gain: a in H(s) = a + (1 - a) / (1 + s / shelf_pole)
    shelf_pole: float = 0.0   # rad/s; 0: the long-wave gain alone
    _hist: list = field(default_factory=list)   # recent (t, eta_R) for the delay
    _lp: list = field(default_factory=lambda: [0.0, 0.0, 0.0])   # shelf's low-pass: t, input, output

    _dt: float = 0.0

    def kinematics(self, t: float, dt: float):
        self._dt = dt
        u_target = float(self.wave.paddle_velocity(t + dt))
        u_r = self.eta_reflected * math.sqrt(self.g / self.depth)       # Eq. 15
        u_new = u_target + u_r                                          # Eq. 16
        if self.drift_correction:
            # Schaffer & Klopman: a slow restoring velocity towards the mean rest position
            u_new -= self.x_mean / self.drift_time_constant
        x_new = self.x + 0.5 * (u_new + self.u) * dt                    # Eq. 17 (trapezoid)
        self._next = (x_new, u_new)
        return piston(0.5 * (self.x + x_new), 0.5 * (self.u + u_new)), piston(x_new, u_new)

    def observe(self, t: float, eta_measured: float) -> None:
        target = self._target_at_gauges(t)   # moving gauge
        if math.isfinite(eta_measured):
            eta_r = target - eta_measured                                   # Eq. 13
            if self.highpass_time_constant > 0.0:
                # one-pole high-pass: a slow change of the mean level at the gauge (set-up,
                # a still-water level that creeps) is not a reflected wave; left in, it
                # drives the paddle away at a steady eta sqrt(g/d)
                a = min(1.0, self._dt / self.highpass_time_constant)
                self.eta_r_mean += a * (eta_r - self.eta_r_mean)
                eta_r -= self.eta_r_mean
            eta_r = self._delayed(t, eta_r) if self.delay > 0.0 else eta_r
            self.eta_reflected = self._shelf(t, eta_r) if self.shelf_pole > 0.0 else eta_r
        if self.drift_correction:
            # exponential moving average of the displacement away from the target motion
            drift = self.x - float(self.wave.paddle_position(t))
            a = min(1.0, self._dt / self.drift_time_constant)
            self.x_mean += a * (drift - self.x_mean)
        self._rec = {"u_target": float(self.wave.paddle_velocity(t)), "eta_target": target,
                     "eta_measured": eta_measured, "eta_reflected": self.eta_reflected}

    def _delayed(self, t: float, eta_r: float) -> float:
        """eta_R measured at t - delay (linear interpolation; 0 before the first sample).

        The gauge is D = gauge_offset in front of the paddle, so a reflected wave passes it
        D/c before it reaches the paddle: used at once, eta_R leads the wave at the paddle by
        k D.  Delayed by D/c (c = sqrt(g d), the long-wave speed of the absorber's own
        theory) the correction and the wave it cancels meet at the paddle: with the loop
        through the correction's own wave, the long-wave absorption becomes exact instead of
        leaving a reflection of about k D / 2."""
        self._hist.append((t, eta_r))
        ts = t - self.delay
        while len(self._hist) > 1 and self._hist[1][0] <= ts:
            self._hist.pop(0)
        t0, e0 = self._hist[0]
        if ts < t0:
            return 0.0                      # not measured yet: nothing reflected
        if len(self._hist) == 1:
            return e0
        t1, e1 = self._hist[1]
        return e0 + (e1 - e0) * (ts - t0) / (t1 - t0)

    def initial_record(self, t: float, eta_measured: float) -> None:
        """The record of the start (before any step), without touching the absorber's state:
        the target at t and what the gauge reads, nothing reflected yet."""
        self._rec = {"u_target": float(self.wave.paddle_velocity(t)), "eta_target": self._target_at_gauges(t),
                     "eta_measured": eta_measured, "eta_reflected": self.eta_reflected}

    def _shelf(self, t: float, eta_r: float) -> float:
        """The dispersive gain's filter H(s) = a + (1 - a) / (1 + s / w_p) (see
        :func:`fit_dispersive_absorber`).  The one-pole low-pass dy/dt = w_p (x - y) is
        integrated exactly for an input linear over the step, whatever the step."""
        t0, x0, y = self._lp
        h, w = t - t0, self.shelf_pole
        if h > 0.0:
            slope = (eta_r - x0) / h
            y = eta_r - slope / w + (y - x0 + slope / w) * math.exp(-w * h)
            self._lp = [t, eta_r, y]
        return self.shelf_level * eta_r + (1.0 - self.shelf_level) * y

    def state(self) -> dict:
        s = super().state()
        s.update(eta_reflected=self.eta_reflected, x_mean=self.x_mean, eta_r_mean=self.eta_r_mean,
                 history=[list(h) for h in self._hist], shelf=list(self._lp))
        return s

    def restore(self, state: dict) -> None:
        super().restore(state)
        self.eta_reflected = float(state.get("eta_reflected", 0.0))
        self.x_mean = float(state.get("x_mean", 0.0))
        self.eta_r_mean = float(state.get("eta_r_mean", 0.0))
        self._hist = [(float(a), float(b)) for a, b in state.get("history", [])]
        self._lp = [float(v) for v in state.get("shelf", [0.0, 0.0, 0.0])]


class _OpenLoop(_PistonBase):
    """A piston moved by a motion x(t), u(t) it is given (_xu), not by what it measures."""

    def _xu(self, t: float) -> tuple[float, float]:
        raise NotImplementedError

    def kinematics(self, t: float, dt: float):
        xm, um = self._xu(t + 0.5 * dt)
        xe, ue = self._xu(t + dt)
        self._next = (xe, ue)
        return piston(xm, um), piston(xe, ue)

    def observe(self, t: float, eta_measured: float) -> None:
        self._rec = {"eta_measured": eta_measured}


@dataclass
class MultiFrequencyPiston(_OpenLoop):
    """SPHysics' piston with several frequencies [[A, T, phase, t_start], ...]: each
    component k is switched in around its start time by tanh(t - t_k) (1 s time constant),
    x = sum_k A_k f_k(t) sin(2 pi (t - t_k)/T_k + phase_k)."""
    strokes: list = field(default_factory=list)

    def _xu(self, t: float) -> tuple[float, float]:
        x = u = 0.0
        for amp, period, phase, t0 in self.strokes:
            if period <= 0:
                continue
            w = 2 * math.pi / period
            f = 0.5 * (1.0 + math.tanh(t - t0)) if len(self.strokes) > 1 else 1.0
            if t < t0 and len(self.strokes) == 1:
                continue
            x += amp * f * math.sin(w * (t - t0) + phase)
            u += amp * f * w * math.cos(w * (t - t0) + phase)
        return x, u


@dataclass
class PrescribedMotion(_OpenLoop):
    """Piston motion from a table: absolute x(t) and u(t), linearly interpolated; held at
    the last value after the end of the table."""
    time: np.ndarray = None
    x_abs: np.ndarray = None
    u_abs: np.ndarray = None

    def _xu(self, t: float) -> tuple[float, float]:
        x = float(np.interp(t, self.time, self.x_abs)) - self.x_rest
        u = float(np.interp(t, self.time, self.u_abs)) if t <= self.time[-1] else 0.0
        return x, u


@dataclass
class Flap(_PistonBase):
    """Piston-flap hinged a distance `hinge_depth` below the bed (SPHysics type 2): the
    horizontal displacement at the still water level is (S/2) sin(wt), i.e. a rotation by
    theta = -atan(S/2 sin(wt) / (d + l)) about the hinge."""
    strokes: list = field(default_factory=list)    # [[stroke, period, phase, t0], ...]
    arm: float = 1.0                               # hinge to still water level (d + l)

    def _theta(self, t: float) -> tuple[float, float]:
        disp = vel = 0.0
        for stroke, period, phase, t0 in self.strokes:
            if period <= 0 or t < t0:
                continue
            w = 2 * math.pi / period
            disp += 0.5 * stroke * math.sin(w * (t - t0) + phase)
            vel += 0.5 * stroke * w * math.cos(w * (t - t0) + phase)
        theta = -math.atan2(disp, self.arm)
        omega = -vel * self.arm / (self.arm ** 2 + disp ** 2)
        return theta, omega

    def kinematics(self, t: float, dt: float):
        tm, om = self._theta(t + 0.5 * dt)
        te, oe = self._theta(t + dt)
        self._next = (te, oe)
        return (0.0, 0.0, tm, 0.0, 0.0, om), (0.0, 0.0, te, 0.0, 0.0, oe)

    def gauge_position(self) -> float | None:
        return None

    def observe(self, t: float, eta_measured: float) -> None:
        self._rec = {}


@dataclass
class GateMotion:
    """A gate moving with constant velocity (u, w) from start_time (SPHysics gates)."""
    group: str
    velocity: tuple[float, float]
    start_time: float
    _pos: tuple[float, float] = (0.0, 0.0)
    _next: tuple[float, float] = (0.0, 0.0)

    def _at(self, t: float):
        s = max(0.0, t - self.start_time)
        moving = t >= self.start_time
        u, w = self.velocity if moving else (0.0, 0.0)
        return (self.velocity[0] * s, self.velocity[1] * s, 0.0, u, w, 0.0)

    def kinematics(self, t: float, dt: float):
        return self._at(t + 0.5 * dt), self._at(t + dt)

    def commit(self) -> None:
        pass

    def observe(self, t: float, eta_measured: float) -> None:
        pass

    def gauge_position(self) -> float | None:
        return None

    def record(self) -> dict[str, float]:
        return {}

    def state(self) -> dict:
        return {}

    def restore(self, state: dict) -> None:
        pass


def absorber_reflection(response, f, depth: float, gauge_offset: float, g: float = waves.G,
                        paddle_response=1.0, near_field: bool = False):
    """Linear reflection coefficient of an absorbing piston whose correction is
    U_R = sqrt(g/d) H(f) eta_R, eta_R read `gauge_offset` in front of the paddle.

    A wave R comes at the paddle; the paddle sends back R + A, where A = (T/w) U_R is the
    wave its correction makes (T = H/S of Biesel's piston).  The gauge reads the arriving wave
    R e^{ikD} and the one leaving (R + A) e^{-ikD}.  With K = T sqrt(g/d) H / w the loop
    gives (R + A) / R = (1 - K e^{ikD}) / (1 + K e^{-ikD}): the absorption is exact when
    K = e^{-ikD}, i.e. the gain w / T(kd) (Schaffer & Klopman 2000) and the delay D / c.

    `gauge_offset` may be a sequence, a strip of gauges whose mean elevation is used: the
    gauge's terms (e^{-ikD}, cos kD, E) become their means over the strip.

    `near_field`: the gauge also reads the paddle's local wave, E X (waves.piston_near_field,
    in phase with the displacement X).  `paddle_response` rho (complex, per f): the wave of the
    paddle as its gauge reads it, relative to that theory (analysis.paddle_response).  Then,
    with s = sqrt(g/d) and P = rho (i T e^{-ikD} + E), the loop gives
    (R + A) / R = 1 - 2 s H rho i T cos(kD) / (i w + s H P); with rho = 1 and E = 0 it is the
    expression above."""
    f = np.asarray(f, dtype=float)
    k = np.asarray(waves.wavenumber(1.0 / f, depth, g))
    om = 2.0 * np.pi * f
    T = np.asarray(waves.biesel_piston(k * depth))
    s = math.sqrt(g / depth)
    offsets = np.atleast_1d(np.asarray(gauge_offset, dtype=float))
    E = np.mean([np.asarray(waves.piston_near_field(f, depth, D, g)) for D in offsets], axis=0) if near_field else 0.0
    H, rho = np.asarray(response), np.asarray(paddle_response)
    P = rho * (1j * T * np.mean([np.exp(-1j * k * D) for D in offsets], axis=0) + E)
    cos_kd = np.mean([np.cos(k * D) for D in offsets], axis=0)
    return np.abs(1.0 - 2.0 * s * H * rho * 1j * T * cos_kd / (1j * om + s * H * P))


def shelf_response(f, level: float, pole: float, delay: float):
    """H(f) of the dispersive absorber: (a + (1 - a) / (1 + i w / w_p)) e^{-i w delay}."""
    om = 2.0 * np.pi * np.asarray(f, dtype=float)
    return (level + (1.0 - level) / (1.0 + 1j * om / pole)) * np.exp(-1j * om * delay)


@dataclass
class DispersiveFit:
    level: float          # a: the gain at high frequency relative to the long-wave one
    pole: float           # rad/s
    delay: float          # s
    band: tuple           # Hz
    kr_max: float         # largest linear reflection over the band
    kr_long_wave: float   # the same with the long-wave gain and the delay D / sqrt(g d)


def fit_dispersive_absorber(depth: float, gauge_offset, band, g: float = waves.G,
                            paddle_response=None) -> DispersiveFit:
    """A causal filter H(s) e^{-s tau}, H(s) = a + (1 - a) / (1 + s / w_p), that brings the
    long-wave correction eta_R sqrt(g/d) to the exact one over the band.

    The exact correction, w / T(kd) with the delay D / c(w) (:func:`absorber_reflection`), is
    not causal as a filter of eta_R (its gain falls from 1 at kd -> 0 to about 0.83 at
    kd = 1.5, with no phase to go with it), so, as Schaffer & Klopman (2000) fit theirs, the
    filter is fitted in the band: the three parameters minimise the rms of the reflection
    over 40 frequencies of the band (grid search, refined twice).  H(0) = 1 keeps the
    long-wave behaviour for slow motions; at high frequency the gain tends to a < 1.

    `paddle_response`: [[f, gain, phase in degrees], ...], the paddle's wave at its gauge
    measured relative to linear theory (analysis.paddle_response; the case's
    `paddle.absorber_response`).  The filter is then fitted to the loop of that paddle, with
    the gauge's near field (:func:`absorber_reflection`), as a physical flume's absorber is
    fitted to its measured transfer function; gain and phase are interpolated linearly in f
    and held at the end values outside the table."""
    f_lo, f_hi = float(band[0]), float(band[1])
    f = np.linspace(f_lo, f_hi, 40)
    rho, near = 1.0, paddle_response is not None
    if near:
        tab = np.asarray(paddle_response, dtype=float)
        rho = np.interp(f, tab[:, 0], tab[:, 1]) * np.exp(1j * np.radians(np.interp(f, tab[:, 0], tab[:, 2])))
    c0 = math.sqrt(g * depth)
    tau0 = float(np.mean(gauge_offset)) / c0    # a strip: its mean distance
    # search ranges: the level, the pole (log) and the delay, refined around the best point
    # a measured paddle that lags may need a phase lead: a high shelf, a > 1
    a_max = 2.0 if near else 1.0
    lv, lp, td = np.linspace(0.3, a_max, 36), \
        np.linspace(math.log(0.05 * f_lo), math.log(20 * f_hi), 50), np.linspace(0.0, 3.0 * tau0, 31)
    best = None
    for _ in range(3):
        # (level, pole, delay, f): the wavenumbers only for the band's frequencies (last axis)
        rms = np.stack([np.sqrt(np.mean(absorber_reflection(
            shelf_response(f, a, np.exp(lp)[:, None, None] * 2 * np.pi, td[None, :, None]),
            f, depth, gauge_offset, g, rho, near) ** 2, axis=-1)) for a in lv])
        i, j, m = np.unravel_index(np.argmin(rms), rms.shape)
        best = (lv[i], math.exp(lp[j]) * 2 * math.pi, td[m])
        dl, dlp, dt = lv[1] - lv[0], lp[1] - lp[0], td[1] - td[0]
        lv = np.clip(np.linspace(lv[i] - dl, lv[i] + dl, 21), 0.05, a_max)
        lp = np.linspace(lp[j] - dlp, lp[j] + dlp, 21)
        td = np.clip(np.linspace(td[m] - dt, td[m] + dt, 21), 0.0, None)
    level, pole, delay = (float(v) for v in best)
    kr = absorber_reflection(shelf_response(f, level, pole, delay), f, depth, gauge_offset, g, rho, near)
    kr0 = absorber_reflection(np.exp(-2j * np.pi * f * tau0), f, depth, gauge_offset, g, rho, near)
    return DispersiveFit(level, pole, delay, (f_lo, f_hi), float(np.max(kr)), float(np.max(kr0)))


def target_wave(case):
    """The target wave of a case (RegularWave, UnifiedWave or IrregularWave), depth at the paddle."""
    from .case import bed_height
    depth = case.water.still_water_depth - bed_height(case.flume.bed, case.paddle.x)
    wv = case.wave
    if wv.type == "irregular":
        return waves.IrregularWave(hs=wv.hs, tp=wv.tp, depth=depth, spectrum=wv.spectrum,
                                   gamma=wv.gamma, seed=wv.seed, n_components=wv.components,
                                   ramp_duration=wv.ramp, repeat_period=wv.repeat_period,
                                   gains=tuple(map(tuple, wv.gains)), g=case.physics.g)
    if wv.stream_function:
        from .streamfunction import UnifiedWave
        return UnifiedWave(height=wv.height, period=wv.period, depth=depth, g=case.physics.g,
                           ramp_duration=wv.ramp, phase=wv.phase)
    return waves.RegularWave(height=wv.height, period=wv.period, depth=depth, g=case.physics.g,
                             ramp_duration=wv.ramp, phase=wv.phase, second_order=wv.second_order)


class StoppedWave:
    """A target wave switched off after stop_time with a tanh ramp-down (absorption tests)."""

    def __init__(self, wave, stop_time: float, ramp: float):
        self.wave, self.stop, self.ramp = wave, stop_time, max(ramp, 1e-9)

    def _f(self, t):
        t = t if waves._scalar(t) else np.asarray(t, float)
        return 1.0 - waves.ramp(t - self.stop, self.ramp)

    def paddle_position(self, t):
        return self.wave.paddle_position(t) * self._f(t)

    def paddle_velocity(self, t):
        # d/dt (X f) = U f + X f', f' = -ramp'(t - stop): the rate of paddle_position
        t = t if waves._scalar(t) else np.asarray(t, float)
        return (self.wave.paddle_velocity(t) * self._f(t)
                - self.wave.paddle_position(t) * waves.ramp_rate(t - self.stop, self.ramp))

    def elevation(self, x, t):
        # the wave of the velocity above: f eta + f' (quadrature part), f' = -ramp'(t - stop)
        t = t if waves._scalar(t) else np.asarray(t, float)
        return (self.wave.elevation(x, t) * self._f(t)
                - self.wave.elevation_quadrature(x, t) * waves.ramp_rate(t - self.stop, self.ramp))
