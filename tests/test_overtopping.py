"""Overtopping gauge: the discharge across a crest line, checked on a uniform
current (analytic) and against particle bookkeeping on a dam break over a weir; the
event split and EurOtop's vertical-wall formulas."""
from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import CASES, run_cli, still_water_case

from pysph_driver.case import case_from_text
from pysph_driver.overtopping import eurotop_vertical_wall, overtopping_events, run_overtopping
from pysph_driver.runner import Run


def test_discharge_of_a_uniform_current():
    """Still water of depth 0.5 m given u = 0.3 m/s: across x = 0.5 m above z = 0.2 m the
    discharge is U times the thickness of the particle rows above the crest level."""
    dp = 0.02
    run = Run(case_from_text(still_water_case("repulsive", dp=dp, t_end=0.1)), threads=1)
    e = run.engine
    snap = e.snapshot(("x", "z", "kind", "mass", "rho"))
    fluid = snap["kind"] == 0
    e.restore({"u": np.where(fluid, 0.3, 0.0)})
    # the line at 20 positions across one particle spacing: each reads within the lattice
    # sum of the kernel (sum dp w1(x_i - x_c) = 1 +- 1.3 % at h/dp = 1.3), their mean within 0.2 %
    xc = 0.5 + dp * np.arange(20) / 20
    for z_crest in (0.2, 0.33):
        q = e.overtopping_flux(xc, np.full(xc.size, z_crest))
        column = fluid & (np.abs(snap["x"] - 0.5) < 0.5 * dp + 1e-9) & (snap["z"] > z_crest)
        thickness = np.sum(snap["mass"][column] / snap["rho"][column]) / dp
        np.testing.assert_allclose(q, 0.3 * thickness, rtol=0.015)
        assert q.mean() == pytest.approx(0.3 * thickness, rel=2e-3), (z_crest, q.mean(), thickness)
    # bookkeeping: the fluid volume beyond x
    vol = e.volume_beyond(np.array([0.5, 2.0]))
    assert vol[0] == pytest.approx(np.sum((snap["mass"] / snap["rho"])[fluid & (snap["x"] > 0.5)]), rel=1e-12)
    assert vol[1] == 0.0


WEIR = """
name = "weir"
[flume]
bed = [[0.0, 0.0], [1.6, 0.0]]
height = 0.6
[[flume.obstacles]]
name = "weir"
points = [[0.9, 0.0], [1.1, 0.0], [1.1, 0.08], [0.9, 0.08]]
[water]
still_water_depth = 0.3
regions = [[0.0, 0.6, 0.0, 0.3]]
[particles]
dp = 0.02
[physics]
kernel = "quadratic"
viscosity = "laminar_sps"
boundary = "repulsive"
sound_speed_coefficient = 12.0
[time]
t_end = 2.0
probe_interval = 0.01
snapshot_interval = 0.5
[probes]
overtopping = [[1.0, 0.08]]
[checks]
on_escape = "drop"
"""


def test_weir_overflow_gauge_matches_bookkeeping(tmp_path):
    """A dam break over a 0.2 m wide weir: the gauge mid-crest integrates its discharge
    every step; the volume it counts stays within 3 particle volumes (1 on average) of the
    fluid found beyond it while about 200 particle volumes pour over and some flow back."""
    run = Run(case_from_text(WEIR), out_dir=tmp_path / "weir", threads=1)
    assert run.run().status == "completed"
    (ev,) = run_overtopping(tmp_path / "weir")
    from pysph_driver.output import RunFile
    with RunFile(tmp_path / "weir") as rf:
        ov = rf.series("overtopping")
    vp = 0.02 ** 2
    diff = (ov["volume"][0] - ov["volume_beyond"][0]) / vp
    assert ov["volume_beyond"][0].max() / vp > 150
    # while water is on the crest, the particles within 2h of the line count partly (the
    # gauge sees a kernel-smoothed step): measured at most 2.2 and on average 0.4
    assert np.abs(diff).max() < 3.0 and np.abs(diff).mean() < 1.0, (np.abs(diff).max(), np.abs(diff).mean())
    assert ov["discharge"][0].min() < 0 < ov["discharge"][0].max()     # it flows back, too
    assert ev.total_volume == pytest.approx(ov["volume"][0][-1])
    # the CSV export carries the record
    out = tmp_path / "csv"
    res = run_cli("export-csv", str(tmp_path / "weir" / "run.h5"), str(out))
    assert res.returncode == 0, res.stderr
    header = (out / "overtopping.csv").read_text().splitlines()[0]
    assert header == "time_s,discharge_x1_m2_per_s,volume_x1_m2,volume_beyond_x1_m2"
    res = run_cli("overtopping", str(tmp_path / "weir"))
    assert res.returncode == 0, res.stderr
    assert "overtopping gauge x = 1 m, crest z = 0.08 m" in res.stdout and "bookkeeping" in res.stdout


