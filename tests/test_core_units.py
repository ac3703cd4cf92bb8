"""Unit tests of the Fortran core: kernels, equation of state, neighbour search, filter."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import still_water_case

from pysph_driver import options
from pysph_driver.case import case_from_text
from pysph_driver.engine import Engine, _core
from pysph_driver.geometry import build_particles


def kernel(name: str, h: float, r: np.ndarray):
    api = _core().flume_api
    r = np.ascontiguousarray(r, float)
    w = np.zeros_like(r)
    f = np.zeros_like(r)
    api.api_kernel(options.code("physics.kernel", name), h, r.size, r, w, f)
    return w, f


@pytest.mark.parametrize("name", ["quadratic", "cubic", "wendland", "gaussian"])
def test_kernel_normalised_over_the_plane(name):
    h = 0.37
    # radial Gauss-Legendre quadrature of 2 pi int_0^2h W(r) r dr, piecewise over [0,h],[h,2h]
    xg, wg = np.polynomial.legendre.leggauss(64)
    total = 0.0
    for a, b in ((0.0, h), (h, 2 * h)):
        r = 0.5 * (b - a) * xg + 0.5 * (b + a)
        w, _ = kernel(name, h, r)
        total += np.sum(0.5 * (b - a) * wg * 2 * np.pi * w * r)
    assert abs(total - 1.0) < 1e-6
    w, f = kernel(name, h, np.array([2.0 * h, 2.5 * h]))
    assert np.all(np.abs(w) < 1e-12) and np.all(np.abs(f) < 1e-12)


@pytest.mark.parametrize("name", ["quadratic", "cubic", "wendland", "gaussian"])
def test_kernel_gradient_matches_finite_differences(name):
    h = 0.2
    r = np.linspace(0.05 * h, 1.95 * h, 40)
    eps = 1e-6 * h
    wp, _ = kernel(name, h, r + eps)
    wm, _ = kernel(name, h, r - eps)
    _, f = kernel(name, h, r)
    dwdr = (wp - wm) / (2 * eps)
    # F = (1/r) dW/dr
    assert np.allclose(f * r, dwdr, rtol=1e-6, atol=1e-6 * np.abs(dwdr).max())


def _engine(toml: str) -> Engine:
    case = case_from_text(toml)
    return Engine(case, build_particles(case), threads=2)


def test_tait_equation_of_state_round_trip():
    """The generator's hydrostatic density (Python, inverse Tait) gives back, through the
    core's Tait pressure, exactly rho0 g depth."""
    e = _engine(still_water_case("dynamic"))
    c = e.case
    f = e.kind == 0
    depth = c.water.still_water_depth - e.z[f]
    assert np.allclose(e.p[f], c.physics.rho0 * c.physics.g * depth, rtol=1e-10, atol=1e-7)
    # and p = B ((rho/rho0)^7 - 1) for every particle
    b = c.tait_b
    assert np.allclose(e.p, b * ((e.rho / c.physics.rho0) ** 7 - 1.0), rtol=1e-12, atol=1e-8)


def test_cell_search_equals_brute_force_on_random_particles():
    e = _engine(still_water_case("repulsive", dp=0.02))
    rng = np.random.default_rng(7)
    f = e.kind == 0
    # scatter the fluid particles randomly (tests the search, not the physics)
    e.x[f] = rng.uniform(0.01, 0.99, f.sum())
    e.z[f] = rng.uniform(0.01, 0.6, f.sum())
    e.sort()
    counts = e.neighbour_counts()
    h2 = (2 * e.case.h) ** 2
    d2 = (e.x[:, None] - e.x[None, :]) ** 2 + (e.z[:, None] - e.z[None, :]) ** 2
    brute = (d2 < h2).sum(1) - 1
    assert np.array_equal(counts, brute)
    api = _core().flume_api
    for i in rng.choice(e.ps.n, 25, replace=False):
        ids = np.zeros(400, dtype=np.int32)
        n = api.api_neighbour_list(int(i) + 1, 400, ids)
        got = set(ids[:n].tolist())
        want = set(e.ids[np.flatnonzero(d2[i] < h2)].tolist()) - {int(e.ids[i])}
        assert got == want


