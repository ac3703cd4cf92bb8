"""A small Python API for scripted runs (docs/api.md has a runnable walk-through).

::

    from pysph_driver import api

    case = api.load_case("cases/breakwater.toml", time__t_end=5.0, **{"wave.height": 0.08})
    out = api.run_case(case, out_dir="runs/bw_h008", on_output=lambda run: print(run.time))
    res = api.read_results(out.out_dir)          # numpy arrays
    t, eta = res.gauges.time, res.gauges.eta     # eta[gauge, sample], gauge x in res.gauges.x

* :func:`load_case` reads a TOML case file, an SPHysics deck or TOML text, with overrides
  given as keyword arguments (``wave__height=0.08`` or ``**{"wave.height": 0.08}``).
* :func:`run_case` runs a case (optionally writing ``out_dir/run.h5``), calling
  ``on_output(run)`` after every snapshot, and returns a :class:`RunOutcome`.
* :func:`read_results` opens a run directory: gauges, paddle, forces and pressure records
  as numpy arrays, snapshots on demand (:class:`Results`).
* Custom wave makers: any object with the methods of
  :class:`pysph_driver.paddle.Controller`; :class:`PushPaddle` below is a complete
  example.  Plug it in with :func:`set_controller` (or ``controllers=`` of
  :func:`run_case`)::

      from pysph_driver.runner import Run
      run = Run(case, out_dir="runs/push")
      run.controllers["paddle"] = PushPaddle(x_rest=0.0, gauge_offset=0.05, stroke=0.1, duration=1.0)
      run.probes.paddle = run.controllers["paddle"]   # the probes record the new controller too
      run.run()

  (:func:`set_controller` does both assignments and checks the group exists.)  The case
  needs a moving boundary group of that name, i.e. ``paddle.type`` other than ``none``.

The Fortran core holds one particle set per process: a new run replaces the previous one,
so runs in one process are sequential (use :mod:`pysph_driver.sweep` for parallel runs).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .errors import InputError

__all__ = ["load_case", "run_case", "read_results", "set_controller", "RunOutcome", "Results",
           "GaugeRecord", "ForceRecord", "PressureRecord", "PushPaddle"]


# ---------------------------------------------------------------------------------------
# cases


def _toml_literal(value: Any) -> str:
    """A Python value as a TOML literal for a ``key=value`` override."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)          # a TOML basic string
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_literal(v) for v in value) + "]"
    if value is None:
        raise InputError("None cannot be given as an override (leave the key out instead)", "load_case")
    raise InputError(f"cannot express {type(value).__name__} {value!r} in TOML", "load_case")


def overrides_from_kwargs(overrides: dict[str, Any]) -> list[str]:
    """``{"wave__height": 0.08, "time.t_end": 5}`` -> ``["wave.height=0.08", "time.t_end=5"]``."""
    return [f"{key.replace('__', '.')}={_toml_literal(v)}" for key, v in overrides.items()]


def load_case(path_or_toml: str | Path, **overrides: Any):
    """A validated :class:`pysph_driver.case.Case` from a TOML case file, an SPHysics deck
    (decided by content) or TOML text (a string that contains a newline or is not an
    existing file).  Keyword overrides set case keys: ``wave__height=0.08`` (``__`` stands
    for the dot) or ``**{"wave.height": 0.08}``; values are Python numbers, booleans,
    strings or lists.  Bad input raises :class:`pysph_driver.errors.InputError`."""
    from .case import case_from_text
    from .inputs import load_any_case
    items = overrides_from_kwargs(overrides)
    if isinstance(path_or_toml, Path):
        return load_any_case(path_or_toml, items)
    text = str(path_or_toml)
    if "\n" not in text and Path(text).is_file():
        return load_any_case(text, items)
    if "\n" not in text and "=" not in text:
        raise InputError("no such case file", text)
    return case_from_text(text, "<toml text>", items)


# ---------------------------------------------------------------------------------------
# running


@dataclass
class RunOutcome:
    """What :func:`run_case` returns: the run's end state and the :class:`Run` itself
    (``run.probes``, ``run.engine`` ... for inspection after the run)."""
    status: str            # "completed", "unstable", "interrupted"
    message: str
    steps: int
    time: float            # simulated time reached (s)
    wall_time: float       # s
    out_dir: Path | None
    run: Any = field(repr=False, default=None)

    @property
    def ok(self) -> bool:
        return self.status == "completed"

    def results(self) -> "Results":
        """The written results (:func:`read_results` of out_dir)."""
        if self.out_dir is None:
            raise InputError("the run wrote no output (run_case without out_dir)", "run_case")
        return read_results(self.out_dir)


