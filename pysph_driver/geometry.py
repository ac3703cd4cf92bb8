"""Particle generation: boundary particles along the tank outline, walls, obstacles, gates
and the paddle; fluid particles on a Cartesian (SC) or staggered (BCC) lattice with a
hydrostatic initial density.

Conventions (close to the SPHysics generator so that decks compare):
- repulsive boundaries: one layer of particles at spacing ``boundary_spacing * dp`` on the
  boundary line, each with its unit normal pointing into the fluid;
- dynamic boundaries: two staggered layers, the inner on the line, the outer half a spacing
  outside and shifted half a spacing along it (plus a particle on the bisector of convex
  corners), mass rho0 s^2 / 2;
- fluid points are lattice points inside the water, above the bed's face (each column of
  the square lattice as deep as the water over the face, remainders carried along a slope)
  and farther than ``clearance * dp`` from every boundary particle; with mDBC walls the
  face lies on the case's lines and the lattice half a spacing off them; hydrostatic Tait density
  rho = rho0 (1 + rho0 g (z_s - z) / B)^(1/gamma) with z_s the level of the water body;
  mass rho dp^2 (SC) or rho dp^2 / 2 (BCC).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from .case import Case, bed_height
from .errors import InputError

log = logging.getLogger(__name__)

FLUID, FIXED, MOVING = 0, 1, 2

# walls built of layers of particles, whose face (where the water meets them) lies half a
# boundary spacing in front of the first layer
LAYERED_WALLS = ("dynamic", "extrapolated", "mdbc")
# layered walls whose face is put on the case's lines (the first layer half a spacing
# behind them); the others have their first layer on the lines
FACE_ON_LINE = ("mdbc",)


def face_offset(case: Case) -> float:
    """How far the walls' face lies in front of the case's lines (m)."""
    ph = case.physics
    if ph.boundary in LAYERED_WALLS and ph.boundary not in FACE_ON_LINE:
        return 0.5 * case.particles.boundary_spacing * case.particles.dp
    return 0.0


@dataclass
class BoundaryGroup:
    """A named set of boundary particles (1-based index as in the Fortran core)."""
    name: str
    index: int
    moving: bool = False
    pivot: tuple[float, float] = (0.0, 0.0)


@dataclass
class ParticleSet:
    x: np.ndarray
    z: np.ndarray
    u: np.ndarray
    w: np.ndarray
    rho: np.ndarray
    mass: np.ndarray
    kind: np.ndarray
    group: np.ndarray
    nx: np.ndarray
    nz: np.ndarray
    spacing: np.ndarray
    wall_depth: np.ndarray          # boundary particles: depth behind the wall's face (m)
    groups: list[BoundaryGroup] = field(default_factory=list)
    domain: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 1.0)

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))

    @property
    def n_boundary(self) -> int:
        return self.n - self.n_fluid

    def group_index(self, name: str) -> int:
        for g in self.groups:
            if g.name == name:
                return g.index
        raise KeyError(name)


class _Builder:
    """Accumulates boundary particles with their group, normal and spacing."""

    def __init__(self, spacing: float, dynamic: bool, layers: int = 2, staggered: bool = True):
        self.s = spacing
        self.dynamic = dynamic
        self.layers = layers          # dynamic boundary: number of particle layers
        self.staggered = staggered    # SPHysics' two staggered layers instead of a lattice
        self.cols: dict[str, list] = {k: [] for k in ("x", "z", "nx", "nz", "sp", "group", "kind", "inner")}
        self.groups: list[BoundaryGroup] = []

    def group(self, name: str, moving: bool = False, pivot=(0.0, 0.0)) -> int:
        for g in self.groups:
            if g.name == name:
                return g.index
        g = BoundaryGroup(name, len(self.groups) + 1, moving, pivot)
        self.groups.append(g)
        return g.index

    def add(self, x, z, nx, nz, sp, group: int, kind: int, inner: bool = False) -> None:
        """Particles of one layer; inner: the layer on the boundary line (the others lie
        behind it)."""
        n = len(np.atleast_1d(x))
        for key, val in (("x", x), ("z", z), ("nx", nx), ("nz", nz), ("sp", sp)):
            self.cols[key].append(np.broadcast_to(np.asarray(val, float), (n,)).copy())
        self.cols["group"].append(np.full(n, group, np.int32))
        self.cols["kind"].append(np.full(n, kind, np.int32))
        self.cols["inner"].append(np.full(n, inner, bool))

    def polyline(self, pts: list[tuple[float, float]], names: list[str], fluid_left: bool,
                 kind: int = FIXED, closed: bool = False, corner_names: str = "vertical") -> None:
        """Particles along a polyline; names[i] is the group name of segment i.  The fluid is
        on the left of the walking direction when fluid_left.  Joint particles get the
        averaged normal and belong to the steeper of the two segments (walls win corners)."""
        pts = [tuple(map(float, p)) for p in pts]
        if closed:
            pts = pts + [pts[0]]
        nseg = len(pts) - 1
        sign = 1.0 if fluid_left else -1.0
        inner = []   # (x, z, nx, nz, spacing, group)
        seg_normals = []
        seg_info = []
        for i in range(nseg):
            (x0, z0), (x1, z1) = pts[i], pts[i + 1]
            length = math.hypot(x1 - x0, z1 - z0)
            if length == 0.0:
                seg_normals.append((0.0, 0.0))
                seg_info.append((0, 0.0))
                continue
            tx, tz = (x1 - x0) / length, (z1 - z0) / length
            nx, nz = -sign * tz, sign * tx          # left normal for fluid on the left
            m = max(1, int(round(length / self.s)))
            seg_normals.append((nx, nz))
            seg_info.append((m, length / m))
        for i in range(nseg):
            (x0, z0), (x1, z1) = pts[i], pts[i + 1]
            m, sp = seg_info[i]
            if m == 0:
                continue
            nx, nz = seg_normals[i]
            g = self.group(names[i])
            start = 0 if i == 0 and not closed else 1   # joints are emitted by the previous segment
            for k in range(start, m + 1):
                t = k / m
                x, z = x0 + t * (x1 - x0), z0 + t * (z1 - z0)
                gx, gz, gi = nx, nz, g
                if k == m and (i < nseg - 1 or closed):
                    j = (i + 1) % nseg
                    if seg_info[j][0] > 0:
                        mx, mz = nx + seg_normals[j][0], nz + seg_normals[j][1]
                        norm = math.hypot(mx, mz)
                        if norm > 1e-12:
                            gx, gz = mx / norm, mz / norm
                        # the corner belongs to the steeper segment (walls get their corners)
                        if abs(seg_normals[j][0]) > abs(nx) + 1e-9:
                            gi = self.group(names[j])
                inner.append((x, z, gx, gz, sp, gi))
        arr = np.array(inner, float)
        self.add(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4], 0, kind, inner=True)
        self.cols["group"][-1] = arr[:, 5].astype(np.int32)
        if not self.dynamic:
            return
        if not self.staggered:
            self._lattice_layers(pts, names, seg_normals, seg_info, sign, closed, kind)
            return
        # dynamic boundary: staggered outer layer half a spacing outside
        outer = []
        for i in range(nseg):
            (x0, z0), (x1, z1) = pts[i], pts[i + 1]
            m, sp = seg_info[i]
            if m == 0:
                continue
            nx, nz = seg_normals[i]
            g = self.group(names[i])
            for k in range(m):
                t = (k + 0.5) / m
                outer.append((x0 + t * (x1 - x0) - 0.5 * sp * nx, z0 + t * (z1 - z0) - 0.5 * sp * nz, nx, nz, sp, g))
            # convex corner seen from outside (the line turns towards the fluid): the two
            # outer layers leave a gap there, filled by a particle on the bisector
            if i < nseg - 1 or closed:
                j = (i + 1) % nseg
                if seg_info[j][0] > 0:
                    (xa, za) = pts[i + 1]
                    (xb, zb) = pts[(i + 2) if i + 2 < len(pts) else 1]
                    turn = (x1 - x0) * (zb - za) - (z1 - z0) * (xb - xa)
                    if sign * turn > 1e-12:
                        ax, az = seg_normals[j]
                        gi = g if abs(nx) >= abs(ax) else self.group(names[j])
                        outer.append((xa - (nx + ax) * 0.5 * sp, za - (nz + az) * 0.5 * sp,
                                      nx, nz, sp, gi))
        # concave corners: the outer layers overlap; drop points that nearly coincide
        keep = []
        for p in outer:
            if all((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 > (0.3 * self.s) ** 2 for q in keep):
                keep.append(p)
        arr = np.array(keep, float)
        self.add(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4], 0, kind)
        self.cols["group"][-1] = arr[:, 5].astype(np.int32)

    def _lattice_layers(self, pts, names, seg_normals, seg_info, sign, closed, kind) -> None:
        """Layers 1..L-1 behind the inner layer, at the boundary spacing, each segment's layers
        extended past convex corners so that the corner block is filled too."""
        nseg = len(pts) - 1
        extra = []
        for i in range(nseg):
            (x0, z0), (x1, z1) = pts[i], pts[i + 1]
            m, sp = seg_info[i]
            if m == 0:
                continue
            nx, nz = seg_normals[i]
            tx, tz = (x1 - x0) / (m * sp), (z1 - z0) / (m * sp)
            g = self.group(names[i])

            def convex(a, b, c):
                return sign * ((b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])) > 1e-12

            k_lo, k_hi = 0, m
            if i > 0 or closed:
                prev = pts[i - 1] if i > 0 else pts[-2]
                if convex(prev, pts[i], pts[i + 1]):
                    k_lo = -(self.layers - 1)
            elif not closed:
                k_lo = -(self.layers - 1)    # open end of the outline: extend
            if i < nseg - 1 or closed:
                nxt = pts[i + 2] if i + 2 < len(pts) else pts[1]
                if convex(pts[i], pts[i + 1], nxt):
                    k_hi = m + self.layers - 1
            else:
                k_hi = m + self.layers - 1
            for layer in range(1, self.layers):
                for k in range(k_lo, k_hi + 1):
                    extra.append((x0 + k * sp * tx - layer * sp * nx, z0 + k * sp * tz - layer * sp * nz,
                                  nx, nz, sp, g))
        # drop points that nearly coincide with each other or with the inner layer
        base = np.column_stack([np.concatenate(self.cols["x"]), np.concatenate(self.cols["z"])])
        keep = _dedupe(np.array([(p[0], p[1]) for p in extra]), base, 0.5 * self.s)
        arr = np.array(extra, float)[keep]
        if len(arr):
            self.add(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4], 0, kind)
            self.cols["group"][-1] = arr[:, 5].astype(np.int32)

    def column(self, x: float, z0: float, z1: float, nx: float, group: int, kind: int,
               skip_first: bool = False) -> None:
        """A vertical column of particles (paddle, gate) with normal (nx, 0); dynamic
        boundaries get their extra layers behind it (opposite to the normal)."""
        m = max(1, int(round((z1 - z0) / self.s)))
        sp = (z1 - z0) / m
        ks = np.arange(1 if skip_first else 0, m + 1)
        self.add(np.full(len(ks), x), z0 + ks * sp, nx, 0.0, sp, group, kind, inner=True)
        if not self.dynamic:
            return
        if self.staggered:
            ko = np.arange(0, m)
            self.add(np.full(len(ko), x - 0.5 * sp * nx), z0 + (ko + 0.5) * sp, nx, 0.0, sp, group, kind)
        else:
            for layer in range(1, self.layers):
                self.add(np.full(len(ks), x - layer * sp * nx), z0 + ks * sp, nx, 0.0, sp, group, kind)

    def arrays(self):
        out = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in self.cols.items()}
        out["depth"] = _wall_depth(out)
        return out


def _wall_depth(b: dict) -> np.ndarray:
    """Depth of each boundary particle behind the wall's face, along its own normal: the
    face lies half a boundary spacing in front of the layer on the boundary line (where the
    fluid's first row stands a spacing away), and a particle of the layers behind is as
    deep as its distance, along its normal, to the nearest particle of that layer, plus
    that half spacing.  (mDBC mirrors each particle through the face: docs/methods.md.)"""
    n = b["x"].size
    depth = 0.5 * b["sp"].copy() if n else np.zeros(0)
    inner = np.flatnonzero(b["inner"]) if n else np.zeros(0, int)
    behind = np.flatnonzero(~b["inner"]) if n else np.zeros(0, int)
    for lo in range(0, behind.size, 2048):
        k = behind[lo:lo + 2048]
        dx = b["x"][inner][None, :] - b["x"][k][:, None]
        dz = b["z"][inner][None, :] - b["z"][k][:, None]
        # the nearest particle of the same wall's layer: one whose normal is the particle's
        # (within 45 degrees), so that a paddle's layers do not measure their depth from the
        # bed's where the two meet
        same = (b["nx"][inner][None, :] * b["nx"][k][:, None] + b["nz"][inner][None, :] * b["nz"][k][:, None]) > 0.7
        q = inner[np.argmin(np.where(same, dx * dx + dz * dz, np.inf), axis=1)]
        along = (b["x"][q] - b["x"][k]) * b["nx"][k] + (b["z"][q] - b["z"][k]) * b["nz"][k]
        depth[k] += np.maximum(along, 0.0)
    return depth


def _dedupe(points: np.ndarray, existing: np.ndarray, tol: float) -> np.ndarray:
    """Mask of the points farther than tol from `existing` and from earlier kept points."""
    if len(points) == 0:
        return np.zeros(0, bool)
    keep = np.zeros(len(points), bool)
    d = _min_distance(points[:, 0], points[:, 1], existing[:, 0], existing[:, 1], tol) if len(existing) else np.full(len(points), 2 * tol)
    key = {}
    for i, (x, z) in enumerate(points):
        if d[i] <= tol:
            continue
        cx, cz = int(np.floor(x / tol)), int(np.floor(z / tol))
        clash = False
        for a in (cx - 1, cx, cx + 1):
            for b in (cz - 1, cz, cz + 1):
                for (qx, qz) in key.get((a, b), ()):
                    if (x - qx) ** 2 + (z - qz) ** 2 <= tol * tol:
                        clash = True
        if not clash:
            keep[i] = True
            key.setdefault((cx, cz), []).append((x, z))
    return keep


def _paddle_extent(case: Case) -> float:
    """How far behind its rest position the paddle can travel (for the bed extension)."""
    pa, wv = case.paddle, case.wave
    if pa.type == "none":
        return 0.0
    from . import waves
    depth = case.water.still_water_depth - bed_height(case.flume.bed, pa.x)
    reach = 0.0
    if pa.type in ("piston", "flap"):
        if pa.strokes:
            # piston: amplitudes; flap: strokes (half of it at the still water level)
            reach = sum(abs(s[0]) for s in pa.strokes) * (1.0 if pa.type == "piston" else 0.5)
        elif wv.type == "regular":
            kd = waves.wavenumber(wv.period, depth) * depth
            reach = wv.height / waves.biesel_piston(kd)
        else:
            reach = 2.0 * wv.hs
    elif pa.type == "prescribed":
        reach = 0.3
    # absorption and drift move the paddle further than the target stroke
    return 1.5 * reach + 6.0 * case.h


def build_particles(case: Case, motion_x0: float | None = None) -> ParticleSet:
    """Generate all particles of a case (validated beforehand by case.validate_case)."""
    fl, ph = case.flume, case.physics
    dp = case.particles.dp
    s = case.particles.boundary_spacing * dp
    dynamic = ph.boundary in LAYERED_WALLS
    staggered = case.particles.wall_layers == 0
    layers = case.particles.wall_layers or 2
    b = _Builder(s, dynamic, layers, staggered)
    bed = [list(p) for p in fl.bed]
    pa = case.paddle
    # mDBC: the walls' face (half a spacing in front of the first layer, where the particles
    # are mirrored) lies on the case's lines, so that the crest, the wall and the paddle
    # stand where the case puts them (with the first layer on the line, the crest would
    # stand half a spacing higher for the water, the water over it that much shallower)
    face_on_line = ph.boundary in FACE_ON_LINE
    paddle_x = pa.x if motion_x0 is None else motion_x0

    # bed extension behind the paddle, so that the moving paddle never opens a gap
    if pa.type != "none":
        need = paddle_x - _paddle_extent(case)
        if bed[0][0] > need:
            bed.insert(0, [need, bed[0][1]])

    # tank outline: left wall (down), bed, right wall (up); fluid on the left when walking
    pts, names = [], []
    if fl.left_wall:
        pts.append((bed[0][0], fl.height))
        names.append("left_wall")
    for i, p in enumerate(bed):
        pts.append(tuple(p))
        if i < len(bed) - 1:
            names.append("bed")
    if fl.right_wall:
        pts.append((bed[-1][0], fl.height))
        names.append(fl.right_wall_name)
    b.polyline(_offset_outline(pts, -0.5 * s) if face_on_line else pts, names, fluid_left=True)
    # vertical walls inside the tank (two faces)
    for w in fl.walls:
        zb = w.z_bottom if w.z_bottom is not None else bed_height(bed, w.x)
        g = b.group(w.name)
        if dynamic:
            b.column(w.x, zb, w.z_top, 1.0, g, FIXED)
        else:
            b.column(w.x - 0.25 * s, zb, w.z_top, -1.0, g, FIXED)
            b.column(w.x + 0.25 * s, zb, w.z_top, 1.0, g, FIXED)
    # obstacles: closed outlines with the fluid outside
    for ob in fl.obstacles:
        pts_o = [tuple(p) for p in ob.points]
        area = 0.5 * sum(a[0] * c[1] - c[0] * a[1] for a, c in zip(pts_o, pts_o[1:] + pts_o[:1]))
        # counter-clockwise outline: the fluid (outside) is on the right
        b.polyline(pts_o, [ob.name] * len(pts_o), fluid_left=area < 0, closed=True)
    # gates
    for gt in fl.gates:
        g = b.group(gt.name, moving=True, pivot=(gt.x, gt.z_bottom))
        if dynamic:
            b.column(gt.x, gt.z_bottom, gt.z_top, 1.0, g, MOVING)
        else:
            b.column(gt.x - 0.25 * s, gt.z_bottom, gt.z_top, -1.0, g, MOVING)
            b.column(gt.x + 0.25 * s, gt.z_bottom, gt.z_top, 1.0, g, MOVING)
    # paddle
    if pa.type != "none":
        zb = pa.z_bottom if pa.z_bottom is not None else bed_height(bed, paddle_x)
        zt = pa.z_top if pa.z_top is not None else fl.height
        pivot = (paddle_x, bed_height(bed, paddle_x) - pa.flap_hinge_depth)
        g = b.group("paddle", moving=True, pivot=pivot)
        if ph.boundary == "mdbc":
            # mDBC walls do not repel: a gap between the paddle's foot and the bed would let
            # fluid in, where the wall particles' ghost nodes lie in solid.  The paddle's
            # layers reach down into the bed's instead (wall-wall pairs are never formed).
            # (its face on the paddle's x, as for the tank's outline)
            b.column(paddle_x - 0.5 * s, zb - layers * s, zt, 1.0, g, MOVING)
        else:
            b.column(paddle_x, zb, zt, 1.0, g, MOVING, skip_first=dynamic)

    bnd = b.arrays()
    if bnd["x"].size == 0:
        raise InputError("the case has no boundary at all", case.source, key="flume")

    # ---- fluid
    fx, fz, surface, vol = _fluid_points(case, bed, bnd, paddle_x)
    if fx.size == 0:
        raise InputError("no fluid particle fits: check the water level/regions against the geometry and dp",
                         case.source, key="water")
    rho0, g_acc, gamma = ph.rho0, ph.g, ph.gamma
    B = case.tait_b
    depth = np.maximum(surface - fz, 0.0)
    rho_f = rho0 * (1.0 + rho0 * g_acc * depth / B) ** (1.0 / gamma)
    mass_f = rho_f * vol

    nb = bnd["x"].size
    rho_b = np.full(nb, rho0)
    if dynamic and ph.boundary_hydrostatic:
        zs = case.water.still_water_depth
        rho_b = rho0 * (1.0 + rho0 * g_acc * np.maximum(zs - bnd["z"], 0.0) / B) ** (1.0 / gamma)
    mass_b = rho_b * s * s * (0.5 if dynamic and staggered else 1.0)

    x = np.concatenate([bnd["x"], fx])
    z = np.concatenate([bnd["z"], fz])
    n = x.size
    kind = np.concatenate([bnd["kind"], np.zeros(fx.size, np.int32)]).astype(np.int32)
    group = np.concatenate([bnd["group"], np.zeros(fx.size, np.int32)]).astype(np.int32)
    nxa = np.concatenate([bnd["nx"], np.zeros(fx.size)])
    nza = np.concatenate([bnd["nz"], np.zeros(fx.size)])
    spa = np.concatenate([bnd["sp"], np.zeros(fx.size)])
    depth_w = np.concatenate([bnd["depth"], np.zeros(fx.size)])

    # domain: a particle outside has escaped the tank.  Past an end wall's back a particle
    # has gone over the wall (a jet up the breakwater, overtopping) and left the flume, as
    # into a physical flume's overflow: it escapes there at once instead of falling behind
    # the wall into the space under the structure, whose walls are only a few layers deep.
    # Over layered walls, below the deepest layer a particle has left the flume as well: water
    # that went over the end wall's top and fell down its back (within half a spacing of it, so
    # not past it) reaches the space under the bed there, and would wander into the bed's layers
    # from below, where nothing holds it
    h = case.h
    xmin = x.min() - 0.5 * s if fl.left_wall else min(x.min(), bed[0][0]) - 4 * h
    xmax = x.max() + 0.5 * s if fl.right_wall else max(x.max(), bed[-1][0]) + 4 * h
    zmin = z.min() - 0.5 * s if dynamic else min(z.min(), min(p[1] for p in bed)) - 4 * h
    zmax = max(z.max(), fl.height) + fl.margin
    if not fl.right_wall:
        xmax += fl.margin
    if not fl.left_wall and pa.type == "none":
        xmin -= fl.margin
    ps = ParticleSet(x=x, z=z, u=np.zeros(n), w=np.zeros(n),
                     rho=np.concatenate([rho_b, rho_f]), mass=np.concatenate([mass_b, mass_f]),
                     kind=kind, group=group, nx=nxa, nz=nza, spacing=spa, wall_depth=depth_w,
                     groups=b.groups,
                     domain=(xmin, xmax, zmin, zmax))
    log.info("geometry: %d particles (%d fluid, %d boundary), dp = %g m", n, fx.size, nb, dp)
    return ps


def _fluid_points(case: Case, bed, bnd, paddle_x: float):
    """Lattice points of the water bodies; returns x, z, free-surface level and volume."""
    fl, wa = case.flume, case.water
    dp = case.particles.dp
    ax, az = wa.anchor
    face_on_line = case.physics.boundary in FACE_ON_LINE
    if face_on_line:
        # the walls' face on the lines: the lattice half a spacing off them, so that the
        # first row and column stand half a spacing in front of a face through the anchor
        ax, az = ax + 0.5 * dp, az + 0.5 * dp
    tol = 1e-9 * max(1.0, abs(bed[-1][0]))
    if wa.regions:
        boxes = [list(r) for r in wa.regions]
        levels = [r[3] for r in boxes]
    else:
        x_lo = paddle_x if case.paddle.type != "none" else bed[0][0]
        boxes = [[x_lo, bed[-1][0], min(p[1] for p in bed), wa.still_water_depth]]
        levels = [wa.still_water_depth]
    xs, zs, lev, vol = [], [], [], []
    if wa.lattice == "hex":
        # triangular lattice with the same area per particle (dp^2): stable under compression
        ex = dp * math.sqrt(2.0 / math.sqrt(3.0))
        ez = ex * math.sqrt(3.0) / 2.0
        offsets, volume = [(0.0, 0.0)], dp * dp
    else:
        ex = ez = dp
        offsets = [(0.0, 0.0)] if wa.lattice == "sc" else [(0.0, 0.0), (0.5 * dp, 0.5 * dp)]
        volume = dp * dp / len(offsets)
    for box, level in zip(boxes, levels):
        i0 = math.floor((box[0] - ax) / ex) - 1
        i1 = math.ceil((box[1] - ax) / ex) + 1
        k0 = math.floor((box[2] - az) / ez) - 1
        k1 = math.ceil((box[3] - az) / ez) + 1
        if (i1 - i0) * (k1 - k0) > 5.0e7:
            raise InputError("too many fluid particles (dp too small for the water volume)",
                             case.source, key="particles.dp")
        ii, kk = np.meshgrid(np.arange(i0, i1 + 1), np.arange(k0, k1 + 1), indexing="ij")
        for ox, oz in offsets:
            shift = 0.5 * ex * (kk % 2) if wa.lattice == "hex" else 0.0
            px = (ax + ii * ex + ox + shift).ravel()
            pz = (az + kk * ez + oz).ravel()
            inside = ((px >= box[0] - tol) & (px <= box[1] + tol) &
                      (pz >= box[2] - tol) & (pz <= box[3] + tol))
            px, pz = px[inside], pz[inside]
            xs.append(px)
            zs.append(pz)
            lev.append(np.full(px.size, level))
            vol.append(np.full(px.size, volume))
    px = np.concatenate(xs)
    pz = np.concatenate(zs)
    level = np.concatenate(lev)
    vol = np.concatenate(vol)
    # unique points (regions may overlap)
    key = np.round(np.stack([px, pz], 1) / (1e-6 * dp)).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    first.sort()
    px, pz, level, vol = px[first], pz[first], level[first], vol[first]
    # above the bed's face (on the bed line for mDBC walls, else half a boundary spacing in
    # front of it, where the first row stands a spacing from the line on a flat bed),
    # behind nothing solid
    bed_x = np.array([p[0] for p in bed])
    face = bed if face_on_line else _offset_outline(bed, 0.5 * case.particles.boundary_spacing * dp)
    face_x = np.array([p[0] for p in face])
    face_z = np.array([p[1] for p in face])
    zface = np.interp(px, face_x, face_z)
    if wa.lattice == "sc":
        # each column as deep as the water above the face: on a slope the lattice's
        # staircase leaves the lowest point anywhere from on the face to a spacing above it,
        # and the wall pushes the water out of its gaps or into them at the start (a
        # settling flow down the slope in still water)
        keep = _column_fill(px, pz, zface, dp)
    else:
        keep = pz > zface - 0.25 * dp
    if face_on_line:
        keep &= (px > bed_x[0] + 0.25 * dp - tol) & (px < bed_x[-1] - 0.25 * dp + tol)
    else:
        keep &= (px > bed_x[0]) & (px < bed_x[-1])
    if case.paddle.type != "none":
        keep &= px > paddle_x + 0.25 * dp
    for ob in fl.obstacles:
        keep &= ~_inside_polygon(px, pz, ob.points)
    px, pz, level, vol = px[keep], pz[keep], level[keep], vol[keep]
    # clearance from boundary particles
    dmin = _min_distance(px, pz, bnd["x"], bnd["z"], max(wa.clearance * dp, 1e-12))
    keep = dmin > wa.clearance * dp
    return px[keep], pz[keep], level[keep], vol[keep]


def _offset_outline(pts: list, distance: float) -> list:
    """The outline moved `distance` along its normals (to the left of the walking direction,
    positive): each inner vertex where the two moved segments meet, each end along its
    segment's normal."""
    p = np.asarray(pts, float)
    t = np.diff(p, axis=0)
    t /= np.hypot(t[:, 0], t[:, 1])[:, None]
    n = np.column_stack([-t[:, 1], t[:, 0]])
    out = []
    for i in range(len(p)):
        if i == 0 or i == len(p) - 1:
            d = n[0] if i == 0 else n[-1]
        else:
            a, c = n[i - 1], n[i]
            d = (a + c) / (1.0 + float(a @ c))     # the corner of the two moved lines
        out.append((float(p[i, 0] + distance * d[0]), float(p[i, 1] + distance * d[1])))
    return out


def _column_fill(px: np.ndarray, pz: np.ndarray, zface: np.ndarray, dp: float) -> np.ndarray:
    """Mask of the lattice points to fill, column by column from the top down: as many as
    the water between the column's top (its highest point plus half a spacing) and the face
    below it holds (zface, at the column's x), the remainders carried from column to column
    so that the water's volume over a slope is right however the lattice meets it (1-D
    error diffusion), and no point more than a quarter spacing behind the face."""
    keep = np.zeros(px.shape, bool)
    col = np.round(px / (1e-6 * dp)).astype(np.int64)
    order = np.lexsort((-pz, col))          # by column, each from the top down
    starts = np.flatnonzero(np.r_[True, col[order][1:] != col[order][:-1]])
    ends = np.r_[starts[1:], order.size]
    carry = 0.0
    for a, b in zip(starts, ends):
        idx = order[a:b]
        zf = zface[idx[0]]
        target = (pz[idx[0]] + 0.5 * dp - zf) / dp
        available = int(np.count_nonzero(pz[idx] > zf - 0.25 * dp))
        n = min(max(int(math.floor(target + carry + 0.5)), 0), available)
        carry = min(max(carry + target - n, -0.5), 0.5)
        keep[idx[:n]] = True
    return keep


def _inside_polygon(x: np.ndarray, z: np.ndarray, poly) -> np.ndarray:
    """Even-odd rule, vectorised over points."""
    inside = np.zeros(x.shape, bool)
    pts = [tuple(p) for p in poly]
    for (x0, z0), (x1, z1) in zip(pts, pts[1:] + pts[:1]):
        cond = (z0 > z) != (z1 > z)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (z - z0) * (x1 - x0) / (z1 - z0)
        inside ^= cond & (x < xc)
    return inside


def _min_distance(px, pz, bx, bz, radius: float) -> np.ndarray:
    """Distance from each point to the nearest of (bx, bz), capped at 2*radius (cell grid)."""
    out = np.full(px.shape, 2.0 * radius)
    if px.size == 0 or bx.size == 0:
        return out
    cell = radius
    x0, z0 = min(px.min(), bx.min()) - cell, min(pz.min(), bz.min()) - cell
    bi = np.floor((bx - x0) / cell).astype(np.int64)
    bk = np.floor((bz - z0) / cell).astype(np.int64)
    ncz = int(max(bk.max(), np.floor((pz.max() - z0) / cell)) + 3)
    bkey = bi * ncz + bk
    order = np.argsort(bkey, kind="stable")
    skey = bkey[order]
    pi = np.floor((px - x0) / cell).astype(np.int64)
    pk = np.floor((pz - z0) / cell).astype(np.int64)
    for di in (-1, 0, 1):
        for dk in (-1, 0, 1):
            q = (pi + di) * ncz + (pk + dk)
            lo = np.searchsorted(skey, q, "left")
            hi = np.searchsorted(skey, q, "right")
            maxc = int((hi - lo).max()) if q.size else 0
            for m in range(maxc):
                has = lo + m < hi
                if not has.any():
                    break
                j = order[np.minimum(lo + m, len(order) - 1)]
                d = np.hypot(px - bx[j], pz - bz[j])
                out = np.where(has, np.minimum(out, d), out)
    return out