def _reference_filter(e: Engine, mls: bool) -> np.ndarray:
    """numpy Shepard / MLS density of every fluid particle (fluid neighbours, self included)."""
    h = e.case.h
    f = np.flatnonzero(e.kind == 0)
    x, z, m, rho = e.x[f], e.z[f], e.mass[f], e.rho[f]
    rx = x[:, None] - x[None, :]
    rz = z[:, None] - z[None, :]
    r = np.sqrt(rx ** 2 + rz ** 2)
    w, _ = kernel(e.case.physics.kernel, h, r.ravel())
    w = w.reshape(r.shape)
    vol = m / rho
    if not mls:
        return f, (w * m[None, :]).sum(1) / (w * vol[None, :]).sum(1)
    out = np.empty(f.size)
    for i in range(f.size):
        basis = np.stack([np.ones(f.size), rx[i], rz[i]])
        a = (basis * (vol * w[i])) @ basis.T
        beta = np.linalg.solve(a, np.array([1.0, 0.0, 0.0]))
        out[i] = np.sum(m * w[i] * (beta @ basis))
    return f, out


@pytest.mark.parametrize("method", ["shepard", "mls"])
def test_partial_filter_only_inside_zones(method):
    zones = [[0.2, 0.45, 0.0, 0.3], [0.7, 0.9, 0.1, 0.25]]
    toml = still_water_case("repulsive", dp=0.025, extra=f'density_filter = "{method}"\nfilter_zones = {zones}')
    e = _engine(toml)
    rng = np.random.default_rng(3)
    f = e.kind == 0
    e.rho[f] *= 1.0 + 0.01 * rng.standard_normal(f.sum())
    e.x[f] += 0.002 * rng.standard_normal(f.sum())
    e.sort()                     # the core re-sorts after particles move; do it first
    before = e.rho.copy()
    ids_before = e.ids.copy()
    idx, ref = _reference_filter(e, method == "mls")
    e.filter_density()
    assert np.array_equal(e.ids, ids_before)
    x, z = e.x, e.z
    inside = np.zeros(e.ps.n, bool)
    for x0, x1, z0, z1 in zones:
        inside |= (x >= x0) & (x <= x1) & (z >= z0) & (z <= z1)
    outside = ~inside
    assert inside[f].sum() > 20
    # bit-for-bit unchanged outside the zones
    assert np.array_equal(e.rho[outside], before[outside])
    # equal to the numpy reference inside
    sel = inside[idx]
    assert np.allclose(e.rho[idx][sel], ref[sel], rtol=1e-10)
    assert not np.allclose(e.rho[idx][sel], before[idx][sel], rtol=1e-6)


def test_wall_depth_of_layered_walls():
    """Layered walls (wall_layers = 3 at the boundary spacing dp): the wall's face lies half a
    spacing in front of its first layer, so the bed's layers are 0.5, 1.5 and 2.5 dp deep,
    the paddle's as well, and a single repulsive layer 0.5 dp; mDBC puts the face on the
    bed line (z = 0; the first layer at -dp/2) and mirrors each particle through it by twice
    its depth along its normal."""
    from conftest import still_water_case

    from pysph_driver.case import case_from_text
    dp = 0.02
    for boundary, depths in (("mdbc", [0.5, 1.5, 2.5]), ("repulsive", [0.5])):
        case = case_from_text(still_water_case(boundary, dp=dp))
        p = build_particles(case)
        bed = (p.kind != 0) & (p.x > 0.2) & (p.x < 0.8)
        got = sorted({round(v / dp, 6) for v in p.wall_depth[bed]})
        assert got == depths, (boundary, got)
        if boundary == "mdbc":
            assert np.isclose(p.z[bed].max(), -0.5 * dp)
            # the depth is the distance behind the face along the normal: ghost nodes of
            # the bed stand as high above the face as the particles lie below it
            zg = p.z[bed] + 2.0 * p.wall_depth[bed] * p.nz[bed]
            assert np.allclose(zg, -p.z[bed])
            # the water stands on the face: its first row half a spacing above it
            assert np.isclose(p.z[p.kind == 0].min(), 0.5 * dp)
    assert np.all(p.wall_depth[p.kind == 0] == 0.0)


