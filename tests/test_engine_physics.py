"""Physics of the engine: still water in a tank, for each boundary type.
The Case1 dam break against SPHysics is in test_legacy.py."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import REPO, still_water_case

from pysph_driver.case import case_from_text
from pysph_driver.runner import Run


@pytest.mark.parametrize("boundary", ["repulsive", "dynamic", "extrapolated"])
def test_still_water_tank(boundary):
    """1 m x 0.5 m tank at rest for 2 s, dp = 0.01 m, with Monaghan's
    artificial viscosity at alpha = 0.3, the value of SPHysics' Case1 deck (its decks use
    0.08-0.3; the dam-break test runs that deck).

    The start-up transient of the square lattice decays, but at low alpha the maximum over
    the particles is set by a few local lattice rearrangements that come and go, and it is
    chaotic: at alpha = 0.02 the repulsive tank read 0.118 m/s at t = 1.5 s, and 0.055 m/s
    at 2 s with 4-lane vectors (Zen 3) against 0.044 with 2-lane ones (Zen 1), round-off
    alone; at alpha = 0.08, 0.032 and 0.051.  At alpha = 0.3 both builds agree to 4 digits
    at every 0.5 s: max |u| = 0.029 (repulsive) and 0.023 m/s (dynamic) at 2 s, under the
    0.044 allowed, and the 99th percentile 0.013, under half of it.  With the flume's
    laminar + SPS viscosity (nu = 1e-6, next to inviscid at this dp) the transient does not
    die out within 2 s (0.18 and 0.077 m/s)."""
    case = case_from_text(still_water_case(boundary, dp=0.01, t_end=2.0,
                                           extra='viscosity = "artificial"\nalpha = 0.3'))
    run = Run(case, threads=2)
    e = run.engine
    d, g, dp = 0.5, 9.81, 0.01
    crossed = []

    def check(r):
        f = r.engine.kind == 0
        x, z = r.engine.x[f], r.engine.z[f]
        crossed.append(int(np.sum((x <= 0.0) | (x >= 1.0) | (z <= 0.0))))

    res = run.run(callback=check)
    assert res.status == "completed", res.message
    f = e.kind == 0
    speed = np.hypot(e.u[f], e.w[f])
    umax = speed.max()
    assert umax < 0.02 * math.sqrt(g * d), f"max |u| = {umax:.4f} m/s"
    u99 = np.percentile(speed, 99)
    assert u99 < 0.01 * math.sqrt(g * d), f"99th percentile of |u| = {u99:.4f} m/s"
    assert max(crossed) == 0 and e.statistics().dropped == 0
    # bottom pressure: the fluid row next to the bed against rho g (d - z)
    bottom = f & (e.z < 2.0 * dp)
    ratio = e.p[bottom] / (1000.0 * g * (d - e.z[bottom]))
    assert abs(ratio.mean() - 1.0) < 0.05, ratio.mean()
    levels = e.free_surface(np.linspace(0.1, 0.9, 17))
    assert np.all(np.isfinite(levels))
    assert levels.max() - levels.min() < 0.5 * dp


def test_extrapolated_walls_take_the_fluid_pressure():
    """Extrapolated walls (Adami et al. 2012): the wall particles' density is relaxed towards
    the fluid's pressure carried to them by the hydrostatic gradient.  Started at rho0
    (p = 0, boundary_hydrostatic = false) in a tank 0.3 m deep, after 8 relaxation times
    the bed's top layer holds rho g (d - z_w) to 5 % (1.007 of it); a dynamic wall started
    the same way, with its continuity rate alone, overshoots while the fluid settles on it
    (1.20 of it here), which is what the relaxation removes."""
    ratios = {}
    for boundary in ("extrapolated", "dynamic"):
        text = still_water_case(boundary, dp=0.02, t_end=0.4,
                                extra='viscosity = "artificial"\nalpha = 0.3\n'
                                      'boundary_hydrostatic = false\nwall_relaxation = 0.05')
        text = text.replace("still_water_depth = 0.5", "still_water_depth = 0.3")
        run = Run(case_from_text(text), threads=2)
        res = run.run()
        assert res.status == "completed", res.message
        e = run.engine
        top = (e.kind != 0) & (np.abs(e.z) < 1e-9) & (e.x > 0.1) & (e.x < 0.9)
        ratios[boundary] = float(np.mean(e.p[top] / (1000.0 * 9.81 * (0.3 - e.z[top]))))
    assert abs(ratios["extrapolated"] - 1.0) < 0.05, ratios
    assert abs(ratios["dynamic"] - 1.0) > 0.1, ratios


def test_moving_wall_particles_carry_their_acceleration():
    """The extrapolated wall needs each moving wall particle's acceleration: move_groups
    stores the change of its velocity over the last placement.  On a piston making a
    regular wave it matches the derivative of the target paddle velocity (to 1 % of its
    amplitude, the backward difference lags by a quarter step); fixed walls have none."""
    from test_flume_waves import flat_flume
    text = flat_flume(2.0, 0.05, "none", 0.8, gauges=(1.0,)).replace('boundary = "repulsive"', 'boundary = "extrapolated"')
    run = Run(case_from_text(text), threads=2)
    res = run.run()
    assert res.status == "completed", res.message
    e, ps = run.engine, run.engine._state.ps
    wave, t = run.controllers["paddle"].wave, e.time
    delta = 1e-4
    a_target = (wave.paddle_velocity(t + delta) - wave.paddle_velocity(t - delta)) / (2 * delta)
    amplitude = 2 * math.pi / 1.3 * float(np.max(np.abs(wave.paddle_velocity(np.linspace(2, 4, 200)))))
    moving, fixed = e.kind == 2, e.kind == 1
    assert np.max(np.abs(ps.ax[moving] - a_target)) < 0.01 * amplitude, (ps.ax[moving].mean(), a_target)
    assert np.max(np.abs(ps.az[moving])) < 1e-9
    assert np.all(ps.ax[fixed] == 0.0) and np.all(ps.az[fixed] == 0.0)


def test_fourtakas_diffusion_leaves_a_hydrostatic_column_alone():
    """Still water on its Tait-hydrostatic start, particles at rest: the continuity rate is
    zero, so the density rate is the diffusion term alone.  Molteni & Colagrossi's term
    diffuses the hydrostatic gradient itself, most where the support is cut (free surface,
    walls: 46 kg/m^3/s at dp = 0.02 m); with each pair's hydrostatic difference taken out
    (Fourtakas et al. 2019) the rest is the third-order error of its trapezoidal integral
    and round-off (0.4 kg/m^3/s).  The term is antisymmetric in each pair, so the fluid's
    mass rate sum_i V_i D_i vanishes to round-off."""
    rates = {}
    for diffusion in ("molteni", "fourtakas"):
        text = still_water_case("dynamic", dp=0.02, t_end=0.1,
                                extra=f'density_diffusion = "{diffusion}"\ndelta = 0.1')
        run = Run(case_from_text(text), threads=2)
        e = run.engine
        f = e.kind == 0
        rates[diffusion] = (np.asarray(e.ps.drho)[f].copy(), e.mass[f] / e.rho[f])
    molteni = np.abs(rates["molteni"][0]).max()
    d, vol = rates["fourtakas"]
    assert molteni > 10.0, molteni
    assert np.abs(d).max() < 0.02 * molteni, (np.abs(d).max(), molteni)
    assert abs(np.sum(vol * d)) < 1e-4 * np.sum(vol * np.abs(d)) + 1e-12


@pytest.mark.parametrize("slip,pressure,layer_tol", [("free_slip", "gradient", 0.02),
                                                     ("wall_velocity", "hydrostatic", 0.03)])
def test_mdbc_walls_hold_the_hydrostatic_pressure(slip, pressure, layer_tol):
    """mDBC walls (English et al. 2022): the bed's top layer takes the pressure the fluid at
    its ghost node implies, carried to it by the density gradient (with free slip) or by the
    hydrostatic term (with the walls showing their own velocity: the recommended set-up).  In still water (dp = 0.02 m, started hydrostatic, the walls' face
    on the bed line and the water 0.5 m over it) the top layer's pressure, averaged over
    0.5-1 s (the lattice's rearrangement near the bed makes it swing by 3-5 % from one 0.1 s
    to the next), is rho g (d - z) at its own depth, half a spacing under the face, to within
    2 % (measured 1.4 %; with the walls' own velocity 3 %, measured 2.2 %: the fluid's lowest
    rows stand a little further off a wall that does not mirror their motion and read 1 %
    low), the fluid row above the bed within 3 %; what the flume measures, the force the
    fluid exerts on the walls, is its weight on the bed to 1.5 % and rho g d^2 / 2 on the end
    wall to 2 % (measured 0.2 % and 0.2 % with the walls' own velocity, 0.1 % and 0.3 % with
    free slip); the surface level is flat to 3 mm (the rearrangement at about 0.5 s sets
    off a sloshing of about 1 mm that free-slip walls do not damp), and nothing crosses the
    walls."""
    text = still_water_case("mdbc", dp=0.02, t_end=1.0,
                            extra=f'viscosity = "artificial"\nalpha = 0.3\nwall_slip = "{slip}"\n'
                                  f'wall_pressure = "{pressure}"')
    run = Run(case_from_text(text), threads=2)
    e = run.engine
    d, g = 0.5, 9.81
    wall, row, bed_force, end_force = [], [], [], []
    for t in (0.5, 0.6, 0.7, 0.8, 0.9, 1.0):
        res = run.run(t)
        assert res.status in ("running", "completed"), res.message
        solid = e.kind != 0
        bed_force.append(-np.sum(np.asarray(e.ps.fz)[solid]) / (np.sum(e.mass[e.kind == 0]) * g))
        end_force.append(np.sum(np.asarray(e.ps.fx)[solid & (e.x > 0.99)]) / (0.5 * 1000.0 * g * d * d))
        # the top layer, half a spacing under the bed line (the walls' face lies on the line)
        top = (e.kind != 0) & (np.abs(e.z + 0.01) < 1e-9) & (e.x > 0.1) & (e.x < 0.9)
        assert top.sum() > 30
        wall.append(np.mean(e.p[top] / (1000.0 * g * (d - e.z[top]))))
        bottom = (e.kind == 0) & (e.z < 2.0 * 0.02)
        row.append(np.mean(e.p[bottom] / (1000.0 * g * (d - e.z[bottom]))))
    assert abs(np.mean(wall) - 1.0) < layer_tol, wall
    assert abs(np.mean(row) - 1.0) < 0.03, row
    assert abs(np.mean(bed_force) - 1.0) < 0.015, bed_force
    assert abs(np.mean(end_force) - 1.0) < 0.02, end_force
    f = e.kind == 0
    levels = e.free_surface(np.linspace(0.1, 0.9, 17))
    assert levels.max() - levels.min() < 0.003, levels
    assert np.all((e.x[f] > 0.0) & (e.x[f] < 1.0) & (e.z[f] > 0.0)) and e.statistics().dropped == 0


def test_mdbc_no_slip_walls_hold_back_a_dam_break_surge():
    """The dam break of cases/dam_break.toml over mDBC walls (three layers): with no-slip
    walls (the fluid's velocity at the ghost node reversed about the wall's) the surge front
    along the bed runs at least 2 % behind the free-slip one at 0.4 and 0.6 s (3.5 and 5 % at
    dp = 0.03 m), and both keep every particle in the tank."""
    from pysph_driver.case import load_case
    fronts = {}
    for slip in ("free_slip", "no_slip"):
        case = load_case(str(REPO / "cases" / "dam_break.toml"),
                         ['physics.boundary="mdbc"', f'physics.wall_slip="{slip}"', "particles.wall_layers=3"])
        run = Run(case, threads=2)
        fronts[slip] = []
        for t in (0.4, 0.6):
            assert run.run(t).status in ("running", "completed")
            e = run.engine
            fronts[slip].append(float(e.x[e.kind == 0].max()))
        assert e.statistics().dropped == 0
    for free, noslip in zip(fronts["free_slip"], fronts["no_slip"]):
        assert noslip < 0.98 * free, fronts


def test_mdbc_piston_holds_the_fluid_in_front_of_it():
    """The plain piston of cases/flat_flume.toml (4 m long here) over mDBC walls at dp =
    0.02 m, 3 s (the ramp and more than a full stroke): no fluid particle gets behind the
    paddle's face by more than a quarter spacing, none below the bed's face, none is lost.
    The paddle's particles carry the velocity of their motion, ramp included: with the
    ramp left out of it the fluid crept into the paddle within 0.2 s."""
    from pysph_driver.case import load_case
    case = load_case(str(REPO / "cases" / "flat_flume.toml"),
                     ['physics.boundary="mdbc"', "particles.dp=0.02", "flume.bed=[[0.0, 0.0], [4.0, 0.0]]",
                      "time.t_end=3.0", "probes.gauges=[1.0]"])
    from pysph_driver.geometry import face_offset
    run = Run(case, threads=2)
    s = case.particles.boundary_spacing * case.particles.dp
    bed_face = face_offset(case)       # the bed's face above its line (0: mDBC's is on it)
    worst_x, worst_z = np.inf, np.inf
    for t in np.arange(0.25, 3.0 + 1e-9, 0.25):
        assert run.run(float(t)).status in ("running", "completed")
        e = run.engine
        paddle = e.kind == 2
        face = e.x[paddle].max() + 0.5 * s
        f = e.kind == 0
        worst_x = min(worst_x, float((e.x[f] - face).min()))
        worst_z = min(worst_z, float(e.z[f].min() - bed_face))
    assert worst_x > -0.25 * s, worst_x
    assert worst_z > -0.25 * s, worst_z
    assert e.statistics().dropped == 0
    # the run's own monitor agrees, and counts a particle put into the bed and one behind the paddle
    assert run.probes.inside_solids_max == 0
    f = np.flatnonzero(e.kind == 0)
    e.z[f[0]] = bed_face - 0.8 * s
    e.x[f[1]] = e.x[e.kind == 2].max() - 0.3 * s      # 0.8 s behind the paddle's face
    assert run.probes.inside_solids() == 2


def test_still_water_tank_with_the_recommended_setup():
    """The same tank with the flume's recommended set-up, read from
    cases/breakwater_recommended.toml (mDBC walls with contact and no viscous shear, the
    Wendland kernel, artificial viscosity at its alpha = 0.005, Fourtakas diffusion, the
    damped settling before t = 0): from 1 s to 2 s
    after the start, the 99th percentile of the particles' speed under 0.005 sqrt(g d) and
    the fastest particle under 0.02 sqrt(g d) (the criteria of the still-water validation in
    the breakwater flume), nothing through the walls, the level flat."""
    import tomllib
    rec = tomllib.loads((REPO / "cases" / "breakwater_recommended.toml").read_text())
    physics = "\n".join(f"{k} = {json.dumps(v)}" for k, v in rec["physics"].items() if k != "boundary")
    text = still_water_case(rec["physics"]["boundary"], dp=0.01, t_end=2.0, extra=physics)
    text = text.replace("[particles]\n", "[particles]\n" + "".join(
        f"{k} = {rec['particles'][k]}\n" for k in ("h_coefficient", "wall_layers")))
    text = text.replace("[time]\n", "[time]\n" + "".join(
        f"{k} = {rec['time'][k]}\n" for k in ("settle", "settle_time_constant")))
    case = case_from_text(text)
    assert case.physics.alpha <= 0.01 and case.time.settle > 0.0
    run = Run(case, threads=2)
    e = run.engine
    d, g, dp = 0.5, 9.81, 0.01
    v = math.sqrt(g * d)
    p99, vmax, crossed = [], [], []

    def check(r):
        f = r.engine.kind == 0
        x, z = r.engine.x[f], r.engine.z[f]
        crossed.append(int(np.sum((x <= 0.0) | (x >= 1.0) | (z <= 0.0))))
        if r.engine.time >= 1.0 - 1e-9:
            speed = np.hypot(r.engine.u[f], r.engine.w[f])
            p99.append(np.percentile(speed, 99))
            vmax.append(speed.max())

    res = run.run(callback=check)
    assert res.status == "completed", res.message
    assert len(p99) >= 2
    assert max(p99) < 0.005 * v, f"99th percentile of |u| = {max(p99):.4f} m/s"
    assert max(vmax) < 0.02 * v, f"max |u| = {max(vmax):.4f} m/s"
    assert max(crossed) == 0 and e.statistics().dropped == 0
    levels = e.free_surface(np.linspace(0.1, 0.9, 17))
    assert np.all(np.isfinite(levels))
    assert levels.max() - levels.min() < 0.5 * dp


def _tank_that_drops_escapes():
    """The mDBC still-water tank (right wall 0.8 m high) with wall contact, dropping escaped
    particles: the run, its engine, dp, and its boundary particles' mask."""
    case = case_from_text(still_water_case("mdbc", dp=0.02, t_end=1.0,
                                           extra="wall_contact = true\n[checks]\non_escape = \"drop\""))
    run = Run(case, threads=1)
    return run, run.engine, case.particles.dp, run.engine.kind != 0