def set_controller(run, controller, name: str = "paddle") -> None:
    """Replace the controller of the moving group ``name`` of a constructed
    :class:`~pysph_driver.runner.Run` (before ``run.run()``).  For the paddle the probes
    are pointed at the new controller as well, so /paddle records what it reports."""
    if name not in run.group_index:
        raise InputError(f"the case has no moving boundary group {name!r} (known: "
                         f"{', '.join(sorted(run.group_index)) or 'none'}); for a custom paddle set "
                         f"paddle.type = \"piston\"", "set_controller")
    run.controllers[name] = controller
    if name == "paddle":
        run.probes.paddle = controller


def run_case(case, out_dir: str | Path | None = None, on_output: Callable | None = None,
             threads: int | None = None, controllers: dict | None = None,
             t_end: float | None = None) -> RunOutcome:
    """Run a case (a :class:`~pysph_driver.case.Case`, or anything :func:`load_case`
    accepts).  ``out_dir``: write ``run.h5`` and ``case.toml`` there (None: nothing is
    written; the records stay in ``outcome.run.probes``).  ``on_output(run)`` is called
    after every snapshot taken while stepping (not after the one at t = 0), with the
    :class:`~pysph_driver.runner.Run` (``run.time``, ``run.engine.snapshot()``,
    ``run.probes`` ...); set ``run.stop_requested = True`` in it to stop early (status
    "interrupted").
    ``threads``: OpenMP threads (default: OMP_NUM_THREADS or all cores).
    ``controllers``: {group name: controller} replacing the built-in ones
    (:func:`set_controller`).  ``t_end`` overrides the case's ``time.t_end``.
    An unstable run does not raise: its outcome has status "unstable" and the message."""
    from .case import Case
    from .runner import Run
    if not isinstance(case, Case):
        case = load_case(case)
    run = Run(case, out_dir=out_dir, threads=threads)
    for name, ctl in (controllers or {}).items():
        set_controller(run, ctl, name)
    res = run.run(t_end=t_end, callback=on_output)
    return RunOutcome(res.status, res.message, res.steps, res.time, res.wall_time, res.out_dir, run)


# ---------------------------------------------------------------------------------------
# reading results


@dataclass
class GaugeRecord:
    """Free-surface gauges: ``eta[i, k]`` (m) at ``x[i]`` (m) and ``time[k]`` (s)."""
    time: np.ndarray
    x: np.ndarray
    eta: np.ndarray

    def at(self, x: float) -> np.ndarray:
        """The record of the gauge at x (the nearest within 1 mm)."""
        if self.x.size == 0:
            raise KeyError("no gauges recorded")
        i = int(np.argmin(np.abs(self.x - x)))
        if abs(self.x[i] - x) > 1e-3:
            raise KeyError(f"no gauge at x = {x:g} m (gauges at {', '.join(f'{v:g}' for v in self.x)})")
        return self.eta[i]


