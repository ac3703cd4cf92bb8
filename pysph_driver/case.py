"""Case files: the dataclasses that describe a run, loaded from TOML and validated.

A case is a TOML file with one table per dataclass below ([flume], [water], [particles],
[physics], [time], [paddle], [wave], [probes], [checks], [output]).  Every key is
optional except where a default cannot make sense; unknown keys, wrong types and values
out of range are refused with a one-line :class:`~pysph_driver.errors.InputError` naming
the file and the key.  ``--set section.key=value`` overrides are applied before
validation, and the fully resolved case can be written back as TOML (:func:`to_toml`).

Units are SI throughout (m, s, kg); x runs along the flume from the paddle's rest
position, z upwards from the flume floor.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints

from . import options
from .errors import InputError

log = logging.getLogger(__name__)

# ---------------------------------------------------------------------------------------
# field helper: every field carries its unit, a one-line description and its constraints,
# which the validator, the docs generator and the error messages use.


def spec(default: Any = dataclasses.MISSING, *, unit: str = "", doc: str = "",
         choices: tuple | None = None, gt: float | None = None, ge: float | None = None,
         le: float | None = None, lt: float | None = None, factory: Any = None):
    meta = {"unit": unit, "doc": doc, "choices": choices, "gt": gt, "ge": ge, "le": le, "lt": lt}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


KERNELS = options.names("physics.kernel")
VISCOSITIES = options.names("physics.viscosity")
BOUNDARIES = options.names("physics.boundary")
FILTERS = options.names("physics.density_filter")
SCHEMES = options.names("time.scheme")
LATTICES = ("sc", "bcc", "hex")
PADDLE_TYPES = ("none", "piston", "flap", "prescribed")
CONTROLS = ("none", "absorbing")
ABSORBER_GAINS = ("long_wave", "dispersive")
WAVE_TYPES = ("regular", "irregular")
DEFAULT_GAUGE_DP = 5.0      # the absorption gauge 5 dp in front of the paddle, as Didier & Neves (2012)


@dataclass
class Wall:
    """A vertical wall: x position, from the bed (or z_bottom) to z_top."""
    name: str = spec("wall", doc="name of the wall (force time series are keyed by it)")
    x: float = spec(0.0, unit="m", doc="x position")
    z_bottom: float | None = spec(None, unit="m", doc="lower end (default: the bed at x)")
    z_top: float = spec(1.0, unit="m", doc="upper end")


@dataclass
class Obstacle:
    """A solid obstacle given by its outline (a closed polygon, counter-clockwise or not)."""
    name: str = spec("obstacle", doc="name (force time series are keyed by it)")
    points: list = spec(factory=list, unit="m", doc="outline [[x, z], ...] (at least 3 points)")


@dataclass
class Gate:
    """A vertical gate that moves with a constant velocity from a start time (dam breaks)."""
    name: str = spec("gate", doc="name")
    x: float = spec(0.0, unit="m", doc="x position")
    z_bottom: float = spec(0.0, unit="m", doc="lower end")
    z_top: float = spec(1.0, unit="m", doc="upper end")
    velocity: list = spec(factory=lambda: [0.0, 1.0], unit="m/s", doc="[u, w] once moving")
    start_time: float = spec(0.0, unit="s", doc="time the gate starts moving", ge=0.0)


@dataclass
class Flume:
    """The tank: a piecewise-linear bed between two end walls, plus walls and obstacles."""
    bed: list = spec(factory=lambda: [[0.0, 0.0], [1.0, 0.0]], unit="m",
                     doc="bed profile [[x, z], ...] with increasing x; its ends are the tank ends")
    height: float = spec(1.0, unit="m", doc="height of the end walls (top z)", gt=0.0)
    left_wall: bool = spec(True, doc="solid wall at the left end (set false when a paddle is there)")
    right_wall: bool = spec(True, doc="solid wall at the right end")
    right_wall_name: str = spec("right_wall", doc="name of the right end wall (force key)")
    walls: list = spec(factory=list, doc="extra vertical walls ([[flume.walls]] tables)")
    obstacles: list = spec(factory=list, doc="solid obstacles ([[flume.obstacles]] tables)")
    gates: list = spec(factory=list, doc="moving gates ([[flume.gates]] tables)")
    margin: float = spec(0.5, unit="m", doc="room above the walls, and beyond an open end, before a particle "
                         "counts as escaped (past an end wall's back it has gone over the wall and escapes at once)",
                         ge=0.0)


@dataclass
class Water:
    """The water at rest at t = 0."""
    still_water_depth: float = spec(0.5, unit="m", doc="still water level above z = 0 (depth at the paddle)", gt=0.0)
    regions: list = spec(factory=list, unit="m",
                         doc="boxes [[xmin, xmax, zmin, zmax], ...] to fill instead of everything below the still water level")
    lattice: str = spec("sc", doc="initial particle lattice", choices=LATTICES)
    anchor: list = spec(factory=lambda: [0.0, 0.0], unit="m",
                        doc="a point of the lattice [x, z] (SPHysics anchors columns at the region's xmin, rows at z = 0)")
    clearance: float = spec(0.45, doc="fluid points closer than this many dp to a boundary are not filled", ge=0.0)


@dataclass
class Particles:
    """Resolution."""
    dp: float = spec(0.01, unit="m", doc="initial particle spacing", gt=0.0)
    h_coefficient: float = spec(0.92, doc="h = h_coefficient * sqrt(2) * dp (SPHysics: coef sqrt(dx^2 + dz^2))", gt=0.0)
    boundary_spacing: float = spec(1.0, doc="boundary particle spacing in units of dp", gt=0.0, le=2.0)
    max_particles: int = spec(3_000_000, doc="refuse cases whose estimated particle count exceeds this (a typo in dp)", ge=1)
    wall_layers: int = spec(3, doc="dynamic, extrapolated and mdbc boundaries: layers of wall particles at the boundary spacing (0 = SPHysics' two staggered layers)", ge=0, le=8)


@dataclass
class Physics:
    """The SPH model."""
    kernel: str = spec("quadratic", doc="smoothing kernel (the paper's quadratic makes waves 3-5 % fast; the cubic spline follows linear dispersion to 1.5 %, docs/methods.md section 2)", choices=KERNELS)
    viscosity: str = spec("laminar_sps", doc="viscosity treatment", choices=VISCOSITIES)
    alpha: float = spec(0.01, doc="artificial viscosity coefficient", ge=0.0)
    nu: float = spec(1.0e-6, unit="m^2/s", doc="kinematic viscosity (laminar, laminar_sps)", ge=0.0)
    sps_cs: float = spec(0.12, doc="Smagorinsky constant (SPS)", ge=0.0)
    sps_ci: float = spec(0.0066, doc="isotropic SPS constant C_I", ge=0.0)
    boundary: str = spec("repulsive", doc="boundary condition: repulsive (Monaghan & Kos 1999, one layer), dynamic (Dalrymple & Knio 2001, wall density by continuity), extrapolated (the dynamic layers with the pressure extrapolated from the fluid, Adami, Hu & Adams 2012), mdbc (the dynamic layers with each particle's density extrapolated from the fluid at its mirror image through the wall's face, English et al. 2022)", choices=BOUNDARIES)
    wall_slip: str = spec("free_slip", doc="mdbc boundary: the velocity the wall shows the fluid: free_slip (the fluid's at the ghost node, its normal component mirrored about the wall's, the tangential one kept), no_slip (the fluid's at the ghost node mirrored about the wall's) or wall_velocity (the wall's own, as dynamic boundaries and English et al. 2022 have it: no suction on water leaving the wall)", choices=options.names("physics.wall_slip"))
    wall_pressure: str = spec("gradient", doc="mdbc boundary: from the ghost node to the wall particle, gradient (rho_b = rho_g + (x_b - x_g) . grad rho_g, English et al. 2022) or hydrostatic (p_b = p_g + 2 d rho0 (g - a_wall) . n, pressure cloning: no noise from the density gradient of a thin sheet of water)", choices=options.names("physics.wall_pressure"))
    wall_viscosity: float = spec(0.0, unit="m^2/s", doc="repulsive boundary: wall viscosity (SPHysics)", ge=0.0)
    wall_viscosity_factor: float = spec(1.0, doc="dynamic, extrapolated and mdbc boundaries: factor on the viscous terms (artificial or laminar viscosity) between a fluid and a wall particle (DualSPHysics' ViscoBoundFactor); 0 gives the walls no viscous shear on the fluid, so that an artificial viscosity chosen for the fluid's stability does not make a bed boundary layer tens of times a real one's", ge=0.0, le=1.0)
    dbc_every: int = spec(1, doc="dynamic boundary: wall density updated every N steps (SPHysics ndt_DBCPerform)", ge=1)
    dbc_clamp: bool = spec(True, doc="dynamic, extrapolated and mdbc boundaries: keep wall density >= rho0 (SPHysics)")
    wall_contact: bool = spec(False, doc="dynamic, extrapolated and mdbc boundaries: a fluid particle that crosses the face of the wall particle beside it is put back on the face and its velocity into the wall taken out (u . n = u_wall . n, an inelastic contact), so that a fast sheet of water cannot pass through the layers; run.h5 /run counts the particles put back (wall_contacts)")
    wall_relaxation: float = spec(0.05, unit="s", doc="extrapolated boundary: time over which the wall density is relaxed towards the one the fluid beside it implies (Adami et al. 2012); short against the wave period, long against the time a particle takes to cross a particle spacing", gt=0.0)
    boundary_hydrostatic: bool = spec(True, doc="dynamic boundary: start wall particles below the still water level with hydrostatic density (SPHysics: correct pressure at boundaries)")
    sound_speed_coefficient: float = spec(10.0, doc="c0 = coefficient * sqrt(g h_swl)", gt=0.0)
    h_swl: float | None = spec(None, unit="m", doc="depth used for c0 and B (default: still_water_depth)")
    rho0: float = spec(1000.0, unit="kg/m^3", doc="reference density", gt=0.0)
    gamma: float = spec(7.0, doc="Tait exponent", gt=0.0)
    g: float = spec(9.81, unit="m/s^2", doc="gravity", ge=0.0)
    xsph_epsilon: float = spec(0.0, doc="XSPH epsilon (0 = off, as in the paper)", ge=0.0, le=1.0)
    gradient_correction: bool = spec(True, doc="repulsive boundary: kernel gradient correction of the pressure gradient next to walls, so that fluid beside a vertical wall feels the full hydrostatic gradient (false = SPHysics)")
    density_filter: str = spec("shepard", doc="density filter", choices=FILTERS)
    filter_every: int = spec(30, doc="steps between filter passes", ge=1)
    filter_zones: list = spec(factory=list, unit="m",
                              doc="boxes [[xmin, xmax, zmin, zmax], ...] where the filter acts (empty = everywhere)")
    density_diffusion: str = spec("none", doc="density diffusion of fluid pairs: molteni (delta-SPH, Molteni & Colagrossi 2009) or fourtakas (the same with each pair's hydrostatic density difference taken out, Fourtakas et al. 2019, so that it leaves a hydrostatic column as it is)",
                                  choices=options.names("physics.density_diffusion"))
    delta: float = spec(0.1, doc="delta-SPH coefficient", ge=0.0)
    precision: str = spec("auto", doc="arithmetic of the pair loop: mixed (partner data, kernel, pair terms and their sums in single precision, the state and the time integration in double; for domains at most 8192 particle spacings long), double, or auto (mixed where the domain allows it, else double)", choices=("auto", *options.names("physics.precision")))


@dataclass
class Time:
    """Time stepping and output intervals."""
    t_end: float = spec(10.0, unit="s", doc="simulated time", gt=0.0)
    scheme: str = spec("leapfrog", doc="time integration: leapfrog (position Verlet, one rate evaluation per step, the midpoint's velocity and density predicted with the rates of the step before), predictor_corrector (SPHysics, two evaluations per step), symplectic (two evaluations), verlet (SPHysics, one evaluation, a first-order step every verlet_every steps)", choices=SCHEMES)
    cfl: float = spec(0.2, doc="CFL number", gt=0.0, le=1.0)
    dt_initial: float = spec(1.0e-4, unit="s", doc="first time step (and the fixed one if variable_dt is false)", gt=0.0)
    variable_dt: bool = spec(True, doc="variable time step (Monaghan & Kos 1999)")
    dt_max: float = spec(1.0e-2, unit="s", doc="upper bound of the time step", gt=0.0)
    dt_floor: float = spec(1.0e-8, unit="s", doc="the run stops if dt falls below this", gt=0.0)
    verlet_every: int = spec(40, doc="Verlet: a first-order step every N steps", ge=1)
    settle: float = spec(0.0, unit="s", doc="settling before t = 0: the flume runs this long with the paddle and gates held and the fluid's velocity damped (time constant settle_time_constant), then starts at rest from the settled particles; the initial lattice relaxes there instead of in the run (0 = off)", ge=0.0)
    settle_time_constant: float = spec(0.6, unit="s", doc="e-folding time of the velocity damping while settling", gt=0.0)
    snapshot_interval: float = spec(0.5, unit="s", doc="interval of particle snapshots", gt=0.0)
    probe_interval: float = spec(0.01, unit="s", doc="sampling interval of gauges, paddle and forces", gt=0.0)


@dataclass
class Wave:
    """Target wave (linear theory)."""
    type: str = spec("regular", doc="regular, or irregular (JONSWAP / Pierson-Moskowitz)", choices=WAVE_TYPES)
    height: float = spec(0.1, unit="m", doc="wave height H (regular)", gt=0.0)
    period: float = spec(1.3, unit="s", doc="wave period T (regular)", gt=0.0)
    phase: float = spec(0.0, unit="rad", doc="phase of the paddle motion")
    ramp: float = spec(2.6, unit="s", doc="length of the tanh start-up ramp", ge=0.0)
    stop_time: float | None = spec(None, unit="s", doc="the target wave is switched off (ramped down) after this time")
    hs: float = spec(0.1, unit="m", doc="significant wave height (irregular)", gt=0.0)
    tp: float = spec(1.3, unit="s", doc="peak period (irregular)", gt=0.0)
    spectrum: str = spec("jonswap", doc="irregular spectrum", choices=("jonswap", "pm"))
    gamma: float = spec(3.3, doc="JONSWAP peak enhancement", gt=0.0)
    seed: int = spec(1, doc="random phases seed (irregular)")
    components: int = spec(200, doc="number of spectral components (irregular)", ge=1)
    gains: list = spec(factory=list, doc="irregular: calibration [[f (Hz), gain], ...], the piston signal and the absorber's target of each component times the gain (linear in f; see pysph-driver calibrate)")
    repeat_period: float | None = spec(None, unit="s", doc="irregular: components on the harmonics n / T_R of this period, so the signal repeats every T_R (analyse whole periods); replaces components", gt=0.0)
    second_order: bool = spec(False, doc="Madsen (1971) second-order piston motion and Stokes bound harmonic (regular waves, piston; Ursell number below 8 pi^2/3)")
    stream_function: bool = spec(False, doc="a stream-function wave (Rienecker & Fenton 1981) of crest-to-trough height H, made by the ad-hoc unified piston motion (Zhang & Schaffer 2007): for steep waves, where the second order leaves free harmonics (regular waves, piston)")
    allow_breaking: bool = spec(False, doc="accept a target wave above the breaking limit (a warning instead of an error)")


@dataclass
class Paddle:
    """Piston wave maker."""
    type: str = spec("none", doc="wave maker: none, piston, flap (piston-flap), prescribed (motion file)",
                     choices=PADDLE_TYPES)
    x: float = spec(0.0, unit="m", doc="rest position")
    z_bottom: float | None = spec(None, unit="m", doc="lower end (default: the bed)")
    z_top: float | None = spec(None, unit="m", doc="upper end (default: the tank height)")
    control: str = spec("absorbing", doc="none (plain piston, Eq. 11-12) or absorbing (Eq. 13-17)", choices=CONTROLS)
    gauge_distance: float | None = spec(None, unit="m", doc="the absorption gauge's distance in front of the paddle "
                                        "(default: 5 dp, the paper's: 0.0199 m at its dp of 3.97 mm)", gt=0.0)
    gauge_count: int = spec(1, doc="absorption gauges: a strip of this many, gauge_spacing apart from gauge_distance "
                            "on, whose mean elevation (and mean target) the absorber uses; the delay is the strip's "
                            "mean distance over sqrt(g d)", ge=1, le=64)
    gauge_spacing: float | None = spec(None, unit="m", doc="distance between the absorption strip's gauges "
                                       "(default: 5 dp)", gt=0.0)
    drift_correction: bool = spec(False, doc="pull the mean paddle position back to rest (Schaffer & Klopman 2000)")
    drift_time_constant: float = spec(20.0, unit="s", doc="time constant of the drift correction", gt=0.0)
    absorber_highpass: float = spec(0.0, unit="s", doc="absorbing: time constant of a high-pass on eta_R "
                                    "that keeps slow mean-level changes out of the correction (0: off)", ge=0.0)
    absorber_delay: bool = spec(False, doc="absorbing: use eta_R delayed by the long-wave travel time from the gauge to the "
                                "paddle, gauge_distance / sqrt(g d), so that the correction meets the reflected wave when it "
                                "reaches the paddle (without it a gauge at distance D leaves a reflection of about k D / 2)")
    absorption_depth: float | None = spec(None, unit="m", doc="depth d in U_R = eta_R sqrt(g/d) (default: still_water_depth)")
    absorber_gain: str = spec("long_wave", doc="absorbing: long_wave (U_R = eta_R sqrt(g/d), Eq. 15) or dispersive "
                              "(a filter fitted to Biesel's piston transfer function and the travel time from the gauge "
                              "over absorber_band; it sets its own delay)", choices=ABSORBER_GAINS)
    absorber_band: list = spec(factory=list, unit="Hz", doc="dispersive: the frequencies [f_low, f_high] the absorber's "
                               "filter is fitted over (default: 0.5-1.5 times the wave's (peak) frequency)")
    absorber_response: list = spec(factory=list, doc="dispersive: the paddle's measured wave at its gauge relative to "
                                   "linear theory, [[f (Hz), gain, phase (deg)], ...] with f increasing (from "
                                   "pysph-driver paddle-response); the filter is fitted to this paddle's loop")
    flap_hinge_depth: float = spec(0.0, unit="m", doc="flap: hinge distance below the bed", ge=0.0)
    motion_file: str = spec("", doc="prescribed: file with columns time, x, u")
    strokes: list = spec(factory=list, unit="m",
                         doc="several frequencies (SPHysics decks): [[amplitude, period, phase, start_time], ...]")

    def gauge_distances(self, dp: float) -> list[float]:
        """Distances (m) of the absorption gauges in front of the paddle: gauge_distance, then
        the strip's others gauge_spacing apart (5 dp each by default)."""
        first = self.gauge_distance if self.gauge_distance is not None else DEFAULT_GAUGE_DP * dp
        return [first + self.strip_spacing(dp) * j for j in range(self.gauge_count)]

    def strip_spacing(self, dp: float) -> float:
        """Distance between the absorption strip's gauges (m)."""
        return self.gauge_spacing if self.gauge_spacing is not None else DEFAULT_GAUGE_DP * dp


