"""Tests of pysph_driver.report (analyse_run) and pysph_driver.plots on synthetic run files.

The fixture writes a run.h5 in the layout of pysph_driver.output with known signals:
regular incident + reflected trains at every gauge (reflection coefficient KR), a known
reflected signal at the paddle, a paddle drifting at a known rate, a wall force with known
per-wave maxima and second peaks, and two particle snapshots.
"""
import json
import math
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

from pysph_driver import report
from pysph_driver.case import load_case, to_dict, to_toml
from pysph_driver.waves import RegularWave, ramp, wavenumber

CASE_FILE = Path(__file__).resolve().parents[1] / "cases" / "breakwater.toml"
D, T, H = 0.266, 1.3, 0.10
A = H / 2
DT = 0.01
GAUGES = [2.0, 2.5, 1.5, 1.8, 2.25]          # /gauges/x order of the runner
PHI_I, PHI_R = 0.3, 1.1
F0 = 35.0                                    # quasi-static force (N/m)
T_WIN0 = 2.6 + 3 * T                         # default window start: ramp + 3 T = 6.5 s


def gauge_height(x: float, kr: float) -> float:
    """Height of incident a cos(kx - wt - phi_i) + kr a cos(-kx - wt + phi_r) at x."""
    k = wavenumber(T, D)
    return 2 * A * abs(np.exp(1j * (k * x - PHI_I)) + kr * np.exp(1j * (-k * x + PHI_R)))


def bump(t, centre, half_width):
    """Raised cosine of height 1 at centre, 0 beyond half_width (compact support)."""
    s = np.abs(t - centre) / half_width
    return np.where(s < 1.0, 0.5 * (1.0 + np.cos(np.pi * np.minimum(s, 1.0))), 0.0)


def force_peaks(n_waves: int, base: float):
    main = base + 3.0 * np.arange(n_waves)                 # per-wave maxima
    second = 0.6 * base + 1.0 * np.arange(n_waves)          # second maxima
    return main, second


