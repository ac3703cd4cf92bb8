"""Wave generation and active absorption in the flume: the wave train's height and period,
mixed against double precision, the leapfrog against the predictor-corrector, the energy left after the end wall's reflection with and
without the absorbing paddle, and the paddle gauge on still water.

Coarse versions (dp = H/5) that fit in the test suite; generation at dp = H/10 and the
40 s breakwater runs are in `make validate` (docs/validation.md)."""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from conftest import CASES, run_cli

from pysph_driver.analysis import zero_crossing
from pysph_driver.case import case_from_text
from pysph_driver.runner import Run

H, T, D = 0.10, 1.3, 0.266


def flat_flume(length: float, dp: float, control: str, t_end: float, extra_wave: str = "",
               gauges=(2.0,), height: float = H, period: float = T, precision: str = "double",
               scheme: str = "leapfrog") -> str:
    return f"""
name = "flat_flume"
[flume]
bed = [[0.0, 0.0], [{length}, 0.0]]
height = 0.45
left_wall = false
[water]
still_water_depth = {D}
[particles]
dp = {dp}
[physics]
kernel = "quadratic"
viscosity = "laminar_sps"
boundary = "repulsive"
precision = "{precision}"
sound_speed_coefficient = 12.0
density_filter = "shepard"
filter_every = 30
filter_zones = [[{length - 0.4}, {length + 0.1}, -0.1, 0.5]]
[time]
t_end = {t_end}
scheme = "{scheme}"
probe_interval = 0.01
snapshot_interval = 1.0
[paddle]
type = "piston"
control = "{control}"
[wave]
height = {height}
period = {period}
ramp = {period}
{extra_wave}
[probes]
gauges = {list(gauges)}
[checks]
on_escape = "drop"
"""


def _gauge_record(text: str) -> tuple[str, str, np.ndarray, np.ndarray]:
    """Run a case on one thread; return status, message and the gauge record (t, eta)."""
    run = Run(case_from_text(text), threads=1)
    res = run.run()
    t, values = run.probes.gauges.pending()
    return res.status, res.message, t, values


# Coarse runs (dp = H/5), side by side on the two cores: generation in a 5.6 m flume (the
# front reflected at its end, at the group velocity, is back at x = 0.6 m after 8.8 s, when
# the run ends; wave 6 has passed by 8.5 s) and the absorption experiment in a 3 m flume
# with a fixed and with an absorbing paddle, the last also in mixed precision and with the
# predictor-corrector up to 3.9 s.
GEN_GAUGES = (0.6,)
ABS_GAUGES = tuple(round(0.2 + 0.1 * i, 2) for i in range(27))      # 0.2 ... 2.8 m
ABS_WINDOW = (6 * T, 7 * T)      # 7.8-9.1 s: every reflected wave has been back at the paddle
TRAIN_WINDOW = (2 * T, 3 * T)    # 2.6-3.9 s: the train fills most of the 3 m flume
MIXED_END = 3 * T                # the mixed-precision run stops after the train window


@pytest.fixture(scope="module")
def coarse_runs():
    stop = f"stop_time = {2 * T}"
    texts = {"generation": flat_flume(5.6, 0.02, "absorbing", 8.8, gauges=GEN_GAUGES),
             "fixed": flat_flume(3.0, 0.02, "none", 7 * T, extra_wave=stop, gauges=ABS_GAUGES),
             "absorbing": flat_flume(3.0, 0.02, "absorbing", 7 * T, extra_wave=stop, gauges=ABS_GAUGES),
             "absorbing_mixed": flat_flume(3.0, 0.02, "absorbing", MIXED_END, extra_wave=stop, gauges=ABS_GAUGES,
                                           precision="mixed"),
             "absorbing_pc": flat_flume(3.0, 0.02, "absorbing", MIXED_END, extra_wave=stop, gauges=ABS_GAUGES,
                                        scheme="predictor_corrector")}
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {name: pool.submit(_gauge_record, text) for name, text in texts.items()}
        out = {name: f.result() for name, f in futures.items()}
    for name, (status, message, _, _) in out.items():
        assert status == "completed", (name, message)
    return out