@dataclass
class Probes:
    """Gauges and force records."""
    gauges: list = spec(factory=list, unit="m", doc="x positions of free-surface gauges")
    separation_gauges: list = spec(factory=list, unit="m",
                                   doc="x positions of the three gauges used for the reflection analysis (Mansard & Funke)")
    forces: list = spec(factory=list, doc="names of walls/obstacles whose force is recorded")
    pressure_points: list = spec(factory=list, unit="m", doc="[[x, z], ...] pressure probes")
    overtopping: list = spec(factory=list, unit="m",
                             doc="[[x, z_crest], ...] overtopping gauges: discharge across the vertical line x above the crest level z_crest (put x mid-crest, on a crest at least 4h wide)")
    gauge_zero: str = spec("initial", doc="gauge zero: still_water (eta = level - d) or initial (level at t = 0)",
                           choices=("still_water", "initial"))


@dataclass
class Checks:
    """Instability detection."""
    density_bounds: list = spec(factory=lambda: [0.8, 1.2], doc="allowed rho/rho0 of fluid particles [low, high]")
    on_escape: str = spec("stop", doc="a particle leaving the domain: stop the run, or drop it and count it",
                          choices=options.names("checks.on_escape"))
    # the run's monitors (run.h5 /monitors) against limits: a breach warns, or stops the run
    # (exit status 3, everything written kept), as on_breach says
    max_inside_solids: int | None = spec(None, unit="particles", doc="at most this many fluid particles inside "
                                         "a solid (bed, structure, end walls, paddle)", ge=0)
    max_volume_change: float | None = spec(None, doc="at most this relative change of the fluid's volume", gt=0.0)
    max_level_change: float | None = spec(None, unit="m", doc="at most this change of the mean free surface along "
                                          "the flume from the still-water level", gt=0.0)
    max_paddle_drift: float | None = spec(None, unit="m", doc="at most this mean displacement of the paddle from "
                                          "its target motion over the last wave period (the drift)", gt=0.0)
    on_breach: str = spec("warn", doc="a monitor beyond its limit: warn (once per monitor) or stop the run",
                          choices=("warn", "stop"))