def write_run(path: Path, t_end: float = 19.5, kr: float = 0.4, control: str = "absorbing",
              force_base: float = 120.0, drift_rate: float = -0.001, paddle_ratio: float = 0.42,
              mean_eta: float = 0.001, noise: float = 2e-4, dry: slice | None = None,
              status: str = "completed") -> Path:
    case = load_case(CASE_FILE, [f"time.t_end={t_end!r}", f"paddle.control={control}",
                                 "probes.separation_gauges=[1.5, 1.8, 2.25]"])
    rng = np.random.default_rng(5)
    n = int(round(t_end / DT)) + 1
    grid = np.arange(n) * DT
    # the probes sample at the first step after k dt: jittered times
    tj = grid + np.r_[0.0, rng.uniform(0.0, 2e-4, n - 1)]
    tj[-1] = grid[-1]
    k, om = wavenumber(T, D), 2 * np.pi / T
    x = np.array(GAUGES)[:, None]
    ri, rr = ramp(tj, 2.6), ramp(tj - 3.0, 2.6)
    eta = (ri * A * np.cos(k * x - om * tj - PHI_I)
           + rr * kr * A * np.cos(-k * x - om * tj + PHI_R)
           + rng.normal(0.0, noise, (len(GAUGES), n)))
    if dry is not None:
        eta[0, dry] = np.nan
    wave = RegularWave(H, T, D, ramp_duration=2.6)
    xp = np.asarray(wave.paddle_position(tj)) + drift_rate * tj
    off = 5 * case.particles.dp
    target = np.asarray(wave.elevation(off, tj))   # a fixed gauge: zero mean over whole periods
    refl = paddle_ratio * A * np.cos(om * tj + 0.7) - mean_eta
    measured = target - refl
    # force: exact grid, per-wave maxima on samples, a spike before the window
    fx = np.full(n, F0)
    n_waves = int(math.floor((t_end - T_WIN0) / T + 1e-9))
    main, second = force_peaks(max(n_waves, 0), force_base)
    for j in range(max(n_waves, 0)):
        a = T_WIN0 + j * T
        fx += (main[j] - F0) * bump(grid, a + 0.39, 0.10) + (second[j] - F0) * bump(grid, a + 0.78, 0.12)
    fx += (500.0 - F0) * bump(grid, 3.0, 0.05)
    with h5py.File(path, "w") as h:
        at = h.attrs
        at["case"] = json.dumps(to_dict(case))
        at["case_toml"] = to_toml(case)
        at["format"] = "pysph-driver run 1"
        at["version"] = "0.1.0"
        at["dp"] = case.particles.dp
        at["h"] = case.h
        at["c0"] = case.c0
        at["still_water_depth"] = D
        at["n_particles"] = 12000
        at["n_fluid"] = 11000
        g = h.create_group("gauges")
        g["x"] = np.array(GAUGES)
        g["time"] = tj
        g["eta"] = eta
        g.attrs["zero"] = np.full(len(GAUGES), D)
        p = h.create_group("paddle")
        p["time"] = tj
        first_nan = lambda v: np.r_[np.nan, v[1:]]  # noqa: E731 - the runner's first sample
        p["x"] = xp
        p["u"] = np.gradient(xp, tj)
        p["u_target"] = first_nan(np.asarray(wave.paddle_velocity(tj)))
        p["eta_target"] = first_nan(target)
        p["eta_measured"] = first_nan(measured)
        p["eta_reflected"] = first_nan(refl)
        p.attrs["x_rest"] = 0.0
        p.attrs["gauge_offset"] = off
        p.attrs["zero"] = D
        p.attrs["control"] = control
        f = h.create_group("force")
        f.attrs["names"] = json.dumps(["breakwater"])
        f["time"] = grid
        f["fx"] = fx[None, :]
        f["fz"] = np.zeros((1, n))
        s = h.create_group("snapshots")
        for i, ts in enumerate((12.0, 12.25)):
            if ts > t_end:
                ts = t_end * (i + 1) / 2
            npart = 400
            xs = np.r_[rng.uniform(3.6, 4.35, 360), np.full(40, 4.363)]
            zs = np.r_[rng.uniform(0.0, 0.26, 360), np.linspace(0.18, 0.56, 40)]
            kind = np.r_[np.zeros(360, np.int32), np.ones(40, np.int32)]
            grp = s.create_group(f"{i:05d}")
            grp.attrs["time"] = ts
            grp.attrs["dt"] = 1e-4
            grp["x"], grp["z"] = xs, zs
            grp["u"], grp["w"] = rng.normal(0, 0.2, npart), rng.normal(0, 0.1, npart)
            grp["rho"] = np.full(npart, 1000.0)
            grp["p"] = 1000 * 9.81 * np.maximum(D - zs, 0.0)
            grp["kind"] = kind
            grp["index"] = np.arange(npart, dtype=np.int32) + 1000
        r = h.create_group("run")
        r.attrs["status"] = status
        r.attrs["message"] = "run completed" if status == "completed" else "run went unstable at t = ..."
        r.attrs["steps"] = 123456
        r.attrs["time"] = t_end
        r.attrs["wall_time"] = 42.0
        r.attrs["dropped"] = 0
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    (d / "a").mkdir()
    (d / "b").mkdir()
    a = write_run(d / "a" / "run.h5")
    b = write_run(d / "b" / "run.h5", kr=0.8, control="none", force_base=300.0, drift_rate=0.0,
                  paddle_ratio=0.7, mean_eta=0.0)
    return a, b


def _png(p) -> bool:
    p = Path(p)
    return p.is_file() and p.stat().st_size > 1000 and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _cell(text: str, label: str, col: int = 0) -> str:
    """The col-th value cell of the table row starting with label."""
    for line in text.splitlines():
        if line.startswith(label):
            cells = re.split(r"\s{2,}", line[len(label):].strip())
            return cells[col]
    raise AssertionError(f"no row {label!r} in\n{text}")


def test_reflection_recovered(runs):
    ra = report.analyse(runs[0])
    assert ra.window == pytest.approx((T_WIN0, 19.5))
    assert ra.window_note is None
    assert ra.spectral_window == pytest.approx((T_WIN0, T_WIN0 + 10 * T))
    for s in (ra.mf, ra.gs, ra.mf_fundamental):
        assert s.Kr == pytest.approx(0.4, abs=0.02)
        assert s.H_incident == pytest.approx(H, rel=0.02)
        assert s.H_reflected == pytest.approx(0.4 * H, rel=0.05)
    assert ra.mf.Hm0_incident == pytest.approx(math.sqrt(2) * ra.mf.H_incident)
    assert ra.paddle_reflection.ratio == pytest.approx(0.42, abs=0.005)
    assert ra.paddle_reflection.amplitude_incident == pytest.approx(A)
    rb = report.analyse(runs[1])
    assert rb.mf.Kr == pytest.approx(0.8, abs=0.02)
    assert rb.gs.Kr == pytest.approx(0.8, abs=0.02)
    assert rb.paddle_reflection.ratio == pytest.approx(0.7, abs=0.005)


