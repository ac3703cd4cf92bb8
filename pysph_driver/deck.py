"""Reader of SPHysics 2-D input decks (the ``CaseN.txt`` answer files).

An SPHysics deck is the sequence of answers that the SPHysics v2.2 2-D generator
(``SPHYSICSgen_2D``) reads from standard input, one ``read(*,*)`` per line.  Which question
comes next depends on earlier answers, so the deck is read here exactly in the generator's
order (see ``docs/legacy-input.md``); follow-up questions that the generator asks
(wall, obstacle, wavemaker, gate, sliding wedge, floating body, solitary wave, fill region)
are followed too, so every deck the generator accepts for geometry 1 (BOX) or 2 (BEACH) is
read completely.

Reading rules
-------------
* Each non-blank line is one record.  It starts with the value(s) the question asks for;
  everything after them is a free-text comment.  Values are separated by blanks (spaces,
  tabs) and/or one comma, as in Fortran list-directed input.  CRLF, LF and CR line ends
  are all accepted.
* Numbers are Fortran list-directed literals: ``10``, ``0.``, ``.5``, ``1.0e-6``,
  ``1.d-3``.  ``inf``/``nan`` and anything else are refused.
* A line asked for *n* values must start with *n* values; otherwise an :class:`InputError`
  names the line, what was expected and what was found.  (Fortran would silently go on
  reading the next line; in a deck that is always a mistake.)
* Integer answers must be integers.  An integral real such as ``2.`` or ``2.0`` is accepted
  for an integer (with a logged warning) because it is unambiguous; ``2.5`` is an error.
* Option values outside the generator's allowed set are errors naming the line and option.
  This includes the "add ...? (1=yes)" flags, which must be 0 or 1.
* Blank lines are skipped wherever they occur, as a Fortran list-directed read skips
  blank records.
* A file that ends before the physics has been read raises an :class:`InputError` naming
  the last line and the question that was being read.  The two final answers (compiler and
  precision) mean nothing to a new code: they are checked when present but may be missing.
* Non-blank lines after the precision line are reported with a logging warning and
  otherwise ignored.
* Physical sanity (positive sizes and times, CFL in (0, 1], regions inside the domain, ...)
  is checked; violations are errors naming the line.
* Combinations the generator itself refuses (``stop``) are errors too: Riemann solver with
  artificial viscosity, conservative Riemann solver with SPS / Verlet / Beeman, DBC
  correction with Verlet, solid obstacle with the repulsive boundary, sliding wedge with a
  wavemaker, unknown floating-body type, EoS 4.
* Options a new code is unlikely to support are **not** refused: they are recorded and
  listed by :meth:`Deck.unsupported` with their line numbers.  Geometry 3 (external
  particle file) is the exception: it cannot be read from the deck and is refused.

Every dataclass keeps ``lines``: a map from field name to the 1-based line number the value
came from, so later stages can write ``"Case3.txt, line 24: ..."``.
"""
from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from .errors import InputError

__all__ = [
    "Beach", "Box", "Deck", "Drop", "FloatingBody", "Frequency", "DeckGate", "InitialParticle",
    "Obstacle", "Region", "SlidingWedge", "SolitaryWave", "DeckWall", "Wavemaker",
    "looks_like_deck", "read_deck", "read_deck_text", "read_motion_file",
]

log = logging.getLogger(__name__)

#: Constants the generator uses (gravity, reference density of water for EoS 1 and 3).
G = 9.81
RHO0 = 1000.0

_WS = " \t\r\f\v"
_SEPARATORS = _WS + ","
_REAL_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdDqQ][+-]?\d+)?\Z")
_INT_RE = re.compile(r"[+-]?\d+\Z")
_MAX_TOKEN = 64  # longer "numbers" are refused (also keeps int() away from huge strings)


# --------------------------------------------------------------------------- dataclasses

@dataclass
class Region:
    """A rectangle ``xmin..xmax`` x ``zmin..zmax`` (a fill region or a water region).

    Iterating gives ``(xmin, xmax, zmin, zmax)``, so ``tuple(region)`` compares with a tuple.
    ``lines`` has keys ``x`` and ``z`` (the x-range and z-range lines).
    """
    xmin: float
    xmax: float
    zmin: float
    zmax: float
    lines: dict[str, int] = field(default_factory=dict)

    def __iter__(self) -> Iterator[float]:
        return iter((self.xmin, self.xmax, self.zmin, self.zmax))


@dataclass
class DeckWall:
    """A vertical wall inside the BOX: x position and height (generator reads Xwall, Zwall
    on two lines)."""
    x: float
    height: float
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class Obstacle:
    """A fixed obstacle.

    ``shape`` 1 rectangular: ``kind`` (1 solid, 2 with solid walls), ``density_factor``
    (points per dx, integer), ``x_range``, ``z_range``, ``inclination_deg`` (slope of the
    sides in x, 90 = vertical).  ``shape`` 2 trapezoid: ``corners`` = four (x, z) points:
    start, top start, top end, end.  Fields not asked for the shape are None.
    """
    shape: int
    kind: int | None = None
    density_factor: int | None = None
    x_range: tuple[float, float] | None = None
    z_range: tuple[float, float] | None = None
    inclination_deg: float | None = None
    corners: list[tuple[float, float]] | None = None
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class Frequency:
    """One wave component of a wavemaker.

    ``value`` is the raw number of the deck.  Its meaning depends on the paddle type: the
    generator reads a piston AMPLITUDE for type 1 (even though deck comments often say
    "stroke"), and a STROKE (= 2 x amplitude) for types 2 and 3; ``value_is_stroke`` says
    which, and :attr:`amplitude` / :attr:`stroke` convert.  Iterating gives
    ``(value, period, phase, start_time)``.
    """
    value: float
    period: float
    phase: float
    start_time: float
    value_is_stroke: bool
    lines: dict[str, int] = field(default_factory=dict)

    @property
    def amplitude(self) -> float:
        return self.value / 2.0 if self.value_is_stroke else self.value

    @property
    def stroke(self) -> float:
        return self.value if self.value_is_stroke else 2.0 * self.value

    def __iter__(self) -> Iterator[float]:
        return iter((self.value, self.period, self.phase, self.start_time))