@dataclass
class Output:
    """Output options."""
    legacy: bool = spec(False, doc="also write SPHysics PART_NNNN/IPART/EPART/DT files")
    fields: list = spec(factory=lambda: ["x", "z", "u", "w", "rho", "p", "kind"], doc="snapshot fields")
    snapshot_window: list = spec(factory=list, unit="m", doc="[xmin, xmax] of the particles kept in snapshots (empty = all)")
    checkpoint_every_steps: int = spec(0, doc="write DIR/checkpoint.npz every N steps (0 = by wall time only)", ge=0)
    checkpoint_every_seconds: float = spec(600.0, unit="s", doc="write DIR/checkpoint.npz every T seconds of wall time (0 = never)", ge=0.0)
    checkpoint_at: list = spec(factory=list, unit="s", doc="simulated times at which a checkpoint is also kept, as DIR/checkpoint_t<T>.npz: runs branched off a developed state start from it with --restart (rising, after 0)")


@dataclass
class Case:
    """A complete run description."""
    name: str = spec("case", doc="case name")
    description: str = spec("", doc="free text")
    flume: Flume = spec(factory=Flume)
    water: Water = spec(factory=Water)
    particles: Particles = spec(factory=Particles)
    physics: Physics = spec(factory=Physics)
    time: Time = spec(factory=Time)
    paddle: Paddle = spec(factory=Paddle)
    wave: Wave = spec(factory=Wave)
    probes: Probes = spec(factory=Probes)
    checks: Checks = spec(factory=Checks)
    output: Output = spec(factory=Output)
    source: str = field(default="<case>", metadata={"internal": True})

    # -- derived quantities -------------------------------------------------------------
    @property
    def h(self) -> float:
        return self.particles.h_coefficient * math.sqrt(2.0) * self.particles.dp

    @property
    def h_swl(self) -> float:
        return self.physics.h_swl if self.physics.h_swl is not None else self.water.still_water_depth

    @property
    def c0(self) -> float:
        return self.physics.sound_speed_coefficient * math.sqrt(self.physics.g * self.h_swl)

    @property
    def tait_b(self) -> float:
        return self.c0 ** 2 * self.physics.rho0 / self.physics.gamma