@pytest.mark.parametrize("kr,which", [(0.4, 0), (0.8, 1)])
def test_gauge_statistics(runs, kr, which):
    ra = report.analyse(runs[which])
    assert sorted(ra.gauges) == sorted(GAUGES)
    for x, st in ra.gauges.items():
        h = gauge_height(x, kr)
        assert st.n_waves in (9, 10)
        assert st.H_mean == pytest.approx(h, rel=0.02)
        assert st.H_1_3 == pytest.approx(h, rel=0.02)
        assert st.H_max == pytest.approx(h, rel=0.02)
        assert st.T_mean == pytest.approx(T, rel=0.01)
        assert 0 <= st.height_variation < 0.02 * h
    # heights really differ along the partial standing wave (the test could fail)
    hs = [gauge_height(x, kr) for x in GAUGES]
    assert max(hs) - min(hs) > 0.01


def test_force_peaks_exact(runs):
    for path, base in ((runs[0], 120.0), (runs[1], 300.0)):
        ra = report.analyse(path)
        fs = ra.forces["breakwater"]
        main, second = force_peaks(10, base)
        assert fs.n_waves == 10
        np.testing.assert_allclose(fs.peaks, main, rtol=1e-12)
        assert fs.mean_peak == pytest.approx(main.mean(), rel=1e-12)
        assert fs.max_peak == pytest.approx(main.max(), rel=1e-12)
        assert fs.overall_max == pytest.approx(main.max(), rel=1e-12)     # not the 500 N spike
        assert fs.n_second == 10
        assert fs.mean_second == pytest.approx(second.mean(), rel=1e-12)
        np.testing.assert_allclose(fs.t_max - fs.t_max[0], T * np.arange(10), atol=1e-9)


def test_paddle_drift_and_mean_level(runs):
    ra = report.analyse(runs[0])
    P = ra.paddle
    assert P["mean_x_minus_target"] == pytest.approx(-0.001 * 13.0, abs=2e-4)
    assert P["mean_x"] == pytest.approx(-0.013, abs=5e-4)
    assert P["drift_change"] == pytest.approx(-0.001 * 9 * T, abs=2e-4)
    stroke = RegularWave(H, T, D).stroke
    assert P["stroke_target"] == pytest.approx(stroke)
    assert P["excursion"] == pytest.approx(stroke + 0.001 * 13, rel=0.02)
    assert P["mean_eta"] == pytest.approx(0.001, abs=1e-4)
    assert report.analyse(runs[1]).paddle["mean_x"] == pytest.approx(0.0, abs=3e-4)


@pytest.fixture(scope="module")
def table_a(runs, tmp_path_factory):
    d = tmp_path_factory.mktemp("fig_a")
    return report.analyse_run(runs[0], figures=d), d


@pytest.fixture(scope="module")
def table_ab(runs, tmp_path_factory):
    d = tmp_path_factory.mktemp("fig_ab")
    return report.analyse_run(runs[0], figures=d, against=runs[1]), d


KR_ROW = "M&F Kr (x = 1.5, 1.8, 2.25 m)"
FORCE_ROW = "breakwater: mean per-wave max fx [N/m]"


def test_table(runs, table_a):
    text, _ = table_a
    assert _cell(text, KR_ROW) == f"{report.analyse(runs[0]).mf.Kr:.3f}"
    assert float(_cell(text, KR_ROW)) == pytest.approx(0.4, abs=0.02)
    assert _cell(text, KR_ROW, 1) == "0.47"                   # the paper beside
    assert float(_cell(text, "G&S Kr (x = 1.5, 1.8 m)")) == pytest.approx(0.4, abs=0.02)
    assert float(_cell(text, "paddle: a_R / (H/2)")) == pytest.approx(0.42, abs=0.005)
    assert _cell(text, "paddle: a_R / (H/2)", 1) == "0.42"
    assert float(_cell(text, "M&F H_incident = sqrt(8 m0) [m]")) == pytest.approx(H, rel=0.02)
    assert float(_cell(text, FORCE_ROW)) == pytest.approx(133.5, abs=0.05)
    assert float(_cell(text, "x = 2.0 m: H_mean [m]")) == pytest.approx(gauge_height(2.0, 0.4), abs=6e-4)
    assert _cell(text, "x = 2.0 m: height variation [m]", 1) == "0.004 abs. / 0.023 none"
    assert float(_cell(text, "mean free surface at gauge [m]")) == pytest.approx(0.001, abs=1e-4)
    assert _cell(text, "status") == "completed"
    assert "nan" not in text.lower() and "n/a" not in text