def test_water_over_an_end_wall_leaves_the_flume():
    """A fluid particle carried over the right end wall (a jet up the wall, overtopping) and
    past its back has left the flume: with checks.on_escape = "drop" it is dropped and counted
    at the next step, instead of falling behind the wall into the space under the structure.
    A particle above the wall's top, not yet past its back, stays (the wall is 0.8 m high)."""
    run, e, s, b = _tank_that_drops_escapes()
    back = float(e.x[b].max())                    # the right wall's last layer
    f = np.flatnonzero(e.kind == 0)
    over, on_top = f[np.argsort(-e.z[f])[:2]]     # two surface particles
    tags = int(e.ids[over]), int(e.ids[on_top])
    e.x[over], e.z[over], e.u[over], e.w[over] = back + 0.6 * s, 0.85, 0.5, 0.0
    e.x[on_top], e.z[on_top], e.u[on_top], e.w[on_top] = back - 1.0 * s, 0.85, 0.0, 0.0
    e.sort()
    e.step(e.initial_dt())
    assert e.statistics().dropped == 1
    kind = {t: int(e.kind[np.flatnonzero(e.ids == t)[0]]) for t in tags}
    assert kind[tags[0]] != 0 and kind[tags[1]] == 0


def test_water_that_fell_down_an_end_walls_back_leaves_the_flume():
    """Water that went over the right end wall's top can fall down its back within half a
    spacing of it (not past the domain's end there) into the space under the structure: over
    layered walls a particle below the bed's deepest layer has left the flume and is dropped
    (checks.on_escape = "drop") instead of wandering into the bed's layers from below.  The
    inside-solids monitor counts water inside a wall, not water over its top."""
    run, e, s, b = _tank_that_drops_escapes()
    back, deepest = float(e.x[b].max()), float(e.z[b].min())   # the right wall's back layer, the bed's lowest
    f = np.flatnonzero(e.kind == 0)
    top = f[np.argsort(-e.z[f])[:3]]                            # three surface particles, moved:
    e.x[top[0]], e.z[top[0]] = back - 1.0 * s, 0.85              # over the wall's top (0.8 m)
    e.x[top[1]], e.z[top[1]] = back - 1.0 * s, 0.5               # inside the wall
    e.x[top[2]], e.z[top[2]] = back + 0.3 * s, deepest - 0.6 * s  # fallen down its back, under the bed
    e.u[top], e.w[top] = 0.0, -0.5
    assert run.probes.inside_solids() == 2
    tags = [int(e.ids[i]) for i in top]
    e.sort()
    e.step(e.initial_dt())
    kind = [int(e.kind[np.flatnonzero(e.ids == t)[0]]) for t in tags]
    assert kind == [0, 0, -1]
    assert e.statistics().dropped == 1