# the core's parameter for each option's name
CORE_PARAMETERS = {
    "physics.kernel": {"quadratic": "kernel_quadratic", "cubic": "kernel_cubic", "wendland": "kernel_wendland",
                       "gaussian": "kernel_gaussian"},
    "physics.viscosity": {"artificial": "visc_artificial", "laminar": "visc_laminar",
                          "laminar_sps": "visc_laminar_sps"},
    "physics.boundary": {"repulsive": "bc_repulsive", "dynamic": "bc_dynamic", "extrapolated": "bc_extrapolated",
                         "mdbc": "bc_mdbc"},
    "physics.wall_slip": {"free_slip": "slip_free", "no_slip": "slip_no", "wall_velocity": "slip_wall"},
    "physics.wall_pressure": {"gradient": "wallp_gradient", "hydrostatic": "wallp_hydrostatic"},
    "physics.density_filter": {"none": "filter_none", "shepard": "filter_shepard", "mls": "filter_mls"},
    "physics.density_diffusion": {"none": "diffusion_none", "molteni": "diffusion_molteni",
                                  "fourtakas": "diffusion_fourtakas"},
    "physics.precision": {"double": "precision_double", "mixed": "precision_mixed"},
    "time.scheme": {"predictor_corrector": "scheme_predictor_corrector", "verlet": "scheme_verlet",
                    "symplectic": "scheme_symplectic", "leapfrog": "scheme_leapfrog"},
}


def test_option_codes_are_the_cores():
    """Every option's code in pysph_driver.options is the core's own parameter for it (the
    kernels' are in sph_kernels, which Python does not see: they are checked through a
    kernel's value at q = 0), and the escape policy's are the ones sph_integrator reads."""
    fc = _core()
    for option, names in CORE_PARAMETERS.items():
        assert set(names) == set(options.names(option)), option
        for name, param in names.items():
            if option == "physics.kernel":
                continue
            assert int(getattr(fc.sph_state, param)) == options.code(option, name), (option, name)
    # the kernels: each code gives that kernel (W(0) of the 2-D kernels, times h^2)
    w0 = {"quadratic": 3 / (2 * np.pi), "cubic": 10 / (7 * np.pi), "wendland": 7 / (4 * np.pi)}
    for name, value in w0.items():
        w, _ = kernel(name, 1.0, np.array([0.0]))
        assert w[0] == pytest.approx(value, rel=1e-12), name
    assert (options.code("checks.on_escape", "stop"), options.code("checks.on_escape", "drop")) == (0, 1)


def test_a_replaced_engine_refuses_to_be_read():
    """The core holds one particle set: a second Engine releases the first one's arrays, and
    the first then raises a clear error for its views, its particle set and its steps instead
    of reading released memory."""
    from pysph_driver.errors import EngineError
    case = case_from_text(still_water_case(), "a.toml")
    first = Engine(case, build_particles(case), threads=1)
    assert first.x.size == first.ps.n > 0
    second = Engine(case, build_particles(case), threads=1)
    for read in (lambda: first.x, lambda: first.rho, lambda: first.ps, lambda: first.step(1e-4),
                 lambda: first.get_state()):
        with pytest.raises(EngineError, match="newer Engine"):
            read()
    assert second.x.size == second.ps.n                    # the live one works
