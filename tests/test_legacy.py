"""SPHysics compatibility: decks run as written, the Case1 dam break against SPHysics v2.2's
own output (surge front and water height at the left wall), SPHysics-format output files
read back, and the convert command (a deck as a TOML case with the same particles)."""
from __future__ import annotations

import csv
import random

import numpy as np
import pytest
from conftest import SPHYSICS_CASE1, SPHYSICS_DECKS, run_cli

from pysph_driver.case import load_case
from pysph_driver.deck import read_deck, read_deck_text
from pysph_driver.errors import InputError
from pysph_driver.geometry import build_particles
from pysph_driver.legacy import deck_to_case
from pysph_driver.output import RunFile, read_part_file

REF = SPHYSICS_CASE1
DECKS = SPHYSICS_DECKS


@pytest.fixture(scope="module")
def case1_run(tmp_path_factory):
    """The Case1 deck as written (tmax cut to 1 s), with SPHysics-format output."""
    out = tmp_path_factory.mktemp("case1") / "run"
    res = run_cli("run", str(DECKS / "Case1" / "Case1.txt"), "--out", str(out), "--tmax", "1.0",
                  "--legacy-output", "--quiet", timeout=1200)
    assert res.returncode == 0, res.stderr
    return out


def _reference():
    rows = list(csv.DictReader(open(REF / "front_and_column.csv")))
    t = np.array([float(r["time_s"]) for r in rows])
    return t, np.array([float(r["front_x_m"]) for r in rows]), \
        np.array([float(r["column_height_at_left_wall_m"]) for r in rows])


def test_dam_break_front_and_column_against_sphysics(case1_run):
    """Surge front at 0.2, 0.4, 0.6 s and water height at the left wall at 0.5, 1.0 s within
    5 % of SPHysics v2.2."""
    t_ref, front_ref, col_ref = _reference()
    with RunFile(case1_run) as rf:
        times = rf.snapshot_times()
        for t_want, which in ((0.2, 0), (0.4, 0), (0.6, 0), (0.5, 1), (1.0, 1)):
            k = int(np.argmin(np.abs(t_ref - t_want)))
            snap = rf.snapshot(int(np.argmin(np.abs(times - t_ref[k]))))
            f = snap["kind"] == 0
            x, z = snap["x"][f], snap["z"][f]
            ours = x.max() if which == 0 else z[x < 0.1].max()
            ref = (front_ref if which == 0 else col_ref)[k]
            assert abs(ours - ref) / ref < 0.05, (t_want, ours, ref)


def test_mixed_precision_dam_break_against_sphysics_and_double(case1_run, tmp_path):
    """physics.precision = "mixed" (single-precision pair loop): the same 5 % criteria
    against SPHysics v2.2, and the surge front and column within 1 % of the double-precision
    run at each time."""
    out = tmp_path / "mixed"
    res = run_cli("run", str(DECKS / "Case1" / "Case1.txt"), "--out", str(out), "--tmax", "1.0",
                  "--set", "physics.precision=mixed", "--quiet", timeout=1200)
    assert res.returncode == 0, res.stderr
    t_ref, front_ref, col_ref = _reference()
    with RunFile(case1_run) as rd, RunFile(out) as rm:
        assert rm.case().physics.precision == "mixed"
        times = rm.snapshot_times()
        for t_want, which in ((0.2, 0), (0.4, 0), (0.6, 0), (0.5, 1), (1.0, 1)):
            k = int(np.argmin(np.abs(t_ref - t_want)))
            vals = []
            for rf in (rm, rd):
                snap = rf.snapshot(int(np.argmin(np.abs(rf.snapshot_times() - t_ref[k]))))
                f = snap["kind"] == 0
                x, z = snap["x"][f], snap["z"][f]
                vals.append(x.max() if which == 0 else z[x < 0.1].max())
            ref = (front_ref if which == 0 else col_ref)[k]
            assert abs(vals[0] - ref) / ref < 0.05, (t_want, vals[0], ref)
            assert abs(vals[0] - vals[1]) / vals[1] < 0.01, (t_want, vals)
        assert times.size > 5


