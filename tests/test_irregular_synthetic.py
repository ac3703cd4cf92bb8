"""The absorption measures of the validation on a linear wall flume whose paddle reflection is known
(tools/irregular_synthetic.py).

The regular-train measure (tools/regular_absorption.py's windows and band) recovers the
reflection that was put in to about 0.5 point.  The irregular measure of tools/validate.py
reads 14 % for a perfect absorber: its floor is above the 10 % reflection criterion of docs/validation.md."""
from __future__ import annotations

import numpy as np
from conftest import load_tool


def _regular_reading(syn, R: float, period: float, window, delta: float = 0.1) -> float:
    from pysph_driver import waves
    from pysph_driver.analysis import mansard_funke
    from pysph_driver.paddle import StoppedWave
    v = syn.v
    x = np.asarray(v.IRR_ARRAY)
    target = StoppedWave(waves.RegularWave(height=0.02, period=period, depth=v.D, ramp_duration=1.0), 8.0, 1.0)
    _, eta = syn.synthetic_records(x, R, delta, target=target, length=5.0, period=period)
    i0, n = int(round(window[0] / syn.DT)), int(round((window[1] - window[0]) / syn.DT))
    sep = mansard_funke(eta[:, i0:i0 + n], x, syn.DT, v.D, band=(0.9 / period, 1.1 / period))
    return sep.H_incident / sep.H_reflected


def test_regular_train_measure_recovers_the_reflection_put_in():
    syn = load_tool("irregular_synthetic")
    # the 1 Hz cubic train's design: 5 m wall flume, stopped at 8 s, window 12-17 s
    assert _regular_reading(syn, 0.0, 1.0, (12.0, 17.0)) < 0.012
    assert abs(_regular_reading(syn, 0.06, 1.0, (12.0, 17.0)) - 0.06) < 0.005
    # the wave the paddle sends before the wall's reflection is back is the target, alone
    from pysph_driver import waves
    from pysph_driver.analysis import mansard_funke
    from pysph_driver.paddle import StoppedWave
    v = syn.v
    x = np.asarray(v.IRR_ARRAY)
    target = StoppedWave(waves.RegularWave(height=0.02, period=1.0, depth=v.D, ramp_duration=1.0), 8.0, 1.0)
    _, eta = syn.synthetic_records(x, 0.3, 0.0, target=target, length=5.0, period=1.0)
    sep = mansard_funke(eta[:, 300:600], x, syn.DT, v.D, band=(0.9, 1.1))
    assert abs(sep.H_incident - 0.02) < 2e-4 and sep.H_reflected < 2e-4


def test_irregular_measure_floor_is_above_the_criterion():
    syn = load_tool("irregular_synthetic")
    x = np.asarray(syn.v.IRR_ARRAY)
    perfect, arriving, _, generated = syn.measured_ratio(x, 0.0, 0.15)
    assert 0.14 < perfect < 0.19                 # 16.5 %: a perfect absorber fails the 10 % criterion
    assert 0.075 < generated < 0.085             # the target's Hm0 (Hs = 0.08 m) in the generation window
    # the paddle's reflection adds to the floor, it is not read on its own
    assert syn.measured_ratio(x, 0.10, 0.15)[0] > perfect + 0.02


def test_whole_repeat_period_measure_resolves_a_few_per_cent():
    """The design of IRR_SHORT (tools/validate.py --only irregular_absorption): one repeat
    period of 5 Tp per window, pooled over 11 windows; on the linear flume a perfect absorber
    reads 0.8-2.9 % and R = 0.05 reads 4.9-5.6 % (delta 0-0.2)."""
    syn = load_tool("irregular_synthetic")
    v = load_tool("validate")
    from pysph_driver.paddle import StoppedWave
    target = StoppedWave(v.wall_flume_wave(v.IRR_SHORT["repeat"]), v.IRR_SHORT["stop"], v.IRR_RAMP)
    x = np.asarray(v.IRR_ARRAY)
    read = {R: v.pooled_absorption(*_with_x(syn.synthetic_records(x, R, 0.1, target=target), x))["ratio"]
            for R in (0.0, 0.05, 0.10)}
    assert read[0.0] < 0.02
    assert abs(read[0.05] - 0.05) < 0.01 and abs(read[0.10] - 0.10) < 0.01
    # the windows end before the record of the SPH run does
    assert v.IRR_SHORT["starts"][-1] + v.IRR_SHORT["repeat"] < v.IRR_SHORT["t_end"]


def _with_x(records, x):
    t, eta = records
    return t, x, eta


def test_analyse_separates_irregular_waves_over_whole_repeat_periods():
    """pysph-driver analyse's spectral window: whole repeat periods for an irregular wave (an
    arriving-only stationary sea then reads no wave leaving), whole periods for a regular one,
    and a note where no repeat period fits (there the same sea reads 17 %)."""
    from types import SimpleNamespace

    from pysph_driver import waves
    from pysph_driver.analysis import mansard_funke
    from pysph_driver.runanalysis import spectral_window
    v = load_tool("irregular_synthetic").v
    irregular = SimpleNamespace(type="irregular", repeat_period=v.IRR_REPEAT)
    spec, note = spectral_window((6.5, 39.5), v.IRR_TP, irregular)
    assert spec == (6.5, 6.5 + v.IRR_REPEAT) and note is None
    short, note = spectral_window((30.0, 38.5), v.IRR_TP, irregular)
    assert note and "repeat period" in note and abs(short[1] - short[0] - 6 * v.IRR_TP) < 1e-9
    regular = SimpleNamespace(type="regular", repeat_period=None)
    assert spectral_window((2.0, 9.5), 1.0, regular) == ((2.0, 9.0), None)
    wave = waves.IrregularWave(hs=v.IRR_HS, tp=v.IRR_TP, depth=v.D, seed=1, repeat_period=v.IRR_REPEAT)
    x = np.asarray(v.IRR_ARRAY)
    band = (0.5 / v.IRR_TP, 1.5 / v.IRR_TP)
    ratios = []
    for t0, t1 in (spec, (30.0, 38.5)):
        t = t0 + 0.01 * np.arange(int(round((t1 - t0) / 0.01)))
        sep = mansard_funke(np.vstack([wave.elevation(-xx, t) for xx in x]), x, 0.01, v.D, band=band)
        ratios.append(sep.Hm0_incident / sep.Hm0_reflected)
    assert ratios[0] < 1e-3 and ratios[1] > 0.1