@dataclass
class ForceRecord:
    """Force per unit width (N/m) on each recorded structure: ``fx[j, k]``, ``fz[j, k]``
    for ``names[j]`` at ``time[k]``."""
    time: np.ndarray
    names: list[str]
    fx: np.ndarray
    fz: np.ndarray
    fx_mean: np.ndarray | None = None   # time mean over the steps since the previous sample
    fx_max: np.ndarray | None = None    # largest value of those steps (None: not recorded)

    def on(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(fx, fz) of one structure."""
        try:
            j = self.names.index(name)
        except ValueError:
            raise KeyError(f"no force record for {name!r} (recorded: {', '.join(self.names) or 'none'})") from None
        return self.fx[j], self.fz[j]


@dataclass
class PressureRecord:
    """Point pressures (Pa): ``p[i, k]`` at ``points[i] = (x, z)`` and ``time[k]``."""
    time: np.ndarray
    points: np.ndarray
    p: np.ndarray


class Results:
    """A run's records as numpy arrays (raw probe times, as written; the analysis in
    :mod:`pysph_driver.report` resamples them onto a uniform grid).

    ``gauges`` (:class:`GaugeRecord`), ``paddle`` (dict: time, x, u, u_target,
    eta_target, eta_measured, eta_reflected; empty without a paddle), ``force``
    (:class:`ForceRecord`), ``pressure`` (:class:`PressureRecord`), ``snapshot_times``,
    ``snapshot(i)`` (dict of particle arrays x, z, u, w, rho, p, kind, and ``time``),
    ``snapshots()`` (iterate over all), ``case`` (the resolved case), ``info`` (the /run
    record: status, message, steps, wall_time, ...), ``attrs`` (root attributes).
    """

    def __init__(self, run_dir: str | Path):
        from .output import RunFile
        p = Path(run_dir)
        self.path = p / "run.h5" if p.is_dir() else p
        if not self.path.exists():
            raise InputError("no such run file", str(self.path))
        with RunFile(self.path) as rf:
            self.attrs = {k: rf.h5.attrs[k] for k in rf.h5.attrs}
            self.info = rf.run_info()
            t, x, eta = rf.gauges()
            eta = np.asarray(eta, float)
            if eta.size == 0:
                eta = np.zeros((len(x), 0))
            self.gauges = GaugeRecord(np.asarray(t, float), np.asarray(x, float), eta)
            self.paddle = rf.series("paddle")
            f = rf.series("force")
            names = rf.force_names()
            self.force = ForceRecord(f.get("time", np.zeros(0)), names,
                                     f.get("fx", np.zeros((len(names), 0))),
                                     f.get("fz", np.zeros((len(names), 0))),
                                     f.get("fx_mean"), f.get("fx_max"))
            pr = rf.series("pressure")
            self.pressure = PressureRecord(pr.get("time", np.zeros(0)),
                                           pr.get("points", np.zeros((0, 2))),
                                           pr.get("p", np.zeros((0, 0))))
            self.snapshot_times = rf.snapshot_times() if "snapshots" in rf.h5 else np.zeros(0)
        self._case = None

    @property
    def status(self) -> str:
        s = self.info.get("status", "no run record")
        return s.decode() if isinstance(s, bytes) else str(s)

    @property
    def case(self):
        if self._case is None:
            from .case import stored_case
            self._case = stored_case(str(self.attrs["case_toml"]), str(self.path))
        return self._case

    @property
    def n_snapshots(self) -> int:
        return int(self.snapshot_times.size)

    def snapshot(self, index: int) -> dict[str, np.ndarray]:
        """Particle arrays of snapshot ``index`` (negative counts from the end)."""
        from .output import RunFile
        n = self.n_snapshots
        if not -n <= index < n:
            raise IndexError(f"snapshot {index} out of range ({n} snapshots)")
        with RunFile(self.path) as rf:
            return rf.snapshot(index % n)

    def snapshots(self):
        """Iterate over all snapshots (one at a time, read on demand)."""
        for i in range(self.n_snapshots):
            yield self.snapshot(i)

    def __repr__(self) -> str:
        return (f"Results({str(self.path)!r}, status={self.status!r}, gauges={self.gauges.x.size}, "
                f"forces={self.force.names}, snapshots={self.n_snapshots})")


def read_results(run_dir: str | Path) -> Results:
    """Open a run directory (or its run.h5): see :class:`Results`."""
    return Results(run_dir)


# ---------------------------------------------------------------------------------------
# an example of a custom paddle controller


@dataclass
class PushPaddle:
    """A custom wave maker, as an example of the Controller protocol
    (:class:`pysph_driver.paddle.Controller`): the piston pushes forward by ``stroke`` over
    ``duration`` with the smooth profile X(t) = S/2 (1 - cos(pi t / T)), then stays; this
    makes a single long wave (a solitary-like hump).

    The run loop calls ``kinematics(t, dt)`` before every step (the rigid motion at
    t + dt/2 and t + dt, as (X, Z, theta, U, W, omega) with X the displacement from rest),
    ``commit()`` after it, and ``observe(t, eta)`` with the elevation measured at
    ``gauge_position()``; ``record()`` gives the /paddle values.
    """
    x_rest: float
    gauge_offset: float
    stroke: float = 0.1
    duration: float = 1.0
    group: str = "paddle"
    x: float = 0.0
    u: float = 0.0
    eta: float = math.nan
    _next: tuple = (0.0, 0.0)

    def _xu(self, t: float) -> tuple[float, float]:
        s = min(max(t / self.duration, 0.0), 1.0)
        x = 0.5 * self.stroke * (1.0 - math.cos(math.pi * s))
        u = 0.5 * self.stroke * math.pi / self.duration * math.sin(math.pi * s) if 0.0 < s < 1.0 else 0.0
        return x, u

    def kinematics(self, t: float, dt: float):
        (xm, um), (xe, ue) = self._xu(t + 0.5 * dt), self._xu(t + dt)
        self._next = (xe, ue)
        return (xm, 0.0, 0.0, um, 0.0, 0.0), (xe, 0.0, 0.0, ue, 0.0, 0.0)

    def commit(self) -> None:
        self.x, self.u = self._next

    def observe(self, t: float, eta_measured: float) -> None:
        self.eta = eta_measured

    def gauge_position(self) -> float | None:
        return self.x_rest + self.x + self.gauge_offset

    def record(self) -> dict[str, float]:
        return {"x": self.x, "u": self.u, "eta_measured": self.eta}

    def state(self) -> dict:
        return {"x": self.x, "u": self.u}

    def restore(self, state: dict) -> None:
        self.x, self.u = float(state["x"]), float(state["u"])
