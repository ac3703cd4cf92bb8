"""Physics of the engine: still water in a tank, for each boundary type (issue 2).
The Case1 dam break against SPHysics is in test_legacy.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pysph_driver.case import case_from_text
from pysph_driver.runner import Run

from conftest import still_water_case


@pytest.mark.parametrize("boundary", ["repulsive", "dynamic"])
def test_still_water_tank(boundary):
    """1 m x 0.5 m tank at rest for 2 s, dp = 0.01 m (issue 2, Must show 1), with Monaghan's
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