def waves_3_to_6(eta: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Heights and periods of waves 3-6 of the train at a gauge: zero down-crossing waves,
    counted from the first one higher than H/10 (the precursors of the start-up are not
    waves of the train)."""
    stats = zero_crossing(eta, dt=float(np.median(np.diff(t))), t0=float(t[0]))
    train = stats.heights > 0.1 * H
    heights, periods = stats.heights[train][2:6], stats.periods[train][2:6]
    assert len(heights) == 4, f"only {int(train.sum())} waves of the train at the gauge"
    return heights, periods


def test_generation_height_and_period_coarse(coarse_runs):
    """Waves 3-6 at x = 0.6 m, absorbing paddle (as in the cases): mean height within
    10 % of H and period within 1 % at dp = H/5.  Farther on, the coarse flume damps the
    wave (H/dp = 5; about 27 % is lost by x = 2 m, docs/validation/damping.md), so the
    issue's 10 % at x = 2 m is checked at dp = H/10 in make validate (docs/validation.md)."""
    _, _, t, eta = coarse_runs["generation"]
    for i, x in enumerate(GEN_GAUGES):
        heights, periods = waves_3_to_6(eta[:, i], t)
        assert heights.mean() == pytest.approx(H, rel=0.10), (x, heights)
        assert periods.mean() == pytest.approx(T, rel=0.01), (x, periods)


def _records_agree(ra, rb, end: float) -> float:
    """rms difference of two gauge records up to `end`, over the rms of the first."""
    (_, _, ta, ea), (_, _, tb, eb) = ra, rb
    tu = np.arange(0.0, end, 0.01)
    a = np.column_stack([np.interp(tu, ta, ea[:, i]) for i in range(ea.shape[1])])
    b = np.column_stack([np.interp(tu, tb, eb[:, i]) for i in range(eb.shape[1])])
    assert not np.array_equal(a, b)          # the two runs are not the same arithmetic
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(a ** 2)))


def test_leapfrog_train_matches_predictor_corrector(coarse_runs):
    """The default leapfrog (one rate evaluation per step) against the predictor-corrector
    (two), double precision, the 3 m flume up to the end of the train window: the same
    criteria as mixed against double (energy over 2.6-3.9 s within 8 %, records within
    0.3 of their rms)."""
    lf = _wave_energy(coarse_runs["absorbing"], TRAIN_WINDOW)
    pc = _wave_energy(coarse_runs["absorbing_pc"], TRAIN_WINDOW)
    assert lf == pytest.approx(pc, rel=0.08), (lf, pc)
    assert _records_agree(coarse_runs["absorbing_pc"], coarse_runs["absorbing"], MIXED_END) < 0.3


def test_mixed_precision_train_matches_double(coarse_runs):
    """physics.precision = "mixed" (single-precision pair loop: quadratic kernel, laminar +
    SPS, repulsive walls with the gradient correction, absorbing paddle), the 3 m flume up to
    the end of the train window: the train's energy over 2.6-3.9 s is within 8 % of the
    double run's (about 4 % in height; measured +2.7 %), and the 27 gauge records differ by
    less than 0.3 of their rms (measured 0.145: at H/dp = 5 round-off changes which
    particles make the surface noise; the double record stretched in time by 2 % gives
    0.3).  (The Case1 deck in test_legacy.py checks the mixed dam break against
    SPHysics.)"""
    _, _, td, ed = coarse_runs["absorbing"]
    _, _, tm, em = coarse_runs["absorbing_mixed"]
    double = _wave_energy(coarse_runs["absorbing"], TRAIN_WINDOW)
    mixed = _wave_energy(coarse_runs["absorbing_mixed"], TRAIN_WINDOW)
    assert mixed == pytest.approx(double, rel=0.08), (mixed, double)
    tu = np.arange(0.0, MIXED_END, 0.01)
    a = np.column_stack([np.interp(tu, td, ed[:, i]) for i in range(ed.shape[1])])
    b = np.column_stack([np.interp(tu, tm, em[:, i]) for i in range(em.shape[1])])
    assert np.sqrt(np.mean((a - b) ** 2)) < 0.3 * np.sqrt(np.mean(a ** 2))
    assert not np.array_equal(a, b)          # the two runs are not the same arithmetic


def _wave_energy(record, window) -> float:
    """Mean of eta^2 over the gauge array and the window (eta about each gauge's mean there):
    the wave energy per unit width is rho g <eta^2> times the length covered (potential and
    kinetic energy being equal on average for linear waves).  The free surface is used, not
    the particles' kinetic energy, which also holds the particle noise of WCSPH."""
    _, _, t, eta = record
    m = (t >= window[0]) & (t < window[1])
    e = eta[m] - eta[m].mean(axis=0)
    return float(np.mean(e ** 2))


def _harmonic_energy(record, window, n: int) -> float:
    """The part of _wave_energy in the n-th harmonic of T, the window one period long:
    mean over the gauges of |Z_n|^2 / 2."""
    _, _, t, eta = record
    m = (t >= window[0]) & (t < window[1])
    e = eta[m] - eta[m].mean(axis=0)
    z = 2.0 * np.mean(e * np.exp(-2j * np.pi * n * t[m] / T)[:, None], axis=0)
    return float(np.mean(np.abs(z) ** 2) / 2.0)