def test_event_split_and_volumes():
    """Two half-sine overtopping events: volumes are the integrals, the bookkeeping check
    reports the difference per event."""
    t = np.arange(0.0, 4.0, 0.001)
    q = np.where((t > 0.5) & (t < 1.0), 0.02 * np.sin(np.pi * (t - 0.5) / 0.5), 0.0) \
        + np.where((t > 2.0) & (t < 2.3), 0.01 * np.sin(np.pi * (t - 2.0) / 0.3), 0.0)
    V = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * 0.001)])
    Vb = V + np.where(t > 1.5, 4e-4, 0.0)              # one particle volume off after event 1
    ev = overtopping_events(t, q, V, Vb, x=1.0, z_crest=0.3, particle_volume=4e-4)
    assert ev.start.size == 2
    np.testing.assert_allclose(ev.volume, [0.02 * 0.5 * 2 / np.pi, 0.01 * 0.3 * 2 / np.pi], rtol=1e-3)
    np.testing.assert_allclose(ev.mismatch / 4e-4, [0.0, 0.0], atol=1e-9)
    assert ev.total_bookkeeping - ev.total_volume == pytest.approx(4e-4)
    assert ev.mean_discharge((0.0, 4.0)) == pytest.approx(ev.volume.sum() / 4.0)


def test_eurotop_vertical_wall_formulas():
    # Eq. 7.1: 0.047 sqrt(g Hm0^3) exp(-(2.35 Rc/Hm0)^1.3), by hand for Hm0 = 0.1, Rc = 0.034
    e = eurotop_vertical_wall(0.1, 0.034, "7.1")
    assert e.q == pytest.approx(0.047 * math.sqrt(9.81 * 1e-3) * math.exp(-(2.35 * 0.34) ** 1.3), rel=1e-12)
    assert e.q == pytest.approx(2.206e-3, abs=1e-6)
    assert e.q_low < e.q < e.q_high
    assert e.q_high == pytest.approx(0.054 * math.sqrt(9.81e-3) * math.exp(-(2.12 * 0.34) ** 1.3), rel=1e-12)
    f = eurotop_vertical_wall(0.1, 0.034, "7.5")
    assert f.q == pytest.approx(0.05 * math.sqrt(9.81e-3) * math.exp(-2.78 * 0.34), rel=1e-12)
    # no freeboard: the coefficient alone
    assert eurotop_vertical_wall(0.1, 0.0).q == pytest.approx(0.047 * math.sqrt(9.81e-3))
    with pytest.raises(ValueError, match="unknown EurOtop"):
        eurotop_vertical_wall(0.1, 0.03, "7.9")


@pytest.mark.parametrize("new,key", [("overtopping = [[3.9, 0.28]]", "probes.overtopping[0]"),
                                     ("overtopping = [[2.6, 0.7]]", "probes.overtopping[0]"),
                                     ("overtopping = [[2.6]]", "probes.overtopping[0]")])
def test_bad_overtopping_gauge(tmp_path, new, key):
    p = tmp_path / "bad_ovt.toml"
    p.write_text((CASES / "overtopping.toml").read_text().replace("overtopping = [[2.6, 0.28]]", new))
    res = run_cli("run", str(p), "--out", str(tmp_path / "out"))
    lines = [l for l in res.stderr.splitlines() if l.strip()]
    assert res.returncode == 2 and len(lines) == 1 and key in lines[0], res.stderr
    assert not (tmp_path / "out").exists()


def test_overtopping_case_builds_with_a_dry_basin():
    from pysph_driver.case import load_case
    from pysph_driver.geometry import build_particles
    case = load_case(CASES / "overtopping.toml")
    p = build_particles(case)
    fluid = p.kind == 0
    assert p.x[fluid].max() < 2.5 and p.z[fluid].max() < 0.266
    (x, zc), = case.probes.overtopping
    assert zc - case.water.still_water_depth == pytest.approx(0.014)