SECTIONS = {"flume": Flume, "water": Water, "particles": Particles, "physics": Physics,
            "time": Time, "paddle": Paddle, "wave": Wave, "probes": Probes, "checks": Checks,
            "output": Output}
SUBTABLES = {("flume", "walls"): Wall, ("flume", "obstacles"): Obstacle, ("flume", "gates"): Gate}


# ---------------------------------------------------------------------------------------
# loading


def load_case(path: str | Path, overrides: list[str] | None = None) -> Case:
    """Read a TOML case file, apply ``key=value`` overrides and validate everything."""
    path = Path(path)
    source = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the case file ({exc.strerror})", source) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError("not a text file (invalid UTF-8)", source) from None
    return case_from_text(text, source, overrides)


def case_from_text(text: str, source: str = "<case>", overrides: list[str] | None = None) -> Case:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        line = None
        # tomllib: "... (at line 3, column 7)"
        if "(at line" in msg:
            try:
                line = int(msg.split("(at line", 1)[1].split(",")[0])
                msg = msg.split("(at line", 1)[0].strip()
            except (ValueError, IndexError):
                pass
        raise InputError(f"malformed TOML: {msg}", source, line=line) from None
    return dict_with_overrides(data, source, overrides)


def dict_with_overrides(data: dict, source: str, overrides: list[str] | None) -> Case:
    """The case of data with the command line's --set items: a mistake in an item is named
    as the command line's ("--set wave.hieght=0.1"), not the file's."""
    given = {}
    for item in overrides or []:
        given[apply_override(data, item)] = item
    try:
        return case_from_dict(data, source)
    except InputError as exc:
        if exc.key in given:
            raise InputError(exc.message, f"command line, --set {given[exc.key]}") from None
        raise