def _one_step_with_three_particles_in_the_walls(contact: bool):
    """The mDBC still-water tank with three fluid particles moved into the walls (one a tenth
    of a spacing under the bed's face moving into it at 0.5 m/s, one a tenth of a spacing
    behind the right wall's face moving into it at 0.3 m/s, one half a spacing under the bed's
    face), one step: the engine, the three particles' indices, the face, the step, their mass."""
    case = case_from_text(still_water_case("mdbc", dp=0.02, t_end=1.0,
                                           extra=f"wall_contact = {'true' if contact else 'false'}"))
    from pysph_driver.geometry import face_offset
    run = Run(case, threads=1)
    e = run.engine
    s = case.particles.dp
    face = face_offset(case)                # the bed's face above z = 0, the wall's left of x = 1
    f = np.flatnonzero(e.kind == 0)
    bed = f[np.argmin(np.abs(e.x[f] - 0.5) + e.z[f])]                # on the bottom row, mid-tank
    wall = f[np.argmin(np.abs(e.x[f] - 1.0) + np.abs(e.z[f] - 0.25))]  # beside the right wall
    deep = f[np.argmin(np.abs(e.x[f] - 0.3) + e.z[f])]
    e.z[bed], e.w[bed] = face - 0.1 * s, -0.5
    e.x[wall], e.u[wall] = 1.0 - face + 0.1 * s, 0.3
    e.z[deep] = face - 0.5 * s
    tag = {name: int(e.ids[i]) for name, i in (("bed", bed), ("wall", wall), ("deep", deep))}
    e.sort()                                # the arrays are re-ordered: find the three by id
    dt = e.initial_dt()
    e.step(dt)
    bed, wall, deep = (int(np.flatnonzero(e.ids == tag[k])[0]) for k in ("bed", "wall", "deep"))
    return e, (bed, wall, deep), face, s, dt, float(e.mass[bed])


