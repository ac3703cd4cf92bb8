"""Results analysis of a flume run: the tables and figures of Didier & Neves (2012).

:func:`analyse_run` reads a ``run.h5`` (layout in :mod:`pysph_driver.output`) and returns a
printable text table: run summary, reflection (Mansard & Funke with the case's separation
gauges, Goda & Suzuki with the first two as a cross-check, the direct estimate at the paddle),
zero-crossing statistics per gauge, per-wave force peaks per structure, the paddle drift and
the mean free surface at the paddle gauge.  With ``figures=DIR`` it also draws the paper's
Figs. 4-9 (and Figs. 10-11 with ``against=``, a second run, e.g. without absorption); see
:mod:`pysph_driver.plots`.  :func:`analyse` gives the same results as Python objects.

Every time series is resampled onto the uniform grid ``k dt`` (``dt = time.probe_interval``)
before the analysis: the probes sample at the first step after each ``k dt``, so the raw
times jitter by up to one time step.  The analysis window defaults to ``[ramp + 3 T, end of
record]``; the spectral separations use the largest whole number of periods inside it (from
its start), since regular waves analysed over a fractional number of periods leak (see
:mod:`pysph_driver.analysis`).  A record too short for that window is analysed over its last
whole periods instead, and the table says so.  Nothing here raises on short or unstable
runs: a value the data cannot give is printed ``n/a`` with the reason in the notes.
"""
from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import analysis as an

log = logging.getLogger(__name__)

NA = "n/a"
#: minimum number of whole wave periods in the window for a spectral separation
MIN_SPECTRAL_PERIODS = 2
#: at most this fraction of a record's samples may be missing (dry gauge) and filled in
MAX_MISSING_FRACTION = 0.05

# The paper's values (Didier & Neves 2012), printed beside ours for the breakwater case.
PAPER = {
    "dp": "0.00397",
    "particles": "69,692",
    "simulated time": "40 s",
    "Kr_mf": "0.47",
    "paddle_ratio": "0.42",
    "height_variation_2.0": "0.004 abs. / 0.023 none",
    "force_peak": "~130 abs. / ~320 none",
    "mean_eta_paddle": "0.001",
}


# ---------------------------------------------------------------------------------------
# loading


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
                   force=force, snapshot_times=snap_t, force_step_max=step_max)


# ---------------------------------------------------------------------------------------
# results


@dataclass
class ForceStats:
    name: str
    n_waves: int
    t_max: np.ndarray
    peaks: np.ndarray
    mean_peak: float
    max_peak: float
    overall_max: float
    t_overall_max: float
    mean_fx: float
    n_second: int
    mean_second: float
    t_second: np.ndarray
    second: np.ndarray
    # the same waves' peaks over every step (the record's step maxima), NaN without them
    step_peaks: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mean_step_peak: float = float("nan")
    step_max: float = float("nan")


@dataclass
class RunAnalysis:
    """Everything :func:`analyse_run` prints, as numbers (NaN / None where n/a)."""

    run: RunData
    window: tuple[float, float] | None
    window_note: str | None
    spectral_window: tuple[float, float] | None
    mf: an.Separation | None = None
    mf_fundamental: an.Separation | None = None
    gs: an.Separation | None = None
    paddle_reflection: an.PaddleReflection | None = None
    gauges: dict = field(default_factory=dict)        # x -> WaveStatistics | None
    forces: dict = field(default_factory=dict)        # name -> ForceStats | None
    paddle: dict = field(default_factory=dict)        # mean_x, drift, excursion, mean_eta, ...
    notes: dict = field(default_factory=dict)         # section -> [str]

    def note(self, section: str, text: str) -> None:
        self.notes.setdefault(section, []).append(text)


def _fill(y: np.ndarray) -> tuple[np.ndarray | None, int]:
    """Fill isolated NaNs (dry gauge, missing sample) by linear interpolation.
    Returns (None, n_missing) if more than MAX_MISSING_FRACTION is missing."""
    bad = ~np.isfinite(y)
    nb = int(np.count_nonzero(bad))
    if nb == 0:
        return y, 0
    if nb > MAX_MISSING_FRACTION * y.size or nb > y.size - 2:
        return None, nb
    i = np.arange(y.size)
    out = y.copy()
    out[bad] = np.interp(i[bad], i[~bad], y[~bad])
    return out, nb


def _select(t: np.ndarray, win: tuple[float, float]) -> np.ndarray:
    return (t >= win[0] - 1e-9) & (t <= win[1] + 1e-9)


