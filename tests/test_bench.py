"""`pysph-driver bench`: the table and the JSON it writes (speed itself is measured
by the command, never asserted in a test)."""
from __future__ import annotations

import json

from conftest import run_cli


def test_bench_reports_median_and_best_of_its_repeats(tmp_path):
    out = tmp_path / "bench.json"
    res = run_cli("bench", "--case", "dam_break", "--particles", "1500", "--threads", "1",
                  "--steps", "3", "--repeats", "4", "--json", str(out), timeout=300)
    assert res.returncode == 0, res.stderr
    header, row = res.stdout.splitlines()[-2:]
    assert header.split()[:8] == ["case", "threads", "particles", "fluid", "dp", "(m)", "us/particle-step", "best"]
    (r,) = json.loads(out.read_text())
    assert r["repeats"] == 4 and r["steps"] == 3 and r["threads"] == 1
    assert 0.0 < r["us_per_particle_step_best"] <= r["us_per_particle_step"]
    cols = row.split()
    assert cols[0] == "dam_break" and int(cols[2]) == r["particles"]
    assert float(cols[6]) == round(r["us_per_particle_step_best"], 3)


def test_bench_refuses_zero_repeats(tmp_path):
    res = run_cli("bench", "--case", "dam_break", "--repeats", "0", cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr and "--repeats" in res.stderr
