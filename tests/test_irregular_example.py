"""The irregular-sea example (cases/breakwater_irregular.toml) as shipped, at a coarse dp:
the JONSWAP sea arrives at the first gauge as linear theory's target, the pressure probes
and the overtopping gauge record, the overtopping gauge agrees with the particle
bookkeeping, and no fluid particle ends up inside the caisson."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import CASES, run_cli

from pysph_driver.geometry import FLUID
from pysph_driver.output import RunFile
from pysph_driver.paddle import target_wave

DP = 0.02            # Hs / dp = 4: the coarsest the example is run at
T_END = 12.0
# The first gauge (x = 1 m) before the structure's reflection is back there: the slowest
# components of the band (3 fp) have passed it by 4.5 s; the reflection from the caisson
# at x = 4.36 m returns after about (2 x 4.36 - 1) m / 1.3 m/s = 6 s of travel.
WINDOW = (4.5, 8.5)


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("irregular") / "run"
    res = run_cli("run", str(CASES / "breakwater_irregular.toml"), "--out", str(out),
                  "--dp", str(DP), "--tmax", str(T_END), "--quiet", timeout=1200)
    assert res.returncode == 0, res.stderr
    return out


def test_the_sea_arrives_as_linear_theory_says(example_run):
    with RunFile(example_run) as rf:
        t, x, eta = rf.gauges()
        wave = target_wave(rf.case())
    i = int(np.argmin(np.abs(x - 1.0)))
    m = (t >= WINDOW[0]) & (t <= WINDOW[1])
    target = wave.elevation(1.0, t[m])
    measured = eta[i, m] - np.mean(eta[i, m])
    # in phase with the target (0.92 measured) and, at Hs/dp = 4, 20-25 % low in rms (the
    # coarse flume's damping over the first metre; 0.77-0.79 measured)
    assert np.corrcoef(target, measured)[0, 1] > 0.85
    assert 0.7 < measured.std() / target.std() < 1.05


def test_probes_record_and_no_fluid_enters_the_caisson(example_run):
    with RunFile(example_run) as rf:
        h = rf.h5
        p = h["pressure/p"][()]
        assert p.shape[0] == 5 and p.shape[1] > 1000
        # the deepest probe stays wet and under water pressure throughout
        assert np.all(p[0, 100:] > 0.0)
        ot = h["overtopping"]
        pv = DP * DP
        # what the crest gauge integrates and the water found behind it agree (m^3/m)
        assert abs(ot["volume"][0, -1] - ot["volume_beyond"][0, -1]) < pv
        snap = rf.snapshot(-1)
        assert int(h["run"].attrs["dropped"]) == 0
    fluid = snap["kind"] == FLUID
    inside = (snap["x"] > 4.363) & (snap["x"] < 4.563) & (snap["z"] > 0.181) & (snap["z"] < 0.326)
    assert np.count_nonzero(fluid & inside) == 0


def test_the_example_is_analysed(example_run):
    res = run_cli("analyse", str(example_run))
    assert res.returncode == 0, res.stderr
    assert "M&F Hm0 incident" in res.stdout
    res = run_cli("overtopping", str(example_run))
    assert res.returncode == 0, res.stderr
    assert "EurOtop 2018 Eq. 7.1" in res.stdout