def default_window(rd: RunData) -> tuple[tuple[float, float] | None, str | None]:
    """[ramp + 3 T, end of record]; if that holds fewer than MIN_SPECTRAL_PERIODS periods, the
    last whole periods of the record (a fallback, with a note); None if there is no record."""
    t_end, t_start = rd.t_end, rd.t_start
    T = rd.period
    if not (math.isfinite(t_end) and t_end > t_start):
        return None, "the run holds no time series"
    ramp = float(rd.case.wave.ramp)
    t0 = ramp + 3.0 * T
    if t_end - t0 >= MIN_SPECTRAL_PERIODS * T - 1e-9:
        return (t0, t_end), None
    avail = int(math.floor((t_end - t_start) / T + 1e-9))
    n = min(avail, max(MIN_SPECTRAL_PERIODS, int(math.floor((t_end - ramp) / T + 1e-9))))
    why = (f"record too short for the default window (ramp {ramp:g} s + 3 T = {t0:.3g} s to the end, "
           f"at least {MIN_SPECTRAL_PERIODS} T; the record ends at {t_end:.3g} s)")
    if n >= 1:
        win = (t_end - n * T, t_end)
        return win, (f"{why}: analysed over its last {n} period(s) {win[0]:.3f}-{win[1]:.3f} s "
                     f"instead; the start-up transient is included, not comparable with the paper")
    return (t_start, t_end), f"{why}: less than one wave period recorded ({t_end - t_start:.3g} s)"


def spectral_window(win, period: float, wave) -> tuple[tuple[float, float] | None, str | None]:
    """The part of the window the spectra and the separation use, and a note.

    Regular waves: whole wave periods (at least MIN_SPECTRAL_PERIODS).  Irregular waves with
    a repeat period: whole repeat periods, the only windows whose Fourier bins hold the
    components exactly; over a part of one, energy leaks between bins whose wavenumbers
    differ across the gauges, and Mansard & Funke's separation then moves 10-20 % of the
    wave into the other direction (a perfect absorber read 14-18 % over 8.5 s of a 19.5 s
    repeat period in the linear flume of tools/irregular_synthetic.py)."""
    if win is None:
        return None, None
    length = win[1] - win[0]
    repeat = getattr(wave, "repeat_period", None) if getattr(wave, "type", "regular") == "irregular" else None
    if repeat:
        n = int(math.floor(length / repeat + 1e-6))
        if n >= 1:
            return (win[0], win[0] + n * repeat), None
    nper = int(math.floor(length / period + 1e-6))
    spec = (win[0], win[0] + nper * period) if nper >= MIN_SPECTRAL_PERIODS else None
    if spec is None or getattr(wave, "type", "regular") != "irregular":
        return spec, None
    why = (f"the window ({length:.3g} s) holds less than one repeat period ({repeat:g} s)" if repeat else
           "the wave has no repeat period (wave.repeat_period)")
    return spec, (f"{why}: the spectra leak between frequencies and the separation can put 10-20 % of "
                  "the wave in the other direction; read Kr with care")


def analyse(run, window=None) -> RunAnalysis:
    """Analyse one run (path or :class:`RunData`); see the module docstring."""
    rd = run if isinstance(run, RunData) else load_run(run)
    note = None
    if window is not None:
        a, b = (float(v) for v in window)
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            from .errors import InputError
            raise InputError(f"the window must satisfy T0 < T1, got {a:g} {b:g}", "--window")
        win = (a, b)
        if math.isfinite(rd.t_end) and (b > rd.t_end + rd.dt or a < rd.t_start - rd.dt):
            lo, hi = max(a, rd.t_start), min(b, rd.t_end)
            if hi > lo:
                note = (f"window {a:g}-{b:g} s clipped to the record: {lo:.3f}-{hi:.3f} s")
                win = (lo, hi)
            else:
                note = f"window {a:g}-{b:g} s lies outside the record ({rd.t_start:.3f}-{rd.t_end:.3f} s)"
                win = None
    else:
        win, note = default_window(rd)
    rd.window = win
    spec, spec_note = spectral_window(win, rd.period, rd.case.wave)
    ra = RunAnalysis(run=rd, window=win, window_note=note, spectral_window=spec)
    if note:
        log.warning("%s: %s", rd.label, note)
        ra.note("Run", note)
    if spec_note:
        ra.note("Reflection", spec_note)
    status = str(rd.info.get("status", "unknown"))
    if status != "completed":
        ra.note("Run", f"status {status}: {rd.info.get('message', 'no run record (killed?)')}")
    _reflection(ra)
    _gauges(ra)
    _forces(ra)
    _paddle(ra)
    return ra


def _window_samples(t: np.ndarray, y: np.ndarray, win) -> tuple[np.ndarray, np.ndarray]:
    sel = _select(t, win)
    return t[sel], y[..., sel]


def _spectral_samples(t: np.ndarray, Y: np.ndarray, spec, dt: float):
    """Samples from spec[0] spanning spec[1] - spec[0] exactly (n = round(length / dt))."""
    i0 = int(np.searchsorted(t, spec[0] - 1e-9))
    n = int(round((spec[1] - spec[0]) / dt))
    if i0 + n > t.size:
        n = t.size - i0
    return t[i0:i0 + n], Y[..., i0:i0 + n]