def stored_case(text: str, source: str) -> Case:
    """A case as the flume stored it (run.h5, checkpoints, sweep directories): as
    case_from_text, after bringing keys an older version wrote up to date (upgrade_stored)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return case_from_text(text, source)          # reports the malformed TOML
    return case_from_dict(upgrade_stored(data), source)


def upgrade_stored(data: dict) -> dict:
    """A stored case's keys of older versions in today's form: paddle.gauge_offset (dp) ->
    paddle.gauge_distance (m); paddle.gauge_spacing was in dp when gauge_offset was."""
    pa = data.get("paddle")
    if isinstance(pa, dict) and "gauge_offset" in pa:
        dp = float(data.get("particles", {}).get("dp", Particles.dp))
        pa = dict(pa)
        pa["gauge_distance"] = float(pa.pop("gauge_offset")) * dp
        if "gauge_spacing" in pa:
            pa["gauge_spacing"] = float(pa["gauge_spacing"]) * dp
        data = {**data, "paddle": pa}
    return data


def parse_value(text: str) -> Any:
    """A --set value: TOML syntax when it parses (numbers, booleans, arrays, quoted
    strings), otherwise the bare text as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_override(data: dict, item: str) -> str:
    """Put one --set key=value into a case's table; returns the key."""
    if "=" not in item:
        raise InputError(f"--set needs key=value, got '{item}'", "command line")
    key, value = item.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if not all(parts):
        raise InputError(f"--set: bad key '{key}'", "command line")
    if parts[0] not in SECTIONS and key not in ("name", "description"):
        raise InputError(f"unknown section '{parts[0]}' (expected one of: {', '.join(SECTIONS)})",
                         f"command line, --set {item}")
    if len(parts) == 2 and parts[0] in SECTIONS:
        fields = [f.name for f in dataclasses.fields(SECTIONS[parts[0]]) if not f.metadata.get("internal")]
        if key in RENAMED:
            raise InputError(RENAMED[key], f"command line, --set {item}")
        if parts[1] not in fields:
            raise InputError(f"unknown key (expected one of: {', '.join(fields)})", f"command line, --set {item}")
    node = data
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise InputError(f"--set: '{p}' is not a table", "command line", key=key)
        node = nxt
    node[parts[-1]] = parse_value(value.strip())
    return key


def case_from_dict(data: dict, source: str = "<case>") -> Case:
    if not isinstance(data, dict):
        raise InputError("a case must be a TOML table", source)
    known = {"name", "description", *SECTIONS}
    for key in data:
        if key not in known:
            raise InputError(f"unknown section or key (expected one of: {', '.join(sorted(known))})",
                             source, key=key)
    kwargs: dict[str, Any] = {"source": source}
    for key in ("name", "description"):
        if key in data:
            if not isinstance(data[key], str):
                raise InputError("must be a string", source, key=key)
            kwargs[key] = data[key]
    for name, cls in SECTIONS.items():
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise InputError("must be a table", source, key=name)
        kwargs[name] = _build(cls, table, name, source)
    case = Case(**kwargs)
    validate_case(case)
    return case


def _type_name(tp: Any) -> str:
    return {float: "a number", int: "an integer", bool: "true or false", str: "a string",
            list: "an array"}.get(tp, str(tp))


def _convert(value: Any, tp: Any, key: str, source: str) -> Any:
    origin = get_origin(tp)
    if origin is not None and type(None) in get_args(tp):     # X | None
        if value is None:
            return None
        inner = [a for a in get_args(tp) if a is not type(None)][0]
        return _convert(value, inner, key, source)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"must be a number, got {value!r}", source, key=key)
        value = float(value)
        if not math.isfinite(value):
            raise InputError("must be finite", source, key=key)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"must be an integer, got {value!r}", source, key=key)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f"must be true or false, got {value!r}", source, key=key)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise InputError(f"must be a string, got {value!r}", source, key=key)
        return value
    if tp is list:
        if not isinstance(value, list):
            raise InputError(f"must be an array, got {value!r}", source, key=key)
        return value
    raise InputError(f"unsupported type {tp}", source, key=key)


# keys that were replaced, with what a case file should say instead
RENAMED = {"paddle.gauge_offset": "replaced by paddle.gauge_distance, in metres (gauge_offset was in dp; "
                                  "5 dp is the default)"}


def _build(cls: type, table: dict, prefix: str, source: str):
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
    for key in table:
        if f"{prefix}.{key}" in RENAMED:
            raise InputError(RENAMED[f"{prefix}.{key}"], source, key=f"{prefix}.{key}")
        if key not in fields:
            raise InputError(f"unknown key (expected one of: {', '.join(fields)})",
                             source, key=f"{prefix}.{key}")
    kwargs = {}
    for name, f in fields.items():
        if name not in table:
            continue
        key = f"{prefix}.{name}"
        sub = SUBTABLES.get((prefix, name))
        if sub is not None:
            items = table[name]
            if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
                raise InputError("must be an array of tables ([[...]])", source, key=key)
            kwargs[name] = [_build(sub, t, f"{key}[{i}]", source) for i, t in enumerate(items)]
            continue
        value = _convert(table[name], hints[name], key, source)
        _check_range(value, f, key, source)
        kwargs[name] = value
    obj = cls(**kwargs)
    return obj


def _check_range(value: Any, f: dataclasses.Field, key: str, source: str) -> None:
    m = f.metadata
    if value is None:
        return
    if m.get("choices") and value not in m["choices"]:
        raise InputError(f"unknown option {value!r} (expected one of: {', '.join(m['choices'])})",
                         source, key=key)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if m.get("gt") is not None and not value > m["gt"]:
            raise InputError(f"must be > {m['gt']:g}, got {value:g}", source, key=key)
        if m.get("ge") is not None and not value >= m["ge"]:
            raise InputError(f"must be >= {m['ge']:g}, got {value:g}", source, key=key)
        if m.get("lt") is not None and not value < m["lt"]:
            raise InputError(f"must be < {m['lt']:g}, got {value:g}", source, key=key)
        if m.get("le") is not None and not value <= m["le"]:
            raise InputError(f"must be <= {m['le']:g}, got {value:g}", source, key=key)


# ---------------------------------------------------------------------------------------
# validation across keys: geometry that cannot exist, probes outside the water, ...


