"""The run loop: geometry -> engine -> (paddle control, probes, output) every step.

The loop lives in Python and does no per-particle work: each step is one call into the
Fortran core plus, for an absorbing paddle, one free-surface measurement at its gauge.

Scripted use::

    from pysph_driver.case import load_case
    from pysph_driver.runner import Run
    run = Run(load_case("cases/breakwater.toml"), out_dir="out")
    result = run.run(callback=lambda run: print(run.time))
"""
from __future__ import annotations

import logging
import math
import os
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import paddle as pad
from .case import Case, bed_height
from .engine import Engine
from .errors import InputError, InstabilityError
from .geometry import FLUID, build_particles
from .output import RunWriter
from .probes import ProbeSampler
from .results import Results, read_results

log = logging.getLogger(__name__)


@dataclass
class RunOutcome:
    """What a run returns (:meth:`Run.run`, :func:`pysph_driver.api.run_case`): its end
    state and the :class:`Run` itself (``run.probes``, ``run.engine`` ... for inspection)."""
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

    def results(self) -> Results:
        """The written results (:func:`pysph_driver.results.read_results` of out_dir)."""
        if self.out_dir is None:
            raise InputError("the run wrote no output (run without out_dir)", "run_case")
        return read_results(self.out_dir)


def _dispersive_absorber(case: Case, depth: float, offset) -> dict:
    """The absorbing piston's filter settings for `paddle.absorber_gain = "dispersive"`."""
    pa = case.paddle
    if pa.absorber_gain != "dispersive":
        return {}
    f0 = 1.0 / (case.wave.tp if case.wave.type == "irregular" else case.wave.period)
    band = pa.absorber_band or [0.5 * f0, 1.5 * f0]
    fit = pad.fit_dispersive_absorber(depth, offset, band, case.physics.g, pa.absorber_response or None)
    log.info("dispersive absorber%s over %.3g-%.3g Hz: a = %.3f, pole %.3f Hz, delay %.4f s; linear reflection "
             "at most %.2f %% (long-wave gain with the gauge delay: %.2f %%)",
             " fitted to the measured paddle response" if pa.absorber_response else "", band[0], band[1], fit.level,
             fit.pole / (2 * math.pi), fit.delay, 100 * fit.kr_max, 100 * fit.kr_long_wave)
    return {"shelf_level": fit.level, "shelf_pole": fit.pole, "delay": fit.delay}


def make_controllers(case: Case, particles, motion=None) -> dict:
    """Controllers of the moving boundary groups of a case, keyed by group name."""
    out: dict = {}
    pa = case.paddle
    dp = case.particles.dp
    if pa.type != "none":
        offsets = np.asarray(pa.gauge_distances(dp))              # the absorption gauges
        offset = float(offsets[0])
        strip = {"gauge_count": pa.gauge_count, "gauge_spacing": pa.strip_spacing(dp)}
        depth = case.water.still_water_depth - bed_height(case.flume.bed, pa.x)
        if pa.type == "prescribed":
            t, x, u = motion
            out["paddle"] = pad.PrescribedMotion(x_rest=float(x[0]), gauge_offset=offset, **strip,
                                                 time=t, x_abs=x, u_abs=u)
        elif pa.type == "flap":
            out["paddle"] = pad.Flap(x_rest=pa.x, gauge_offset=offset, strokes=pa.strokes,
                                     arm=depth + pa.flap_hinge_depth)
        elif pa.strokes:
            out["paddle"] = pad.MultiFrequencyPiston(x_rest=pa.x, gauge_offset=offset, strokes=pa.strokes, **strip)
        else:
            wave = pad.target_wave(case)
            if case.wave.stop_time is not None:
                wave = pad.StoppedWave(wave, case.wave.stop_time, case.wave.ramp or case.wave.period)
            if pa.control == "absorbing":
                shelf = _dispersive_absorber(case, depth, offsets)
                d_abs = pa.absorption_depth or depth
                out["paddle"] = pad.AbsorbingPiston(
                    x_rest=pa.x, gauge_offset=offset, wave=wave, **strip,
                    depth=d_abs, g=case.physics.g,
                    drift_correction=pa.drift_correction,
                    drift_time_constant=pa.drift_time_constant,
                    highpass_time_constant=pa.absorber_highpass,
                    # the gauge delay: the strip's mean distance at the long-wave speed
                    **(shelf or {"delay": float(np.mean(offsets)) / math.sqrt(case.physics.g * d_abs)
                                 if pa.absorber_delay else 0.0}))
            else:
                out["paddle"] = pad.PlainPiston(x_rest=pa.x, gauge_offset=offset, wave=wave, **strip)
    for gt in case.flume.gates:
        out[gt.name] = pad.GateMotion(group=gt.name, velocity=tuple(gt.velocity), start_time=gt.start_time)
    return out