def test_figures(table_a):
    text, d = table_a
    for name in ("fig4_paddle_eta.png", "fig5_paddle_position.png", "fig6_fig7_gauges.png",
                 "fig8_wall_force.png", "fig9_snapshots_pressure.png", "fig9_snapshots_velocity.png"):
        assert _png(d / name), name
        assert str(d / name) in text
    assert "Figs. 10-11 (with/without)" in text and "skipped: no --against run" in text
    assert not (d / "fig10_gauge_with_without_absorption.png").exists()


def test_against_overlays(table_ab):
    text, d = table_ab
    assert "A: a [absorbing]" in text and "B: b [none]" in text
    assert float(_cell(text, KR_ROW, 0)) == pytest.approx(0.4, abs=0.02)
    assert float(_cell(text, KR_ROW, 1)) == pytest.approx(0.8, abs=0.02)
    assert _cell(text, KR_ROW, 2) == "0.47"
    assert float(_cell(text, FORCE_ROW, 1)) == pytest.approx(313.5, abs=0.05)
    for name in ("fig4_paddle_eta.png", "fig5_paddle_position.png", "fig6_fig7_gauges.png",
                 "fig8_wall_force.png", "fig9_snapshots_pressure.png", "fig9_snapshots_pressure_B.png",
                 "fig10_gauge_with_without_absorption.png", "fig11_force_with_without_absorption.png"):
        assert _png(d / name), name
        assert str(d / name) in text


def test_short_run_fallback_window(tmp_path):
    p = write_run(tmp_path / "run.h5", t_end=4.0, status="unstable")
    ra = report.analyse(p)
    assert ra.window == pytest.approx((4.0 - 2 * T, 4.0))
    assert "too short" in ra.window_note
    assert math.isfinite(ra.mf.Kr) and math.isfinite(ra.gs.Kr)
    assert math.isfinite(ra.paddle_reflection.ratio)
    text = report.analyse_run(p, figures=tmp_path / "f")
    assert "record too short" in text and "status unstable" in text
    assert _png(tmp_path / "f" / "fig4_paddle_eta.png")


def test_very_short_run_says_na(tmp_path):
    p = write_run(tmp_path / "run.h5", t_end=1.0)
    text = report.analyse_run(p)
    assert _cell(text, KR_ROW) == "n/a"
    assert "fewer than 2 wave periods" in text or "less than one wave period" in text
    assert "nan" not in text.lower()


def test_window_and_missing_samples(tmp_path):
    p = write_run(tmp_path / "run.h5", dry=slice(900, 905))          # gauge x = 2.0 dry for 5 samples
    ra = report.analyse(p, window=(T_WIN0, T_WIN0 + 6 * T))
    assert ra.spectral_window == pytest.approx((T_WIN0, T_WIN0 + 6 * T))
    assert ra.forces["breakwater"].n_waves == 6
    assert ra.gauges[2.0].H_mean == pytest.approx(gauge_height(2.0, 0.4), rel=0.02)
    assert any("missing samples interpolated" in n for n in ra.notes["Gauges"])
    outside = report.analyse_run(p, window=(30.0, 40.0))
    assert "outside the record" in outside


def test_cli_analyse(runs, tmp_path, capsys):
    from pysph_driver.cli import main
    assert main(["analyse", str(runs[0]), "--window", "6.5", "19.5", "--against", str(runs[1])]) == 0
    out = capsys.readouterr().out
    assert "Mansard & Funke" in out
    assert _cell(out, "analysis window [s]", 0) == "6.500-19.500"
    assert float(_cell(out, KR_ROW, 1)) == pytest.approx(0.8, abs=0.02)


def test_plot_compare(tmp_path):
    from pysph_driver.plots import plot_compare
    rows = []
    for t in np.linspace(0.0, 1.0, 6):
        ours = {"front": 0.5 + t, "column": 0.3 - 0.1 * t, "kinetic": 10 * t + 1.0, "potential": 100 - 10 * t,
                "mean_density": 1000.5, "count": 500}
        ref = {k: v * 1.01 for k, v in ours.items()}
        rel = {k: (ours[k] - ref[k]) / ref[k] for k in ours}
        rows.append({"time_ref": t, "time": t + 1e-3, "ours": ours, "sphysics": ref, "relative": rel})
    paths = plot_compare(rows, tmp_path / "cmp")
    assert [p.name for p in paths] == ["compare_front_column.png", "compare_energy.png",
                                       "compare_density.png"]
    assert all(_png(p) for p in paths)
    assert plot_compare([], tmp_path / "empty") == []