def _reflection(ra: RunAnalysis) -> None:
    rd, S = ra.run, "Reflection"
    case = rd.case
    tg, gx, eta = rd.gauges
    sep = sorted(float(v) for v in case.probes.separation_gauges)
    if ra.spectral_window is None:
        why = ("no analysis window" if ra.window is None else
               f"the window {ra.window[0]:.3f}-{ra.window[1]:.3f} s holds fewer than "
               f"{MIN_SPECTRAL_PERIODS} wave periods (T = {rd.period:g} s)")
        ra.note(S, f"separation n/a: {why}")
    elif len(sep) < 2:
        ra.note(S, "separation n/a: the case has no probes.separation_gauges")
    elif tg.size == 0:
        ra.note(S, "separation n/a: no /gauges record")
    else:
        rows = []
        for x in sep:
            m = np.flatnonzero(np.isclose(gx, x, atol=1e-6))
            rows.append(int(m[0]) if m.size else -1)
        if min(rows) < 0:
            missing = [x for x, r in zip(sep, rows) if r < 0]
            ra.note(S, f"separation n/a: no gauge record at x = {missing} m in /gauges/x")
        else:
            from .case import bed_height
            depths = [case.water.still_water_depth - bed_height(case.flume.bed, x) for x in sep]
            depth = depths[0]
            if max(depths) - min(depths) > 1e-3 * depth:
                ra.note(S, f"the separation gauges stand in different depths {depths}; using {depth:.4g} m")
            ts, E = _spectral_samples(tg, eta[rows], ra.spectral_window, rd.dt)
            filled = []
            for i in range(E.shape[0]):
                y, nb = _fill(E[i])
                if y is None:
                    filled = None
                    ra.note(S, f"separation n/a: gauge x = {sep[i]:g} m misses {nb} of {E.shape[1]} "
                               f"samples in the window (dry or lost)")
                    break
                if nb:
                    ra.note(S, f"gauge x = {sep[i]:g} m: {nb} missing samples interpolated")
                filled.append(y)
            if filled is not None and ts.size >= 8:
                E = np.vstack(filled)
                if len(sep) >= 3:
                    try:
                        ra.mf = an.mansard_funke(E[:3], sep[:3], rd.dt, depth, g=case.physics.g)
                        for msg in ra.mf.messages:
                            ra.note(S, msg)
                    except ValueError as exc:
                        ra.note(S, f"Mansard & Funke n/a: {exc}")
                    try:
                        f0 = 1.0 / rd.period
                        ra.mf_fundamental = an.mansard_funke(E[:3], sep[:3], rd.dt, depth,
                                                             band=(0.5 * f0, 1.5 * f0), g=case.physics.g)
                    except ValueError as exc:
                        ra.note(S, f"Mansard & Funke (fundamental band) n/a: {exc}")
                else:
                    ra.note(S, "Mansard & Funke n/a: needs three separation gauges")
                try:
                    ra.gs = an.goda_suzuki(E[0], E[1], sep[1] - sep[0], rd.dt, depth, g=case.physics.g)
                    for msg in ra.gs.messages:
                        ra.note(S, msg)
                except ValueError as exc:
                    ra.note(S, f"Goda & Suzuki n/a: {exc}")
                for s in (ra.mf, ra.gs):
                    if s is not None and math.isfinite(s.Kr) and s.Kr > 1.0:
                        ra.note(S, f"{s.method}: Kr = {s.Kr:.3g} > 1: check the gauges and the window")
                if ra.mf is not None and rd.height > 0:
                    r = ra.mf.H_incident / rd.height
                    if not 0.5 < r < 1.5:
                        ra.note(S, f"the incident height {ra.mf.H_incident:.4g} m is {r:.2f} x the target "
                                   f"{rd.height:g} m")
            elif filled is not None:
                ra.note(S, "separation n/a: fewer than 8 samples in the window")
    # direct estimate at the paddle
    pad = rd.paddle
    if ra.window is None:
        ra.note(S, "paddle estimate n/a: no analysis window")
    elif not pad or "eta_reflected" not in pad:
        ra.note(S, "paddle estimate n/a: no /paddle/eta_reflected record")
    else:
        tw, yr = _window_samples(pad["time"], pad["eta_reflected"], ra.window)
        y, nb = _fill(yr) if yr.size else (None, 0)
        if y is None or y.size < 2:
            ra.note(S, f"paddle estimate n/a: eta_reflected has {y.size if y is not None else yr.size - nb} "
                       f"usable samples in the window")
        else:
            a_target = 0.5 * rd.height
            try:
                ra.paddle_reflection = an.reflection_at_paddle(y, a_target, rd.dt, window=ra.window,
                                                               t0=float(tw[0]))
            except ValueError as exc:
                ra.note(S, f"paddle estimate n/a: {exc}")