def load_motion(case: Case):
    """Read the prescribed paddle motion file of a case (time, x, u)."""
    if case.paddle.type != "prescribed":
        return None
    from .deck import read_motion_file
    path = Path(case.paddle.motion_file)
    if not path.is_absolute() and case.source and not case.source.startswith("<"):
        path = Path(case.source).parent / path
    return read_motion_file(path)


class Run:
    """One simulation: builds the particles, the engine, controllers, probes and output."""

    def __init__(self, case: Case, out_dir: str | Path | None = None, threads: int | None = None,
                 legacy_output: bool | None = None, progress: Callable | None = None):
        self.case = case
        self.motion = load_motion(case)
        x0 = float(self.motion[1][0]) if self.motion is not None else None
        self.particles = build_particles(case, motion_x0=x0)
        self.engine = Engine(case, self.particles, threads=threads)
        self.controllers = make_controllers(case, self.particles, self.motion)
        self.group_index = {g.name: g.index for g in self.particles.groups}
        self.probes = ProbeSampler(self.engine, case, self.controllers)
        self.out_dir = None
        self.writer = None
        if out_dir is not None:
            self.attach_output(out_dir, case.output.legacy if legacy_output is None else legacy_output)
        self.progress = progress
        self.dt = self.engine.initial_dt()
        self.next_snapshot = 0.0
        self.n_snapshots = 0
        self.wall_start = _time.perf_counter()
        self.wall_before = 0.0      # wall time of the run before its last restart
        self._last_checkpoint_wall = self.wall_start
        self.stop_requested = False
        self.stop_at: float | None = None      # s: stop there with a checkpoint, as on SIGTERM
        # s into the settling (time.settle) while it runs; None once it is done or when
        # there is none.  A checkpoint carries it, so a run stopped while it settles goes on.
        self.settle_elapsed: float | None = 0.0 if case.time.settle > 0.0 else None

    def attach_output(self, out_dir: str | Path, legacy: bool = False, resume: bool = False,
                      lock=None) -> None:
        """Write results to out_dir (created; run.h5, case.toml, legacy files).  With resume,
        append to the run.h5 already there (after a restart from a checkpoint).  lock: the
        directory's RunLock when the caller holds it already (output.empty_locked_directory)."""
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.writer = RunWriter(self.out_dir, self.case, self.engine, self.probes, legacy=legacy,
                                resume=resume, lock=lock)

    # -- checkpoints ----------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path | None:
        return self.out_dir / "checkpoint.npz" if self.out_dir is not None else None

    def write_checkpoint(self, path: str | Path | None = None) -> Path:
        """Flush all output, then write the full state (atomically)."""
        from . import checkpoint
        if self.writer is not None:
            self.writer.flush()
        path = Path(path) if path is not None else self.checkpoint_path
        if path is None:
            raise ValueError("no output directory: give the checkpoint path")
        self._last_checkpoint_wall = _time.perf_counter()
        return checkpoint.save(self, path)

    @classmethod
    def from_checkpoint(cls, path: str | Path, case: Case | None = None, out_dir: str | Path | None = None,
                        threads: int | None = None, progress: Callable | None = None) -> "Run":
        """Continue a run from a checkpoint.  The case is the checkpoint's own unless one is
        given (it must then build the same particles; only time.t_end may differ).  Output is
        appended to out_dir (default: the checkpoint's directory), cut back to the
        checkpoint first."""
        from . import checkpoint
        from .case import stored_case, to_dict
        state, arrays = checkpoint.load(path)
        saved = stored_case(state["case_toml"], str(path))
        if case is not None:
            a, b = to_dict(case), to_dict(saved)
            a["time"].pop("t_end")
            b["time"].pop("t_end")
            if a != b:
                diff = [f"{sec}.{k}" for sec in a if isinstance(a[sec], dict)
                        for k in a[sec] if a[sec].get(k) != b[sec].get(k)]
                raise InputError(f"the case differs from the checkpoint's ({', '.join(diff) or 'name'}); "
                                 "only time.t_end may change on a restart", str(path))
        else:
            case = saved
        run = cls(case, threads=threads, progress=progress)
        checkpoint.restore(run, state, arrays)
        out = Path(out_dir) if out_dir is not None else Path(path).parent
        if not (out / "run.h5").exists():
            raise InputError("no run.h5 to continue in the output directory", str(out))
        run.attach_output(out, legacy=(out / "IPART").exists(), resume=True)
        run.writer.truncate(int(state["writer"]["n_snap"]), state["series_flushed"])
        if str(state.get("code_version", "")).endswith("+modified"):
            log.warning("restarting with uncommitted code changes (%s): the checkpoint cannot tell "
                        "whether they are the ones it was written with", state["code_version"])
        return run

    def wall_time(self) -> float:
        """Wall time of the whole run so far, over all its restarts (s)."""
        return self.wall_before + _time.perf_counter() - self.wall_start

    def _checkpoint_due(self) -> bool:
        out = self.case.output
        if self.out_dir is None:
            return False
        if out.checkpoint_every_steps and self.step_number % out.checkpoint_every_steps == 0:
            return True
        if out.checkpoint_every_seconds and \
                _time.perf_counter() - self._last_checkpoint_wall > out.checkpoint_every_seconds:
            return True
        return False

    def _keep_checkpoints(self) -> None:
        """The checkpoints of output.checkpoint_at, each written at the first step that
        reaches its time (a restart past a time does not write it again)."""
        if self.out_dir is None:
            return
        for t_keep in self.case.output.checkpoint_at:
            if self._kept_through < t_keep <= self.engine.time + 1e-12:
                path = self.out_dir / f"checkpoint_t{t_keep:g}.npz"
                try:
                    self.write_checkpoint(path)
                    log.info("checkpoint kept: %s (t = %.5f s)", path, self.engine.time)
                except OSError as exc:
                    log.error("checkpoint not written: %s", exc)
        self._kept_through = self.engine.time

    @property
    def time(self) -> float:
        return self.engine.time

    @property
    def step_number(self) -> int:
        return self.engine.step_number

    def _sample_and_write(self, t: float) -> None:
        if self.probes.due(t):
            self.probes.sample(t)
            for msg in self.probes.breaches():
                if self.case.checks.on_breach == "stop":
                    raise InstabilityError(msg + " (checks.on_breach = \"stop\")")
                log.warning("t = %.3f s: %s", t, msg)
        if t >= self.next_snapshot - 1e-12:
            if self.writer is not None:
                self.writer.write_snapshot(t, self.dt)
            self.n_snapshots += 1
            self.next_snapshot = self.n_snapshots * self.case.time.snapshot_interval

    def settle(self) -> None:
        """Let the water settle before t = 0 (time.settle): the paddle and gates held at
        rest, the fluid's velocity damped, du/dt = ... - u / tau, for time.settle seconds;
        then the clock, the step count and the velocities start again from zero.  A lattice
        of particles under its own weight is not at rest: its rows slide and the particles
        rearrange over a second or two, and the motion that leaves dies out only slowly
        (docs/validation.md, still water); here it happens before the waves start."""
        tm = self.case.time
        eng = self.engine
        hold = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)     # every controller's displacement at rest
        log.info("settling: %.2f s with the fluid's velocity damped (time constant %.2f s)",
                 tm.settle, tm.settle_time_constant)
        t = self.settle_elapsed
        while t < tm.settle - 1e-12:
            dt = min(self.dt, tm.settle - t) if tm.settle - t > 0.5 * self.dt else self.dt
            for name in self.controllers:
                eng.set_motion(self.group_index[name], hold, hold)
            dt_next = eng.step(dt)
            if not (dt_next >= tm.dt_floor):
                raise InstabilityError(f"time step collapsed to {dt_next:.3e} s while settling, "
                                       f"{t:.3f} s into it")
            fluid = eng.kind == FLUID         # the arrays are re-sorted as the run goes
            damp = math.exp(-dt / tm.settle_time_constant)
            eng.u[fluid] *= damp
            eng.w[fluid] *= damp
            t += dt
            self.dt = dt_next
            self.settle_elapsed = t
            if self._checkpoint_due():
                try:
                    self.write_checkpoint()
                except OSError as exc:
                    log.error("checkpoint not written: %s", exc)
            if self.progress is not None:
                self.progress(self)
            if self.stop_requested:
                return
        fluid = eng.kind == FLUID
        log.info("settled: the fastest particle at %.2e m/s when released", float(
            np.sqrt(eng.u[fluid] ** 2 + eng.w[fluid] ** 2).max()) if fluid.any() else 0.0)
        eng.u[fluid] = 0.0
        eng.w[fluid] = 0.0
        eng.time = 0.0
        eng.step_number = 0
        counters = eng.counters()
        counters["verlet_started"] = 0        # the integrator starts afresh
        eng.set_counters(counters)
        self.settle_elapsed = None

    def step(self) -> None:
        """One time step with the paddle corrections applied between steps."""
        t, dt = self.engine.time, self.dt
        for name, ctl in self.controllers.items():
            mid, end = ctl.kinematics(t, dt)
            self.engine.set_motion(self.group_index[name], mid, end)
        dt_next = self.engine.step(dt)
        self.probes.after_step(dt)
        for ctl in self.controllers.values():
            ctl.commit()
        t = self.engine.time
        paddle = self.controllers.get("paddle")
        if paddle is not None:
            paddle.observe(t, self.probes.paddle_eta())
        if not (dt_next >= self.case.time.dt_floor):
            raise InstabilityError(f"time step collapsed to {dt_next:.3e} s (floor "
                                   f"{self.case.time.dt_floor:.1e} s) at t = {t:.5f} s, step {self.step_number}")
        self.dt = dt_next

    def run(self, t_end: float | None = None, callback: Callable | None = None,
            checkpoint_at_end: bool = False) -> RunOutcome:
        """Run to t_end (default: the case's time.t_end).  callback(run) is called after each
        snapshot.  Instabilities stop the run with status 'unstable' and keep the output.
        With checkpoint_at_end, a completed run leaves its checkpoint (to continue it with
        a later t_end)."""
        t_end = self.case.time.t_end if t_end is None else t_end
        status, message = "completed", "run completed"
        last_log = _time.perf_counter()
        try:
            if self.settle_elapsed is not None:
                self.settle()       # returns early when a stop is requested
            if self.settle_elapsed is None and self.engine.step_number == 0 and self.engine.time == 0.0:
                self._sample_and_write(0.0)
            self._kept_through = self.engine.time      # checkpoint_at times from here on
            while self.engine.time < t_end - 1e-12 and not self.stop_requested:
                remaining = t_end - self.engine.time
                if remaining < 1.5 * self.dt:
                    # land on t_end without a sliver of a step
                    self.dt = remaining if remaining <= self.dt else 0.5 * remaining
                before = self.n_snapshots
                self.step()
                self._sample_and_write(self.engine.time)
                if self._checkpoint_due():
                    try:
                        self.write_checkpoint()
                    except OSError as exc:      # a full disk must not end a long run
                        log.error("checkpoint not written: %s", exc)
                self._keep_checkpoints()
                if callback is not None and self.n_snapshots != before:
                    callback(self)
                if self.stop_at is not None and self.engine.time >= self.stop_at - 1e-12:
                    self.stop_requested = True
                if self.progress is not None:
                    self.progress(self)
                elif _time.perf_counter() - last_log > 30.0:
                    last_log = _time.perf_counter()
                    log.info("t = %.3f s of %.3f s, step %d, dt = %.2e s", self.engine.time, t_end,
                             self.engine.step_number, self.dt)
            if self.stop_requested:
                status, message = "interrupted", (
                    f"interrupted at t = {self.engine.time:.5f} s" if self.settle_elapsed is None else
                    f"interrupted while settling, {self.settle_elapsed:.5f} s of {self.case.time.settle:g} s into it")
                if self.out_dir is not None:
                    ck = self.write_checkpoint()
                    message += f"; checkpoint {ck} (continue with --restart {ck})"
        except InstabilityError as exc:
            status = "unstable"
            message = (f"run went unstable at t = {self.engine.time:.5f} s, step "
                       f"{self.engine.step_number + 1}: {exc}")
            log.error(message)
        if checkpoint_at_end and status == "completed" and self.out_dir is not None:
            self.write_checkpoint()
        wall = self.wall_time()
        stats = self.engine.statistics()
        if self.writer is not None:
            self.writer.finish(status, message, {
                "steps": self.engine.step_number, "time": self.engine.time, "wall_time": wall,
                "engine_seconds": self.engine.wall_seconds, "dropped": stats.dropped,
                "sorts": stats.sorts, "threads": self.engine.threads(),
                "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", "OpenMP's default"),
                "inside_solids_max": self.probes.inside_solids_max,
                "wall_contacts": self.engine.wall_contacts()})
        if self.probes.inside_solids_max:
            log.warning("%d fluid particles at most were inside a solid (bed, end walls or paddle): "
                        "the walls leak (run.h5 /monitors)", self.probes.inside_solids_max)
        if self.case.physics.wall_contact:
            log.info("the walls put back %d fluid particles that had crossed a face (physics.wall_contact)",
                     self.engine.wall_contacts())
        log.info("%s", self.probes.monitor_summary())
        return RunOutcome(status, message, self.engine.step_number, self.engine.time, wall, self.out_dir, self)