@dataclass
class Wavemaker:
    """A paddle.  ``paddle_type`` 1 piston, 2 piston-flap, 3 piston with prescribed motion.

    ``paddle_swl`` is asked for types 2 and 3, ``flap_length`` (pivot distance under the bed)
    for type 2, ``motion_file`` for type 3 (resolved relative to the deck's folder;
    ``motion_file_raw`` is the text of the deck).  Fields not asked are None.  The motion
    file is not read here: use :meth:`load_motion` / :func:`read_motion_file`.
    """
    paddle_type: int
    x_centre: float
    z_range: tuple[float, float]
    start_time: float
    frequencies: list[Frequency]
    paddle_swl: float | None = None
    flap_length: float | None = None
    motion_file: Path | None = None
    motion_file_raw: str | None = None
    lines: dict[str, int] = field(default_factory=dict)

    def load_motion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Read the prescribed motion (type 3): arrays t, x, u."""
        if self.motion_file is None:
            raise InputError(f"paddle type {self.paddle_type} has no motion file")
        return read_motion_file(self.motion_file)


@dataclass
class DeckGate:
    """A moving gate: x position, z range, velocity (vx, vz), start time."""
    x: float
    z_range: tuple[float, float]
    velocity: tuple[float, float]
    start_time: float
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class FloatingBody:
    """A floating body, values kept raw as the generator reads them.

    ``body_type`` 1 square cylinder, 2 Antifer block.  ``values`` keys, in deck order:
    type 1 ``size`` (X, Z); type 2 ``bottom_top_height`` (bottom, top, height); then both
    ``specific_weight``, ``bottom_left`` (x, z), ``cog_shift`` (dx, dz), ``velocity``
    (U, W), ``angle_omega`` (angle in degrees, rotation rate), ``friction``.  ``lines`` has
    ``type`` plus the same keys.
    """
    body_type: int
    values: dict[str, tuple[float, ...]]
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class SlidingWedge:
    """The sliding (Raichlen) wedge of a BEACH: block top above SWL, specific weight, block
    length/height/width, and (repulsive boundary only) its discretisation (dxW, dzW)."""
    top_above_swl: float
    specific_weight: float
    length: float
    height: float
    width: float
    discretisation: tuple[float, float] | None
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class SolitaryWave:
    """Solitary wave of a BEACH: x range, y range (an unlabelled line the generator reads),
    zmin, depth, amplitude, crest position x0."""
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    zmin: float
    depth: float
    amplitude: float
    x0: float
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class InitialParticle:
    """One particle of BOX initial condition 1 (set of particles without grid)."""
    x: float
    z: float
    u: float
    w: float
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class Drop:
    """BOX initial condition 3 (round drop): centre (x, z), radius, velocity (u, w)."""
    centre: tuple[float, float]
    radius: float
    velocity: tuple[float, float]
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class Box:
    """Geometry 1.  ``periodic`` = (x, y, z) flags.  ``initial_condition`` 1 set of
    particles (``initial_particles``), 2 staggered grid in ``fill_regions`` (with
    ``correct_pressure``), 3 round drop (``drop``)."""
    lx: float
    lz: float
    dx: float
    dz: float
    floor_angle_deg: float
    periodic: tuple[int, int, int]
    walls: list[DeckWall] = field(default_factory=list)
    obstacles: list[Obstacle] = field(default_factory=list)
    wavemakers: list[Wavemaker] = field(default_factory=list)
    gates: list[DeckGate] = field(default_factory=list)
    floating_bodies: list[FloatingBody] = field(default_factory=list)
    initial_condition: int = 2
    correct_pressure: int | None = None
    fill_regions: list[Region] = field(default_factory=list)
    initial_particles: list[InitialParticle] = field(default_factory=list)
    drop: Drop | None = None
    lines: dict[str, int] = field(default_factory=dict)


@dataclass
class Beach:
    """Geometry 2: flat bed of ``flat_length`` then a slope of ``slope_deg``.

    ``wavemaker_no_left_wall`` is the generator's ``iopt_wavemaker``: 1 means "a wavemaker
    replaces the left wall" and the wavemaker block(s) follow the obstacles.
    ``water_flat`` / ``water_inclined`` are None when not asked for."""
    lx: float
    lz: float
    dx: float
    dz: float
    flat_length: float
    slope_deg: float
    periodic: tuple[int, int, int]
    wavemaker_no_left_wall: int
    obstacles: list[Obstacle] = field(default_factory=list)
    wavemakers: list[Wavemaker] = field(default_factory=list)
    gates: list[DeckGate] = field(default_factory=list)
    sliding_wedge: SlidingWedge | None = None
    floating_bodies: list[FloatingBody] = field(default_factory=list)
    water_flat: Region | None = None
    water_inclined: Region | None = None
    solitary_wave: SolitaryWave | None = None
    lines: dict[str, int] = field(default_factory=dict)


_NAMES = {
    "start_option": {0: "new run", 1: "restart", 2: "new run with checkpointing",
                     3: "restart with checkpointing"},
    "kernel": {1: "Gaussian", 2: "quadratic", 3: "cubic spline", 5: "Wendland quintic"},
    "time_stepping": {1: "predictor-corrector", 2: "Verlet", 3: "symplectic", 4: "Beeman"},
    "density_filter": {0: "none", 1: "Shepard", 2: "MLS"},
    "kernel_correction": {0: "none", 1: "kernel correction", 2: "gradient kernel correction"},
    "viscosity_kind": {1: "artificial", 2: "laminar", 3: "laminar + SPS"},
    "eos": {1: "Tait", 2: "ideal gas", 3: "Morris"},
    "boundary": {1: "repulsive (Monaghan & Kos)", 2: "dynamic (Dalrymple)"},
    "geometry": {1: "BOX", 2: "BEACH", 3: "external geometry"},
    "lattice": {1: "SC", 2: "BCC"},
    "riemann": {0: "none", 1: "conservative (Vila)", 2: "non-conservative (Parshikov)"},
    "initial_condition": {1: "set of particles without grid", 2: "particles on a staggered grid",
                          3: "round drop"},
    "paddle_type": {1: "piston", 2: "piston-flap", 3: "piston with prescribed motion"},
    "obstacle_shape": {1: "rectangular", 2: "trapezoid"},
    "obstacle_kind": {1: "solid", 2: "with solid walls"},
    "body_type": {1: "square cylinder", 2: "Antifer"},
    "compiler": {1: "gfortran", 2: "ifort", 3: "win_ifort", 4: "Silverfrost FTN95"},
    "precision": {1: "single", 2: "double"},
    "flag": {0: "no", 1: "yes"},
}


@dataclass
class Deck:
    """A whole SPHysics 2-D deck, in the generator's terms.

    Follow-up answers that were not asked are None: ``verlet_every`` (time stepping 2),
    ``filter_every`` (density filter > 0), ``coefficient`` (EoS 1, 3: c0 = coef sqrt(g
    h_SWL)), ``temperature`` (EoS 2), ``wall_viscosity`` (boundary 1), ``dbc_every``
    (boundary 2; a 0 in the deck is stored as 1, "no correction", as the generator does),
    ``lattice`` (geometry 1, 2), ``tvd`` / ``beta_lim`` (Riemann > 0), ``compiler`` /
    ``precision`` (when the deck ends before them).  Exactly one of ``box`` / ``beach`` is set.
    ``detail`` is (interval, start, end) of detailed recording.  ``trailing_lines`` lists
    non-blank lines after the end of the deck (ignored).
    """
    source: str
    path: Path | None
    start_option: int
    kernel: int
    time_stepping: int
    verlet_every: int | None
    density_filter: int
    filter_every: int | None
    kernel_correction: int
    viscosity_kind: int
    viscosity_value: float
    vorticity: int
    eos: int
    h_swl: float
    coefficient: float | None
    temperature: float | None
    boundary: int
    wall_viscosity: float | None
    dbc_every: int | None
    geometry: int
    lattice: int
    box: Box | None
    beach: Beach | None
    tmax: float
    out_interval: float
    out_start: float
    detail: tuple[float, float, float]
    dt0: float
    variable_dt: int
    cfl: float
    h_coef: float
    riemann: int
    tvd: int | None
    beta_lim: float | None
    compiler: int | None
    precision: int | None
    trailing_lines: list[int] = field(default_factory=list)
    lines: dict[str, int] = field(default_factory=dict)

    # -- derived values (as the generator computes them) --------------------------------
    @property
    def domain(self) -> Box | Beach:
        """The geometry block (``box`` or ``beach``)."""
        return self.box if self.box is not None else self.beach  # type: ignore[return-value]

    @property
    def dx(self) -> float:
        return self.domain.dx

    @property
    def dz(self) -> float:
        return self.domain.dz

    @property
    def h(self) -> float:
        """Smoothing length h = h_coef * sqrt(dx^2 + dz^2)."""
        return self.h_coef * math.hypot(self.dx, self.dz)

    @property
    def c0(self) -> float | None:
        """Reference speed of sound coef * sqrt(g h_SWL) (EoS 1 and 3), else None."""
        if self.coefficient is None:
            return None
        return self.coefficient * math.sqrt(G * self.h_swl)

    @property
    def tait_b(self) -> float | None:
        """Tait constant B = coef^2 rho0 g h_SWL / 7 (EoS 1 and 3), else None."""
        if self.coefficient is None:
            return None
        return self.coefficient ** 2 * RHO0 * G * self.h_swl / 7.0

    @property
    def wavemakers(self) -> list[Wavemaker]:
        return self.domain.wavemakers

    def unsupported(self) -> list[tuple[int, str]]:
        """(line, description) of every recorded option a new code is unlikely to support.

        Listed: restart start options 1 and 3, kernel correction > 0, Beeman time stepping,
        EoS 2 and 3, Riemann solver > 0, periodic boundaries, floating bodies, sliding wedge,
        solitary wave, BOX initial conditions 1 (free particles) and 3 (drop).  Sorted by line.
        """
        out: list[tuple[int, str]] = []
        L = self.lines
        if self.start_option in (1, 3):
            out.append((L["start_option"], f"start option {self.start_option} "
                        f"({_NAMES['start_option'][self.start_option]}): restart from a "
                        "previous run"))
        if self.kernel_correction > 0:
            out.append((L["kernel_correction"], f"kernel correction {self.kernel_correction} "
                        f"({_NAMES['kernel_correction'][self.kernel_correction]})"))
        if self.time_stepping == 4:
            out.append((L["time_stepping"], "time stepping 4 (Beeman)"))
        if self.eos in (2, 3):
            out.append((L["eos"], f"equation of state {self.eos} ({_NAMES['eos'][self.eos]})"))
        if self.riemann > 0:
            out.append((L["riemann"], f"Riemann solver {self.riemann} "
                        f"({_NAMES['riemann'][self.riemann]}) with TVD {self.tvd} and "
                        f"beta_lim {self.beta_lim:g}"))
        dom = self.domain
        if any(dom.periodic):
            x, y, z = dom.periodic
            out.append((dom.lines["periodic"], f"periodic boundaries x={x}, y={y}, z={z}"))
        for i, body in enumerate(dom.floating_bodies, 1):
            out.append((body.lines["type"], f"floating body {i} "
                        f"({_NAMES['body_type'][body.body_type]})"))
        if self.beach is not None:
            if self.beach.sliding_wedge is not None:
                out.append((self.beach.lines["sliding_wedge"], "sliding (Raichlen) wedge"))
            if self.beach.solitary_wave is not None:
                out.append((self.beach.lines["solitary_wave"], "solitary wave"))
        if self.box is not None and self.box.initial_condition in (1, 3):
            ic = self.box.initial_condition
            out.append((self.box.lines["initial_condition"],
                        f"initial condition {ic} ({_NAMES['initial_condition'][ic]})"))
        return sorted(out)


# --------------------------------------------------------------------------- detection

def _leading_int(line: str) -> int | None:
    """The integer a deck line starts with, or None (also None for a TOML ``1 = ...``)."""
    m = re.match(r"[ \t]*([+-]?\d+)(?:\.0*)?(?=[ \t,]|$)", line)
    if not m:
        return None
    rest = line[m.end():].lstrip(" \t,")
    if rest.startswith("="):
        return None
    return int(m.group(1)) if len(m.group(1)) < 10 else None


def looks_like_deck(text: str) -> bool:
    """True when ``text`` looks like an SPHysics deck rather than a TOML case.

    Decided by content: the first three non-blank lines must start with an integer start
    option (0-3), kernel (1, 2, 3, 5) and time-stepping option (1-4), each followed by
    blanks, a comma or nothing -- never by ``=`` (a TOML key) or ``.``; a first line that is
    a TOML table (``[...]``), comment (``#``) or key is therefore rejected.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    lines = [ln for ln in _split_lines(text) if ln.strip(_WS)]
    if len(lines) < 3:
        return False
    wanted = ({0, 1, 2, 3}, {1, 2, 3, 5}, {1, 2, 3, 4})
    for line, allowed in zip(lines, wanted):
        if line.lstrip(_WS).startswith("["):
            return False
        value = _leading_int(line)
        if value is None or value not in allowed:
            return False
    return True


# --------------------------------------------------------------------------- low level

def _split_lines(text: str) -> list[str]:
    """Split into records on LF, CRLF, or lone CR (old Mac files)."""
    if "\n" not in text and "\r" in text:
        return text.split("\r")
    lines = text.split("\n")
    return [ln[:-1] if ln.endswith("\r") else ln for ln in lines]


def _show(text: str, limit: int = 40) -> str:
    """A short, one-line, quoted rendering of deck text for messages."""
    s = text.strip(_WS)
    if len(s) > limit:
        s = s[:limit] + "..."
    return repr(s)


def _tokens(text: str, n: int) -> tuple[list[str], str]:
    """First ``n`` value tokens of a record (Fortran list-directed rules) and what follows.

    Blanks and/or one comma separate values; ``,,`` or a leading comma gives an empty
    (null) token; a ``/`` ends the values.
    """
    toks: list[str] = []
    i, end = 0, len(text)
    while len(toks) < n:
        while i < end and text[i] in _WS:
            i += 1
        if i >= end or text[i] == "/":
            break
        if text[i] == ",":          # null value
            toks.append("")
            i += 1
            continue
        j = i
        while j < end and text[j] not in _SEPARATORS and text[j] != "/":
            j += 1
        toks.append(text[i:j])
        i = j
        while i < end and text[i] in _WS:
            i += 1
        if i < end and text[i] == ",":
            i += 1
    return toks, text[i:]


def _parse_real(tok: str) -> float | None:
    if len(tok) > _MAX_TOKEN or not _REAL_RE.match(tok):
        return None
    value = float(tok.translate(str.maketrans("dDqQ", "eEeE")))
    return value if math.isfinite(value) else None


def _parse_int(tok: str) -> tuple[int | None, bool]:
    """(value, was_written_as_real); value None when not an integer."""
    if len(tok) <= _MAX_TOKEN and _INT_RE.match(tok):
        return int(tok), False
    value = _parse_real(tok)
    if value is not None and value == int(value) and abs(value) < 2 ** 53:
        return int(value), True
    return None, False


class _Reader:
    """Hands out the records of a deck one question at a time."""

    def __init__(self, text: str, source: str):
        self.source = source
        self.lines = _split_lines(text)
        self.pos = 0                # index of the next line to look at
        self.last = 0               # line number of the last record read

    def error(self, message: str, line: int | None) -> InputError:
        return InputError(message, source=self.source, line=line)

    def record(self, what: str, optional: bool = False) -> tuple[int, str] | None:
        while self.pos < len(self.lines):
            text = self.lines[self.pos]
            self.pos += 1
            if text.strip(_WS):
                self.last = self.pos
                return self.pos, text
        if optional:
            return None
        if self.last == 0:
            raise self.error("file is empty (no SPHysics deck answers)", None)
        raise self.error(f"the deck ends after this line while reading the {what} "
                         "(truncated file?)", self.last)

    def remaining(self) -> list[int]:
        return [i + 1 for i in range(self.pos, len(self.lines)) if self.lines[i].strip(_WS)]

    # -- typed reads --------------------------------------------------------------------
    def _values(self, what: str, n: int, kind: str, optional: bool = False):
        rec = self.record(what, optional)
        if rec is None:
            return None
        line, text = rec
        toks, _ = _tokens(text, n)
        values: list = []
        for k, tok in enumerate(toks):
            if tok == "":
                raise self.error(f"{what}: value {k + 1} is empty (two commas, or a leading "
                                 "comma)", line)
            if kind == "integer":
                value, as_real = _parse_int(tok)
                if value is None:
                    if _parse_real(tok) is not None:
                        raise self.error(f"{what}: expected an integer, found {_show(tok)}",
                                         line)
                    break
                if as_real:
                    log.warning("%s, line %d: integer %s written as %r; read as %d",
                                self.source, line, what, tok, value)
            else:
                value = _parse_real(tok)
                if value is None:
                    break
            values.append(value)
        if len(values) < n:
            plural = "s" if n > 1 else ""
            if not values:
                found = f"found {_show(toks[0] if toks else text)}"
            else:
                found = f"found {len(values)}"
                if len(values) < len(toks):
                    found += f" followed by {_show(toks[len(values)])}"
            raise self.error(f"{what}: expected {n} {kind}{plural}, {found}", line)
        return line, values

    def reals(self, what: str, n: int) -> tuple[int, list[float]]:
        return self._values(what, n, "number")

    def real(self, what: str) -> tuple[int, float]:
        line, v = self._values(what, 1, "number")
        return line, v[0]

    def integer(self, what: str, optional: bool = False):
        res = self._values(what, 1, "integer", optional)
        if res is None:
            return None
        return res[0], res[1][0]

    def option(self, what: str, names: dict[int, str], optional: bool = False):
        res = self.integer(what, optional)
        if res is None:
            return None
        line, value = res
        if value not in names:
            allowed = ", ".join(f"{k} ({v})" for k, v in names.items())
            raise self.error(f"{what} must be one of {allowed}; found {value}", line)
        return line, value

    def flag(self, what: str) -> tuple[int, int]:
        return self.option(what, _NAMES["flag"])

    def word(self, what: str) -> tuple[int, str]:
        line, text = self.record(what)
        s = text.lstrip(_WS)
        if s[:1] in ("'", '"'):
            quote = s[0]
            buf, i = [], 1
            while i < len(s):
                if s[i] == quote:
                    if s[i + 1:i + 2] == quote:
                        buf.append(quote)
                        i += 2
                        continue
                    break
                buf.append(s[i])
                i += 1
            else:
                raise self.error(f"{what}: unterminated quoted name {_show(s)}", line)
            word = "".join(buf)
        else:
            toks, _ = _tokens(s, 1)
            word = toks[0] if toks else ""
        if not word or not word.isprintable():
            raise self.error(f"{what}: expected a file name, found {_show(text)}", line)
        return line, word


# --------------------------------------------------------------------------- checks

class _Checker:
    """Physical sanity checks that raise InputError at the offending line."""

    def __init__(self, reader: _Reader):
        self.r = reader

    def require(self, ok: bool, line: int, message: str) -> None:
        if not ok:
            raise self.r.error(message, line)

    def positive(self, value: float, line: int, what: str) -> None:
        self.require(value > 0, line, f"{what} must be > 0, found {value:g}")

    def non_negative(self, value: float, line: int, what: str) -> None:
        self.require(value >= 0, line, f"{what} must be >= 0, found {value:g}")

    def ordered(self, lo: float, hi: float, line: int, what: str, strict: bool = True) -> None:
        ok = lo < hi if strict else lo <= hi
        rel = "<" if strict else "<="
        self.require(ok, line, f"{what}: minimum {lo:g} must be {rel} maximum {hi:g}")

    def inside(self, lo: float, hi: float, length: float, step: float, line: int,
               what: str, axis: str) -> None:
        tol = 0.5 * step + 1e-9 * max(1.0, length)
        self.require(lo >= -tol and hi <= length + tol, line,
                     f"{what} {lo:g}..{hi:g} is outside the domain 0..{length:g} in {axis}")


# --------------------------------------------------------------------------- blocks

def _read_region(r: _Reader, c: _Checker, what: str, lx: float, lz: float,
                 dx: float, dz: float) -> Region:
    lxr, (x0, x1) = r.reals(f"x range (XMin, XMax) of {what}", 2)
    c.ordered(x0, x1, lxr, f"x range of {what}")
    c.inside(x0, x1, lx, dx, lxr, f"x range of {what}", "x")
    lzr, (z0, z1) = r.reals(f"z range (ZMin, ZMax) of {what}", 2)
    c.ordered(z0, z1, lzr, f"z range of {what}")
    c.inside(z0, z1, lz, dz, lzr, f"z range of {what}", "z")
    return Region(x0, x1, z0, z1, lines={"x": lxr, "z": lzr})


def _read_obstacles(r: _Reader, c: _Checker, boundary: int, lx: float, lz: float,
                    dx: float, dz: float, where: str) -> tuple[list[Obstacle], int]:
    obstacles: list[Obstacle] = []
    first, flag = r.flag(f"'add obstacle inside the {where}' flag")
    while flag == 1:
        n = len(obstacles) + 1
        name = f"obstacle {n}"
        ls, shape = r.option(f"shape of {name}", _NAMES["obstacle_shape"])
        if shape == 1:
            lk, kind = r.option(f"kind of {name}", _NAMES["obstacle_kind"])
            c.require(not (boundary == 1 and kind == 1), lk,
                      f"{name}: a solid obstacle (kind 1) is not valid with the repulsive "
                      "boundary condition (the generator stops); use kind 2")
            ld, dens = r.integer(f"point density factor of {name}")
            c.require(dens >= 1, ld, f"point density factor of {name} must be >= 1, "
                      f"found {dens}")
            lxr, (x0, x1) = r.reals(f"x range (XMin, XMax) of {name}", 2)
            c.ordered(x0, x1, lxr, f"x range of {name}", strict=False)
            c.inside(x0, x1, lx, dx, lxr, f"x range of {name}", "x")
            lzr, (z0, z1) = r.reals(f"z range (ZMin, ZMax) of {name}", 2)
            c.ordered(z0, z1, lzr, f"z range of {name}", strict=False)
            c.inside(z0, z1, lz, dz, lzr, f"z range of {name}", "z")
            la, angle = r.real(f"inclination (deg) of {name}")
            c.require(0 < angle < 180, la,
                      f"inclination of {name} must be in (0, 180) degrees, found {angle:g}")
            obstacles.append(Obstacle(shape, kind=kind, density_factor=dens,
                                      x_range=(x0, x1), z_range=(z0, z1),
                                      inclination_deg=angle,
                                      lines={"shape": ls, "kind": lk, "density_factor": ld,
                                             "x_range": lxr, "z_range": lzr,
                                             "inclination_deg": la}))
        else:
            corners: list[tuple[float, float]] = []
            clines: list[int] = []
            for label in ("start", "top start", "top end", "end"):
                lc, (x, z) = r.reals(f"(x, z) of the {label} of {name} (trapezoid)", 2)
                c.inside(x, x, lx, dx, lc, f"x of the {label} of {name}", "x")
                c.inside(z, z, lz, dz, lc, f"z of the {label} of {name}", "z")
                corners.append((x, z))
                clines.append(lc)
            (xa, _), (xb, _), (xc, _), (xd, _) = corners
            c.require(xa < xb, clines[1], f"{name}: top start x {xb:g} must be > start x "
                      f"{xa:g}")
            c.require(xb <= xc, clines[2], f"{name}: top end x {xc:g} must be >= top start "
                      f"x {xb:g}")
            c.require(xc < xd, clines[3], f"{name}: end x {xd:g} must be > top end x {xc:g}")
            obstacles.append(Obstacle(shape, corners=corners,
                                      lines={"shape": ls, "corners": clines[0],
                                             "corner1": clines[0], "corner2": clines[1],
                                             "corner3": clines[2], "corner4": clines[3]}))
        _, flag = r.flag(f"'add another obstacle' flag after {name}")
    return obstacles, first


def _read_wavemaker(r: _Reader, c: _Checker, n: int, lx: float, lz: float, dx: float,
                    dz: float, base_dir: Path) -> Wavemaker:
    name = f"wavemaker {n}"
    L: dict[str, int] = {}
    L["paddle_type"], ptype = r.option(f"paddle type of {name}", _NAMES["paddle_type"])
    L["x_centre"], xc = r.real(f"paddle centre X of {name}")
    c.inside(xc, xc, lx, dx, L["x_centre"], f"paddle centre X of {name}", "x")
    swl = flap = None
    motion = raw = None
    if ptype == 2:
        L["paddle_swl"], swl = r.real(f"paddle SWL of {name} (piston-flap)")
        c.positive(swl, L["paddle_swl"], f"paddle SWL of {name}")
        L["flap_length"], flap = r.real(f"flap length of {name} (pivot distance under the "
                                        "bed)")
        c.non_negative(flap, L["flap_length"], f"flap length of {name}")
    elif ptype == 3:
        L["motion_file"], raw = r.word(f"prescribed-motion file name of {name}")
        if len(raw) > 40:
            log.warning("%s, line %d: motion file name %r is longer than the 40 characters "
                        "SPHysics keeps", r.source, L["motion_file"], raw)
        rel = Path(raw.replace("\\", "/"))
        motion = rel if rel.is_absolute() else base_dir / rel
        L["paddle_swl"], swl = r.real(f"paddle SWL of {name} (prescribed motion)")
        c.non_negative(swl, L["paddle_swl"], f"paddle SWL of {name}")
    L["z_range"], (z0, z1) = r.reals(f"z range (ZZMin, ZZMax) of {name}", 2)
    c.ordered(z0, z1, L["z_range"], f"z range of {name}")
    c.inside(z0, z1, lz, dz, L["z_range"], f"z range of {name}", "z")
    L["start_time"], t0 = r.real(f"start time of {name}")
    c.non_negative(t0, L["start_time"], f"start time of {name}")
    L["n_frequencies"], nfreq = r.integer(f"number of frequencies of {name}")
    minimum = 0 if ptype == 3 else 1
    c.require(nfreq >= minimum, L["n_frequencies"],
              f"number of frequencies of {name} must be >= {minimum}, found {nfreq}")
    freqs: list[Frequency] = []
    for k in range(1, nfreq + 1):
        fname = f"frequency {k} of {name}"
        label = "amplitude" if ptype == 1 else "stroke"
        fl: dict[str, int] = {}
        fl["value"], value = r.real(f"{label} of {fname}")
        fl["period"], period = r.real(f"period of {fname}")
        if ptype in (1, 2):
            c.positive(period, fl["period"], f"period of {fname}")
        else:
            c.non_negative(period, fl["period"], f"period of {fname}")
        fl["phase"], phase = r.real(f"phase of {fname}")
        fl["start_time"], ts = r.real(f"start time of {fname}")
        freqs.append(Frequency(value, period, phase, ts, value_is_stroke=ptype != 1, lines=fl))
    return Wavemaker(ptype, xc, (z0, z1), t0, freqs, paddle_swl=swl, flap_length=flap,
                     motion_file=motion, motion_file_raw=raw, lines=L)


def _read_gates(r: _Reader, c: _Checker, lx: float, lz: float, dx: float, dz: float,
                where: str) -> tuple[list[DeckGate], int]:
    gates: list[DeckGate] = []
    first, flag = r.flag(f"'add gate inside the {where}' flag")
    while flag == 1:
        name = f"gate {len(gates) + 1}"
        L: dict[str, int] = {}
        L["x"], x = r.real(f"X position of {name}")
        c.inside(x, x, lx, dx, L["x"], f"X position of {name}", "x")
        L["z_range"], (z0, z1) = r.reals(f"z range (ZZMin, ZZMax) of {name}", 2)
        c.ordered(z0, z1, L["z_range"], f"z range of {name}")
        c.inside(z0, z1, lz, dz, L["z_range"], f"z range of {name}", "z")
        L["velocity"], (vx, vz) = r.reals(f"velocity (Vx, Vz) of {name}", 2)
        L["start_time"], t0 = r.real(f"start time of {name}")
        c.non_negative(t0, L["start_time"], f"start time of {name}")
        gates.append(DeckGate(x, (z0, z1), (vx, vz), t0, lines=L))
        _, flag = r.flag(f"'add another gate' flag after {name}")
    return gates, first


def _read_floating_bodies(r: _Reader, c: _Checker) -> tuple[list[FloatingBody], int]:
    bodies: list[FloatingBody] = []
    first, flag = r.flag("'add floating body' flag")
    while flag == 1:
        name = f"floating body {len(bodies) + 1}"
        L: dict[str, int] = {}
        L["type"], btype = r.option(f"type of {name}", _NAMES["body_type"])
        values: dict[str, tuple[float, ...]] = {}
        if btype == 1:
            fields = [("size", 2, "X & Z dimensions")]
        else:
            fields = [("bottom_top_height", 3, "Antifer bottom, top & height")]
        fields += [("specific_weight", 1, "specific weight"),
                   ("bottom_left", 2, "(x, z) of the bottom-left corner"),
                   ("cog_shift", 2, "(x, z) shift of the centre of gravity"),
                   ("velocity", 2, "initial (U, W) velocity"),
                   ("angle_omega", 2, "initial angle (deg) and rotation rate"),
                   ("friction", 1, "friction coefficient")]
        for key, n, label in fields:
            L[key], vals = r.reals(f"{label} of {name}", n)
            values[key] = tuple(vals)
        dims = values.get("size") or (values["bottom_top_height"][0],
                                       values["bottom_top_height"][2])
        key = "size" if btype == 1 else "bottom_top_height"
        c.require(min(dims) > 0, L[key], f"dimensions of {name} must be > 0")
        c.positive(values["specific_weight"][0], L["specific_weight"],
                   f"specific weight of {name}")
        bodies.append(FloatingBody(btype, values, lines=L))
        _, flag = r.flag(f"'add another floating body' flag after {name}")
    return bodies, first


def _read_wedge(r: _Reader, c: _Checker, boundary: int) -> SlidingWedge:
    L: dict[str, int] = {}
    L["top_above_swl"], top = r.real("sliding wedge block-top elevation above SWL")
    L["specific_weight"], sw = r.real("sliding wedge specific weight")
    c.positive(sw, L["specific_weight"], "sliding wedge specific weight")
    L["size"], (length, height, width) = r.reals(
        "sliding wedge block length, height, width", 3)
    c.require(min(length, height, width) > 0, L["size"],
              "sliding wedge block length, height and width must be > 0")
    disc = None
    if boundary == 1:
        L["discretisation"], (dxw, dzw) = r.reals("sliding wedge discretisation (dxW, dzW)",
                                                  2)
        c.require(dxw > 0 and dzw > 0, L["discretisation"],
                  "sliding wedge discretisation dxW, dzW must be > 0")
        disc = (dxw, dzw)
    return SlidingWedge(top, sw, length, height, width, disc, lines=L)


def _read_extent(r: _Reader, c: _Checker):
    """LX, LZ ; dx, dz (common to BOX and BEACH)."""
    L: dict[str, int] = {}
    L["lx"], (lx, lz) = r.reals("domain size (LX, LZ)", 2)
    L["lz"] = L["lx"]
    c.positive(lx, L["lx"], "LX")
    c.positive(lz, L["lz"], "LZ")
    L["dx"], (dx, dz) = r.reals("particle spacing (dx, dz)", 2)
    L["dz"] = L["dx"]
    c.positive(dx, L["dx"], "dx")
    c.positive(dz, L["dz"], "dz")
    c.require(dx <= lx and dz <= lz, L["dx"],
              f"spacing dx={dx:g}, dz={dz:g} is larger than the domain {lx:g} x {lz:g}")
    return L, lx, lz, dx, dz


def _read_periodic(r: _Reader, c: _Checker, L: dict[str, int]) -> tuple[int, int, int]:
    L["periodic"], flags = r._values("periodic flags in X, Y, Z", 3, "integer")
    c.require(all(f in (0, 1) for f in flags), L["periodic"],
              f"periodic flags must be 0 or 1, found {flags[0]}, {flags[1]}, {flags[2]}")
    return (flags[0], flags[1], flags[2])


def _read_box(r: _Reader, c: _Checker, boundary: int, base_dir: Path) -> Box:
    L, lx, lz, dx, dz = _read_extent(r, c)
    L["floor_angle_deg"], beta = r.real("floor inclination beta (deg)")
    c.require(-90 < beta < 90, L["floor_angle_deg"],
              f"floor inclination must be in (-90, 90) degrees, found {beta:g}")
    periodic = _read_periodic(r, c, L)
    box = Box(lx, lz, dx, dz, beta, periodic, lines=L)

    L["walls"], flag = r.flag("'add wall inside the box' flag")
    while flag == 1:
        name = f"wall {len(box.walls) + 1}"
        wl: dict[str, int] = {}
        wl["x"], x = r.real(f"X position of {name}")
        c.inside(x, x, lx, dx, wl["x"], f"X position of {name}", "x")
        wl["height"], zw = r.real(f"height of {name}")
        c.positive(zw, wl["height"], f"height of {name}")
        box.walls.append(DeckWall(x, zw, lines=wl))
        _, flag = r.flag(f"'add another wall' flag after {name}")

    box.obstacles, L["obstacles"] = _read_obstacles(r, c, boundary, lx, lz, dx, dz, "box")
    L["wavemakers"], flag = r.flag("'add wavemaker inside the box' flag")
    while flag == 1:
        box.wavemakers.append(_read_wavemaker(r, c, len(box.wavemakers) + 1, lx, lz, dx, dz,
                                              base_dir))
        _, flag = r.flag("'add another wavemaker' flag")
    box.gates, L["gates"] = _read_gates(r, c, lx, lz, dx, dz, "box")
    box.floating_bodies, L["floating_bodies"] = _read_floating_bodies(r, c)

    L["initial_condition"], ic = r.option("initial condition", _NAMES["initial_condition"])
    box.initial_condition = ic
    if ic == 2:
        L["correct_pressure"], box.correct_pressure = r.flag(
            "'correct pressure at boundaries' flag")
        flag = 1
        while flag == 1:
            box.fill_regions.append(_read_region(
                r, c, f"fill region {len(box.fill_regions) + 1}", lx, lz, dx, dz))
            _, flag = r.flag("'fill a new region' flag")
        L["fill_regions"] = box.fill_regions[0].lines["x"]
    elif ic == 1:
        L["initial_particles"], count = r.integer("number of particles")
        c.non_negative(count, L["initial_particles"], "number of particles")
        for k in range(1, count + 1):
            pl: dict[str, int] = {}
            pl["position"], (x, z) = r.reals(f"position (X, Z) of particle {k}", 2)
            c.inside(x, x, lx, dx, pl["position"], f"X of particle {k}", "x")
            c.inside(z, z, lz, dz, pl["position"], f"Z of particle {k}", "z")
            pl["velocity"], (u, w) = r.reals(f"velocity (X, Z) of particle {k}", 2)
            box.initial_particles.append(InitialParticle(x, z, u, w, lines=pl))
    else:
        dl: dict[str, int] = {}
        dl["centre"], (xc, zc) = r.reals("drop centre (Xcen, Zcen)", 2)
        dl["radius"], radius = r.real("drop radius")
        c.positive(radius, dl["radius"], "drop radius")
        c.inside(xc - radius, xc + radius, lx, dx, dl["centre"], "drop", "x")
        c.inside(zc - radius, zc + radius, lz, dz, dl["centre"], "drop", "z")
        dl["velocity"], (u, w) = r.reals("drop velocity (X, Z)", 2)
        box.drop = Drop((xc, zc), radius, (u, w), lines=dl)
        L["drop"] = dl["centre"]
    return box


def _read_beach(r: _Reader, c: _Checker, boundary: int, base_dir: Path) -> Beach:
    L, lx, lz, dx, dz = _read_extent(r, c)
    L["flat_length"], flat = r.real("length of the flat bed")
    c.require(0 <= flat <= lx, L["flat_length"],
              f"length of the flat bed must be in 0..LX={lx:g}, found {flat:g}")
    L["slope_deg"], slope = r.real("beach slope (deg)")
    c.require(0 <= slope < 90, L["slope_deg"],
              f"beach slope must be in [0, 90) degrees, found {slope:g}")
    periodic = _read_periodic(r, c, L)
    L["wavemaker_no_left_wall"], wm = r.flag(
        "'wavemaker will be added, no left wall' flag")
    beach = Beach(lx, lz, dx, dz, flat, slope, periodic, wm, lines=L)
    beach.obstacles, L["obstacles"] = _read_obstacles(r, c, boundary, lx, lz, dx, dz,
                                                      "beach")
    flag = wm
    while flag == 1:
        beach.wavemakers.append(_read_wavemaker(r, c, len(beach.wavemakers) + 1, lx, lz, dx,
                                                dz, base_dir))
        _, flag = r.flag("'add another wavemaker' flag")
    if beach.wavemakers:
        L["wavemakers"] = beach.wavemakers[0].lines["paddle_type"]
    beach.gates, L["gates"] = _read_gates(r, c, lx, lz, dx, dz, "beach")
    L["sliding_wedge"], flag = r.flag("'add sliding wedge' flag")
    if flag == 1:
        c.require(wm != 1, L["sliding_wedge"],
                  "a sliding wedge cannot be combined with a wavemaker (the generator "
                  f"stops); the wavemaker flag is 1 at line {L['wavemaker_no_left_wall']}")
        beach.sliding_wedge = _read_wedge(r, c, boundary)
    beach.floating_bodies, L["floating_bodies"] = _read_floating_bodies(r, c)
    L["water_flat"], flag = r.flag("'water in the flat region' flag")
    if flag == 1:
        beach.water_flat = _read_region(r, c, "the water in the flat region", lx, lz, dx, dz)
    L["water_inclined"], flag = r.flag("'water in the inclined region' flag")
    if flag == 1:
        beach.water_inclined = _read_region(r, c, "the water in the inclined region", lx, lz,
                                            dx, dz)
    L["solitary_wave"], flag = r.flag("'add a solitary wave' flag")
    if flag == 1:
        sl: dict[str, int] = {}
        sl["x_range"], (x0, x1) = r.reals("solitary wave x range (XMin, XMax)", 2)
        c.ordered(x0, x1, sl["x_range"], "solitary wave x range", strict=False)
        sl["y_range"], (y0, y1) = r.reals("solitary wave y range (YMin, YMax)", 2)
        sl["zmin"], zmin = r.real("solitary wave ZZMin")
        sl["depth"], depth = r.real("solitary wave depth")
        c.positive(depth, sl["depth"], "solitary wave depth")
        sl["amplitude"], amp = r.real("solitary wave amplitude")
        c.positive(amp, sl["amplitude"], "solitary wave amplitude")
        sl["x0"], xw = r.real("solitary wave crest position x0")
        beach.solitary_wave = SolitaryWave((x0, x1), (y0, y1), zmin, depth, amp, xw, lines=sl)
    return beach


# --------------------------------------------------------------------------- the deck

def _read(r: _Reader, path: Path | None, base_dir: Path) -> Deck:
    c = _Checker(r)
    L: dict[str, int] = {}
    N = _NAMES
    L["start_option"], start = r.option("start option", N["start_option"])
    L["kernel"], kernel = r.option("kernel", N["kernel"])
    L["time_stepping"], stepping = r.option("time-stepping algorithm", N["time_stepping"])
    verlet_every = None
    if stepping == 2:
        L["verlet_every"], verlet_every = r.integer("Verlet correction interval "
                                                    "(ndt_VerletPerform)")
        c.require(verlet_every >= 1, L["verlet_every"],
                  f"Verlet correction interval must be >= 1, found {verlet_every}")
    L["density_filter"], dfilter = r.option("density filter", N["density_filter"])
    filter_every = None
    if dfilter > 0:
        L["filter_every"], filter_every = r.integer("density filter interval "
                                                    "(ndt_FilterPerform)")
        c.require(filter_every >= 1, L["filter_every"],
                  f"density filter interval must be >= 1, found {filter_every}")
    L["kernel_correction"], kcorr = r.option("kernel correction", N["kernel_correction"])
    L["viscosity_kind"], visc = r.option("viscosity treatment", N["viscosity_kind"])
    label = "artificial viscosity alpha" if visc == 1 else "kinematic viscosity nu"
    L["viscosity_value"], visc_value = r.real(label)
    c.non_negative(visc_value, L["viscosity_value"], label)
    L["vorticity"], vort = r.flag("vorticity printing flag")
    L["eos"], eos = r.option("equation of state", N["eos"])
    L["h_swl"], h_swl = r.real("maximum depth h_SWL")
    c.positive(h_swl, L["h_swl"], "h_SWL")
    coef = temp = None
    if eos in (1, 3):
        L["coefficient"], coef = r.real("speed-of-sound coefficient")
        c.positive(coef, L["coefficient"], "speed-of-sound coefficient")
    else:
        L["temperature"], temp = r.real("initial temperature (TE0) for the ideal gas")
    L["boundary"], bc = r.option("boundary condition", N["boundary"])
    wall_visc = dbc_every = None
    if bc == 1:
        L["wall_viscosity"], wall_visc = r.real("wall viscosity of the repulsive boundary")
        c.non_negative(wall_visc, L["wall_viscosity"], "wall viscosity")
    else:
        L["dbc_every"], dbc_every = r.integer("DBC correction interval (ndt_DBCPerform)")
        c.non_negative(dbc_every, L["dbc_every"], "DBC correction interval")
        dbc_every = dbc_every or 1
        c.require(not (stepping == 2 and dbc_every != 1), L["dbc_every"],
                  f"DBC correction every {dbc_every} steps does not work with Verlet time "
                  f"stepping (line {L['time_stepping']}); the generator stops. Use 1")
    L["geometry"], geom = r.option("geometry of the zone", N["geometry"])
    if geom == 3:
        raise r.error("geometry 3 (externally fixed geometry, particles from INI_POS_VEL) "
                      "is not supported by this reader", L["geometry"])
    L["lattice"], lattice = r.option("fluid particle lattice", N["lattice"])
    box = beach = None
    if geom == 1:
        box = _read_box(r, c, bc, base_dir)
    else:
        beach = _read_beach(r, c, bc, base_dir)

    L["tmax"], (tmax, out) = r.reals("tmax and output interval", 2)
    L["out_interval"] = L["tmax"]
    c.positive(tmax, L["tmax"], "tmax")
    c.positive(out, L["tmax"], "output interval")
    L["out_start"], out_start = r.real("initial output time")
    c.non_negative(out_start, L["out_start"], "initial output time")
    L["detail"], detail = r.reals("detailed recording interval, start, end", 3)
    c.non_negative(detail[0], L["detail"], "detailed recording interval")
    L["dt0"], (dt0, var_dt) = r.reals("initial dt and variable-dt flag", 2)
    L["variable_dt"] = L["dt0"]
    c.positive(dt0, L["dt0"], "initial dt")
    c.require(var_dt in (0.0, 1.0), L["dt0"],
              f"variable-dt flag must be 0 or 1, found {var_dt:g}")
    L["cfl"], cfl = r.real("CFL number")
    c.require(0 < cfl <= 1, L["cfl"], f"CFL number must be in (0, 1], found {cfl:g}")
    L["h_coef"], h_coef = r.real("h coefficient")
    c.positive(h_coef, L["h_coef"], "h coefficient")
    L["riemann"], riemann = r.option("Riemann solver", N["riemann"])
    tvd = beta = None
    if riemann > 0:
        c.require(visc != 1, L["riemann"],
                  "a Riemann solver cannot be used with artificial viscosity (viscosity 1 at "
                  f"line {L['viscosity_kind']}); the generator stops")
        if riemann == 1:
            c.require(visc != 3, L["riemann"],
                      "the conservative Riemann solver is not available with the SPS model "
                      f"(viscosity 3 at line {L['viscosity_kind']}); the generator stops")
            c.require(stepping in (1, 3), L["riemann"],
                      f"the conservative Riemann solver is not available with time stepping "
                      f"{stepping} (line {L['time_stepping']}); the generator stops")
        if dfilter > 0:
            log.warning("%s, line %d: the generator disables the density filter (line %d) "
                        "when a Riemann solver is used", r.source, L["riemann"],
                        L["density_filter"])
        L["tvd"], (tvd_v, beta) = r.reals("TVD flag and slope limiter beta_lim", 2)
        L["beta_lim"] = L["tvd"]
        c.require(tvd_v in (0.0, 1.0), L["tvd"], f"TVD flag must be 0 or 1, found {tvd_v:g}")
        c.positive(beta, L["tvd"], "slope limiter beta_lim")
        tvd = int(tvd_v)
    compiler = precision = None
    res = r.option("compiler choice", N["compiler"], optional=True)
    if res is not None:
        L["compiler"], compiler = res
        res = r.option("precision of XYZ variables", N["precision"], optional=True)
        if res is not None:
            L["precision"], precision = res
    trailing = r.remaining()
    if trailing:
        log.warning("%s, line %d: %d non-blank line(s) after the end of the deck are ignored",
                    r.source, trailing[0], len(trailing))
    return Deck(source=r.source, path=path, start_option=start, kernel=kernel,
                time_stepping=stepping, verlet_every=verlet_every, density_filter=dfilter,
                filter_every=filter_every, kernel_correction=kcorr, viscosity_kind=visc,
                viscosity_value=visc_value, vorticity=vort, eos=eos, h_swl=h_swl,
                coefficient=coef, temperature=temp, boundary=bc, wall_viscosity=wall_visc,
                dbc_every=dbc_every, geometry=geom, lattice=lattice, box=box, beach=beach,
                tmax=tmax, out_interval=out, out_start=out_start,
                detail=(detail[0], detail[1], detail[2]), dt0=dt0, variable_dt=int(var_dt),
                cfl=cfl, h_coef=h_coef, riemann=riemann, tvd=tvd, beta_lim=beta,
                compiler=compiler, precision=precision, trailing_lines=trailing, lines=L)


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def read_deck_text(text: str, source: str = "<deck>", base_dir: str | Path | None = None,
                   path: Path | None = None) -> Deck:
    """Read a deck from a string.  ``source`` names it in error messages; relative motion
    file names are resolved against ``base_dir`` (default: the folder of ``source``)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    base = Path(base_dir) if base_dir is not None else Path(source).parent
    return _read(_Reader(text, str(source)), path, base)


def read_deck(path: str | Path) -> Deck:
    """Read an SPHysics 2-D deck file (geometry 1 or 2); raises :class:`InputError`."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the deck: {exc.strerror or exc}", source=str(path)) from None
    return read_deck_text(_decode(data), str(path), base_dir=p.parent, path=p)


