"""The validation report (tools/validate.py, docs/validation.md): the fast dam-break section run
into a temporary directory against SPHysics v2.2's own output, and the committed document
against what `--report` writes from the committed records."""
from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, load_tool

DOCS = REPO / "docs"
FORBIDDEN = re.compile(r"(\bstop\s[0-9]+|\bissue\s[0-9]+|must\sshow|\bsessions?\b|\.\./shared)", re.I)
# absolute paths of a machine (home, work or temporary folders)
MACHINE_PATH = re.compile(r"(?<![\w.])/(work|home|root|tmp|mnt|Users)/")


def _validate(*args: str, timeout: float) -> subprocess.CompletedProcess:
    # threads that sleep while they wait: on a machine whose cores are busy with other runs,
    # spinning OpenMP threads make a 2-thread run many times slower (the results do not change)
    env = dict(os.environ)
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    return subprocess.run([sys.executable, str(REPO / "tools" / "validate.py"), *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture(scope="module")
def dam_break(tmp_path_factory):
    """`--only dam_break` into a temporary directory: the record and the report it writes."""
    tmp = tmp_path_factory.mktemp("validate")
    res = _validate("--only", "dam_break", "--runs", str(tmp / "runs"), "--results", str(tmp / "results.json"),
                    "--report-to", str(tmp / "validation.md"), "--threads", "2", timeout=1800)
    assert res.returncode == 0, res.stdout + res.stderr
    records = json.loads((tmp / "results.json").read_text())
    return records, (tmp / "validation.md").read_text(), tmp


def test_dam_break_against_sphysics(dam_break):
    """Surge front at 0.2, 0.4, 0.6 s and the water column at the left wall at 0.5 and 1.0 s
    within 5 % of SPHysics v2.2 (the criteria of tests/test_legacy.py), read from the record."""
    records, _, tmp = dam_break
    assert set(records) == {"dam_break"}
    r = records["dam_break"]
    assert r["tmax"] == 1.0 and len(r["times"]) == 51 and r["times"][-1] == pytest.approx(1.0, abs=1e-6)
    checks = {(c["quantity"], round(c["t"], 2)): c for c in r["checks"]}
    assert set(checks) == {("front", 0.2), ("front", 0.4), ("front", 0.6), ("column", 0.5), ("column", 1.0)}
    for key, c in checks.items():
        assert abs(c["ours"] / c["sphysics"] - 1.0) < 0.05, (key, c)
        assert c["met"]
    assert (tmp / "validation" / "figures" / "dam_break_case1.png").stat().st_size > 0


def test_dam_break_record_and_section_carry_their_provenance(dam_break):
    """The record names the commit, CPU, threads, wall time and command; the report's section
    prints the command and the commit."""
    records, report, _ = dam_break
    p = records["dam_break"]["provenance"]
    assert re.fullmatch(r"[0-9a-f]{12}(\+modified)?", p["commit"]), p
    assert re.fullmatch(r"\d{4}-\d\d-\d\d", p["date"]) and p["cpu"] and p["threads"] == "2"
    assert p["wall_s"] > 0 and p["command"].startswith("python tools/validate.py --only dam_break")
    section = report.split("## 1. Dam break", 1)[1].split("\n## ", 1)[0]
    assert "`python tools/validate.py --only dam_break`" in section
    assert f"commit {p['commit']}" in section and p["cpu"] in section


def test_accept_runs_analyses_a_completed_run_of_another_commit(dam_break, tmp_path):
    """--accept-runs takes a completed run as it is and names the commit that made it (a long
    run continued with --restart); without it the run of another code is made again."""
    import shutil

    import h5py
    _, _, tmp = dam_break
    runs = tmp_path / "runs"
    shutil.copytree(tmp / "runs" / "dam_break_case1", runs / "dam_break_case1")
    with h5py.File(runs / "dam_break_case1" / "run.h5", "r+") as fh:
        fh.attrs["code_version"] = "0123456789ab"
    res = _validate("--only", "dam_break", "--accept-runs", "--runs", str(runs), "--results",
                    str(tmp_path / "results.json"), "--report-to", str(tmp_path / "validation.md"), timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "already complete" in res.stdout
    p = json.loads((tmp_path / "results.json").read_text())["dam_break"]["provenance"]
    assert p["commit"] == "0123456789ab" and "--accept-runs" in p["command"]


def test_committed_report_is_what_the_records_give(tmp_path):
    """docs/validation.md is `--report` of docs/validation/results.json (so the document cannot
    drift from the records), under 400 lines, and says nothing of how the work was organised."""
    out = tmp_path / "validation.md"
    res = _validate("--report", "--report-to", str(out), timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    committed = (DOCS / "validation.md").read_text()
    assert out.read_text() == committed, ("docs/validation.md is out of date: run "
                                          "python tools/validate.py --report")
    assert len(committed.splitlines()) < 400
    hits = [m.group(0) for m in FORBIDDEN.finditer(committed)]
    assert not hits, hits
    assert not MACHINE_PATH.search(committed)


def test_every_record_has_provenance_and_a_command_the_cli_takes():
    """Each record of results.json carries its provenance, and its command parses with
    tools/validate.py's options and names the record's section."""
    validate = load_tool("validate")
    results = json.loads((DOCS / "validation" / "results.json").read_text())
    for key, rec in results.items():
        p = rec.get("provenance")
        assert p and {"commit", "date", "cpu", "threads", "wall_s", "command"} <= set(p), key
        argv = shlex.split(p["command"])
        assert argv[:2] == ["python", "tools/validate.py"], key
        args = validate.parser().parse_args(argv[2:])
        assert args.only == p["section"], key


def test_validation_files_say_nothing_of_how_the_work_was_organised():
    """The validation's own files: no organisational words and no paths of a machine."""
    files = [DOCS / "validation.md", *(DOCS / "validation").glob("*.md"), *(DOCS / "validation").glob("*.txt"),
             *(DOCS / "validation" / "cases").glob("*.toml"), DOCS / "validation" / "results.json",
             *(REPO / "tools").glob("*.py")]
    for f in files:
        text = f.read_text()
        assert not FORBIDDEN.search(text), (f.name, FORBIDDEN.search(text).group(0))
        if f.suffix != ".py":
            assert not MACHINE_PATH.search(text), f.name


def test_a_breakwater_record_of_one_run_reads_n_a_for_the_other():
    """A paper-resolution run takes hours, so its record may hold the run with absorption
    only (`--bw-controls absorbing`): the section shows n/a for the other, lists the
    criteria it cannot judge as not run yet (never as met or missed), keeps the figures of
    the finest complete pair, and compares the resolutions on what both have."""
    import copy
    import math
    vr = load_tool("validation_report")
    res = json.loads((DOCS / "validation" / "results.json").read_text())
    full = res["breakwater_dp0.01"]
    part = copy.deepcopy(full)
    part["dp"], part["controls"] = 0.00397, ["absorbing"]
    part["none"] = dict.fromkeys(part["none"], math.nan)
    part["absorbing"]["Kr_MF"] = full["absorbing"]["Kr_MF"] * 1.02      # 2 % from the coarser
    sec = vr._sec_breakwater({"breakwater_dp0.01": full, "breakwater_dp0.00397": part})
    text = "\n".join(sec.lines)
    row = next(line for line in sec.lines if line.startswith("| reflection coefficient, Mansard & Funke"))
    assert row.endswith(f"| {full['absorbing']['Kr_MF']:.3f} / {full['none']['Kr_MF']:.3f} | "
                        f"{part['absorbing']['Kr_MF']:.3f} / n/a |")
    assert "--dp 0.00397 --tmax 40 --bw-controls absorbing`" in text
    assert "only the run with absorption is made so far" in text
    assert "not run yet - force without within 15 % of 320 N/m; height variation without at least 0.015 m" in text
    assert "Figures (numbered as the paper's, from dp = 0.01 m)" in text
    assert "Kr with +2.0 %" in text and "mean force peak without n/a (not run)" in text
    rows = {r[1]: r for r in sec.summary}
    force = next(r for k, r in rows.items() if k.startswith("dp = 0.00397 m: wall force"))
    assert force[2] == f"{vr.force_peak(part['absorbing']):.0f} / n/a N/m"
    assert force[4] is None                     # met with absorption, the other not run: not judged


def test_the_committed_breakwater_records_give_the_committed_numbers(tmp_path):
    """The Breakwater section's numbers come from the probe records committed in
    docs/validation/data (runs of hours, made from one commit outside the work tree):
    `tools/breakwater_ladder.py record` analyses them again into an empty results file and
    gets every number of docs/validation/results.json, with the same provenance (commit, CPU,
    threads, wall time, command)."""
    import math
    res = subprocess.run([sys.executable, str(REPO / "tools" / "breakwater_ladder.py"), "record",
                          "--results", str(tmp_path / "results.json"), "--report-to", str(tmp_path / "validation.md")],
                         cwd=REPO, capture_output=True, text=True, timeout=600,
                         env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert res.returncode == 0, res.stdout + res.stderr
    made = json.loads((tmp_path / "results.json").read_text())
    committed = json.loads((DOCS / "validation" / "results.json").read_text())
    keys = [k for k in made if k.startswith("breakwater_dp")]
    assert {"breakwater_dp0.01", "breakwater_dp0.00397"} <= set(keys)
    for key in keys:
        a, b = made[key], committed[key]
        # the date is the run file's time stamp, a clone's own: the rest is the runs'
        same_provenance = {k: v for k, v in a["provenance"].items() if k != "date"}
        assert same_provenance == {k: v for k, v in b["provenance"].items() if k != "date"}, key
        assert a.get("controls") == b.get("controls"), key
        for control in ("absorbing", "none"):
            for name, value in b[control].items():
                got = a[control][name]
                same = got == value or (math.isnan(got) and math.isnan(value)) or got == pytest.approx(value, rel=1e-9)
                assert same, (key, control, name, got, value)


def test_the_still_water_wall_force_convergence_reads_its_order_and_limit():
    """A deficit 1 - F/F_h = C dp exactly gives order 1, the hydrostatic force at dp -> 0
    and the dp of a 2 % deficit; a deficit that does not fall gives no claim."""
    vr = load_tool("validation_report")
    still = [(0.01, 1 - 20 * 0.01), (0.0057, 1 - 20 * 0.0057), (0.00397, 1 - 20 * 0.00397)]
    text = vr.still_force_order(still)
    assert "dp^1.00" in text and "reads 1.000 of hydrostatic" in text
    assert "2 % at dp = 1.0 mm" in text and "is 4.0 times" in text
    assert vr.still_force_order([(0.01, 0.9), (0.005, 0.85)]) == ""
    assert vr.still_force_order([(0.01, 0.9)]) == ""


def test_the_recommended_section_compares_with_the_paper_resolution_runs():
    """Where the paper-resolution pair exists, the recommended set-up's record is compared with
    it quantity by quantity (within 5 %), and the section says which target it reached: the
    paper's tolerances, those runs, or neither. A record 4 % off every number of the reference
    reaches the runs; one 6 % off on a single number does not; with the reference's plain
    piston not run, no comparison is drawn."""
    import copy
    import math
    vr = load_tool("validation_report")
    res = json.loads((DOCS / "validation" / "results.json").read_text())
    ref = copy.deepcopy(res["breakwater_dp0.01"])
    ref["dp"] = 0.00397
    rec = copy.deepcopy(res["breakwater_recommended_dp0.01"])
    for control in ("absorbing", "none"):
        for key in ("Kr_MF", "force_mean_peak", "force_mean_peak_steps", "height_variation_2m", "H_incident"):
            v = ref[control].get(key)
            rec[control][key] = None if v is None else 1.04 * v
    rec["criteria"] = dict.fromkeys(rec["criteria"], False)
    sec = vr._sec_breakwater_recommended({"breakwater_dp0.00397": ref, "breakwater_recommended_dp0.01": rec})
    text = "\n".join(sec.lines)
    assert "Reached: within 5 % of the paper-resolution runs." in text
    assert text.count("| +4.0 % | yes |") == 7
    assert sec.summary[0][4] is True
    rec["none"]["H_incident"] = 1.06 * ref["none"]["H_incident"]
    sec = vr._sec_breakwater_recommended({"breakwater_dp0.00397": ref, "breakwater_recommended_dp0.01": rec})
    text = "\n".join(sec.lines)
    assert "| +6.0 % | **no** |" in text and "Reached: neither" in text and sec.summary[0][4] is False
    ref["none"] = dict.fromkeys(ref["none"], math.nan)
    sec = vr._sec_breakwater_recommended({"breakwater_dp0.00397": ref, "breakwater_recommended_dp0.01": rec})
    assert "Against this flume" not in "\n".join(sec.lines)


def test_the_recommended_section_names_a_record_of_another_set_up():
    """A record of cases/breakwater_recommended.toml made with another set-up than the case has
    now says so, naming what changed; one made with the case as it stands says nothing."""
    import copy
    vr = load_tool("validation_report")
    fd = load_tool("flume_designs")
    from pysph_driver.case import load_case, to_dict
    res = json.loads((DOCS / "validation" / "results.json").read_text())
    rec = copy.deepcopy(res["breakwater_recommended_dp0.01"])
    now = fd.breakwater_configuration(to_dict(load_case(REPO / "cases" / "breakwater_recommended.toml")))
    rec["configuration"] = dict(now)
    text = "\n".join(vr._sec_breakwater_recommended({"breakwater_recommended_dp0.01": rec}).lines)
    assert "earlier set-up" not in text
    rec["configuration"]["wall_layers"] = now["wall_layers"] - 1
    text = "\n".join(vr._sec_breakwater_recommended({"breakwater_recommended_dp0.01": rec}).lines)
    assert f"an earlier set-up of the case: wall_layers {now['wall_layers'] - 1} (now {now['wall_layers']})" in text
    del rec["configuration"]
    text = "\n".join(vr._sec_breakwater_recommended({"breakwater_recommended_dp0.01": rec}).lines)
    assert "the record does not name it" in text


@pytest.mark.parametrize("section, case", [("breakwater", "breakwater.toml"),
                                           ("breakwater_recommended", "breakwater_recommended.toml")])
def test_bw_controls_choose_the_runs_of_both_breakwater_sections(tmp_path, monkeypatch, section, case):
    """`--bw-controls none` makes the plain piston's run only, in the paper's section and in
    the recommended one alike (two of them can then run side by side, each into its own
    directory)."""
    from conftest import load_tool
    validate = load_tool("validate")
    made = []

    def fake_run(case_file, out, args, threads, ok=(0,)):
        made.append((Path(case_file).name, out.name, args))
        raise SystemExit(0)            # the run's command is all this test looks at
    monkeypatch.setattr(validate.validation_runs, "_run", fake_run)
    with pytest.raises(SystemExit):
        validate.main(["--only", section, "--dp", "0.01", "--tmax", "40", "--bw-controls", "none",
                       "--runs", str(tmp_path / "runs"), "--results", str(tmp_path / "r.json"),
                       "--report-to", str(tmp_path / "r.md"), "--threads", "1"])
    assert made and made[0][0] == case and "_none_" in made[0][1], made
    assert "paddle.control=none" in made[0][2]
