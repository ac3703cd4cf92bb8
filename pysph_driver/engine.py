"""The engine: loads a particle set into the Fortran core and advances it.

The core holds one particle set at a time (module state of the Fortran library), so there
is at most one live :class:`Engine` per process; creating a new one replaces the old.
Particle arrays are numpy views of the Fortran arrays (no copies); they are permuted in
place when the core re-sorts particles into cell order, and ``ids`` gives each particle's
index in the original (generated) order.
"""
from __future__ import annotations

import functools
import logging
import math
import time as _time
from dataclasses import dataclass

import numpy as np

from . import options
from .case import Case
from .errors import EngineError, InstabilityError
from .geometry import ParticleSet

log = logging.getLogger(__name__)

# The core's configuration (sph_state's sph_config) from the case: each entry the cfg field
# and the case key it takes, or a function of the case; options (pysph_driver.options) go
# in by their codes.  Filter zones and group pivots are set by calls of their own.
CONFIG = (
    ("kernel", "physics.kernel"), ("viscosity", "physics.viscosity"), ("boundary", "physics.boundary"),
    ("scheme", "time.scheme"), ("filter", "physics.density_filter"), ("filter_every", "physics.filter_every"),
    ("diffusion", "physics.density_diffusion"), ("pair_precision", "physics.precision"),
    ("delta", "physics.delta"), ("verlet_every", "time.verlet_every"), ("dbc_every", "physics.dbc_every"),
    ("dbc_clamp", "physics.dbc_clamp"), ("wall_contact", "physics.wall_contact"), ("wall_slip", "physics.wall_slip"),
    ("wall_pressure", "physics.wall_pressure"), ("wall_relaxation", "physics.wall_relaxation"),
    ("g", "physics.g"), ("rho_ref", "physics.rho0"), ("gamma", "physics.gamma"),
    ("c0", lambda c: c.c0), ("b", lambda c: c.tait_b), ("h", lambda c: c.h), ("dp_fluid", "particles.dp"),
    ("alpha", "physics.alpha"), ("nu", "physics.nu"), ("cs_sps", "physics.sps_cs"), ("ci_sps", "physics.sps_ci"),
    # SPHysics' SPS filter width: sqrt(dx^2 + dz^2) / 2
    ("sps_delta", lambda c: c.particles.dp / math.sqrt(2.0)),
    ("eps_xsph", "physics.xsph_epsilon"), ("gradient_correction", "physics.gradient_correction"),
    ("wall_viscosity", "physics.wall_viscosity"), ("wall_visc_factor", "physics.wall_viscosity_factor"),
    ("h_swl", lambda c: c.h_swl), ("cfl", "time.cfl"),
    ("variable_dt", "time.variable_dt"), ("dt_fixed", "time.dt_initial"), ("dt_max", "time.dt_max"),
    ("rho_low", lambda c: c.checks.density_bounds[0]), ("rho_high", lambda c: c.checks.density_bounds[1]),
    ("escape_policy", "checks.on_escape"),
)


def config_value(case: Case, source):
    """The value of one CONFIG entry for a case: the key's value (an option's code), or the
    function's."""
    if callable(source):
        return source(case)
    section, key = source.split(".")
    value = getattr(getattr(case, section), key)
    if source in options.CODES:
        return options.code(source, value)
    return bool(value) if isinstance(value, bool) else value


def _core():
    try:
        from . import flumecore
    except ImportError as exc:  # pragma: no cover - only without a build
        raise EngineError(f"the Fortran core is not built ({exc}); install the package with pip") from None
    return flumecore


@functools.lru_cache(maxsize=1)
def particle_fields() -> tuple[str, ...]:
    """The names of the core's particle arrays, in the order of its table of fields
    (fortran/sph_fields.fypp): every one is a numpy view ``Engine.ps.NAME``."""
    api = _core().flume_api
    names = []
    for k in range(1, int(api.api_field_count()) + 1):
        name = api.api_field_name(k)
        names.append((name.decode() if isinstance(name, bytes) else str(name)).strip())
    return tuple(names)