def _gauges(ra: RunAnalysis) -> None:
    rd, S = ra.run, "Gauges"
    tg, gx, eta = rd.gauges
    if tg.size == 0:
        ra.note(S, "no /gauges record")
        return
    for i in np.argsort(gx, kind="stable"):
        x = float(gx[i])
        ra.gauges[x] = None
        if ra.window is None:
            continue
        tw, y = _window_samples(tg, eta[i], ra.window)
        y, nb = _fill(y) if y.size else (None, 0)
        if y is None or y.size < 3:
            ra.note(S, f"x = {_xfmt(x)} m: n/a, {nb} of {tw.size} samples in the window are missing")
            continue
        if nb:
            ra.note(S, f"x = {_xfmt(x)} m: {nb} missing samples interpolated")
        st = an.zero_crossing(y, rd.dt, t0=float(tw[0]))
        if st.n_waves == 0:
            ra.note(S, f"x = {_xfmt(x)} m: no complete wave (zero down-crossing to down-crossing) in the window")
        elif abs(st.T_mean / rd.period - 1.0) > 0.25 and rd.case.wave.type == "regular":
            ra.note(S, f"x = {_xfmt(x)} m: the zero-crossing waves have T_mean = {st.T_mean:.3g} s, not "
                       f"T = {rd.period:g} s: the window holds ripples or a transient, not the regular wave")
        ra.gauges[x] = st


def _forces(ra: RunAnalysis) -> None:
    rd, S = ra.run, "Forces"
    if rd.force is None:
        ra.note(S, "no /force record" + (" (probes.forces is empty)" if not rd.case.probes.forces
                                         else " in the run file"))
        return
    tf, names, fx = rd.force
    for j, name in enumerate(names):
        ra.forces[name] = None
        if ra.window is None:
            continue
        tw, y = _window_samples(tf, fx[j], ra.window)
        y, nb = _fill(y) if y.size else (None, 0)
        if y is None or y.size < 2:
            ra.note(S, f"{name}: n/a, fewer than 2 usable samples in the window")
            continue
        if nb:
            ra.note(S, f"{name}: {nb} missing samples interpolated")
        T = rd.period
        t0w = float(tw[0])
        win = (max(ra.window[0], t0w), ra.window[1])
        try:
            pk = an.per_wave_peaks(y, rd.dt, T, t0=t0w, window=win, second_peak=True)
        except ValueError as exc:
            ra.note(S, f"{name}: {exc}")
            continue
        imax = int(np.argmax(y))
        n = int(pk.max.size)
        # a second maximum counts when it is a real hump: the wave's force range is at least
        # 25 % of its maximum (not noise on a quasi-static force), the hump rises at least
        # 20 % of that range above the wave's minimum and the force dips at least 10 % of
        # the range between it and the main maximum (Didier & Neves: impact, then the
        # collapse of the water column)
        sec_ok = np.zeros(n, bool)
        for k in range(n):
            v2, t2 = pk.second[k], pk.t_second[k]
            if not np.isfinite(v2):
                continue
            rng = pk.max[k] - pk.min[k]
            if rng <= 0.25 * abs(pk.max[k]) or v2 - pk.min[k] < 0.2 * rng:
                continue
            a, b = sorted((t2, pk.t_max[k]))
            between = y[(tw > a) & (tw < b)]
            if between.size and v2 - between.min() >= 0.1 * rng:
                sec_ok[k] = True
        if n == 0:
            ra.note(S, f"{name}: no complete wave period (T = {T:g} s) in the window; only the maximum")
        steps = {}
        if rd.force_step_max is not None:
            _, ym = _window_samples(tf, rd.force_step_max[j], ra.window)
            ym, _nb = _fill(ym) if ym.size else (None, 0)
            if ym is not None and ym.size == y.size:
                sp = an.per_wave_peaks(ym, rd.dt, T, t0=t0w, window=win).max
                steps = {"step_peaks": sp, "step_max": float(ym.max()),
                         "mean_step_peak": float(sp.mean()) if sp.size else float("nan")}
        ra.forces[name] = ForceStats(**steps,
            name=name, n_waves=n, t_max=pk.t_max, peaks=pk.max,
            mean_peak=float(pk.max.mean()) if n else float("nan"),
            max_peak=float(pk.max.max()) if n else float("nan"),
            overall_max=float(y[imax]), t_overall_max=float(tw[imax]), mean_fx=float(y.mean()),
            n_second=int(sec_ok.sum()),
            mean_second=float(pk.second[sec_ok].mean()) if sec_ok.any() else float("nan"),
            t_second=np.where(sec_ok, pk.t_second, np.nan) if n else np.zeros(0),
            second=np.where(sec_ok, pk.second, np.nan) if n else np.zeros(0))