def test_compare_command_against_sphysics_output(case1_run):
    """`pysph-driver compare`: front and left-wall height within 5 % at every reference
    time up to 1.0 s (PART_0025 and PART_0050: t = 0.50, 1.00 s)."""
    res = run_cli("compare", str(case1_run), str(REF))
    assert res.returncode == 0, res.stderr
    rows = [l.split() for l in res.stdout.splitlines()[1:] if l.strip()]
    checked = 0
    for r in rows:
        t_ref = float(r[0])
        assert t_ref < 1.01                     # the run stops at 1 s: no later rows
        front_rel = float(r[4].rstrip("%"))
        col_rel = float(r[7].rstrip("%"))
        assert abs(front_rel) < 5.0 and abs(col_rel) < 5.0, r
        checked += 1
    assert checked == 2


def test_part_files_round_trip(case1_run):
    """Our PART files follow the documented format (7 columns E16.8, boundary particles
    first) and read back equal to the snapshots."""
    parts = sorted(case1_run.glob("PART_*"))
    assert len(parts) >= 10 and (case1_run / "IPART").exists() and (case1_run / "EPART").exists()
    line = parts[0].read_text().splitlines()[0]
    assert len(line) == 7 * 16 and line[2:4] == "0." and "E" in line[11:16]
    with RunFile(case1_run) as rf:
        snap = rf.snapshot(3)
    arr = read_part_file(case1_run / "PART_0003")
    kind = snap["kind"]
    order = np.concatenate([np.flatnonzero(kind != 0), np.flatnonzero(kind == 0)])
    assert arr.shape == (kind.size, 7)
    for col, name in enumerate(("x", "z", "u", "w", "rho", "p")):
        assert np.allclose(arr[:, col], snap[name][order], rtol=1e-7, atol=1e-12 + 1e-7 * np.abs(snap[name]).max())
    dt_lines = (case1_run / "DT").read_text().splitlines()
    assert dt_lines[0].split() == ["time", "dt1", "dt2", "dt_new"] and len(dt_lines) >= len(parts)
    # SPHysics' own file reads with the same reader
    ref = read_part_file(REF / "PART_0025.gz")
    assert ref.shape == (5123, 7)


@pytest.mark.parametrize("deck", ["Case1", "Case2", "Case3", "Case4", "Case7"])
def test_convert_gives_the_same_particles(tmp_path, deck):
    """`pysph-driver convert DECK --to case.toml`: the TOML builds the same geometry (or the
    deck's unsupported option is refused with its line)."""
    path = DECKS / deck / f"{deck}.txt"
    out = tmp_path / "case.toml"
    res = run_cli("convert", str(path), "--to", str(out))
    if deck in ("Case4", "Case7"):
        assert res.returncode == 2 and "line " in res.stderr and "not supported" in res.stderr
        assert ("wedge" in res.stderr) if deck == "Case4" else ("Riemann" in res.stderr)
        return
    assert res.returncode == 0, res.stderr
    a = build_particles(deck_to_case(read_deck(path)))
    b = build_particles(load_case(out))
    assert a.n == b.n and a.n_fluid == b.n_fluid
    for name in ("x", "z", "rho", "mass", "kind"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("deck", ["Case2", "Case3"])
def test_decks_run_as_written(tmp_path, deck):
    """0.04 s of flume time, a few hundred steps (Case1 runs in the fixture above)."""
    res = run_cli("run", str(DECKS / deck / f"{deck}.txt"), "--out", str(tmp_path / "r"),
                  "--tmax", "0.04", "--quiet", timeout=900)
    assert res.returncode == 0, res.stderr
    with RunFile(tmp_path / "r") as rf:
        assert rf.run_info()["status"] == "completed"
        assert abs(rf.run_info()["time"] - 0.04) < 1e-9


def test_fuzzed_decks_never_crash_the_geometry():
    """Decks that survive the reader must build or be refused with an InputError."""
    lines = (DECKS / "Case1" / "Case1.txt").read_text().splitlines()
    rng = random.Random(11)
    built = 0
    for _ in range(120):
        ls = list(lines)
        i = rng.randrange(15, 31)
        ls[i] = rng.choice(["0.5,0.5", "-1", "0.031,0.03", "4.0,0.1", "1", "0", "2", "9.9,9.9", "0.0002,0.0002"]) + " x"
        try:
            case = deck_to_case(read_deck_text("\n".join(ls), "fuzz.txt"))
            build_particles(case)
            built += 1
        except InputError as exc:
            assert "\n" not in str(exc) and "fuzz.txt" in str(exc)
    assert built > 5