def test_wall_contact_at_the_paddles_foot():
    """The recommended breakwater's piston over mDBC walls: the paddle's layers reach down into
    the bed's, so a fluid particle just under the bed's face beside the paddle's face can be
    nearer to a paddle particle (in front of whose face it is) than to any of the bed's.  With
    the paddle where its foot particles stand over the gap between two of the bed's (paddle.x =
    half a spacing), such a particle a tenth of a spacing under the bed's face is put back on it
    all the same.  (Left there, it sank into the bed's layers, where nothing pushes it out: the
    plain piston's run at dp = 0.01 m went unstable that way under its grown standing wave.)"""
    from pysph_driver.geometry import face_offset
    from pysph_driver.inputs import load_any_case
    case = load_any_case(str(REPO / "cases" / "breakwater_recommended.toml"),
                         ["particles.dp=0.02", "paddle.control=\"none\"", "paddle.x=0.01"])
    face = face_offset(case)
    e = Run(case, threads=1).engine
    s = case.particles.dp
    f = np.flatnonzero(e.kind == 0)
    i = f[np.argmin(e.x[f] + e.z[f])]                   # the bottom row's particle at the paddle
    paddle_face = float(e.x[e.kind == 2].max()) + 0.5 * s
    e.x[i], e.z[i], e.u[i], e.w[i] = paddle_face + 0.05 * s, face - 0.1 * s, 0.0, -0.3
    b = np.flatnonzero(e.kind != 0)
    nearest = b[np.argmin((e.x[b] - e.x[i]) ** 2 + (e.z[b] - e.z[i]) ** 2)]
    assert e.kind[nearest] == 2 and e.ps.nx[nearest] > 0.9, "its nearest wall particle is the paddle's"
    tag = int(e.ids[i])
    e.sort()
    e.step(e.initial_dt())
    i = int(np.flatnonzero(e.ids == tag)[0])
    assert e.z[i] >= face - 1e-9 and e.w[i] >= -1e-9, (e.z[i] - face, e.w[i])
    assert e.wall_contacts() == 1