def running_mean(y: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples (NaN where the window leaves the record)."""
    out = np.full(y.size, np.nan)
    n = int(n)
    if n < 1 or y.size < n:
        return out
    c = np.cumsum(np.r_[0.0, y])
    m = (c[n:] - c[:-n]) / n
    h = (n - 1) // 2
    out[h:h + m.size] = m
    return out


def _paddle(ra: RunAnalysis) -> None:
    rd, S = ra.run, "Paddle"
    pad = rd.paddle
    if not pad:
        ra.note(S, "no /paddle record" + (" (the case has no paddle)" if rd.case.paddle.type == "none"
                                          else " in the run file"))
        return
    t, x = pad["time"], pad.get("x", np.zeros(0))
    P = ra.paddle
    xf = x[np.isfinite(x)]
    if xf.size:
        P["record_min"], P["record_max"] = float(xf.min()), float(xf.max())
    wave = rd.target_wave()
    if wave is not None and hasattr(wave, "stroke"):
        P["stroke_target"] = float(wave.stroke)
    else:
        ra.note(S, "target stroke n/a: not a regular target wave")
    if ra.window is None:
        return
    tw, xw = _window_samples(t, x, ra.window)
    xw, nb = _fill(xw) if xw.size else (None, 0)
    if xw is None or xw.size < 2:
        ra.note(S, "paddle position n/a: no usable samples in the window")
    else:
        P["mean_x"] = float(xw.mean())
        P["excursion"] = float(xw.max() - xw.min())
        nT = int(round(rd.period / rd.dt))
        if xw.size >= 2 * nT:
            P["drift_change"] = float(xw[-nT:].mean() - xw[:nT].mean())
        else:
            ra.note(S, "drift (last - first period) n/a: the window holds fewer than 2 periods")
        if wave is not None:
            P["mean_x_minus_target"] = float(np.mean(xw - np.asarray(wave.paddle_position(tw))))
        else:
            ra.note(S, "position - target n/a: no linear target wave for this case")
    if "eta_measured" in pad:
        _, ew = _window_samples(t, pad["eta_measured"], ra.window)
        ew, nb = _fill(ew) if ew.size else (None, 0)
        if ew is None or ew.size < 2:
            ra.note(S, "mean free surface n/a: the paddle gauge has too few finite samples in the window")
        else:
            P["mean_eta"] = float(ew.mean())
            if nb:
                ra.note(S, f"paddle gauge: {nb} missing samples interpolated")
    if "eta_target" in pad:
        _, et = _window_samples(t, pad["eta_target"], ra.window)
        et, _nb = _fill(et) if et.size else (None, 0)
        if et is not None and et.size >= 2:
            # the gauge moves with the paddle: the target elevation there has a non-zero mean
            P["mean_eta_target"] = float(et.mean())


# ---------------------------------------------------------------------------------------
# the text table


@dataclass
class Row:
    section: str
    label: str
    value: object
    fmt: str = ".4g"
    paper: str = ""

    def cell(self) -> str:
        v = self.value
        if v is None:
            return NA
        if isinstance(v, str):
            return v
        if isinstance(v, (bool, np.bool_)):
            return str(bool(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        v = float(v)
        return format(v, self.fmt) if math.isfinite(v) else NA


def _xfmt(x: float) -> str:
    """2.0 -> '2.0', 2.25 -> '2.25' (gauge positions as the paper writes them)."""
    s = f"{x:g}"
    return s if any(c in s for c in ".e") else s + ".0"


def _rows(ra: RunAnalysis, paper: bool) -> list[Row]:
    rd, R = ra.run, []
    P = PAPER if paper else {}
    add = lambda sec, label, value, fmt=".4g", pk=None: R.append(  # noqa: E731
        Row(sec, label, value, fmt, P.get(pk, "") if pk else ""))
    S = "Run"
    case = rd.case
    add(S, "case", case.name)
    add(S, "paddle control", rd.control)
    add(S, "dp [m]", float(rd.attrs.get("dp", case.particles.dp)), ".4g", "dp")
    npart, nfl = rd.attrs.get("n_particles"), rd.attrs.get("n_fluid")
    add(S, "particles (fluid)", f"{int(npart)} ({int(nfl)})" if npart is not None and nfl is not None else None,
        pk="particles")
    t_sim = rd.info.get("time", rd.t_end)
    add(S, "simulated time [s]", float(t_sim) if t_sim is not None else None, ".4g", "simulated time")
    add(S, "steps", int(rd.info["steps"]) if "steps" in rd.info else None)
    add(S, "status", str(rd.info.get("status", "no run record")))
    if "wall_time" in rd.info:
        add(S, "wall time [s]", float(rd.info["wall_time"]), ".4g")
    if "dropped" in rd.info:
        add(S, "dropped particles", int(rd.info["dropped"]))
    wv = case.wave
    add(S, "target wave", f"{wv.type} H = {rd.height:g} m, T = {rd.period:g} s, ramp {wv.ramp:g} s")
    add(S, "analysis window [s]", f"{ra.window[0]:.3f}-{ra.window[1]:.3f}" if ra.window else None)
    add(S, "spectral window [s]", (f"{ra.spectral_window[0]:.3f}-{ra.spectral_window[1]:.3f} "
                                   f"({round((ra.spectral_window[1] - ra.spectral_window[0]) / rd.period)} T)")
        if ra.spectral_window else None)

    S = "Reflection"
    sep = sorted(float(v) for v in case.probes.separation_gauges)
    mf, gs = ra.mf, ra.gs
    gtxt = ", ".join(f"{x:g}" for x in sep)
    add(S, f"M&F Kr (x = {gtxt} m)", mf.Kr if mf else None, ".3f", "Kr_mf")
    add(S, "M&F H_incident = sqrt(8 m0) [m]", mf.H_incident if mf else None, ".4f")
    add(S, "M&F H_reflected [m]", mf.H_reflected if mf else None, ".4f")
    add(S, "M&F Hm0 incident [m]", mf.Hm0_incident if mf else None, ".4f")
    add(S, "M&F Hm0 reflected [m]", mf.Hm0_reflected if mf else None, ".4f")
    add(S, "M&F band [Hz]", f"{mf.band[0]:.3g}-{mf.band[1]:.3g} (f_p {mf.f_peak:.3g}, df {mf.df:.3g})"
        if mf else None)
    add(S, "M&F excluded frequencies",
        (an._ranges(np.array([e[0] for e in mf.excluded]), mf.df) or "none") if mf else None)
    mff = ra.mf_fundamental
    add(S, "M&F Kr, fundamental 0.5-1.5/T", mff.Kr if mff else None, ".3f")
    dx = f"{sep[0]:g}, {sep[1]:g}" if len(sep) >= 2 else "-"
    add(S, f"G&S Kr (x = {dx} m)", gs.Kr if gs else None, ".3f")
    add(S, "G&S H_incident [m]", gs.H_incident if gs else None, ".4f")
    add(S, "G&S H_reflected [m]", gs.H_reflected if gs else None, ".4f")
    add(S, "G&S excluded frequencies",
        (an._ranges(np.array([e[0] for e in gs.excluded]), gs.df) or "none") if gs else None)
    pr = ra.paddle_reflection
    add(S, "paddle: a_R / (H/2)", pr.ratio if pr else None, ".3f", "paddle_ratio")
    add(S, "paddle: a_R = sqrt2 rms(eta_R) [m]", pr.amplitude_reflected if pr else None, ".4f")

    S = "Gauges"
    if not ra.gauges:
        add(S, "gauges", None)
    for x, st in ra.gauges.items():
        ok = st is not None and st.n_waves > 0
        pre = f"x = {_xfmt(x)} m:"
        add(S, f"{pre} n waves", st.n_waves if st is not None else None)
        add(S, f"{pre} H_mean [m]", st.H_mean if ok else None, ".4f")
        add(S, f"{pre} H_1/3 [m]", st.H_1_3 if ok else None, ".4f")
        add(S, f"{pre} H_max [m]", st.H_max if ok else None, ".4f")
        add(S, f"{pre} T_mean [s]", st.T_mean if ok else None, ".3f")
        R.append(Row(S, f"{pre} height variation [m]", st.height_variation if ok else None, ".4f",
                     P.get("height_variation_2.0", "") if abs(x - 2.0) < 1e-6 else ""))

    S = "Forces"
    if not ra.forces:
        add(S, "force record", None)
    for name, fs in ra.forces.items():
        pre = f"{name}:"
        has = fs is not None and fs.n_waves > 0
        add(S, f"{pre} n waves", fs.n_waves if fs is not None else None)
        add(S, f"{pre} mean per-wave max fx [N/m]", fs.mean_peak if has else None, ".1f", "force_peak")
        add(S, f"{pre} max per-wave max fx [N/m]", fs.max_peak if has else None, ".1f")
        if fs is not None and np.isfinite(fs.step_max):
            add(S, f"{pre} the same over every step [N/m]", fs.mean_step_peak if has else None, ".1f",
                "force_peak")
            add(S, f"{pre} largest fx of any step [N/m]", fs.step_max, ".1f")
        add(S, f"{pre} overall max fx [N/m] (t)", f"{fs.overall_max:.1f} ({fs.t_overall_max:.2f} s)"
            if fs is not None else None)
        add(S, f"{pre} mean fx [N/m]", fs.mean_fx if fs is not None else None, ".1f")
        add(S, f"{pre} second peak: waves, mean [N/m]",
            (f"{fs.n_second} of {fs.n_waves}" + (f", {fs.mean_second:.1f}" if fs.n_second else ""))
            if has else None)

    S = "Paddle"
    Pd = ra.paddle
    add(S, "mean position (drift) [m]", Pd.get("mean_x"), ".4f")
    add(S, "mean position - target [m]", Pd.get("mean_x_minus_target"), ".4f")
    add(S, "drift, last - first period [m]", Pd.get("drift_change"), ".4f")
    add(S, "excursion in window [m]", Pd.get("excursion"), ".4f")
    add(S, "target stroke S [m]", Pd.get("stroke_target"), ".4f")
    add(S, "range over record [m]", f"{Pd['record_min']:.4f}..{Pd['record_max']:.4f}"
        if "record_min" in Pd else None)
    add(S, "mean free surface at gauge [m]", Pd.get("mean_eta"), ".4f", "mean_eta_paddle")
    add(S, "mean target eta at (moving) gauge [m]", Pd.get("mean_eta_target"), ".4f")
    return R


def _na_reasons(ra: RunAnalysis, rows: list[Row]) -> None:
    """A section whose rows hold n/a without a note gets one (the reason is always printed)."""
    for sec in dict.fromkeys(r.section for r in rows):
        if any(r.cell() == NA for r in rows if r.section == sec) and not ra.notes.get(sec):
            ra.note(sec, "n/a: the data do not allow this value (see the other notes)")


SECTION_TITLES = {
    "Run": "Run",
    "Reflection": "Reflection (Mansard & Funke 1980; Goda & Suzuki 1976; direct at the paddle)",
    "Gauges": "Free-surface gauges: zero down-crossing statistics",
    "Forces": "Horizontal force on the structures (per wave period)",
    "Paddle": "Paddle",
}


def format_report(analyses: list[RunAnalysis], figures: list[tuple[str, str]] | None = None) -> str:
    """The text table of one or two runs (side by side); figures: (what, path or reason)."""
    paper = all(a.run.case.name == "breakwater" for a in analyses[:1])
    per_run = [_rows(a, paper) for a in analyses]
    for a, rows in zip(analyses, per_run):
        _na_reasons(a, rows)
    order: list[tuple[str, str]] = []
    cells: list[dict] = []
    papers: dict = {}
    for rows in per_run:
        d = {}
        for r in rows:
            key = (r.section, r.label)
            if key not in papers:
                order.append(key)
                papers[key] = r.paper
            d[key] = r.cell()
        cells.append(d)
    # group the keys by section, in the order of the sections
    sections = list(dict.fromkeys(k[0] for k in order))
    tags = ["A", "B", "C", "D"]
    heads = [f"{tags[i]}: {a.run.label} [{a.run.control}]" if len(analyses) > 1 else
             f"{a.run.label} [{a.run.control}]" for i, a in enumerate(analyses)]
    w0 = max(len(k[1]) for k in order) + 2
    widths = [max([len(heads[i])] + [len(c) for c in cells[i].values()]) + 2 for i in range(len(analyses))]
    show_paper = paper and any(papers.values())
    wp = max([len("paper")] + [len(v) for v in papers.values()]) if show_paper else 0
    lines = []
    title = "Wave-flume analysis: " + " vs ".join(str(a.run.path) for a in analyses)
    lines.append(title)
    if show_paper:
        lines.append("paper: Didier & Neves (2012), dp = 0.00397 m, 40 s; "
                     "'abs.' with absorption, 'none' without")
    head = " " * w0 + "".join(f"{h:<{w}}" for h, w in zip(heads, widths)) + ("paper" if show_paper else "")
    rule = "-" * len(head.rstrip())
    for sec in sections:
        lines.append("")
        lines.append(f"== {SECTION_TITLES.get(sec, sec)}")
        lines.append(head.rstrip())
        lines.append(rule)
        for key in (k for k in order if k[0] == sec):
            row = f"{key[1]:<{w0}}" + "".join(f"{cells[i].get(key, '-'):<{widths[i]}}"
                                             for i in range(len(analyses)))
            if show_paper:
                row += papers[key]
            lines.append(row.rstrip())
        for i, a in enumerate(analyses):
            for text in a.notes.get(sec, []):
                tag = f"[{tags[i]}] " if len(analyses) > 1 else ""
                lines.append(f"  note {tag}{text}")
    if figures is not None:
        lines.append("")
        lines.append("== Figures")
        for what, where in figures:
            lines.append(f"{what:<{w0}}{where}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# the figures


def make_figures(analyses: list[RunAnalysis], out_dir) -> list[tuple[str, str]]:
    """Draw Figs. 4-9 (and 10-11 with two runs) into out_dir; returns (what, path or reason)."""
    from . import plots
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = [a.run for a in analyses]
    done: list[tuple[str, str]] = []

    def attempt(what, fn, *args, **kw):
        try:
            p = fn(*args, **kw)
        except plots.NoData as exc:
            done.append((what, f"skipped: {exc}"))
            log.info("%s skipped: %s", what, exc)
            return
        except Exception as exc:  # noqa: BLE001 - one failed figure must not lose the table
            log.exception("%s failed", what)
            done.append((what, f"failed: {type(exc).__name__}: {exc}"))
            return
        done.append((what, str(p)))

    attempt("Fig. 4 (paddle signals)", plots.fig4_paddle_eta, runs, out)
    attempt("Fig. 5 (paddle position)", plots.fig5_paddle_position, runs, out)
    attempt("Figs. 6-7 (gauges)", plots.fig6_fig7_gauges, runs, out)
    attempt("Fig. 8 (wall force)", plots.fig8_wall_force, runs, out,
            peaks=[a.forces for a in analyses])
    for i, a in enumerate(analyses):
        suffix = "" if i == 0 else "_B"
        times = plots.pick_snapshot_times(a.run, a.forces)
        for fld in ("pressure", "velocity"):
            attempt(f"Fig. 9 ({fld}{', run B' if i else ''})", plots.fig9_snapshots, a.run, out,
                    field=fld, times=times, suffix=suffix)
    if len(runs) >= 2:
        attempt("Fig. 10 (gauge, with/without)", plots.fig10_gauge_comparison, runs[0], runs[1], out)
        attempt("Fig. 11 (force, with/without)", plots.fig11_force_comparison, runs[0], runs[1], out)
    else:
        done.append(("Figs. 10-11 (with/without)", "skipped: no --against run to compare with"))
    return done


def results_dict(ra: RunAnalysis) -> dict:
    """The headline numbers of one analysed run, for scripts and sweeps (``pysph-driver analyse
    --json``): SI units, None where n/a.  The force is the first recorded structure's, its
    per-wave peaks over every step when the record has the step maxima (else over the
    samples); the height variation is max - min of the zero-crossing heights at x = 2 m."""
    def num(v):
        return float(v) if v is not None and np.isfinite(v) else None
    rd = ra.run
    fs = next(iter(ra.forces.values()), None)
    steps = fs is not None and np.isfinite(fs.step_max)
    g2 = next((st for x, st in ra.gauges.items() if abs(x - 2.0) < 1e-6), None)
    ok2 = g2 is not None and g2.n_waves > 0
    return {
        "run": str(rd.path), "label": rd.label, "control": rd.control,
        "status": str(rd.info.get("status", "unknown")), "code_version": str(rd.attrs.get("code_version", "")),
        "dp": num(rd.attrs.get("dp")), "window": list(ra.window) if ra.window else None,
        "kr_mansard_funke": num(ra.mf.Kr) if ra.mf else None,
        "incident_height": num(ra.mf.H_incident) if ra.mf else None,
        "reflected_height": num(ra.mf.H_reflected) if ra.mf else None,
        "paddle_reflection": num(ra.paddle_reflection.ratio) if ra.paddle_reflection else None,
        "force_structure": fs.name if fs is not None else None,
        "force_peaks_over": ("every step" if steps else "the samples") if fs is not None else None,
        "force_mean_peak": num(fs.mean_step_peak if steps else fs.mean_peak) if fs is not None and fs.n_waves else None,
        "force_max": num(fs.step_max if steps else fs.overall_max) if fs is not None else None,
        "force_mean_peak_sampled": num(fs.mean_peak) if fs is not None and fs.n_waves else None,
        "force_mean": num(fs.mean_fx) if fs is not None else None,
        "force_waves": int(fs.n_waves) if fs is not None else 0,
        "height_variation_x2": num(g2.height_variation) if ok2 else None,
        "mean_height_x2": num(g2.H_mean) if ok2 else None,
        "paddle_mean_position": num(ra.paddle.get("mean_x")),
        "paddle_drift_last_minus_first_period": num(ra.paddle.get("drift_change")),
        "paddle_mean_eta": num(ra.paddle.get("mean_eta")),
        "notes": {k: list(v) for k, v in ra.notes.items()},
    }


def analyse_run(run_path, window=None, figures=None, against=None, json_path=None) -> str:
    """Analyse a run (and optionally a second one, ``against``) and return the text table;
    with ``figures`` (a directory) also draw the paper's figures there."""
    analyses = [analyse(run_path, window)]
    if against is not None:
        analyses.append(analyse(against, window))
    if json_path is not None:
        res = [results_dict(a) for a in analyses]
        Path(json_path).write_text(json.dumps(res[0] if len(res) == 1 else res, indent=2) + "\n")
    if figures is not None:
        figs = make_figures(analyses, figures)
    else:
        figs = [("figures", "not drawn (no figures directory given)")]
    return format_report(analyses, figs)