# --------------------------------------------------------------------------- motion file

def read_motion_file(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a prescribed paddle motion (paddle type 3): columns time, x, u.

    Columns are separated by blanks and/or commas; blank lines are skipped; text after the
    third value is ignored.  Time must be strictly increasing and at least two rows are
    needed.  Returns float64 arrays (t, x, u); raises :class:`InputError` naming the line.
    """
    p = Path(path)
    src = str(path)
    try:
        text = _decode(p.read_bytes())
    except OSError as exc:
        raise InputError(f"cannot read the paddle motion file: {exc.strerror or exc}",
                         source=src) from None
    rows: list[tuple[float, float, float]] = []
    prev_line = 0
    for number, line in enumerate(_split_lines(text), 1):
        if not line.strip(_WS):
            continue
        toks, _ = _tokens(line, 3)
        vals = [_parse_real(t) for t in toks]
        if len(vals) < 3 or any(v is None for v in vals):
            raise InputError(f"expected 3 numbers (time, x, u), found {_show(line)}",
                             source=src, line=number)
        t, x, u = vals  # type: ignore[misc]
        if rows and not t > rows[-1][0]:
            raise InputError(f"time {t:g} is not greater than the time {rows[-1][0]:g} of "
                             f"line {prev_line}; times must be strictly increasing",
                             source=src, line=number)
        rows.append((t, x, u))  # type: ignore[arg-type]
        prev_line = number
    if not rows:
        raise InputError("the paddle motion file is empty", source=src)
    if len(rows) < 2:
        raise InputError("the paddle motion file needs at least two rows", source=src,
                         line=prev_line)
    arr = np.asarray(rows, dtype=np.float64)
    return arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy()