def _numbers(value: Any, n: int | None, key: str, source: str) -> list[float]:
    if not isinstance(value, list) or (n is not None and len(value) != n):
        want = f"{n} numbers" if n else "numbers"
        raise InputError(f"must be an array of {want}, got {value!r}", source, key=key)
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"must contain only finite numbers, got {v!r}", source, key=key)
        out.append(float(v))
    return out


def _boxes(value: list, key: str, source: str) -> list[list[float]]:
    out = []
    for i, b in enumerate(value):
        box = _numbers(b, 4, f"{key}[{i}]", source)
        if not (box[1] > box[0] and box[3] > box[2]):
            raise InputError("a box [xmin, xmax, zmin, zmax] needs xmax > xmin and zmax > zmin",
                             source, key=f"{key}[{i}]")
        out.append(box)
    return out


def bed_height(bed: list[list[float]], x: float) -> float:
    """Bed elevation at x (linear interpolation, constant beyond the ends)."""
    xs = [p[0] for p in bed]
    zs = [p[1] for p in bed]
    if x <= xs[0]:
        return zs[0]
    for (x0, z0), (x1, z1) in zip(bed[:-1], bed[1:]):
        if x <= x1:
            return z0 + (z1 - z0) * (x - x0) / (x1 - x0)
    return zs[-1]


def _check_absorber(pa: Paddle, src: str) -> None:
    """The dispersive absorber's options: it fits its own delay and follows the depth at the paddle."""
    if pa.absorber_band:
        pa.absorber_band = _numbers(pa.absorber_band, 2, "paddle.absorber_band", src)
        if not 0.0 < pa.absorber_band[0] < pa.absorber_band[1]:
            raise InputError("the band needs 0 < f_low < f_high (Hz)", src, key="paddle.absorber_band")
    if pa.absorber_response:
        if not isinstance(pa.absorber_response, list):
            raise InputError("must be an array of [f, gain, phase] rows", src, key="paddle.absorber_response")
        rows = [_numbers(r, 3, f"paddle.absorber_response[{i}]", src) for i, r in enumerate(pa.absorber_response)]
        if any(b[0] <= a[0] for a, b in zip(rows[:-1], rows[1:])) or rows[0][0] <= 0.0:
            raise InputError("the frequencies must be positive and increasing", src, key="paddle.absorber_response")
        if any(not 0.0 < r[1] <= 10.0 or abs(r[2]) > 180.0 for r in rows):
            raise InputError("each gain must be in (0, 10] and each phase within +-180 degrees", src,
                             key="paddle.absorber_response")
        pa.absorber_response = rows
    if pa.absorber_gain == "long_wave":
        for key in ("absorber_band", "absorber_response"):
            if getattr(pa, key):
                raise InputError('only used with paddle.absorber_gain = "dispersive"', src, key=f"paddle.{key}")
        return
    if pa.control != "absorbing" or pa.type != "piston" or pa.strokes:
        raise InputError('only for a piston with control = "absorbing"', src, key="paddle.absorber_gain")
    if pa.absorber_delay:
        raise InputError('not used with absorber_gain = "dispersive", whose filter fits its own delay',
                         src, key="paddle.absorber_delay")
    if pa.absorption_depth is not None:
        raise InputError('not used with absorber_gain = "dispersive", which follows the depth at the paddle',
                         src, key="paddle.absorption_depth")


def _check_precision(ph: Physics, extent: float, src: str) -> None:
    """The single-precision pair loop holds positions within the domain in single precision:
    their rounding (2^-24 of the domain's size) stays under 1e-3 dp up to 8192 particle
    spacings (2^13).  "auto" is resolved here: mixed within that bound, double beyond it."""
    if ph.precision == "auto":
        ph.precision = "mixed" if extent <= 8192 else "double"
    if ph.precision == "mixed" and extent > 8192:
        raise InputError(f'"mixed" needs a domain at most 8192 particle spacings long (here {extent:.0f})',
                         src, key="physics.precision")