def test_wall_contact_puts_back_fluid_that_crossed_a_face():
    """physics.wall_contact over mDBC walls: the particles a tenth of a spacing behind the
    bed's and the right wall's faces are on the face after one step, their velocity into the
    wall taken out, counted, and the momentum they gave up is on the walls' recorded force
    (m u_n / dt, against the same step without the option); the particle half a spacing in
    (deeper than a step can carry one) is left where it is.  Without the option the first two
    stay behind the faces and nothing is counted."""
    e0, (bed0, wall0, _), face, s, dt, m = _one_step_with_three_particles_in_the_walls(False)
    assert e0.z[bed0] < face - 0.05 * s and e0.x[wall0] > 1.0 - face + 0.05 * s
    assert e0.wall_contacts() == 0
    w_in, u_in = float(e0.w[bed0]), float(e0.u[wall0])         # still closing on the walls
    b = e0.kind != 0
    fx0, fz0 = float(e0.ps.fx[b].sum()), float(e0.ps.fz[b].sum())
    e, (bed, wall, deep), face, s, dt, m = _one_step_with_three_particles_in_the_walls(True)
    assert e.z[bed] >= face - 1e-9 and e.w[bed] >= -1e-9, (e.z[bed] - face, e.w[bed])
    assert e.x[wall] <= 1.0 - face + 1e-9 and e.u[wall] <= 1e-9, (e.x[wall] - 1.0 + face, e.u[wall])
    assert e.wall_contacts() == 2
    assert e.z[deep] < face - 0.4 * s
    b = e.kind != 0
    # the bed is pushed down by m |w| / dt, the right wall to the right by m u / dt
    assert float(e.ps.fz[b].sum()) - fz0 == pytest.approx(m * w_in / dt, rel=0.05)
    assert float(e.ps.fx[b].sum()) - fx0 == pytest.approx(m * u_in / dt, rel=0.05)