def test_absorption_removes_the_reflected_waves(coarse_runs):
    """Waves for two periods, then the target is switched off; the end wall at x = 3 m
    reflects them back.  Over 7.8-9.1 s, when the train's reflection has been back at the
    paddle, the wave energy the absorbing paddle leaves in the flume's fundamental is at most
    20 % of what the paddle fixed after the waves leaves (measured 10 %).  The free second and
    third harmonics that the first-order piston also made travel at 0.53 and 0.34 m/s and are
    not back at the paddle before about 11 s: over the window they are there with either
    paddle (measured 1.5e-6 m^2 with absorption, 2.4e-6 fixed; all harmonics together 20 %),
    and absorption must not add to them."""
    fixed = _wave_energy(coarse_runs["fixed"], ABS_WINDOW)
    # the waves were really there: over 2.6-3.9 s the train fills most of the flume
    # (a progressive wave of height H has <eta^2> = H^2/8; measured about 0.37 of that)
    assert _wave_energy(coarse_runs["fixed"], TRAIN_WINDOW) > 0.2 * H ** 2 / 8
    f_fixed, f_abs = (_harmonic_energy(coarse_runs[c], ABS_WINDOW, 1) for c in ("fixed", "absorbing"))
    assert f_fixed > 0.6 * fixed                     # the fixed paddle's flume: mostly the fundamental
    assert f_abs <= 0.2 * f_fixed, (f_abs, f_fixed)
    h_fixed, h_abs = (sum(_harmonic_energy(coarse_runs[c], ABS_WINDOW, n) for n in (2, 3)) for c in ("fixed", "absorbing"))
    assert h_abs <= h_fixed, (h_abs, h_fixed)


def test_paddle_gauge_reads_zero_on_still_water():
    """The paddle's free-surface gauge on still water reads zero within 0.25 dp over 1 s,
    here at the coarse test spacing dp = 0.02 m (measured 0.043 dp)."""
    dp = 0.02
    text = flat_flume(1.0, dp, "absorbing", 1.0, gauges=(0.5,)).replace(f"height = {H}", "height = 1e-9")
    run = Run(case_from_text(text), threads=2)
    res = run.run()
    assert res.status == "completed"
    _, values = run.probes.paddle_series.pending()
    eta = values[:, 4]                                                   # eta_measured
    eta = eta[np.isfinite(eta)]
    assert eta.size > 90 and np.abs(eta).max() < 0.25 * dp


def test_recommended_setup_keeps_the_wave_along_a_flat_flume(tmp_path):
    """The propagation benchmark (tools/flat_flume.py, `tools/validate.py --only propagation`)
    at the coarse spacing dp = 0.02 m (H/dp = 5), with the recommended set-up of
    cases/breakwater_recommended.toml (mDBC walls with contact and no viscous shear, Wendland
    kernel with h = 1.5 sqrt(2) dp, artificial viscosity alpha = 0.005, Fourtakas diffusion,
    stream-function generation): the fundamental at x = 2 m keeps at least 90 % of its height
    at 0.5 m (measured 0.95; the paper's set-up keeps 0.76 there), and the height at 0.5 m is
    within 10 % of Biesel's for the stroke the paddle made (measured 0.96)."""
    from conftest import load_tool
    ff = load_tool("flat_flume")
    overrides = load_tool("validate").recommended_overrides()
    out = tmp_path / "ff"
    res = run_cli("run", str(CASES / "flat_flume.toml"), "--out", str(out), "--dp", "0.02", "--quiet",
                  "--tmax", "8.3", "--set", "probes.gauges=[0.5, 1.0, 2.0]", *overrides, timeout=900)
    assert res.returncode == 0, res.stderr
    r = ff.analyse(out)
    assert r["ratio_to_first"]["2"] is not None and r["ratio_to_first"]["2"] > 0.90, r["heights"]
    assert abs(r["generation_ratio"] - 1.0) < 0.10, (r["heights"], r["biesel_height"])


def test_recommended_setup_carries_the_waves_onto_the_breakwater(tmp_path):
    """cases/breakwater_recommended.toml as it stands, at the coarse spacing dp = 0.02 m, for
    the first 10 s of waves: the bores that run over the berm's crest into the wall (from
    about 6 s) neither stop the run (with the walls' velocity mirrored from the fluid and
    their density carried by its gradient it went unstable at 8.1 s: a sheet of water shot
    up the wall) nor push water into the structure (at most 2 particles inside a solid at
    any probe time; measured 0, with the walls' contact putting back 6,237 particles over the
    run), and the fluid keeps its volume to 0.5 % (measured 0.02 %)."""
    import h5py
    out = tmp_path / "bw"
    res = run_cli("run", str(CASES / "breakwater_recommended.toml"), "--out", str(out), "--dp", "0.02",
                  "--quiet", "--tmax", "10", "--set", "time.snapshot_interval=10", timeout=900)
    assert res.returncode == 0, res.stderr
    with h5py.File(out / "run.h5", "r") as f:
        assert f["run"].attrs["status"] == "completed"
        assert f["monitors/inside_solids"][()].max() <= 2
        vol = f["monitors/fluid_volume"][()]
        assert np.abs(vol / vol[0] - 1.0).max() < 0.005, (vol.min(), vol.max())
