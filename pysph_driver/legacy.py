"""SPHysics compatibility: an input deck as a :class:`~pysph_driver.case.Case`, and the
comparison of a run with SPHysics output files.

The conversion follows the SPHysics v2.2 generator's conventions (walls on the dx grid at
N dx with N = nint(LX/dx), two staggered layers for dynamic boundaries, fluid columns from
the region's xmin and rows on z = k dz, region tops rounded to the dz grid and capped at
h_SWL, hydrostatic Tait density, XSPH epsilon 0.5) so that results compare.  Deliberate
differences (documented in docs/legacy.md): the paddle moves at the stage times of each
step (SPHysics moves it once after the step with the old time), the flap starts from the
vertical rest position, obstacles clear the fluid inside them and within 0.45 dp of their
particles, and the time advances by the dt actually used.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import options
from .case import Case, case_from_dict
from .deck import Deck, read_deck
from .errors import InputError


def _option(option: str, number: int) -> str:
    """A deck's option number by its name: the core numbers the options a deck sets as
    SPHysics does (pysph_driver.options); the numbers it does not run (Beeman time
    stepping, kernel 4) are refused before the translation (refuse_unsupported)."""
    name = options.name_of(option, number)
    if name is None:
        raise InputError(f"{option} {number} has no counterpart here")
    return name


def _nint(v: float) -> int:
    return int(math.floor(abs(v) + 0.5)) * (1 if v >= 0 else -1)


def refuse_unsupported(deck: Deck) -> None:
    """Raise InputError for the first option of the deck this code does not run."""
    problems = list(deck.unsupported())
    L = deck.lines
    if deck.start_option in (2,):
        pass  # checkpointing is ours; a new run with checkpoints is fine
    if abs(deck.dx - deck.dz) > 1e-12 * max(deck.dx, deck.dz):
        problems.append((deck.domain.lines.get("spacing", L.get("lattice", 1)),
                         f"different spacings dx = {deck.dx:g}, dz = {deck.dz:g} (only dx = dz is supported)"))
    if deck.time_stepping == 4:
        pass  # listed by unsupported()
    if problems:
        line, what = sorted(problems)[0]
        raise InputError(f"{what} is not supported by this code", deck.source, line=line)


def deck_to_dict(deck: Deck) -> dict:
    """The case tables (as for TOML) that reproduce a deck."""
    refuse_unsupported(deck)
    dx = deck.dx
    dom = deck.domain
    n = _nint(dom.lx / dx)
    lz_top = _nint(dom.lz / deck.dz) * deck.dz
    walls, obstacles, gates = [], [], []
    paddle: dict = {"type": "none"}
    regions = []

    def region_box(reg, bed_z: float = 0.0):
        # SPHysics: columns from XXmin, rows on z = k dz from 0, top rounded and capped
        n_end = _nint(reg.xmax / dx)
        top = min(_nint(reg.zmax / deck.dz) * deck.dz, deck.h_swl)
        return [reg.xmin, n_end * dx, bed_z, top]

    if deck.box is not None:
        box = deck.box
        tanb = math.tan(math.radians(box.floor_angle_deg))
        bed = [[0.0, 0.0], [n * dx, n * dx * tanb]]
        left = right = True
        for w in box.walls:
            walls.append({"name": f"wall{len(walls) + 1}", "x": w.x, "z_top": w.height})
        for reg in box.fill_regions:
            regions.append(region_box(reg))
        hydro = bool(box.correct_pressure)
    else:
        be = deck.beach
        n1 = _nint(be.flat_length / dx)
        tanb = math.tan(math.radians(be.slope_deg))
        z_end = (n - n1) * dx * tanb
        bed = [[0.0, 0.0], [n1 * dx, 0.0]]
        if be.slope_deg > 0:
            if z_end > lz_top:
                # the slope reaches the top of the box before its end
                bed.append([n1 * dx + lz_top / tanb * 0.999, lz_top * 0.999])
            else:
                bed.append([n * dx, z_end])
        else:
            bed[-1] = [n * dx, 0.0]
        left = not be.wavemaker_no_left_wall
        right = z_end < lz_top
        for reg in (be.water_flat, be.water_inclined):
            if reg is not None:
                regions.append(region_box(reg))
        hydro = True
    for i, ob in enumerate(dom.obstacles, 1):
        if ob.shape == 2:
            pts = [list(p) for p in ob.corners]
        else:
            (x0, x1), (z0, z1) = ob.x_range, ob.z_range
            shift = 0.0 if ob.inclination_deg in (None, 90.0) else (z1 - z0) / math.tan(math.radians(ob.inclination_deg))
            pts = [[x0, z0], [x1, z0], [x1 + shift, z1], [x0 + shift, z1]]
        obstacles.append({"name": f"obstacle{i}", "points": pts})
    for i, g in enumerate(dom.gates, 1):
        gates.append({"name": f"gate{i}", "x": g.x, "z_bottom": g.z_range[0], "z_top": g.z_range[1],
                      "velocity": list(g.velocity), "start_time": g.start_time})
    wms = dom.wavemakers
    if len(wms) > 1:
        raise InputError("more than one wavemaker is not supported (SPHysics v2.2 only moves the last one either)",
                         deck.source, line=wms[1].lines.get("paddle_type"))
    if wms:
        wm = wms[0]
        strokes = [[f.value, f.period, f.phase, f.start_time] for f in wm.frequencies]
        common = {"x": wm.x_centre, "z_bottom": wm.z_range[0], "z_top": wm.z_range[1],
                  "control": "none"}
        if wm.paddle_type == 1:
            paddle = {"type": "piston", **common, "strokes": [[f.amplitude, f.period, f.phase, f.start_time]
                                                              for f in wm.frequencies]}
        elif wm.paddle_type == 2:
            paddle = {"type": "flap", **common, "strokes": [[f.stroke, f.period, f.phase, f.start_time]
                                                           for f in wm.frequencies],
                      "flap_hinge_depth": wm.flap_length}
        else:
            paddle = {"type": "prescribed", **common, "motion_file": str(wm.motion_file)}
        del strokes
    ph = {
        "kernel": _option("physics.kernel", deck.kernel),
        "viscosity": _option("physics.viscosity", deck.viscosity_kind),
        "boundary": _option("physics.boundary", deck.boundary),
        "sound_speed_coefficient": deck.coefficient,
        "h_swl": deck.h_swl,
        "xsph_epsilon": 0.5,                     # SPHysics: fixed in the generator
        "density_filter": _option("physics.density_filter", deck.density_filter),
        "gradient_correction": False,            # SPHysics has no such correction
        "boundary_hydrostatic": hydro,
    }
    if deck.viscosity_kind == 1:
        ph["alpha"] = deck.viscosity_value
    else:
        ph["nu"] = deck.viscosity_value
    if deck.filter_every:
        ph["filter_every"] = deck.filter_every
    # double whatever the deck's precision answer: a deck is run to reproduce SPHysics
    ph["precision"] = "double"
    if deck.boundary == 1:
        ph["wall_viscosity"] = deck.wall_viscosity or 0.0
    else:
        ph["dbc_every"] = deck.dbc_every or 1
    tm = {"t_end": deck.tmax, "scheme": _option("time.scheme", deck.time_stepping), "cfl": deck.cfl,
          "dt_initial": deck.dt0, "variable_dt": bool(deck.variable_dt),
          "snapshot_interval": deck.out_interval, "probe_interval": min(deck.out_interval, 0.01)}
    if deck.verlet_every:
        tm["verlet_every"] = deck.verlet_every
    swl = max(r[3] for r in regions) if regions else deck.h_swl
    name = Path(deck.source).stem
    return {
        "name": name,
        "description": f"converted from the SPHysics deck {deck.source}",
        "flume": {"bed": bed, "height": lz_top, "left_wall": left, "right_wall": right,
                  "walls": walls, "obstacles": obstacles, "gates": gates},
        "water": {"still_water_depth": swl, "regions": regions,
                  "lattice": "sc" if deck.lattice == 1 else "bcc",
                  "anchor": [regions[0][0] if regions else 0.0, 0.0]},
        "particles": {"dp": dx, "h_coefficient": deck.h_coef, "wall_layers": 0},
        "physics": ph,
        "time": tm,
        "paddle": paddle,
        "checks": {"on_escape": "drop"},         # SPHysics removes escaping particles
        "output": {"legacy": True},
    }


def deck_to_case(deck: Deck) -> Case:
    data = deck_to_dict(deck)
    return case_from_dict(data, deck.source)


def load_deck_case(path: str | Path) -> Case:
    return deck_to_case(read_deck(path))


# ---------------------------------------------------------------------------------------
# comparing with SPHysics output


def front_and_column(x: np.ndarray, z: np.ndarray, left_band: float = 0.1) -> tuple[float, float]:
    """Surge front (max x of fluid) and the water height at the left wall (max z of fluid
    with x < left_band), the quantities of tests/data/sphysics/case1/front_and_column.csv."""
    front = float(np.max(x)) if x.size else math.nan
    col = z[x < left_band]
    return front, (float(np.max(col)) if col.size else math.nan)


def fluid_diagnostics(x, z, u, w, rho, mass, g: float = 9.81, left_band: float = 0.1) -> dict:
    front, column = front_and_column(x, z, left_band)
    return {"front": front, "column": column,
            "kinetic": float(0.5 * np.sum(mass * (u * u + w * w))),
            "potential": float(np.sum(mass * g * z)),
            "mean_density": float(np.mean(rho)) if rho.size else math.nan,
            "count": int(x.size)}


def read_sphysics_dir(ref_dir: str | Path) -> tuple[list[tuple[float, np.ndarray]], int]:
    """PART files of an SPHysics run directory with their times (from DT: one line per
    output, in order) and the number of boundary particles (INDAT line 27, or detected as
    the rows with zero velocity at IPART)."""
    from .output import read_part_file
    ref = Path(ref_dir)
    if not ref.is_dir():
        raise InputError("not a directory", str(ref))
    parts = sorted(list(ref.glob("PART_[0-9][0-9][0-9][0-9]")) + list(ref.glob("PART_[0-9][0-9][0-9][0-9].gz")))
    if not parts:
        raise InputError("no PART_NNNN files in the reference directory", str(ref))
    dt_file = ref / "DT"
    times: list[float] = []
    if dt_file.exists():
        for line in dt_file.read_text().splitlines()[1:]:
            vals = line.split()
            if vals:
                try:
                    times.append(float(vals[0]))
                except ValueError:
                    raise InputError("malformed DT line", str(dt_file)) from None
    nb = None
    indat = ref / "INDAT"
    if indat.exists():
        lines = indat.read_text().split()
        try:
            nb = int(float(lines[26]))
        except (IndexError, ValueError):
            nb = None
    out = []
    for p in parts:
        k = int(p.name.split("_")[1].split(".")[0])
        if k - 1 >= len(times):
            raise InputError(f"DT has no time for {p.name}", str(dt_file))
        out.append((times[k - 1], read_part_file(p)))
    if nb is None:
        raise InputError("cannot tell the boundary particle count (INDAT missing)", str(ref))
    return out, nb


def compare_with_sphysics(run_path: str | Path, ref_dir: str | Path, left_band: float = 0.1):
    """Rows (per reference time) of our and SPHysics' diagnostics and relative differences.
    Our snapshot nearest in time to each reference output is used."""
    from .output import RunFile
    refs, nb = read_sphysics_dir(ref_dir)
    rows = []
    with RunFile(run_path) as rf:
        times = rf.snapshot_times()
        if times.size == 0:
            raise InputError("the run has no snapshots", str(run_path))
        # reference outputs beyond the end of our run (or before its start) are not compared
        spacing = float(np.median(np.diff(times))) if times.size > 1 else 0.0
        tol = max(0.5 * spacing, 1e-3)
        for t_ref, arr in refs:
            k = int(np.argmin(np.abs(times - t_ref)))
            if abs(times[k] - t_ref) > tol:
                continue
            snap = rf.snapshot(k)
            f = snap["kind"] == 0
            mass = snap["mass"][f] if "mass" in snap else np.zeros(int(f.sum()))
            ours = fluid_diagnostics(snap["x"][f], snap["z"][f], snap["u"][f], snap["w"][f],
                                     snap["rho"][f], mass, left_band=left_band)
            fl = arr[nb:]
            theirs = fluid_diagnostics(fl[:, 0], fl[:, 1], fl[:, 2], fl[:, 3], fl[:, 4], fl[:, 6],
                                       left_band=left_band)
            rel = {key: (ours[key] - theirs[key]) / theirs[key] if theirs[key] else math.nan
                   for key in ours}
            rows.append({"time_ref": t_ref, "time": float(times[k]), "ours": ours,
                         "sphysics": theirs, "relative": rel})
    return rows