@dataclass
class StepStats:
    dt_force: float
    dt_sound: float
    max_acceleration: float
    max_sound_speed: float
    sorts: int
    dropped: int


# the numpy views an Engine caches, by attribute: the core's field of each
VIEWS = {"x": "x", "z": "z", "u": "u", "w": "w", "rho": "rho", "p": "p", "mass": "mass", "kind": "kind",
         "group": "group", "ids": "id", "fx_particle": "fx", "fz_particle": "fz"}


class Engine:
    """Owns the Fortran state for one run.

    The core holds one particle set per process: a new Engine releases the arrays of the one
    before it, whose views (``x``, ``rho``, ``ps``, ...) and calls then raise EngineError
    instead of reading released memory (arrays taken from it before stay numpy views of
    that memory: do not keep them past the Engine)."""

    _generation = 0          # the live Engine's number

    def __init__(self, case: Case, particles: ParticleSet, threads: int | None = None):
        Engine._generation += 1
        self._gen = Engine._generation
        self._views: dict[str, np.ndarray] = {}
        self.case = case
        self.particles = particles
        fc = _core()
        self._api = fc.flume_api
        self._state = fc.sph_state
        if threads:
            self._api.api_set_threads(int(threads))
        self.groups = particles.groups
        self.n_groups = len(self.groups)
        self._configure()
        self._load(particles)
        self._kin_mid = np.zeros((6, max(self.n_groups, 1)), order="F")
        self._kin_end = np.zeros((6, max(self.n_groups, 1)), order="F")
        self._fx = np.zeros(max(self.n_groups, 1))
        self._x1, self._z1 = np.zeros(1), np.zeros(1)      # free_surface_at
        self._fz = np.zeros(max(self.n_groups, 1))
        self.step_number = 0
        self.time = 0.0
        self.wall_seconds = 0.0

    # -- set-up -------------------------------------------------------------------------
    def _require_live(self) -> None:
        if self._gen != Engine._generation:
            raise EngineError("this Engine's particle arrays were released when a newer Engine was "
                              "created (the core holds one particle set per process)")

    @property
    def ps(self):
        """The core's particle set (f90wrap): every field of fortran/sph_fields.fypp."""
        self._require_live()
        return self._ps

    def _check(self, status: int, what: str) -> None:
        if status != 0:
            msg = self._api.api_last_error()
            if isinstance(msg, bytes):
                msg = msg.decode(errors="replace")
            msg = msg.strip() or what
            if status == 3:
                raise InstabilityError(msg)
            raise EngineError(f"{what}: {msg}")

    def _configure(self) -> None:
        c, ph = self.case, self.case.physics
        cfg = self._state.cfg
        for name, source in CONFIG:
            setattr(cfg, name, config_value(c, source))
        cfg.n_filter_zones = 0
        for k, zone in enumerate(ph.filter_zones, start=1):
            self._check(self._api.api_set_zone(k, *map(float, zone)), "filter zone")
        cfg.n_groups = 0
        for g in self.groups:
            self._check(self._api.api_set_pivot(g.index, float(g.pivot[0]), float(g.pivot[1])), "group")

    def _load(self, p: ParticleSet) -> None:
        n = p.n
        self._check(self._api.api_allocate(n), "allocate")
        cfg = self._state.cfg
        cfg.xmin, cfg.xmax, cfg.zmin, cfg.zmax = map(float, p.domain)
        s = self._state.ps
        self._ps = s
        s.x[:] = p.x
        s.z[:] = p.z
        s.u[:] = p.u
        s.w[:] = p.w
        s.rho[:] = p.rho
        s.mass[:] = p.mass
        s.kind[:] = p.kind
        s.group[:] = p.group
        s.xref[:] = p.x
        s.zref[:] = p.z
        s.nx[:] = p.nx
        s.nz[:] = p.nz
        s.nxref[:] = p.nx
        s.nzref[:] = p.nz
        s.spacing[:] = p.spacing
        s.wall_depth[:] = p.wall_depth
        self._check(self._api.api_initialise(), "initialise")
        # cached numpy views (valid for the life of this allocation)
        self._views = {attr: getattr(s, field) for attr, field in VIEWS.items()}

    # -- stepping -------------------------------------------------------------------------
    def initial_dt(self) -> float:
        """Time step from the rates of the initial state (bounded by time.dt_initial)."""
        self._check(self._api.api_rates(), "rates")
        st = self.statistics()
        tm = self.case.time
        if not tm.variable_dt:
            return tm.dt_initial
        return min(tm.dt_initial, tm.cfl * min(st.dt_force, st.dt_sound))

    def set_motion(self, index: int, mid: tuple, end: tuple) -> None:
        """Rigid kinematics (X, Z, theta, U, W, omega) of group `index` at t+dt/2 and t+dt."""
        self._kin_mid[:, index - 1] = mid
        self._kin_end[:, index - 1] = end

    def step(self, dt: float) -> float:
        """Advance one step of length dt; returns the next dt allowed by the CFL conditions."""
        self._require_live()
        self.step_number += 1
        t0 = _time.perf_counter()
        dt_next, status = self._api.api_step(self.step_number, float(dt), self.n_groups,
                                             self._kin_mid, self._kin_end)
        self.wall_seconds += _time.perf_counter() - t0
        if status != 0:
            self.step_number -= 1
            self._check(status, "step")
        self.time += dt
        return dt_next

    # -- probes ---------------------------------------------------------------------------
    def free_surface(self, xs: np.ndarray) -> np.ndarray:
        """Absolute free-surface level at the x positions (NaN where no water is found)."""
        xs = np.ascontiguousarray(xs, dtype=float)
        out = np.zeros(xs.size)
        if xs.size:
            self._api.api_free_surface(xs.size, xs, out)
        out[out < -1e29] = np.nan
        return out

    def free_surface_at(self, x: float) -> float:
        """free_surface at one x, as a float (the absorbing paddle's gauge, every step)."""
        self._x1[0] = x
        self._api.api_free_surface(1, self._x1, self._z1)
        z = float(self._z1[0])
        return math.nan if z < -1e29 else z

    def group_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """Force per unit width (N/m) on every group (index order), from the last step."""
        if self.n_groups:
            self._api.api_group_forces(self.n_groups, self._fx, self._fz)
        return self._fx[: self.n_groups].copy(), self._fz[: self.n_groups].copy()

    def point_pressure(self, xz: np.ndarray) -> np.ndarray:
        xz = np.asarray(xz, float).reshape(-1, 2)
        out = np.zeros(len(xz))
        if len(xz):
            self._api.api_point_pressure(len(xz), np.ascontiguousarray(xz[:, 0]),
                                         np.ascontiguousarray(xz[:, 1]), out)
        return out

    def overtopping_flux(self, x: np.ndarray, z_crest: np.ndarray) -> np.ndarray:
        """Discharge per unit width (m^2/s, +x) across the lines x above z_crest."""
        x = np.ascontiguousarray(x, float)
        out = np.zeros(x.size)
        if x.size:
            self._api.api_overtopping_flux(x.size, x, np.ascontiguousarray(z_crest, float), out)
        return out

    def volume_beyond(self, x: np.ndarray) -> np.ndarray:
        """Fluid volume per unit width (m^2) beyond each x (particle bookkeeping)."""
        x = np.ascontiguousarray(x, float)
        out = np.zeros(x.size)
        if x.size:
            self._api.api_volume_beyond(x.size, x, out)
        return out

    def filter_density(self) -> None:
        self._api.api_filter()

    def sort(self) -> None:
        self._api.api_sort()

    def statistics(self) -> StepStats:
        dtf, dts, amax, cmax, _sigma, sorts, dropped = self._api.api_statistics()
        return StepStats(dtf, dts, amax, cmax, sorts, dropped)

    def wall_contacts(self) -> int:
        """Fluid particles put back on a wall's face since the run began (physics.wall_contact)."""
        return int(self._api.api_wall_contacts())

    def threads(self) -> int:
        return int(self._api.api_threads())

    def neighbour_counts(self) -> np.ndarray:
        out = np.zeros(self.ps.n, dtype=np.int32)
        self._api.api_neighbour_counts(self.ps.n, out)
        return out

    # -- checkpoints ----------------------------------------------------------------------
    def get_state(self) -> tuple[dict, dict[str, np.ndarray]]:
        """Everything of the core a restart needs: (counters, time and step; arrays): every
        particle field in the current, cell-sorted order ("ps_NAME") and the positions at the
        last neighbour sort ("grid_xs", "grid_zs", "grid_ks"), so that a run continued from
        it re-sorts at the same steps and goes on bitwise as the uninterrupted one."""
        self._require_live()
        arrays = {"ps_" + name: np.array(getattr(self._ps, name)) for name in particle_fields()}
        arrays["grid_xs"], arrays["grid_zs"], arrays["grid_ks"] = self.sort_positions()
        return {"engine": self.counters(), "time": self.time, "step": self.step_number}, arrays

    def set_state(self, meta: dict, arrays: dict[str, np.ndarray], missing: dict[str, np.ndarray]) -> None:
        """Put the core into a state of get_state; `missing`: the fields the arrays lack (of
        a checkpoint written before the field existed), in the arrays' order."""
        self._require_live()
        for name in particle_fields():
            getattr(self._ps, name)[:] = arrays["ps_" + name] if "ps_" + name in arrays else missing[name]
        # counters first: rebuilding the grid counts as a sort, then the count is put back
        self.set_counters(meta["engine"])
        self.restore_sort_positions(arrays["grid_xs"], arrays["grid_zs"], arrays["grid_ks"],
                                    meta["engine"]["sorts"])
        self.time = float(meta["time"])
        self.step_number = int(meta["step"])

    def sort_positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and kinds of the particles at the last neighbour sort."""
        n = self.ps.n
        xs, zs = np.zeros(n), np.zeros(n)
        ks = np.zeros(n, dtype=np.int32)
        self._check(self._api.api_grid_state(n, xs, zs, ks), "grid state")
        return xs, zs, ks

    def restore_sort_positions(self, xs, zs, ks, sorts: int) -> None:
        """Rebuild the neighbour grid and lists as they were at the checkpoint's last sort."""
        n = self.ps.n
        self._check(self._api.api_grid_restore(n, np.ascontiguousarray(xs, float),
                                               np.ascontiguousarray(zs, float),
                                               np.ascontiguousarray(ks, np.int32), int(sorts)),
                    "grid restore")

    def counters(self) -> dict:
        """The core's counters that a restart must carry over."""
        dropped, started, dtf, dts = self._api.api_counters()
        st = self.statistics()
        return {"dropped": int(dropped), "verlet_started": int(started), "dt_force": float(dtf),
                "dt_sound": float(dts), "sorts": int(st.sorts), "wall_seconds": self.wall_seconds,
                "wall_contacts": self.wall_contacts()}

    def set_counters(self, c: dict) -> None:
        self._api.api_set_counters(int(c["dropped"]), int(c["verlet_started"]),
                                   float(c["dt_force"]), float(c["dt_sound"]))
        self._api.api_set_wall_contacts(int(c.get("wall_contacts", 0)))
        self.wall_seconds = float(c.get("wall_seconds", 0.0))

    def snapshot(self, fields=("x", "z", "u", "w", "rho", "p", "kind")) -> dict[str, np.ndarray]:
        """Copies of the particle fields in the original particle order."""
        order = np.argsort(self.ids, kind="stable")
        return {f: np.array(getattr(self.ps, f)[order]) for f in fields}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Overwrite particle fields with arrays in the original particle order (the inverse
        of snapshot)."""
        order = np.argsort(self.ids, kind="stable")
        for name, values in arrays.items():
            getattr(self.ps, name)[order] = values


def _view(attr: str):
    def get(self):
        if self._gen != Engine._generation:
            self._require_live()
        return self._views[attr]
    return property(get, doc=f"numpy view of the core's particle field {VIEWS[attr]!r}")


for _attr in VIEWS:
    setattr(Engine, _attr, _view(_attr))