def validate_case(case: Case) -> None:
    src = case.source
    fl, wa, pa = case.flume, case.water, case.paddle
    bed = [_numbers(p, 2, f"flume.bed[{i}]", src) for i, p in enumerate(fl.bed)]
    if len(bed) < 2:
        raise InputError("the bed needs at least two points", src, key="flume.bed")
    for i in range(1, len(bed)):
        if not bed[i][0] > bed[i - 1][0]:
            raise InputError("bed x must increase strictly", src, key=f"flume.bed[{i}]")
    fl.bed = bed
    x_left, x_right = bed[0][0], bed[-1][0]
    if fl.height <= max(p[1] for p in bed):
        raise InputError("the tank height must be above the highest bed point", src, key="flume.height")
    dp = case.particles.dp
    if (x_right - x_left) / dp > 2.0e5 or fl.height / dp > 2.0e5:
        raise InputError(f"dp = {dp:g} m is far too small for this tank", src, key="particles.dp")
    _check_precision(case.physics, max(x_right - x_left, fl.height) / dp, src)
    wa.regions = _boxes(wa.regions, "water.regions", src)
    wa.anchor = _numbers(wa.anchor, 2, "water.anchor", src)
    swl = wa.still_water_depth
    if not wa.regions:
        if swl >= fl.height:
            raise InputError("the still water level must be below the top of the tank", src,
                             key="water.still_water_depth")
        if swl <= min(p[1] for p in bed):
            raise InputError("the still water level is below the whole bed: no water", src,
                             key="water.still_water_depth")
    if wa.regions:
        area = sum((r[1] - r[0]) * (r[3] - r[2]) for r in wa.regions)
    else:
        area = (x_right - x_left) * max(swl - min(p[1] for p in bed), 0.0)
    estimate = area / dp ** 2 * (2 if wa.lattice == "bcc" else 1)
    if estimate > case.particles.max_particles:
        raise InputError(f"about {estimate:.3g} fluid particles at dp = {dp:g} m, more than "
                         f"particles.max_particles = {case.particles.max_particles}", src, key="particles.dp")
    for i, r in enumerate(wa.regions):
        if r[0] < x_left - 1e-9 or r[1] > x_right + 1e-9 or r[3] > fl.height + 1e-9 or r[2] < min(p[1] for p in bed) - 1e-9:
            raise InputError("water region lies outside the tank", src, key=f"water.regions[{i}]")
    case.physics.filter_zones = _boxes(case.physics.filter_zones, "physics.filter_zones", src)
    if len(case.physics.filter_zones) > 16:
        raise InputError("at most 16 filter zones", src, key="physics.filter_zones")
    for i, w in enumerate(fl.walls):
        key = f"flume.walls[{i}]"
        if not (x_left < w.x < x_right):
            raise InputError(f"wall x = {w.x:g} is outside the tank ({x_left:g} .. {x_right:g})", src, key=key)
        zb = w.z_bottom if w.z_bottom is not None else bed_height(bed, w.x)
        if not w.z_top > zb:
            raise InputError("wall z_top must be above its bottom", src, key=key)
    for i, ob in enumerate(fl.obstacles):
        key = f"flume.obstacles[{i}].points"
        pts = [_numbers(p, 2, f"{key}[{j}]", src) for j, p in enumerate(ob.points)]
        if len(pts) < 3:
            raise InputError("an obstacle outline needs at least 3 points", src, key=key)
        area = 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(pts, pts[1:] + pts[:1]))
        if abs(area) < dp * dp:
            raise InputError("the obstacle outline has no area", src, key=key)
        if any(not (x_left <= p[0] <= x_right) for p in pts):
            raise InputError("the obstacle lies outside the tank", src, key=key)
        ob.points = pts
    for i, g in enumerate(fl.gates):
        key = f"flume.gates[{i}]"
        g.velocity = _numbers(g.velocity, 2, f"{key}.velocity", src)
        if not (x_left < g.x < x_right) or not g.z_top > g.z_bottom:
            raise InputError("the gate must stand inside the tank with z_top > z_bottom", src, key=key)
    names = [w.name for w in fl.walls] + [o.name for o in fl.obstacles] + [g.name for g in fl.gates]
    names += [fl.right_wall_name, "bed", "left_wall", "paddle"]
    if len(set(names)) != len(names):
        raise InputError("walls, obstacles and gates need distinct names (also distinct from "
                         "'bed', 'left_wall', 'paddle' and the right wall name)", src, key="flume")
    for i, name in enumerate(case.probes.forces):
        if not isinstance(name, str) or name not in names:
            raise InputError(f"no wall or obstacle named {name!r} (known: {', '.join(sorted(set(names)))})",
                             src, key=f"probes.forces[{i}]")
    lo, hi = _numbers(case.checks.density_bounds, 2, "checks.density_bounds", src)
    if not (0.0 < lo < 1.0 < hi):
        raise InputError("density bounds must satisfy 0 < low < 1 < high", src, key="checks.density_bounds")
    case.checks.density_bounds = [lo, hi]
    # paddle
    if pa.type != "none":
        if not (x_left <= pa.x < x_right):
            raise InputError(f"paddle x = {pa.x:g} is outside the tank ({x_left:g} .. {x_right:g})",
                             src, key="paddle.x")
        if fl.left_wall and pa.x - x_left < 4 * dp and pa.type != "none":
            pass  # a paddle in front of a wall is allowed (SPHysics BOX decks)
        zt = pa.z_top if pa.z_top is not None else fl.height
        zb = pa.z_bottom if pa.z_bottom is not None else bed_height(bed, pa.x)
        if not zt > zb:
            raise InputError("paddle z_top must be above its bottom", src, key="paddle.z_top")
        if pa.type == "prescribed" and not pa.motion_file:
            raise InputError("a prescribed paddle needs a motion_file", src, key="paddle.motion_file")
        depth_at_paddle = swl - bed_height(bed, pa.x)
        if depth_at_paddle <= 0:
            raise InputError("the paddle stands in no water", src, key="paddle.x")
        pa.strokes = [_numbers(s, 4, f"paddle.strokes[{i}]", src) for i, s in enumerate(pa.strokes)]
        far = pa.x + pa.gauge_distances(dp)[-1]          # the last absorption gauge
        if far >= x_right:
            raise InputError(f"the paddle's absorption gauges reach x = {far:g} m, past the tank's end ({x_right:g})",
                             src, key="paddle.gauge_count" if pa.gauge_count > 1 else "paddle.gauge_distance")
        _check_absorber(pa, src)
        if case.wave.stream_function and case.wave.second_order:
            raise InputError("wave.stream_function and wave.second_order are two ways of making the "
                             "same wave: choose one", src, key="wave.stream_function")
        if pa.type == "piston" and not pa.strokes and case.wave.type == "regular":
            from . import waves
            limit = float(waves.breaking_limit_height(case.wave.period, depth_at_paddle, case.physics.g))
            if case.wave.height > limit:
                msg = (f"H = {case.wave.height:g} m is above the breaking limit H/L = 0.142 tanh(kd) "
                       f"(H_max = {limit:.4f} m for T = {case.wave.period:g} s in d = {depth_at_paddle:g} m)")
                if not case.wave.allow_breaking:
                    raise InputError(msg + "; set wave.allow_breaking = true to run it anyway", src,
                                     key="wave.height")
                log.warning("%s: %s", src, msg)
            if case.wave.stream_function:
                from .streamfunction import UnifiedWave
                try:
                    # the stream-function wave solved now, so that a wave it cannot reach is refused here
                    _ = UnifiedWave(case.wave.height, case.wave.period, depth_at_paddle,
                                    case.physics.g).stroke
                except ValueError as e:
                    raise InputError(f"wave.stream_function: {e}", src, key="wave.height") from None
            if case.wave.second_order:
                wave = waves.RegularWave(case.wave.height, case.wave.period, depth_at_paddle, case.physics.g)
                if not wave.second_order_valid:
                    raise InputError(
                        f"second-order generation is outside Madsen's validity range: Ursell number "
                        f"H L^2/d^3 = {wave.ursell:.1f} >= 8 pi^2/3 = {waves.URSELL_LIMIT_SECOND_ORDER:.1f} "
                        f"(a Stokes second-order wave no longer holds); use first-order generation",
                        src, key="wave.second_order")
                if wave.steepness > waves.STEEPNESS_WARN_SECOND_ORDER:
                    log.warning(
                        "%s: wave.second_order at H/L = %.3f: Madsen's correction is second order in "
                        "the steepness and above H/L = %.2f leaves much of the free second harmonic "
                        "(about half at H/L = 0.053, docs/validation.md section 4); "
                        "wave.stream_function = true makes steep waves", src, wave.steepness,
                        waves.STEEPNESS_WARN_SECOND_ORDER)
    if case.wave.gains:
        gains = [_numbers(g, 2, f"wave.gains[{i}]", src) for i, g in enumerate(case.wave.gains)]
        if case.wave.type != "irregular":
            raise InputError("calibration gains are for irregular waves", src, key="wave.gains")
        from . import waves
        try:
            waves.check_gains(gains)
        except ValueError as e:
            raise InputError(str(e), src, key="wave.gains") from None
        case.wave.gains = gains
    if case.wave.type == "irregular" and pa.type != "none" and case.wave.repeat_period is not None:
        from . import waves
        try:                              # the harmonics of the repeat period must cover the band
            waves.discretise_spectrum(case.wave.spectrum, case.wave.hs, case.wave.tp, 0.5 / case.wave.tp,
                                      3.0 / case.wave.tp, case.wave.components, case.wave.gamma,
                                      case.wave.repeat_period)
        except ValueError as e:
            raise InputError(str(e), src, key="wave.repeat_period") from None
    if case.wave.second_order and not (pa.type == "piston" and not pa.strokes
                                       and case.wave.type == "regular"):
        raise InputError("second-order generation (Madsen 1971) is for a piston making regular "
                         "waves (paddle.type = \"piston\", wave.type = \"regular\", no paddle.strokes)",
                         src, key="wave.second_order")
    if case.wave.stream_function and not (pa.type == "piston" and not pa.strokes
                                          and case.wave.type == "regular"):
        raise InputError("stream-function generation is for a piston making regular waves "
                         "(paddle.type = \"piston\", wave.type = \"regular\", no paddle.strokes)",
                         src, key="wave.stream_function")
    # gauges: inside the tank, in the water
    for key in ("gauges", "separation_gauges"):
        xs = getattr(case.probes, key)
        vals = _numbers(xs, None, f"probes.{key}", src)
        for i, x in enumerate(vals):
            lo_x = pa.x if pa.type != "none" else x_left
            if not (lo_x < x < x_right):
                raise InputError(f"gauge x = {x:g} is outside the water ({lo_x:g} .. {x_right:g})",
                                 src, key=f"probes.{key}[{i}]")
            if not wa.regions and bed_height(bed, x) >= swl:
                raise InputError(f"gauge x = {x:g} is on dry bed (bed above the still water level)",
                                 src, key=f"probes.{key}[{i}]")
        setattr(case.probes, key, vals)
    if case.probes.separation_gauges and len(case.probes.separation_gauges) != 3:
        raise InputError("give exactly three separation gauges", src, key="probes.separation_gauges")
    case.probes.pressure_points = [_numbers(p, 2, f"probes.pressure_points[{i}]", src)
                                   for i, p in enumerate(case.probes.pressure_points)]
    case.probes.overtopping = [_numbers(p, 2, f"probes.overtopping[{i}]", src)
                               for i, p in enumerate(case.probes.overtopping)]
    for i, (x, zc) in enumerate(case.probes.overtopping):
        if not (x_left < x < x_right):
            raise InputError(f"overtopping gauge x = {x:g} is outside the tank ({x_left:g} .. {x_right:g})",
                             src, key=f"probes.overtopping[{i}]")
        if not (bed_height(bed, x) <= zc < fl.height):
            raise InputError(f"overtopping gauge crest z = {zc:g} must lie between the bed "
                             f"({bed_height(bed, x):g}) and the top of the tank ({fl.height:g})",
                             src, key=f"probes.overtopping[{i}]")
    if case.output.snapshot_window:
        case.output.snapshot_window = _numbers(case.output.snapshot_window, 2, "output.snapshot_window", src)
    times = _numbers(case.output.checkpoint_at, None, "output.checkpoint_at", src)
    if any(t <= 0.0 for t in times) or any(b <= a for a, b in zip(times, times[1:])):
        raise InputError(f"must be rising times after 0 s, got {case.output.checkpoint_at!r}", src,
                         key="output.checkpoint_at")
    case.output.checkpoint_at = times
    allowed_fields = {"x", "z", "u", "w", "rho", "p", "kind", "mass", "id"}
    for i, f in enumerate(case.output.fields):
        if f not in allowed_fields:
            raise InputError(f"unknown snapshot field {f!r} (known: {', '.join(sorted(allowed_fields))})",
                             src, key=f"output.fields[{i}]")


# ---------------------------------------------------------------------------------------
# writing the resolved case


def to_dict(case: Case) -> dict:
    out: dict[str, Any] = {"name": case.name, "description": case.description}
    for name in SECTIONS:
        out[name] = _plain(getattr(case, name))
    return out


def _plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.metadata.get("internal")}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(v)


def to_toml(case: Case) -> str:
    """The fully resolved case (every default filled in) as TOML; None values are omitted."""
    d = to_dict(case)
    lines = ["# resolved case written by pysph-driver", f"name = {_toml_value(d['name'])}",
             f"description = {_toml_value(d['description'])}", ""]
    for section in SECTIONS:
        table = d[section]
        lines.append(f"[{section}]")
        arrays = []
        for k, v in table.items():
            if v is None:
                continue
            if (section, k) in SUBTABLES:
                arrays.append((k, v))
                continue
            lines.append(f"{k} = {_toml_value(v)}")
        lines.append("")
        for k, items in arrays:
            for item in items:
                lines.append(f"[[{section}.{k}]]")
                for kk, vv in item.items():
                    if vv is not None:
                        lines.append(f"{kk} = {_toml_value(vv)}")
                lines.append("")
    return "\n".join(lines)


def iter_keys() -> list[tuple[str, dataclasses.Field, Any]]:
    """Every case key (dotted), its field and its type: used by the docs generator and tests."""
    out = []
    hints = get_type_hints(Case)
    for f in dataclasses.fields(Case):
        if f.metadata.get("internal"):
            continue
        if f.name in SECTIONS:
            cls = SECTIONS[f.name]
            for g in dataclasses.fields(cls):
                out.append((f"{f.name}.{g.name}", g, get_type_hints(cls)[g.name]))
                sub = SUBTABLES.get((f.name, g.name))
                if sub is not None:
                    for s in dataclasses.fields(sub):
                        out.append((f"{f.name}.{g.name}[].{s.name}", s, get_type_hints(sub)[s.name]))
        else:
            out.append((f.name, f, hints[f.name]))
    return out
