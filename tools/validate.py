"""`make validate`: the validation runs and the reference document docs/validation.md.

Sections (`--only NAME`; without it: dam_break, generation, breakwater, second_order, overtopping):

- dam_break: SPHysics v2.2's Case1 deck (cases/sphysics/Case1/Case1.txt) to t = 1 s, the surge
  front and the water column at the left wall at each output time against SPHysics's own output
  (tests/data/sphysics/case1/front_and_column.csv).  About 20-30 s on 2 threads of an AMD
  EPYC (family 25 model 1).
- generation: a long flat flume at dp = H/10, mean height of waves 3-6 at x = 2 m and their
  period against the target.
- breakwater: the case of Didier & Neves (2012) for 40 s, with and without absorption:
  reflection coefficient, wave-height variation at x = 2 m, wall force, paddle drift, beside
  the paper's values; the paper's figures.
- second_order: the free second harmonic along a flat flume with a first-order and with a
  second-order piston (Madsen 1971), bound and free parts separated along a gauge array, for
  two waves of the same Ursell number.
- overtopping: the low-crested caisson (cases/overtopping.toml): the volume the crest gauge
  counts per event against the fluid found behind it, the mean discharge beside EurOtop.
- irregular, irregular_absorption, still_water: a JONSWAP sea in a wall flume: the incident
  spectrum against the target, and the absorbing paddle's reflection of the waves the wall
  sends back (on demand only: long).
- density: Shepard filter everywhere, near the structure only, and delta-SPH on the
  breakwater case (on demand only).
- propagation: the 12 m flat flume of cases/flat_flume.toml with the paper's set-up and with
  the recommended one (cases/breakwater_recommended.toml's physics): the height of the
  fundamental every 0.5 m against its value at 0.5 m, and the generated height against
  Biesel's (tools/flat_flume.py; on demand only).
- breakwater_at_rest: still water in the breakwater flume for 10 s with both set-ups: particle
  speeds, the free surface, fluid inside solids and the wall force against hydrostatic
  (tools/still_water.py; on demand only).

Every record in docs/validation/results.json carries its provenance (commit, date, CPU model,
threads, wall time, command).  `--report` rewrites docs/validation.md from results.json
without running anything.  Runs go to docs/validation/runs/ (`--runs`; not committed); each
run is skipped when its run.h5 is already complete, so an interrupted validation resumes.

usage: python tools/validate.py [--only SECTION] [--report] [--runs DIR] [--results FILE]
       [--report-to FILE] [--threads N] [section options: see --help]
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
# where runs, records, the report and its figures go (main() sets them from --runs,
# --results and --report-to; the figures and the breakwater table sit beside the report)
RUNS = DOCS / "validation" / "runs"
RESULTS = DOCS / "validation" / "results.json"
REPORT = DOCS / "validation.md"
FIGS = DOCS / "validation" / "figures"
sys.path.insert(0, str(REPO / "tools"))
from flume_designs import (  # noqa: E402
    IRR_ARRAY,
    IRR_FIRST_ORDER,
    IRR_HS,
    IRR_LENGTH,
    IRR_RAMP,
    IRR_REPEAT,
    IRR_SEP,
    IRR_TP,
    D,
    H,
    T,
    group_velocity,
    irregular_windows,
    wall_flume_wave,
)

GEN_LENGTH, GEN_T_END = 8.0, 10.5
# Second order: two regular waves inside Madsen's range (Ursell number < 8 pi^2 / 3), with
# gauges over a good part of the beat length 2 pi / (k_2 - 2 k) and a window after the free
# second harmonic (group velocity of T/2) has passed the last gauge, ramp included, and
# before the front reflected at the flume's end wall is back there.
# - "steep": the breakwater wave, H/d = 0.38, H/L = 0.053, Ur = 18.7; beat length 2.13 m;
#   free wave past x = 2.4 m by 6.5 s, reflection back at 9.1 s (6.5 m flume).
# - "mild": the same Ursell number and about the same free wave at half the steepness,
#   H/d = 0.23, H/L = 0.026 (kd = 0.70): beat length 4.38 m, gauges over half of it; free
#   wave (0.71 m/s) past x = 2.6 m by 6 s, reflection (1.31 m/s) back after 9.4 s (7.5 m flume).
@dataclass(frozen=True)
class SecondOrderCase:
    name: str
    height: float
    period: float
    length: float
    t_end: float
    window: tuple
    gauges: tuple

    @property
    def key_prefix(self) -> str:          # results.json keys and figure names
        return "second_order" if self.name == "steep" else f"second_order_{self.name}"


SO_CASES = {
    "steep": SecondOrderCase("steep", H, T, 6.5, 9.2, (6.5, 6.5 + 2 * T),
                             tuple(round(0.4 + 0.1 * i, 2) for i in range(21))),     # 0.4 ... 2.4 m
    "mild": SecondOrderCase("mild", 0.062, 1.6, 7.5, 9.4, (6.0, 9.2),
                            tuple(round(0.4 + 0.1 * i, 2) for i in range(23))),      # 0.4 ... 2.6 m
}


RECOMMENDED_CASE = REPO / "cases" / "breakwater_recommended.toml"
PAPER_CASE = REPO / "cases" / "breakwater.toml"


def _complete(run_dir: Path) -> bool:
    """Whether run_dir holds a completed run made by the current code (a run of another
    code version is made again, so that a section never mixes two)."""
    import h5py
    p = run_dir / "run.h5"
    if not p.exists():
        return False
    try:
        with h5py.File(p, "r") as fh:
            if fh["run"].attrs.get("status") != "completed":
                return False
            made = str(fh.attrs.get("code_version", ""))
    except (OSError, KeyError):
        return False
    commit = made.split("+")[0]
    return bool(commit) and "+" not in made and _code_unchanged(commit) is True


# the run directories of the section being made, for its provenance record
_SECTION_RUNS: list[Path] = []


def _provenance(section: str) -> dict:
    """Where the section's record comes from, read from its runs' run.h5: the commit (all
    runs of a record must share it), the date the last run ended, the CPU model, the
    thread count and the summed wall time; and the command that made it."""
    import datetime

    import h5py
    commits, cpus, threads, wall, ended = set(), set(), set(), 0.0, 0.0
    for out in dict.fromkeys(_SECTION_RUNS):
        with h5py.File(out / "run.h5", "r") as fh:
            commits.add(str(fh.attrs.get("code_version", "not recorded")))
            cpus.add(str(fh.attrs.get("cpu", "not recorded")))
            r = fh["run"].attrs
            threads.add(int(r.get("threads", 0)))
            wall += float(r.get("wall_time", math.nan))
        ended = max(ended, (out / "run.h5").stat().st_mtime)
    _SECTION_RUNS.clear()
    return {"section": section, "commit": ", ".join(sorted(commits)),
            "date": datetime.datetime.fromtimestamp(ended, datetime.timezone.utc).strftime("%Y-%m-%d"),
            "cpu": ", ".join(sorted(cpus)), "threads": ", ".join(str(n) for n in sorted(threads)),
            "wall_s": wall, "command": " ".join(["python tools/validate.py", *_physics_args(sys.argv[1:])])}


def _physics_args(argv: list[str]) -> list[str]:
    """The command's arguments without the locations of its files (--runs, --results,
    --report-to), which do not change a record."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a in ("--runs", "--results", "--report-to"):
            skip = True
        elif not a.startswith(("--runs=", "--results=", "--report-to=")):
            out.append(a)
    return out


def _run(case: Path | str, out: Path, args: list[str], threads: int) -> float:
    _SECTION_RUNS.append(out)
    if _complete(out):
        print(f"  {out.name}: already complete")
        import h5py
        with h5py.File(out / "run.h5", "r") as fh:
            return float(fh["run"].attrs.get("wall_time", math.nan))
    t0 = time.time()
    cmd = [sys.executable, "-m", "pysph_driver", "run", str(case), "--out", str(out), "--overwrite",
           "--quiet", "--threads", str(threads), *args]
    print("  $", " ".join(cmd[2:]), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO)
    return time.time() - t0


DAM_BREAK_DECK = REPO / "cases" / "sphysics" / "Case1" / "Case1.txt"
DAM_BREAK_REF = REPO / "tests" / "data" / "sphysics" / "case1" / "front_and_column.csv"
DAM_BREAK_TMAX = 1.0
# the comparison of tests/test_legacy.py: surge front at 0.2, 0.4, 0.6 s (it reaches the right
# wall at about 0.75 s), water column at the left wall at 0.5 and 1.0 s, each within 5 %
DAM_BREAK_CHECKS = (("front", 0.2), ("front", 0.4), ("front", 0.6), ("column", 0.5), ("column", 1.0))
DAM_BREAK_TOLERANCE = 0.05


def dam_break(threads: int, tmax: float = DAM_BREAK_TMAX) -> dict:
    """SPHysics v2.2's Case1 deck as written, to tmax: the surge front (largest x of the fluid)
    and the water column at the left wall (largest z of the fluid with x < 0.1 m) at each output
    time, against the same quantities of SPHysics's own run of the deck."""
    import csv

    from pysph_driver.legacy import front_and_column
    from pysph_driver.output import RunFile
    out = RUNS / "dam_break_case1"
    wall = _run(DAM_BREAK_DECK, out, ["--tmax", f"{tmax:g}"], threads)
    rows = list(csv.DictReader(DAM_BREAK_REF.open()))
    t_ref = np.array([float(r["time_s"]) for r in rows])
    ref = {"front": np.array([float(r["front_x_m"]) for r in rows]),
           "column": np.array([float(r["column_height_at_left_wall_m"]) for r in rows])}
    times, ours, theirs = [], {"front": [], "column": []}, {"front": [], "column": []}
    with RunFile(out) as rf:
        info = rf.run_info()
        snap_times = rf.snapshot_times()
        for i, t in enumerate(snap_times):
            k = int(np.argmin(np.abs(t_ref - t)))
            if abs(t_ref[k] - t) > 1e-3:        # an output SPHysics did not write
                continue
            snap = rf.snapshot(i)
            f = snap["kind"] == 0
            front, column = front_and_column(snap["x"][f], snap["z"][f])
            times.append(float(t))
            for name, v in (("front", front), ("column", column)):
                ours[name].append(v)
                theirs[name].append(float(ref[name][k]))
        n_fluid = int(np.count_nonzero(rf.snapshot(0)["kind"] == 0))
        dp = float(rf.case().particles.dp)
    rel = {n: [a / b - 1.0 for a, b in zip(ours[n], theirs[n])] for n in ours}
    checks = []
    for name, t_want in DAM_BREAK_CHECKS:
        if t_want > tmax + 1e-9:
            continue
        j = int(np.argmin(np.abs(np.asarray(times) - t_want)))
        checks.append({"quantity": name, "t": times[j], "ours": ours[name][j], "sphysics": theirs[name][j],
                       "relative": rel[name][j], "met": abs(rel[name][j]) < DAM_BREAK_TOLERANCE})
    rec = {"deck": str(DAM_BREAK_DECK.relative_to(REPO)), "reference": str(DAM_BREAK_REF.relative_to(REPO)),
           "tmax": tmax, "dp": dp, "n_fluid": n_fluid, "steps": int(info.get("steps", 0)), "times": times,
           "front": ours["front"], "front_sphysics": theirs["front"],
           "column": ours["column"], "column_sphysics": theirs["column"],
           "checks": checks, "tolerance": DAM_BREAK_TOLERANCE,
           "max_relative_front": float(np.max(np.abs(rel["front"]))),
           "max_relative_column": float(np.max(np.abs(rel["column"]))), "wall_s": wall}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    for a, name, label in ((ax[0], "front", "surge front x (m)"), (ax[1], "column", "water column at the left wall (m)")):
        keep = t_ref <= tmax + 0.01
        a.plot(t_ref[keep], ref[name][keep], "k-", lw=1.2, label="SPHysics v2.2")
        a.plot(times, ours[name], "o", ms=3, color="C0", label="pysph_driver")
        a.set_xlabel("t (s)")
        a.set_ylabel(label)
        a.legend(fontsize=8)
    fig.suptitle(f"SPHysics Case1 dam break, dp = {dp:g} m", fontsize=10)
    fig.tight_layout()
    FIGS.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGS / "dam_break_case1.png", dpi=110)
    plt.close(fig)
    return rec


def generation(dp: float, threads: int) -> dict:
    from pysph_driver.output import RunFile
    sys.path.insert(0, str(REPO / "tests"))
    from test_flume_waves import flat_flume, waves_3_to_6  # the same flume and count as the coarse test
    case = RUNS / "generation.toml"
    case.parent.mkdir(parents=True, exist_ok=True)
    # the paddle runs as in the flume's cases, absorbing: with nothing reflected its
    # correction U_R = (eta_target - eta_measured) sqrt(g/d) makes up for the wave the
    # piston fails to make (the fluid lags the moving wall by a part of dp).  8 m flume:
    # the front reflected at its end wall is back at x = 2 m after 11.5 s.
    case.write_text(flat_flume(GEN_LENGTH, dp, "absorbing", GEN_T_END))
    out = RUNS / f"generation_absorbing_dp{dp:g}"
    wall = _run(case, out, [], threads)
    with RunFile(out) as rf:
        t, x, eta = rf.gauges()
    heights, periods = waves_3_to_6(eta[0], t)
    H_mean, T_mean = float(heights.mean()), float(periods.mean())
    return {"dp": dp, "H_mean": H_mean, "T_mean": T_mean, "n_waves": len(heights),
            "heights": [float(v) for v in heights], "periods": [float(v) for v in periods],
            "wall_s": wall, "H_error": H_mean / H - 1.0, "T_error": T_mean / T - 1.0,
            "control": "absorbing", "length": GEN_LENGTH, "t_end": GEN_T_END}


def breakwater(dp: float, tmax: float, threads: int, case: Path = PAPER_CASE, prefix: str = "breakwater",
               figures: bool = True) -> dict:
    """The breakwater case with and without absorption; the paper's figures and the full
    table for the paper's case (figures), the numbers only otherwise."""
    from pysph_driver import report
    out_a = RUNS / f"{prefix}_absorbing_dp{dp:g}"
    out_b = RUNS / f"{prefix}_none_dp{dp:g}"
    common = ["--dp", str(dp), "--tmax", str(tmax)]
    wall_a = _run(case, out_a, common + ["--set", "paddle.control=absorbing"], threads)
    wall_b = _run(case, out_b, common + ["--set", "paddle.control=none"], threads)
    window = (15.0, tmax) if tmax > 20 else None
    text = ""
    if figures:
        text = report.analyse_run(out_a / "run.h5", window=window, figures=FIGS, against=out_b / "run.h5")
        # the table names runs and figures relative to the repository (runs/ may be a link elsewhere)
        for runs in {RUNS.resolve(), RUNS.absolute()}:
            text = text.replace(f"{runs}/", "docs/validation/runs/")
        text = text.replace(f"{REPO}/", "")
    ra = report.analyse(out_a / "run.h5", window=window)
    rb = report.analyse(out_b / "run.h5", window=window)

    def smoothed_force_peak(run_dir: Path, r) -> float:
        """The mean per-wave peak of the wall force after a centred 0.1 s running mean: the
        quasi-static force of the standing wave without the impacts, which last 10-30 ms
        and whose sampled peaks depend on the probe interval."""
        import h5py

        from pysph_driver import analysis as an
        with h5py.File(run_dir / "run.h5", "r") as fh:
            if "force" not in fh:
                return math.nan
            t, fx = fh["force/time"][()], fh["force/fx"][0]
        dt = float(np.median(np.diff(t)))
        y = report.running_mean(fx, max(1, round(0.1 / dt)))
        win = r.window if r.window is not None else (float(t[0]), float(t[-1]))
        keep = np.isfinite(y) & (t >= win[0]) & (t <= win[1])
        if keep.sum() < 2:
            return math.nan
        pk = an.per_wave_peaks(y[keep], dt, T, t0=float(t[keep][0]), window=(float(t[keep][0]), win[1]))
        return float(pk.max.mean()) if pk.max.size else math.nan

    def numbers(r, run_dir):
        g = r.gauges.get(2.0)
        f = next(iter(r.forces.values()), None)
        return {"Kr_MF": getattr(r.mf, "Kr", math.nan),
                "Kr_paddle": getattr(r.paddle_reflection, "ratio", math.nan) if r.paddle_reflection else math.nan,
                "H_incident": getattr(r.mf, "H_incident", math.nan),
                "height_variation_2m": getattr(g, "height_variation", math.nan) if g else math.nan,
                # the same over whole waves only: where the second harmonic dips a crest below
                # the mean level, the zero down-crossing splits one wave into two of about T/2
                "height_variation_2m_whole": _whole_wave_variation(g),
                "split_waves_2m": int(np.count_nonzero(g.periods < 0.75 * T)) if g else 0,
                "H_mean_2m": getattr(g, "H_mean", math.nan) if g else math.nan,
                "force_mean_peak": getattr(f, "mean_peak", math.nan) if f else math.nan,
                "force_max": getattr(f, "overall_max", math.nan) if f else math.nan,
                # the per-wave peaks over every step (the record's step maxima; NaN in runs
                # recorded before them)
                "force_mean_peak_steps": getattr(f, "mean_step_peak", math.nan) if f else math.nan,
                "force_max_steps": getattr(f, "step_max", math.nan) if f else math.nan,
                "force_mean_peak_smoothed": smoothed_force_peak(run_dir, r),
                "paddle_mean_x": r.paddle.get("mean_x", math.nan),
                "paddle_drift": r.paddle.get("drift_change", math.nan),
                "mean_eta_paddle": r.paddle.get("mean_eta", math.nan)}
    out = {"dp": dp, "tmax": tmax, "window": window, "absorbing": numbers(ra, out_a), "none": numbers(rb, out_b),
           "wall_s": [wall_a, wall_b]}
    if figures:
        out["table"] = text
    out["case"] = str(Path(case).relative_to(REPO)) if Path(case).is_relative_to(REPO) else str(case)
    out["criteria"] = breakwater_criteria(out)
    return out


# the paper's results as the tolerances the coarse flume is held to (Didier & Neves 2012)
BW_KR, BW_KR_TOL = 0.47, 0.05
BW_FORCE, BW_FORCE_TOL = (130.0, 320.0), 0.15
BW_VARIATION_WITH, BW_VARIATION_WITHOUT = 0.006, 0.015


BW_PADDLE, BW_PADDLE_TOL = 0.42, 0.05     # the paddle's own reading a_R / (H/2)
BW_DRIFT = 0.005                          # m: the absorbing paddle's mean position
BW_CONVERGED = 0.05                       # relative change between the two finest dp


def force_peak(numbers: dict) -> float:
    """The wall force's mean per-wave peak: over every step where the run recorded the step
    maxima (independent of the probe interval), else over the samples."""
    v = numbers.get("force_mean_peak_steps", math.nan)
    return v if v is not None and math.isfinite(v) else numbers["force_mean_peak"]


def breakwater_criteria(rec: dict) -> dict:
    a, n = rec["absorbing"], rec["none"]
    return {"Kr": abs(a["Kr_MF"] - BW_KR) <= BW_KR_TOL,
            "force_with": abs(force_peak(a) / BW_FORCE[0] - 1.0) <= BW_FORCE_TOL,
            "force_without": abs(force_peak(n) / BW_FORCE[1] - 1.0) <= BW_FORCE_TOL,
            "variation_with": a["height_variation_2m"] <= BW_VARIATION_WITH,
            "variation_without": n["height_variation_2m"] >= BW_VARIATION_WITHOUT}


def paper_criteria(rec: dict) -> dict:
    """The paper's case at the paper's dp: its numbers within the paper's tolerances, and the
    paddle's reading and drift as well."""
    a = rec["absorbing"]
    return {**breakwater_criteria(rec), "paddle_reading": abs(a["Kr_paddle"] - BW_PADDLE) <= BW_PADDLE_TOL,
            "drift": abs(a["paddle_mean_x"]) <= BW_DRIFT}


def _whole_wave_variation(stats) -> float:
    """max(H) - min(H) over the waves of a zero-crossing analysis longer than 0.75 T."""
    if stats is None:
        return math.nan
    whole = np.asarray(stats.heights)[np.asarray(stats.periods) >= 0.75 * T]
    return float(whole.max() - whole.min()) if whole.size else math.nan


def second_order(dp: float, threads: int, case: SecondOrderCase, control: str = "none") -> dict:
    """The first- and second-order pair of one case; ``control`` is the paddle's ("none": a
    plain piston; "absorbing": the flume's set-up, whose target then holds the bound
    harmonic with second-order generation and not with first-order)."""
    from pysph_driver import waves
    from pysph_driver.analysis import second_harmonics
    from pysph_driver.output import RunFile
    sys.path.insert(0, str(REPO / "tests"))
    from test_flume_waves import flat_flume
    out: dict = {"case": case.name, "height": case.height, "period": case.period, "dp": dp,
                 "length": case.length, "t_end": case.t_end, "window": list(case.window),
                 "gauges": list(case.gauges), "control": control}
    wave = waves.RegularWave(case.height, case.period, D, second_order=True)
    k2 = float(waves.wavenumber(case.period / 2, D))
    # the free wave a first-order piston sends out, by Madsen's theory: the second-harmonic
    # stroke that cancels it times Biesel's H/S at T/2, in antiphase with that stroke's wave
    free_theory = wave.amplitude_paddle_2 * float(waves.biesel_piston(k2 * D))
    out.update(ursell=wave.ursell, ursell_limit=waves.URSELL_LIMIT_SECOND_ORDER,
               steepness=wave.steepness, relative_height=case.height / D, kd=wave.kd,
               madsen_a2=wave.amplitude_paddle_2, stokes_eta2=wave.bound_amplitude_2,
               free_theory=free_theory, beat_length=2 * np.pi / (k2 - 2 * wave.k))
    fits = {}
    for order in ("first", "second"):
        stem = f"{so_prefix(case.name, control)}_{order}"
        toml = RUNS / f"{stem}.toml"
        toml.write_text(flat_flume(case.length, dp, control, case.t_end, gauges=case.gauges,
                                   extra_wave=f"second_order = {'true' if order == 'second' else 'false'}",
                                   height=case.height, period=case.period))
        run_dir = RUNS / f"{stem}_dp{dp:g}"
        wall = _run(toml, run_dir, [], threads)
        with RunFile(run_dir) as rf:
            t, x, eta = rf.gauges()
        dt = float(np.median(np.diff(t)))
        r = second_harmonics(eta, x, dt, case.period, D, case.window, t0=float(t[0]))
        fits[order] = r
        out[order] = {"free_amplitude": r.free_amplitude, "free": [r.free.real, r.free.imag],
                      "bound_amplitude": r.bound_amplitude,
                      "stokes_bound_amplitude": r.stokes_bound_amplitude, "residual": r.residual,
                      "first_harmonic_mean": float(np.mean(np.abs(r.first))),
                      "second_min": float(np.min(np.abs(r.second))), "second_max": float(np.max(np.abs(r.second))),
                      "wall_s": wall}
    out["free_ratio"] = out["first"]["free_amplitude"] / out["second"]["free_amplitude"]
    # what the second-order stroke did: the change of the free wave it made, as a share of
    # the free wave it had to cancel (1 + 0i = perfect cancellation)
    f1, f2 = fits["first"].free, fits["second"].free
    c = (f2 - f1) / (-f1)
    out["correction_ratio"] = [c.real, c.imag]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for order, colour in (("first", "C3"), ("second", "C0")):
        r = fits[order]
        ax[0].plot(r.x, np.abs(r.first), "o-", color=colour, label=f"{order}-order paddle")
        ax[1].plot(r.x, np.abs(r.second), "o", color=colour, label=f"{order}-order paddle: measured")
        model = r.bound_coefficient * r.first ** 2 + r.free * np.exp(-1j * r.k_free * r.x)
        ax[1].plot(r.x, np.abs(model), "-", color=colour, lw=1,
                   label=f"bound + free fit (free {1000 * r.free_amplitude:.1f} mm)")
    ax[1].axhline(out["stokes_eta2"], color="k", ls=":", lw=1, label="Stokes bound harmonic of the target")
    ax[0].set_ylabel("first harmonic (m)")
    ax[1].set_ylabel("second harmonic (m)")
    ax[1].set_xlabel("x from the paddle (m)")
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=7)
    ax[0].set_title(f"H = {case.height} m, T = {case.period} s, d = {D} m, dp = {dp:g} m, "
                    f"window {case.window[0]:g}-{case.window[1]:g} s"
                    + ("" if control == "none" else f", {control} paddle"), fontsize=10)
    fig.tight_layout()
    fig.savefig(FIGS / so_figure(out), dpi=110)
    plt.close(fig)
    return out


def so_prefix(case: str, control: str) -> str:
    """Key prefix of a second-order record in results.json (and of its runs and figure)."""
    return SO_CASES[case].key_prefix + ("" if control == "none" else f"_{control}")


def so_figure(rec: dict) -> str:
    prefix = so_prefix(rec["case"], rec["control"])
    return f"{prefix.replace('second_order', 'second_order_harmonics')}_dp{rec['dp']:g}.png"


OT_WINDOW = (7.8, 20.0)      # the train is steady at the caisson after 6 T


def overtopping(dp: float, threads: int) -> dict:
    from pysph_driver import report
    from pysph_driver.overtopping import eurotop_vertical_wall, run_overtopping
    run_dir = RUNS / f"overtopping_dp{dp:g}"
    wall = _run(REPO / "cases" / "overtopping.toml", run_dir, ["--dp", str(dp)], threads)
    (ev,) = run_overtopping(run_dir / "run.h5")
    ra = report.analyse(run_dir / "run.h5", window=OT_WINDOW)
    h_inc = float(getattr(ra.mf, "H_incident", math.nan))
    rc = ev.z_crest - D
    vp = ev.particle_volume
    q_mean = ev.mean_discharge(OT_WINDOW)
    h_for = h_inc if math.isfinite(h_inc) and h_inc > 0 else H
    eur = {eq: vars(eurotop_vertical_wall(h_for, rc, eq)) for eq in ("7.1", "7.5")}
    eur_target = {eq: vars(eurotop_vertical_wall(H, rc, eq)) for eq in ("7.1", "7.5")}
    mism = ev.mismatch / vp
    return {"dp": dp, "window": list(OT_WINDOW), "rc": rc, "n_events": int(ev.start.size),
            "event_start": ev.start.tolist(), "event_volume": ev.volume.tolist(),
            "event_bookkeeping": ev.volume_bookkeeping.tolist(), "mismatch_particles": mism.tolist(),
            "max_abs_mismatch_particles": float(np.max(np.abs(mism))) if mism.size else 0.0,
            "total_volume": ev.total_volume, "total_bookkeeping": ev.total_bookkeeping,
            "total_mismatch_particles": (ev.total_volume - ev.total_bookkeeping) / vp,
            "q_mean": q_mean, "H_incident": h_inc, "eurotop": eur, "eurotop_target": eur_target,
            "wall_s": wall}


IRR_ALONG = (2.0, 4.0, 6.0, 7.5)     # the wave height along the flume (damping), not analysed for the criteria
IRR_WALLS = ("repulsive", "dynamic", "extrapolated")   # the walls the wall flume is run with
# The absorbing paddle's variants: run-name tag, record-key tag, case setting, label.
# The SPH paddle's wave at its absorption gauges against linear theory, measured on the run of
# record irregular_repeats_cubic_gauges4_5to20dp_calibrated_delay_dp0.01 (dp = 0.01 m, cubic
# kernel, Hs = 0.08 m, 4 gauges at 5-20 dp) before any reflection was back:
# `pysph-driver paddle-response docs/validation/runs/irregular_wall_cubic_gauges4_5to20dp_absorbing_
# delay_calibrated_repeats_array_dp0.01 --band 0.38 1.16 --bands 5` ([f Hz, gain, phase deg]).
IRR_RESPONSE = [[0.458, 0.9085, -0.46], [0.614, 0.9331, -4.96], [0.77, 0.9417, -3.52], [0.926, 0.9248, -2.32],
                [1.082, 0.936, -1.31]]
IRR_ABSORBERS = {"long_wave": ("", "", "", ""),
                 "delay": ("_delay", "delay_", "absorber_delay = true", "gauge delay"),
                 "dispersive": ("_dispersive", "dispersive_", 'absorber_gain = "dispersive"', "dispersive gain"),
                 # the dispersive filter fitted to the loop of the measured paddle
                 "measured": ("_measured", "measured_",
                              f'absorber_gain = "dispersive"\nabsorber_response = {IRR_RESPONSE}',
                              "dispersive gain fitted to the measured paddle")}


def _absorber(r: dict) -> str:
    """The absorber variant of a record (the oldest records hold only absorber_delay)."""
    return r.get("absorber") or ("delay" if r.get("absorber_delay") else "long_wave")


IRR_KERNELS = ("quadratic", "cubic")   # the paper's kernel; the cubic spline follows linear dispersion (methods.md 2)
# The absorption measured over whole repeat periods (`--only irregular_absorption`).  In
# the design above the absorption window is 8.5 s of a 19.5 s repeat period: the arriving
# wave leaks between Fourier bins whose wavenumbers differ across the array, and a perfect
# absorber reads 14-18 % (tools/irregular_synthetic.py).  Here the repeat period is 5 Tp =
# 6.5 s (13 components over 0.5-3 fp, the peak on a bin), the target stops at 14 s, and the
# separation runs over one repeat period starting every 0.1 s from 19.0 to 20.0 s: the
# leaving and arriving Hm0 are pooled over those 11 windows (mean of the squares).  On the
# linear flume (damping 0-0.2 per metre at fp) a perfect absorber then reads 0.8-2.9 % (seed 1;
# 2.3-5.6 % for seeds 2-3) and R = 0.05 / 0.10 read 4.9-5.6 % / 9.7-10.1 %.
IRR_GAUGE = 5.0    # the absorbing paddle's gauge, dp in front of it: the case's default (paddle.gauge_offset)
IRR_GAUGE_SPACING = 5.0   # a strip of absorption gauges (`--irr-gauge-count`): the case's paddle.gauge_spacing
IRR_SHORT = {"repeat": 5 * IRR_TP, "stop": 14.0, "starts": tuple(round(19.0 + 0.1 * i, 1) for i in range(11)),
             "t_end": 26.6}


def _kernel_tag(kernel: str) -> str:
    """Names of the wall-flume runs and records: the quadratic-kernel ones keep their first names."""
    return "" if kernel == "quadratic" else f"{kernel}_"


def _kernel(r: dict) -> str:
    return r.get("kernel", "quadratic")


def _walls_tag(boundary: str) -> str:
    """Names of the wall-flume runs and records: the repulsive-wall ones keep their first names."""
    return "" if boundary == "repulsive" else f"{boundary}_"


def _irr_name(control: str, dp: float, boundary: str, calibrated: bool = False, absorber: str = "long_wave",
              array: bool = False, kernel: str = "quadratic") -> str:
    """Run directory of the wall flume (the absorber variant changes only the absorbing paddle)."""
    tag = IRR_ABSORBERS[absorber][0] if control == "absorbing" else ""
    return (f"irregular_wall_{_walls_tag(boundary)}{_kernel_tag(kernel)}{control}{tag}{'_calibrated' if calibrated else ''}"
            f"{'_array' if array else ''}_dp{dp:g}")


def _walls(r: dict) -> str:
    return r.get("boundary", "repulsive")


def _irr_key(r: dict) -> str:
    """results.json key and figure name of a wall-flume record."""
    return (f"irregular_{_walls_tag(_walls(r))}{_kernel_tag(_kernel(r))}{IRR_ABSORBERS[_absorber(r)][1]}{'array_' if r.get('array') else ''}"
            f"dp{r['dp']:g}")


def _irregular_case(dp: float, control: str, gains: list | None = None, boundary: str = "repulsive",
                    absorber: str = "long_wave", array: bool = False, kernel: str = "quadratic",
                    short: bool = False, hs: float = IRR_HS, gauge_offset: float = IRR_GAUGE,
                    gauge_count: int = 1) -> str:
    """The wall flume; with gains (the flume's calibration) it runs only to the end of the
    generation window.  boundary: the walls (bed, paddle, end wall) as repulsive particles
    (the paper's), as dynamic boundary particles (they damp a regular wave far less,
    docs/validation/damping.md, but the absorbing paddle fails over them: docs/validation.md),
    or as the same layers held at the fluid's pressure ("extrapolated").  absorber: the
    absorbing paddle's variant, "delay" (it reads its gauge D/sqrt(g d) earlier,
    `paddle.absorber_delay`) or "dispersive" (`paddle.absorber_gain`).  array: the gauges of
    IRR_ARRAY as well.  kernel: the paper's quadratic, or the cubic spline, whose waves follow
    linear dispersion (docs/methods.md section 2).  short: the whole-repeat-period absorption
    design of IRR_SHORT (its repeat period, stop and end).  hs: the target's Hs.  gauge_offset:
    the absorbing paddle's gauge distance in front of it, in dp (`paddle.gauge_distance` / dp).
    gauge_count: a strip of that many gauges, IRR_GAUGE_SPACING dp apart from gauge_offset on
    (`paddle.gauge_count`)."""
    w = irregular_windows()
    gauges = list(IRR_ALONG) + ([x for x in IRR_ARRAY if x not in IRR_SEP] if array else [])
    t_end = w["t_end"] if gains is None else w["generation"][1] + 0.2
    repeat, stop = IRR_REPEAT, w["stop_time"]
    if short:
        repeat, stop, t_end = IRR_SHORT["repeat"], IRR_SHORT["stop"], IRR_SHORT["t_end"]
    calibration = "" if gains is None else "gains = [" + ", ".join(f"[{f:.5f}, {g:.4f}]" for f, g in gains) + "]"
    return f"""
name = "irregular_wall_flume"
[flume]
bed = [[0.0, 0.0], [{IRR_LENGTH}, 0.0]]
height = 0.5
left_wall = false
[water]
still_water_depth = {D}
[particles]
dp = {dp}
[physics]
kernel = "{kernel}"
viscosity = "laminar_sps"
boundary = "{boundary}"
sound_speed_coefficient = 12.0
density_filter = "shepard"
filter_every = 30
filter_zones = [[{IRR_LENGTH - 0.5}, {IRR_LENGTH + 0.1}, -0.1, 0.6]]
[time]
t_end = {t_end}
probe_interval = 0.01
snapshot_interval = 2.0
[paddle]
type = "piston"
control = "{control}"
{IRR_ABSORBERS[absorber][2] if control == "absorbing" else ""}
{f"gauge_distance = {gauge_offset * dp:g}" if abs(gauge_offset - IRR_GAUGE) > 1e-12 else ""}
{f"gauge_count = {gauge_count}" if gauge_count > 1 else ""}
[wave]
{calibration}
type = "irregular"
hs = {hs}
tp = {IRR_TP}
spectrum = "jonswap"
gamma = 3.3
seed = 1
repeat_period = {repeat}
ramp = {IRR_RAMP}
stop_time = {stop}
[probes]
separation_gauges = {list(IRR_SEP)}
gauges = {gauges}
[checks]
on_escape = "drop"
"""


def _gauge_records(run_dir: Path, gauges):
    """(t, x, eta) of the run's gauges at the positions asked for, in order along the flume."""
    from pysph_driver.output import RunFile
    with RunFile(run_dir) as rf:
        t, x, eta = rf.gauges()
    keep = sorted((i for i, xx in enumerate(x) if any(abs(xx - s) < 1e-9 for s in gauges)), key=lambda i: x[i])
    if len(keep) != len(gauges):
        raise RuntimeError(f"{run_dir.name}: the run has {len(keep)} of the {len(gauges)} gauges asked for")
    return t, np.asarray(x)[keep], [eta[i] for i in keep]


def _separation(run_dir: Path, window, gauges=IRR_SEP):
    """Mansard & Funke on the separation gauges over the window (uniform resampling); also
    returns the window's times, the gauges, the band and the resampled records."""
    from pysph_driver.analysis import mansard_funke
    t, x, eta = _gauge_records(run_dir, gauges)
    dt = 0.01
    n = int(round((window[1] - window[0]) / dt))
    tu = window[0] + dt * np.arange(n)
    if tu[-1] > t[-1] + 1e-9:
        raise RuntimeError(f"{run_dir.name}: the record ends at {t[-1]:g} s, before the window ({window[1]:g} s)")
    E = np.vstack([np.interp(tu, t, e) for e in eta])
    band = (0.5 / IRR_TP, 3.0 / IRR_TP)
    return mansard_funke(E, x, dt, D, band=band), tu, x, band, E


def irregular(dp: float, threads: int, controls=("absorbing", "none"), boundary: str = "repulsive",
              absorber: str = "long_wave", array: bool = False, kernel: str = "quadratic") -> dict:
    """Generation and absorption of an irregular sea in one flume: 8 m, flat, closed by a vertical wall.

    Generation: the spectrum of the incident wave (Mansard & Funke) over one repeat period
    against the target's.  Absorption: after the target stops, the Hm0 moving away from the
    paddle over the Hm0 coming at it, with the absorbing paddle and with a plain piston.
    """
    from pysph_driver.analysis import mansard_funke
    from pysph_driver.output import RunFile
    w = irregular_windows()
    out: dict = {"dp": dp, "hs": IRR_HS, "tp": IRR_TP, "gauges": list(IRR_SEP), "length": IRR_LENGTH,
                 "repeat_period": IRR_REPEAT, "design": "wall flume, repeat period, stop", "boundary": boundary,
                 "absorber": absorber, "absorber_delay": absorber == "delay", "array": array, "kernel": kernel}
    runs = {}
    for control in controls:             # the absorbing run first: the generation is measured on it
        run_dir = RUNS / _irr_name(control, dp, boundary, absorber=absorber, array=array, kernel=kernel)
        case = RUNS / f"{run_dir.name}.toml"
        case.parent.mkdir(parents=True, exist_ok=True)
        case.write_text(_irregular_case(dp, control, boundary=boundary, absorber=absorber, array=array, kernel=kernel))
        runs[control] = (run_dir, _run(case, run_dir, [], threads))
    wave = wall_flume_wave()
    gen_window = w["generation"]
    sep, tu, x, band, _ = _separation(runs["absorbing"][0], gen_window)
    target = np.vstack([wave.elevation(xx, tu) for xx in x])
    tsep = mansard_funke(target, x, 0.01, D, band=band)
    # the peak of the incident spectrum (the gauges' mean spectrum also holds the wall's reflection)
    tp_inc = 1.0 / float(sep.freq[np.argmax(sep.S_I)])
    tp_target = 1.0 / float(tsep.freq[np.argmax(tsep.S_I)])
    out["generation"] = {"window": list(gen_window), "Hm0_incident": sep.Hm0_incident,
                         "Hm0_reflected": sep.Hm0_reflected, "Tp_incident": tp_inc,
                         "Hm0_target_record": tsep.Hm0_incident, "Tp_target_record": tp_target,
                         "Tp_target_discrete": wave.peak_period_discrete, "wall_s": runs["absorbing"][1],
                         "Hm0_error": sep.Hm0_incident / IRR_HS - 1.0, "Tp_error": tp_inc / IRR_TP - 1.0,
                         "f": sep.freq.tolist(), "S_incident": sep.S_I.tolist(), "S_reflected": sep.S_R.tolist(),
                         "f_target": tsep.freq.tolist(), "S_target": tsep.S_I.tolist()}
    out["absorption"] = {"window": list(w["absorption"]), "stop_time": w["stop_time"],
                         "first_order_band_fp": list(IRR_FIRST_ORDER)}
    for control, (run_dir, wall) in runs.items():
        sep, _, x, _, E = _separation(run_dir, w["absorption"])
        first = mansard_funke(E, x, 0.01, D, band=(IRR_FIRST_ORDER[0] / IRR_TP, IRR_FIRST_ORDER[1] / IRR_TP))
        with RunFile(run_dir) as rf:
            p = rf.series("paddle")
        g0 = (p["time"] >= gen_window[0]) & (p["time"] <= gen_window[1])
        out["absorption"][control] = {"Hm0_towards_paddle": sep.Hm0_reflected,
                                      "Hm0_from_paddle": sep.Hm0_incident,
                                      "ratio": sep.Hm0_incident / sep.Hm0_reflected, "wall_s": wall,
                                      "Hm0_towards_paddle_first_order": first.Hm0_reflected,
                                      "Hm0_from_paddle_first_order": first.Hm0_incident,
                                      "ratio_first_order": first.Hm0_incident / first.Hm0_reflected,
                                      "Hm0_noise_first_order": first.Hm0_noise,
                                      "paddle_mean_x": float(np.mean(p["x"][g0])),
                                      "paddle_min_x": float(np.min(p["x"][g0])),
                                      "paddle_max_x": float(np.max(p["x"][g0])),
                                      "Kr_per_frequency": (np.abs(sep.Z_I) / np.abs(sep.Z_R)).tolist(),
                                      "f": sep.freq.tolist()}
        if array:                        # the same window and band, the 20 gauges of IRR_ARRAY
            *_, xa, _, Ea = _separation(run_dir, w["absorption"], IRR_ARRAY)
            fa = mansard_funke(Ea, xa, 0.01, D, band=(IRR_FIRST_ORDER[0] / IRR_TP, IRR_FIRST_ORDER[1] / IRR_TP))
            out["absorption"][control].update({
                "array_gauges": [float(v) for v in xa],
                "Hm0_towards_paddle_first_order_array": fa.Hm0_reflected,
                "Hm0_from_paddle_first_order_array": fa.Hm0_incident,
                "ratio_first_order_array": fa.Hm0_incident / fa.Hm0_reflected,
                "Hm0_noise_first_order_array": fa.Hm0_noise,
                "Kr_per_frequency_array": (np.abs(fa.Z_I) / np.abs(fa.Z_R)).tolist(), "f_array": fa.freq.tolist()})
    return out


def pooled_absorption(t, x, eta, starts=IRR_SHORT["starts"], length=IRR_SHORT["repeat"], dt: float = 0.01) -> dict:
    """Leaving / arriving Hm0 over 0.5-1.5 fp pooled over windows of one repeat period
    (Mansard & Funke per window on the gauges x, records eta[gauge] at times t)."""
    from pysph_driver.analysis import mansard_funke
    n = int(round(length / dt))
    band = (IRR_FIRST_ORDER[0] / IRR_TP, IRR_FIRST_ORDER[1] / IRR_TP)
    leaving, arriving, noise, bins = [], [], [], []
    for t0 in starts:
        tu = t0 + dt * np.arange(n)
        if tu[-1] > t[-1] + 1e-9:
            raise RuntimeError(f"the record ends at {t[-1]:g} s, before the window {t0:g}-{t0 + length:g} s")
        sep = mansard_funke(np.vstack([np.interp(tu, t, e) for e in eta]), x, dt, D, band=band)
        leaving.append(sep.Hm0_incident)
        arriving.append(sep.Hm0_reflected)
        noise.append(sep.Hm0_noise)
        bins.append((sep.freq, np.abs(sep.Z_I) ** 2, np.abs(sep.Z_R) ** 2))
    lv, ar = float(np.sqrt(np.mean(np.square(leaving)))), float(np.sqrt(np.mean(np.square(arriving))))
    out = {"Hm0_from_paddle": lv, "Hm0_towards_paddle": ar, "ratio": lv / ar,
           "Hm0_noise": float(np.sqrt(np.mean(np.square(noise)))),
           "ratio_per_window": [a / b for a, b in zip(leaving, arriving)], "starts": list(starts),
           "length": length}
    if all(np.array_equal(b[0], bins[0][0]) for b in bins):
        # per Fourier bin: the amplitudes of the two waves, pooled over the windows as the Hm0 are
        out["per_frequency"] = {"f": [float(v) for v in bins[0][0]],
                                "leaving": [float(v) for v in np.sqrt(np.mean([b[1] for b in bins], axis=0))],
                                "arriving": [float(v) for v in np.sqrt(np.mean([b[2] for b in bins], axis=0))]}
    return out


def irregular_short(dp: float, threads: int, absorber: str = "delay", kernel: str = "cubic",
                    hs: float = IRR_HS, calibrated: bool = False, gauge_offset: float = IRR_GAUGE,
                    gains_from: str | None = None, gauge_count: int = 1) -> dict:
    """The absorption over whole repeat periods (IRR_SHORT): the absorbing paddle in the wall
    flume with the 20-gauge array; the same measure on the linear flume with a perfect
    absorber beside it (tools/irregular_synthetic.py).  hs: the target's Hs (the wall flume's
    IRR_HS unless asked; the linear flume's figures do not depend on it).  calibrated: the wave
    maker calibrated (`pysph-driver calibrate`'s gains) from the uncalibrated run of the same
    design over its generation window (_short_generation).  gauge_offset: the absorbing paddle's
    gauge, dp in front of it (gauge_count: a strip of them).  gains_from: with calibrated, the
    gains of that results.json record instead (a wave maker calibrated once, with the case's
    gauge, then kept)."""
    from pysph_driver.paddle import StoppedWave
    sys.path.insert(0, str(REPO / "tools"))
    import irregular_synthetic as syn

    from pysph_driver.analysis import calibration_gains
    wave = wall_flume_wave(IRR_SHORT["repeat"], hs)
    gains = None
    if calibrated and gains_from:
        store = json.loads(RESULTS.read_text())
        if "gains" not in store.get(gains_from, {}):
            raise SystemExit(f"--irr-gains-from: results.json has no record {gains_from} with gains")
        gains = store[gains_from]["gains"]
    elif calibrated:
        base = RUNS / _irr_short_name(dp, absorber, kernel, hs, gauge_offset=gauge_offset, gauge_count=gauge_count)
        if not _complete(base):
            raise SystemExit(f"calibration needs the complete run {base} (the same command without --irr-calibrated)")
        window = _short_generation_window()
        *_, xs, _, E = _separation(base, window)
        gains = calibration_gains(E, xs, 0.01, D, wave, window[0])
    run_dir = RUNS / _irr_short_name(dp, absorber, kernel, hs, calibrated, gauge_offset, gauge_count)
    case = RUNS / f"{run_dir.name}.toml"
    case.parent.mkdir(parents=True, exist_ok=True)
    case.write_text(_irregular_case(dp, "absorbing", gains, absorber=absorber, array=True, kernel=kernel, short=True,
                                    hs=hs, gauge_offset=gauge_offset, gauge_count=gauge_count))
    wall = _run(case, run_dir, [], threads)
    t, xa, eta = _gauge_records(run_dir, IRR_ARRAY)
    out = {"design": "whole repeat periods", "dp": dp, "absorber": absorber, "kernel": kernel, "wall_s": wall,
           "calibrated": calibrated, **({"gains": gains} if calibrated else {}), "gauge_offset": gauge_offset,
           **({"gauge_count": gauge_count} if gauge_count > 1 else {}),
           **({"gains_from": gains_from} if calibrated and gains_from else {}),
           "repeat_period": IRR_SHORT["repeat"], "stop_time": IRR_SHORT["stop"], "hs": hs, "tp": IRR_TP,
           **pooled_absorption(t, xa, eta)}
    out["generation"] = _short_generation(run_dir, wave)
    out["linear_flume_perfect_absorber"] = {}
    for delta in (0.0, 0.1, 0.2):
        ts, es = syn.synthetic_records(xa, 0.0, delta, target=StoppedWave(wave, IRR_SHORT["stop"], IRR_RAMP))
        out["linear_flume_perfect_absorber"][f"{delta:g}"] = pooled_absorption(ts, xa, es)["ratio"]
    return out


# The flume with (almost) nothing sent: the whole-repeat-period design with Hs = 0.1 mm,
# so that what leaves the paddle over the absorption windows is what the flume and its paddle
# make by themselves; the absorbing paddle against the plain piston (control "none").
STILL_HS = 1e-4


def _still_name(dp: float, control: str, absorber: str, kernel: str, gauge_offset: float = IRR_GAUGE,
                gauge_count: int = 1) -> str:
    tag = IRR_ABSORBERS[absorber][0] if control == "absorbing" else ""
    return f"still_wall_{_kernel_tag(kernel)}{_gauge_tag(gauge_offset, gauge_count)}{control}{tag}_repeats_array_dp{dp:g}"


def _still_key(r: dict) -> str:
    tag = IRR_ABSORBERS[r["absorber"]][1] if r["control"] == "absorbing" else ""
    gauge = _gauge_tag(r.get("gauge_offset", IRR_GAUGE), r.get("gauge_count", 1))
    return f"still_{_kernel_tag(r['kernel'])}{gauge}{r['control']}_{tag}dp{r['dp']:g}"


def _band_hm0(Z: np.ndarray, freq: np.ndarray, band) -> float:
    """Hm0 over the band from the amplitude spectrum Z (one-sided, analysis._amplitude_spectra)."""
    sel = (freq >= band[0]) & (freq <= band[1])
    return 4.0 * float(np.sqrt(0.5 * np.sum(np.abs(Z[sel]) ** 2)))


def still_water(dp: float, threads: int, control: str = "absorbing", absorber: str = "delay",
                kernel: str = "cubic", gauge_offset: float = IRR_GAUGE, gauge_count: int = 1) -> dict:
    """The wall flume of IRR_SHORT with a sea of Hs = STILL_HS: the leaving and arriving Hm0
    pooled over the absorption windows as in irregular_short, and, over 19.0-26.5 s, 0.5-1.5 fp,
    the Hm0 of the paddle gauge's record and of the wave Biesel's piston theory makes of the
    paddle's motion (T(kd) times its displacement's spectrum, both records without their
    linear trend): the wave the paddle sends out by itself, if the array's leaving wave is its."""
    from pysph_driver import waves
    from pysph_driver.analysis import _amplitude_spectra
    from pysph_driver.output import RunFile
    run_dir = RUNS / _still_name(dp, control, absorber, kernel, gauge_offset, gauge_count)
    case = RUNS / f"{run_dir.name}.toml"
    case.parent.mkdir(parents=True, exist_ok=True)
    case.write_text(_irregular_case(dp, control, absorber=absorber, array=True, kernel=kernel, short=True,
                                    hs=STILL_HS, gauge_offset=gauge_offset, gauge_count=gauge_count))
    wall = _run(case, run_dir, [], threads)
    t, xa, eta = _gauge_records(run_dir, IRR_ARRAY)
    out = {"design": "whole repeat periods, still water", "dp": dp, "control": control, "absorber": absorber,
           "kernel": kernel, "hs": STILL_HS, "gauge_offset": gauge_offset, "wall_s": wall,
           **({"gauge_count": gauge_count} if gauge_count > 1 else {}),
           **pooled_absorption(t, xa, eta)}
    band = (IRR_FIRST_ORDER[0] / IRR_TP, IRR_FIRST_ORDER[1] / IRR_TP)
    window = (IRR_SHORT["starts"][0], IRR_SHORT["starts"][-1] + IRR_SHORT["repeat"])
    with RunFile(run_dir) as rf:
        p = rf.series("paddle")
    tu = window[0] + 0.01 * np.arange(int(round((window[1] - window[0]) / 0.01)))
    rec = np.vstack([np.interp(tu, p["time"], p[k]) for k in ("eta_measured", "x")])
    # the linear trend off: the absorbing paddle drifts (a few mm over the window), and a
    # trend over a window that is not periodic would leak into the band as 1/f
    rec -= np.vstack([np.polyval(np.polyfit(tu - tu[0], r, 1), tu - tu[0]) for r in rec])
    freq, Z, _ = _amplitude_spectra(rec, 0.01)
    kd = np.asarray(waves.wavenumber(1.0 / freq, D)) * D
    out.update({"spectra_window": list(window), "Hm0_paddle_gauge": _band_hm0(Z[0], freq, band),
                "Hm0_radiated_by_motion": _band_hm0(np.asarray(waves.biesel_piston(kd)) * Z[1], freq, band),
                "paddle_x_rms": float(np.std(rec[1])),
                "paddle_mean_x": float(np.mean(np.interp(tu, p["time"], p["x"])))})
    return out


def _gauge_tag(gauge_offset: float, gauge_count: int = 1) -> str:
    """Names of the whole-repeat-period and still-water runs and records: those with the
    case's gauge (IRR_GAUGE dp in front of the paddle) keep their first names; a strip of
    gauges is named by its count and span."""
    if gauge_count > 1:
        return f"gauges{gauge_count}_{gauge_offset:g}to{_strip_end(gauge_offset, gauge_count):g}dp_"
    return "" if abs(gauge_offset - IRR_GAUGE) < 1e-12 else f"gauge{gauge_offset:g}dp_"


def _gauge_label(r: dict) -> str:
    """The report's note of a record whose absorbing paddle's gauge is not the case's."""
    g, n = r.get("gauge_offset", IRR_GAUGE), r.get("gauge_count", 1)
    if n > 1:
        return f", mean of {n} gauges {g:g}-{_strip_end(g, n):g} dp"
    return "" if abs(g - IRR_GAUGE) < 1e-12 else f", gauge {g:g} dp"


def _strip_end(gauge_offset: float, gauge_count: int) -> float:
    """The last gauge of a strip of absorption gauges, dp in front of the paddle."""
    return gauge_offset + IRR_GAUGE_SPACING * (gauge_count - 1)


def _hs_tag(hs: float) -> str:
    """Names of the whole-repeat-period runs and records: those of the wall flume's Hs keep their first names."""
    return "" if abs(hs - IRR_HS) < 1e-12 else f"hs{hs:g}_"


def _short_generation_window() -> tuple:
    """One repeat period from the start of the wall flume's generation window; it must end
    before the target stops and before the wall's reflection of 0.5 fp is back at the gauges."""
    t0 = irregular_windows()["generation"][0]
    window = (t0, round(t0 + IRR_SHORT["repeat"], 6))
    back = IRR_RAMP + (2 * IRR_LENGTH - max(IRR_SEP)) / group_velocity(IRR_FIRST_ORDER[0] / IRR_TP)
    if window[1] > min(IRR_SHORT["stop"], back):
        raise RuntimeError(f"the generation window {window} runs past the stop or the reflection ({back:.1f} s)")
    return window


def _short_generation(run_dir: Path, wave) -> dict:
    """The generation in the whole-repeat-period design (of the run as it was made, calibrated
    or not, against the target without gains): Mansard & Funke on the separation gauges over
    one repeat period from the start of the wall flume's generation window (ramp over, 3/Tp
    past the last gauge) against the target signal over the same window.  It ends before the target stops and before the wall's reflection of the fastest
    band component (0.5 fp) is back at the gauges, so the flume is a long one there."""
    from pysph_driver.analysis import mansard_funke
    window = _short_generation_window()
    sep, tu, x, band, _ = _separation(run_dir, window)
    tsep = mansard_funke(np.vstack([wave.elevation(xx, tu) for xx in x]), x, 0.01, D, band=band)
    tp_inc = 1.0 / float(sep.freq[np.argmax(sep.S_I)])
    return {"window": list(window), "Hm0_incident": sep.Hm0_incident, "Hm0_reflected": sep.Hm0_reflected,
            "Hm0_target_record": tsep.Hm0_incident, "Tp_incident": tp_inc,
            "Hm0_error": sep.Hm0_incident / tsep.Hm0_incident - 1.0, "Tp_error": tp_inc / IRR_TP - 1.0,
            "f": sep.freq.tolist(), "S_incident": sep.S_I.tolist(), "S_target": tsep.S_I.tolist()}


def _irr_short_name(dp: float, absorber: str, kernel: str, hs: float = IRR_HS, calibrated: bool = False,
                    gauge_offset: float = IRR_GAUGE, gauge_count: int = 1) -> str:
    return (f"irregular_wall_{_kernel_tag(kernel)}{_hs_tag(hs)}{_gauge_tag(gauge_offset, gauge_count)}"
            f"absorbing{IRR_ABSORBERS[absorber][0]}"
            f"{'_calibrated' if calibrated else ''}_repeats_array_dp{dp:g}")


def _irr_short_key(r: dict) -> str:
    return (f"irregular_repeats_{_kernel_tag(r['kernel'])}{_hs_tag(r.get('hs', IRR_HS))}"
            f"{_gauge_tag(r.get('gauge_offset', IRR_GAUGE), r.get('gauge_count', 1))}"
            f"{'calibrated_' if r.get('calibrated') else ''}{IRR_ABSORBERS[r['absorber']][1]}dp{r['dp']:g}")


def irregular_calibrated(dp: float, threads: int, boundary: str = "repulsive", absorber: str = "long_wave",
                         array: bool = False, kernel: str = "quadratic") -> dict:
    """The generation again with the flume's calibration (`pysph-driver calibrate`) made from
    the absorbing run at the same dp and kernel (array: that run had the gauge array): the
    gains are each component's target over measured incident amplitude at the separation
    gauges.  The calibrated run itself has the separation gauges only."""
    from pysph_driver.analysis import calibration_gains, mansard_funke
    w = irregular_windows()
    base = RUNS / _irr_name("absorbing", dp, boundary, absorber=absorber, array=array, kernel=kernel)
    if not _complete(base):
        raise SystemExit(f"calibration needs the complete run {base} (python tools/validate.py --only irregular)")
    gen_window = w["generation"]
    *_, x, _, E = _separation(base, gen_window)
    wave = wall_flume_wave()
    gains = calibration_gains(E, x, 0.01, D, wave, gen_window[0])
    run_dir = RUNS / _irr_name("absorbing", dp, boundary, calibrated=True, absorber=absorber, kernel=kernel)
    case = RUNS / f"{run_dir.name}.toml"
    case.write_text(_irregular_case(dp, "absorbing", gains, boundary, absorber, kernel=kernel))
    wall = _run(case, run_dir, [], threads)
    sep, tu, x, band, _ = _separation(run_dir, gen_window)
    target = np.vstack([wave.elevation(xx, tu) for xx in x])
    tsep = mansard_funke(target, x, 0.01, D, band=band)
    tp_inc = 1.0 / float(sep.freq[np.argmax(sep.S_I)])
    return {"window": list(gen_window), "gains": gains, "Hm0_incident": sep.Hm0_incident,
            "Hm0_reflected": sep.Hm0_reflected, "Tp_incident": tp_inc,
            "Hm0_error": sep.Hm0_incident / IRR_HS - 1.0, "Tp_error": tp_inc / IRR_TP - 1.0,
            "f": sep.freq.tolist(), "S_incident": sep.S_I.tolist(), "S_target": tsep.S_I.tolist(),
            "wall_s": wall}


def irregular_figure(r: dict) -> None:
    import matplotlib

    from pysph_driver.output import RunFile
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    g, a = r["generation"], r["absorption"]
    run_dirs = {c: RUNS / _irr_name(c, r["dp"], _walls(r), absorber=_absorber(r), array=bool(r.get("array")),
                                    kernel=_kernel(r))
                for c in ("absorbing", "none") if c in a}
    fig, ax = plt.subplots(1 + len(run_dirs), 1, figsize=(8, 3.4 * (1 + len(run_dirs))))
    ax[0].plot(g["f_target"], g["S_target"], "k.-", lw=1, label="target signal")
    ax[0].plot(g["f"], g["S_incident"], "o-", ms=3, label=f"incident (Mansard & Funke), Hm0 {g['Hm0_incident']:.4f} m")
    ax[0].plot(g["f"], g["S_reflected"], "s-", ms=3, lw=0.8, label="reflected by the wall")
    k = r.get("generation_calibrated")
    if k:
        ax[0].plot(k["f"], k["S_incident"], "^-", ms=3, label=f"incident, calibrated, Hm0 {k['Hm0_incident']:.4f} m")
    ax[0].axvline(1 / r["tp"], color="grey", ls=":", lw=1)
    ax[0].set_xlabel("f (Hz)")
    ax[0].set_ylabel("S (m$^2$/Hz)")
    ax[0].set_title(f"JONSWAP Hs {r['hs']} m, Tp {r['tp']} s, dp {r['dp']:g} m: spectra over "
                    f"{g['window'][0]:g}-{g['window'][1]:g} s", fontsize=10)
    ax[0].legend(fontsize=8)
    for i, (control, rd) in enumerate(run_dirs.items()):
        with RunFile(rd) as rf:
            t, x, eta = rf.gauges()
        j = int(np.argmin(np.abs(np.asarray(x) - IRR_SEP[0])))
        ax[1 + i].plot(t, eta[j], lw=0.6)
        for win, col in ((g["window"], "C2"), (a["window"], "C3")):
            ax[1 + i].axvspan(*win, color=col, alpha=0.12)
        ax[1 + i].axvline(a["stop_time"], color="k", ls=":", lw=1)
        v = a[control]
        first = (f", {IRR_FIRST_ORDER[0]:g}-{IRR_FIRST_ORDER[1]:g} fp: {100 * v['ratio_first_order']:.1f} %"
                 if "ratio_first_order" in v else "")
        if "ratio_first_order_array" in v:
            first += f", {len(v['array_gauges'])} gauges: {100 * v['ratio_first_order_array']:.1f} %"
        label = IRR_ABSORBERS[_absorber(r)][3] if control == "absorbing" else ""
        ax[1 + i].set_title(f"paddle {control}{f' ({label})' if label else ''}: "
                            f"eta at x = {x[j]:g} m; green: generation window, red: absorption window\n"
                            f"(leaving / arriving = {100 * v['ratio']:.1f} % over 0.5-3 fp{first})", fontsize=9)
        ax[1 + i].set_ylabel("eta (m)")
    ax[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(FIGS / f"{_irr_key(r)}.png", dpi=110)
    plt.close(fig)


DENSITY_GAUGES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
DENSITY_VARIANTS = {
    "filter near the structure": [],                        # the case as written
    "filter everywhere": ["--set", "physics.filter_zones=[]"],
    "delta-SPH": ["--set", "physics.density_filter=\"none\"", "--set", "physics.density_diffusion=\"molteni\""],
}


def density(dp: float, tmax: float, threads: int) -> dict:
    """The three density treatments on the breakwater case (absorbing paddle)."""
    from pysph_driver import report
    window = (max(tmax - 10.0, 0.5 * tmax), tmax)
    out: dict = {"dp": dp, "tmax": tmax, "window": list(window), "gauges": list(DENSITY_GAUGES), "variants": {}}
    traces = {}
    for name, extra in DENSITY_VARIANTS.items():
        slug = name.replace(" ", "_").replace("-", "_")
        run_dir = RUNS / f"density_{slug}_dp{dp:g}"
        args = ["--dp", str(dp), "--tmax", str(tmax),
                "--set", f"probes.gauges={list(DENSITY_GAUGES)}", *extra]
        wall = _run(REPO / "cases" / "breakwater.toml", run_dir, args, threads)
        ra = report.analyse(run_dir / "run.h5", window=window)
        heights = [getattr(ra.gauges.get(x), "H_mean", math.nan) for x in DENSITY_GAUGES]
        tf, names, fx = ra.run.force
        sel = (tf >= window[0]) & (tf <= window[1])
        f = fx[0][sel]
        dt = float(np.median(np.diff(tf)))
        smooth = report.running_mean(f, max(3, int(round(T / 10 / dt))))
        ok = np.isfinite(smooth)
        noise = float(np.sqrt(np.mean((f[ok] - smooth[ok]) ** 2)))
        fs = ra.forces.get(names[0])
        peak = getattr(fs, "mean_peak", math.nan)
        out["variants"][name] = {"H_mean": heights, "force_noise_rms": noise, "force_mean_peak": peak,
                                 "noise_over_peak": noise / peak if peak else math.nan,
                                 "Kr_MF": getattr(ra.mf, "Kr", math.nan), "wall_s": wall}
        traces[name] = (tf[sel], f)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(8, 7))
    for name, v in out["variants"].items():
        ax[0].plot(DENSITY_GAUGES, v["H_mean"], "o-", label=name)
        t, f = traces[name]
        keep = t <= window[0] + 4 * T
        ax[1].plot(t[keep], f[keep], lw=0.8, label=name)
    ax[0].axhline(H, color="k", ls=":", lw=1, label="target H")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel(f"mean wave height, {window[0]:g}-{window[1]:g} s (m)")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("wall force Fx (N/m)")
    ax[1].legend(fontsize=8)
    ax[0].set_title(f"Breakwater case, dp = {dp:g} m: three density treatments")
    fig.tight_layout()
    fig.savefig(FIGS / "density_treatments.png", dpi=110)
    plt.close(fig)
    return out


def _tool(name: str):
    """A script of tools/ as a module."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(f"tool_{name}", REPO / "tools" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod




def recommended_overrides() -> list[str]:
    """--set arguments that give another case the recommended set-up: the [physics] table of
    cases/breakwater_recommended.toml (with the density filter off), its kernel support and
    wall layers and its settling, so that the case file stays the one place that defines it."""
    import tomllib
    rec = tomllib.loads(RECOMMENDED_CASE.read_text())
    out = []
    for key, value in rec["physics"].items():
        out += ["--set", f"physics.{key}={json.dumps(value)}"]
    out += ["--set", "physics.filter_zones=[]"]
    for key in ("h_coefficient", "wall_layers"):
        if key in rec["particles"]:
            out += ["--set", f"particles.{key}={rec['particles'][key]}"]
    for key in ("settle", "settle_time_constant"):
        if key in rec["time"]:
            out += ["--set", f"time.{key}={rec['time'][key]}"]
    return out


def propagation(dp: float, threads: int) -> dict:
    """The flat flume with the paper's and the recommended set-up (tools/flat_flume.py)."""
    ff = _tool("flat_flume")
    out = {"dp": dp, "case": "cases/flat_flume.toml", "keep": ff.KEEP, "generation_tolerance": ff.GENERATION,
           "configs": {}}
    for name, extra in (("paper", []), ("recommended", recommended_overrides())):
        run_dir = RUNS / f"propagation_{name}_dp{dp:g}"
        wall = _run(REPO / "cases" / "flat_flume.toml", run_dir, ["--dp", str(dp), *extra], threads)
        r = ff.analyse(run_dir)
        r["run"] = run_dir.name
        r["wall_s"] = wall
        out["configs"][name] = r
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, r in out["configs"].items():
        x = np.array(r["gauges"])
        h = np.array([np.nan if v is None else v for v in r["heights"]])
        ax.plot(x, h, "o-", label=f"{name} set-up")
        if r["biesel_height"] is not None:
            ax.axhline(r["biesel_height"], color="k", ls=":", lw=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("height of the fundamental (m)")
    ax.set_title(f"12 m flat flume, plain piston, dp = {dp:g} m (dotted: Biesel for the stroke made)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(FIGS / f"propagation_dp{dp:g}.png", dpi=110)
    plt.close(fig)
    return out


def breakwater_at_rest(dp: float, threads: int) -> dict:
    """Still water in the breakwater flume, 10 s, both set-ups (tools/still_water.py)."""
    sw = _tool("still_water")
    out = {"dp": dp, "t_end": sw.T_END, "from": sw.FROM, "configs": {}}
    still = sw.STILL_ARGS
    for name, case in (("paper", PAPER_CASE), ("recommended", RECOMMENDED_CASE)):
        run_dir = RUNS / f"rest_{name}_dp{dp:g}"
        wall = _run(case, run_dir, ["--dp", str(dp), *still], threads)
        r = sw.analyse(run_dir)
        r["run"] = run_dir.name
        r["wall_s"] = wall
        out["configs"][name] = r
    return out


def store_records(results: dict, gen: dict | None = None, bw: dict | None = None, so: list | None = None,
                  ot: dict | None = None, irr: dict | None = None, dens: dict | None = None,
                  irr_short: dict | None = None, still: dict | None = None, dam: dict | None = None,
                  prop: dict | None = None, rest: dict | None = None, bw_rec: dict | None = None) -> None:
    """Put the records just made into results (in place), under their keys; the aliases
    "overtopping" (the finest dp) and "irregular" (the finest repulsive-wall, quadratic-kernel
    wall-flume record) follow the records they copy."""
    if dam is not None:
        results["dam_break"] = dam
    if gen is not None:
        results["generation"] = gen
    # the paper's breakwater: kept per dp; "breakwater" is the finest, whose analysis table
    # and figures the report shows
    if "breakwater" in results:
        results.setdefault(f"breakwater_dp{results['breakwater']['dp']:g}", results["breakwater"])
    if bw is not None:
        results[f"breakwater_dp{bw['dp']:g}"] = {k: v for k, v in bw.items() if k != "table"}
        if "table" in bw:
            table = REPORT.parent / REPORT.stem / "breakwater_table.txt"
            table.parent.mkdir(parents=True, exist_ok=True)
            table.write_text(bw["table"])
    finest = _dp_keys(results, "breakwater_dp")
    if finest:
        results["breakwater"] = results[finest[0]]
    for rec in so or []:                # kept per case, control and dp
        results[f"{so_prefix(rec['case'], rec['control'])}_dp{rec['dp']:g}"] = rec
    # overtopping: kept per dp; "overtopping" is the finest
    if "overtopping" in results:
        results.setdefault(f"overtopping_dp{results['overtopping']['dp']:g}", results["overtopping"])
    if ot is not None:
        results[f"overtopping_dp{ot['dp']:g}"] = ot
    ot_runs = _overtopping_runs(results)
    if ot_runs:
        results["overtopping"] = ot_runs[0][1]
    # irregular: kept per walls, kernel, absorber and dp; "irregular" is the finest repulsive-wall one
    if irr is not None:
        results[_irr_key(irr)] = irr
    irr_runs = _wall_flume_runs(results)
    if irr_runs:
        results["irregular"] = irr_runs[0][1]
    if dens is not None:
        results["density"] = dens
    if irr_short is not None:
        results[_irr_short_key(irr_short)] = irr_short
    if still is not None:
        results[_still_key(still)] = still
    if prop is not None:
        results[f"propagation_dp{prop['dp']:g}"] = prop
    if rest is not None:
        results[f"breakwater_at_rest_dp{rest['dp']:g}"] = rest
    if bw_rec is not None:
        results[f"breakwater_recommended_dp{bw_rec['dp']:g}"] = bw_rec


def _overtopping_runs(results: dict) -> list:
    return sorted(((k, v) for k, v in results.items() if k.startswith("overtopping_dp")), key=lambda kv: kv[1]["dp"])


def _wall_flume_runs(results: dict) -> list:
    """(key, record) of the wall-flume records of `--only irregular`, the alias left out."""
    prefixes = tuple(f"irregular_{_walls_tag(b)}{_kernel_tag(kn)}{a[1]}{arr}dp"
                     for b in IRR_WALLS for kn in IRR_KERNELS for a in IRR_ABSORBERS.values() for arr in ("", "array_"))
    return sorted(((k, v) for k, v in results.items() if k.startswith(prefixes)),
                  key=lambda kv: (_walls(kv[1]) != "repulsive", _kernel(kv[1]) != "quadratic", kv[1]["dp"],
                                  list(IRR_ABSORBERS).index(_absorber(kv[1])), bool(kv[1].get("array"))))


# ---------------------------------------------------------------------------------------------
# the report: docs/validation.md, a function of results.json (and of the repository's history,
# which says whether a record's commit has the current code)

@dataclass
class _Section:
    title: str
    lines: list
    summary: list          # (case, quantity, result, criterion or reference, met, record)
    keys: list             # the results.json keys the section shows


def _pct(v: float, digits: int = 1, sign: bool = False) -> str:
    x = round(100 * v, digits) + 0.0           # no "-0.0"
    return f"{x:+.{digits}f} %" if sign else f"{x:.{digits}f} %"


def _mm(v: float, digits: int = 2) -> str:
    return f"{1000 * v:.{digits}f}"


def _yes(ok: bool) -> str:
    return "yes" if ok else "**no**"


def _wall_text(s) -> str:
    if s is None or not isinstance(s, (int, float)) or not math.isfinite(s):
        return "not recorded"
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _code_unchanged(commit: str) -> bool | None:
    """Whether the code paths (pysph_driver.provenance.CODE_PATHS) are the same at commit as at
    HEAD; None when git cannot tell (no repository, unknown commit)."""
    if commit not in _CODE_UNCHANGED:
        from pysph_driver.provenance import CODE_PATHS
        try:
            r = subprocess.run(["git", "-C", str(REPO), "diff", "--quiet", commit, "HEAD", "--", *CODE_PATHS],
                               capture_output=True, timeout=60)
            _CODE_UNCHANGED[commit] = {0: True, 1: False}.get(r.returncode)
        except (OSError, subprocess.SubprocessError):
            _CODE_UNCHANGED[commit] = None
    return _CODE_UNCHANGED[commit]


_CODE_UNCHANGED: dict = {}


def reproduced(rec: dict) -> tuple[bool, str]:
    """(whether the record was made by the current code, the report's sentence about it): it is
    when its provenance names one commit, without uncommitted changes, whose code paths are
    those of HEAD."""
    p = rec.get("provenance") or {}
    commit = str(p.get("commit", ""))
    if not commit or commit == "not recorded":
        return False, "No commit recorded: not re-run with the current code."
    if "," in commit:
        return False, "Made with several commits: not re-run with the current code."
    if commit.endswith("+modified"):
        return False, "Made with uncommitted changes to the code: not reproducible from a commit."
    same = _code_unchanged(commit)
    if same is None:
        return False, "The commit is not in this repository's history: not checked against the current code."
    if same:
        return True, "Reproduced by the current code: the code is unchanged since that commit."
    return False, "The code has changed since: not re-run with the current code."


def _prov_line(key: str, rec: dict) -> str:
    """One line: where the record comes from, and whether the current code made it."""
    p = rec.get("provenance") or {}
    threads = p.get("threads", "not recorded")
    threads = ("threads not recorded" if threads in ("", "not recorded", None) else
               f"{threads} thread{'' if str(threads) == '1' else 's'}")
    cpu = p.get("cpu", "not recorded")
    cpu = "CPU not recorded" if cpu in ("", "not recorded", None) else cpu
    return (f"- `{key}`: commit {p.get('commit', 'not recorded')} ({p.get('date', 'date not recorded')}), {cpu}, "
            f"{threads}, wall time {_wall_text(p.get('wall_s'))}; `{p.get('command', 'command not recorded')}`. "
            f"{reproduced(rec)[1]}")


def _provenance_block(results: dict, keys: list) -> list:
    shown = [k for k in keys if k in results]
    head = "Provenance:" if len(shown) == 1 else "Provenance, one line per record in the order of the tables:"
    return [head, "", *(_prov_line(k, results[k]) for k in shown), ""]


def _fig(name: str, label: str | None = None) -> str:
    return f"[{label or name}]({REPORT.stem}/figures/{name})"


def _sec_dam_break(res: dict) -> _Section | None:
    r = res.get("dam_break")
    if not r:
        return None
    tol = r["tolerance"]
    lines = [f"SPHysics v2.2's 2-D Case1 deck run as written (`{r['deck']}`): a water column 0.96 m wide and "
             f"2 m high released at the left wall of a 4 m box; dp = {r['dp']:g} m ({r['n_fluid']:,} fluid particles), "
             "the deck's own options (Wendland kernel, artificial viscosity alpha = 0.3, dynamic boundary "
             "particles, MLS density filter every 30 steps, predictor-corrector), to "
             f"t = {r['tmax']:g} s. At each output time (every 0.02 s) the surge front (largest x of the fluid) "
             "and the water column at the left wall (largest z of the fluid within 0.1 m of it) are compared "
             f"with the same quantities of SPHysics's own run of the deck (`{r['reference']}`). Criterion: "
             f"within {100 * tol:g} % of SPHysics at the times below (the front reaches the right wall at "
             "about 0.75 s).", "",
             "Command: `python tools/validate.py --only dam_break`.", "",
             "| t (s) | quantity | ours (m) | SPHysics v2.2 (m) | difference | within 5 % |", "|---|---|---|---|---|---|"]
    for c in r["checks"]:
        lines.append(f"| {c['t']:.2f} | {'surge front' if c['quantity'] == 'front' else 'column at the left wall'} | "
                     f"{c['ours']:.3f} | {c['sphysics']:.3f} | {_pct(c['relative'], 2, True)} | {_yes(c['met'])} |")
    rel_front = [abs(a / b - 1) for a, b in zip(r["front"], r["front_sphysics"])]
    t_worst = r["times"][int(np.argmax(rel_front))]
    lines += ["", f"Over all {len(r['times'])} output times the largest difference is "
              f"{_pct(r['max_relative_front'], 2)} for the front (at t = {t_worst:.2f} s"
              f"{', with the front at the right wall' if r['front_sphysics'][int(np.argmax(rel_front))] > 3.9 else ''}) "
              f"and {_pct(r['max_relative_column'], 2)} for the column. Figure: {_fig('dam_break_case1.png')}.", ""]
    met = all(c["met"] for c in r["checks"])
    worst = max(abs(c["relative"]) for c in r["checks"])
    return _Section("Dam break (SPHysics v2.2 Case1)", lines + _provenance_block(res, ["dam_break"]),
                    [("Dam break, SPHysics Case1", "surge front and column at the left wall",
                      f"largest difference {_pct(worst, 2)}", f"within {100 * tol:g} % of SPHysics v2.2", met, r)],
                    ["dam_break"])


def _sec_generation(res: dict) -> _Section | None:
    g = res.get("generation")
    if not g:
        return None
    h_ok, t_ok = abs(g["H_error"]) <= 0.10, abs(g["T_error"]) <= 0.01
    lines = [f"A flat flume {g.get('length', 8.0):g} m long, d = {D} m, piston paddle, target H = {H} m, T = {T} s "
             f"(linear piston theory), dp = {g['dp']:g} m (H/dp = {H / g['dp']:.0f}). The paddle absorbs, as in "
             "the flume's cases: with nothing reflected, its correction makes up for the wave the piston fails "
             "to make. Gauge at x = 2 m; waves 3-6, counted from the first one higher than H/10, pass it before "
             f"the front reflected at the end wall is back ({g.get('t_end', GEN_T_END):g} s run).", "",
             "Command: `python tools/validate.py --only generation`.", "",
             "| quantity | result | target | error | criterion | met |", "|---|---|---|---|---|---|",
             f"| mean wave height | {g['H_mean']:.4f} m | {H} m | {_pct(g['H_error'], 1, True)} | within 10 % | {_yes(h_ok)} |",
             f"| mean period | {g['T_mean']:.4f} s | {T} s | {_pct(g['T_error'], 2, True)} | within 1 % | {_yes(t_ok)} |",
             "", f"Wave heights {', '.join(f'{h:.4f}' for h in g['heights'])} m. The rest of the height is lost "
             "along the flume to the repulsive walls' damping ([damping.md](validation/damping.md)); the coarse "
             "version at dp = H/5 is a unit test (tests/test_flume_waves.py, gauge at x = 0.6 m).", ""]
    return _Section("Wave generation (flat flume, linear piston theory)", lines + _provenance_block(res, ["generation"]),
                    [("Wave generation", "mean height, waves 3-6 at x = 2 m", _pct(g["H_error"], 1, True),
                      "within 10 % of H", h_ok, g),
                     ("Wave generation", "mean period", _pct(g["T_error"], 2, True), "within 1 % of T", t_ok, g)],
                    ["generation"])


BREAKWATER_FIGURES = ("fig4_paddle_eta.png", "fig5_paddle_position.png", "fig6_fig7_gauges.png", "fig8_wall_force.png",
                      "fig9_snapshots_pressure.png", "fig9_snapshots_velocity.png", "fig9_snapshots_pressure_B.png",
                      "fig9_snapshots_velocity_B.png", "fig10_gauge_with_without_absorption.png",
                      "fig11_force_with_without_absorption.png")


PAPER_DP = 0.00397


def _bw_cells(recs: list, fn, fmt: str) -> list:
    """One table cell per record: "with / without absorption"."""
    out = []
    for r in recs:
        v = [fn(r[c]) for c in ("absorbing", "none")]
        out.append(" / ".join("n/a" if x is None or not math.isfinite(x) else format(x, fmt) for x in v))
    return out


def _sec_breakwater(res: dict) -> _Section | None:
    keys = _dp_keys(res, "breakwater_dp") or (["breakwater"] if "breakwater" in res else [])
    if not keys:
        return None
    recs = [res[k] for k in reversed(keys)]          # coarsest first, as the table reads
    fin = recs[-1]
    w = fin.get("window") or ("default",)
    lines = ["`cases/breakwater.toml`, after Didier & Neves (2012): regular waves H = 0.10 m, T = 1.3 s in "
             "d = 0.266 m over a 1:3 berm to an impermeable vertical wall at x = 4.36 m; quadratic kernel, "
             "laminar + SPS viscosity, repulsive walls, Shepard filter near the structure only, as the paper. "
             f"Each dp for {fin['tmax']:g} s, once with the absorbing paddle and once with a plain piston; "
             f"analysis window {'-'.join(f'{v:g}' for v in w)} s (the paper: the paddle's motion is regular after "
             "about 15 s). The paper: dp = 3.97 mm, 40 s. Kr is Mansard & Funke's on the gauges at 1.5, 1.69 and "
             "1.95 m; the paddle's own reading is a_R / (H/2), a_R from the rms of eta_R; the force is the "
             "horizontal force per metre of wall, its per-wave peaks over every step where the run recorded "
             "them (else over the probe samples, every 0.01 s). The absorbing paddle's start-up ramp and gauge "
             "distance, measured: [paddle_setup.md](validation/paddle_setup.md).", "",
             "Commands: " + "; ".join(f"`python tools/validate.py --only breakwater --dp {r['dp']:g} "
                                      f"--tmax {r['tmax']:g}`" for r in recs) + ".", "",
             "Each cell: with absorption / without.", "",
             "| quantity | Didier & Neves | " + " | ".join(f"dp = {r['dp']:g} m" for r in recs) + " |",
             "|---|---|" + "---|" * len(recs)]

    def row(label, paper, fn, fmt):
        lines.append(f"| {label} | {paper} | " + " | ".join(_bw_cells(recs, fn, fmt)) + " |")
    row("reflection coefficient, Mansard & Funke", "0.47 / -", lambda x: x["Kr_MF"], ".3f")
    row("the paddle's reading a_R / (H/2)", "0.42 / -", lambda x: x["Kr_paddle"], ".3f")
    row("incident height at the separation gauges (m)", "", lambda x: x["H_incident"], ".4f")
    row("wall force, mean per-wave peak (N/m)", "about 130 / 320", force_peak, ".0f")
    row("the same over the probe samples only (N/m)", "", lambda x: x["force_mean_peak"], ".0f")
    row("wall force, largest (N/m)", "", lambda x: x.get("force_max_steps") if math.isfinite(
        x.get("force_max_steps", math.nan)) else x["force_max"], ".0f")
    row("wave-height variation at x = 2 m (m)", "0.004 / 0.023", lambda x: x["height_variation_2m"], ".4f")
    row("the same over whole waves, period above 0.75 T (m)", "",
        lambda x: x.get("height_variation_2m_whole", math.nan), ".4f")
    row("mean wave height at x = 2 m (m)", "", lambda x: x["H_mean_2m"], ".4f")
    row("mean paddle position (mm)", "", lambda x: 1000 * x["paddle_mean_x"], "+.1f")
    row("mean free surface at the paddle gauge (mm)", "1", lambda x: 1000 * x["mean_eta_paddle"], ".1f")
    lines += ["", "Figures (numbered as the paper's, from dp = " f"{fin['dp']:g} m): "
              + ", ".join(_fig(f) for f in BREAKWATER_FIGURES) + ". Full analysis table at that dp: "
              "[breakwater_table.txt](validation/breakwater_table.txt).", ""]
    summary = []
    a, n = fin["absorbing"], fin["none"]
    at_paper = abs(fin["dp"] - PAPER_DP) < 1e-9
    crit = paper_criteria(fin) if at_paper else None
    if crit is not None:
        names = {"Kr": f"Kr {BW_KR} +- {BW_KR_TOL}", "paddle_reading": f"paddle reading {BW_PADDLE} +- {BW_PADDLE_TOL}",
                 "force_with": f"force with absorption within {BW_FORCE_TOL * 100:.0f} % of {BW_FORCE[0]:.0f} N/m",
                 "force_without": f"force without within {BW_FORCE_TOL * 100:.0f} % of {BW_FORCE[1]:.0f} N/m",
                 "variation_with": f"height variation with absorption at most {BW_VARIATION_WITH} m",
                 "variation_without": f"height variation without at least {BW_VARIATION_WITHOUT} m",
                 "drift": f"mean paddle position within {1000 * BW_DRIFT:g} mm"}
        met = [names[k] for k, v in crit.items() if v]
        missed = [names[k] for k, v in crit.items() if not v]
        lines += [f"At the paper's dp, against the paper's results: met - {'; '.join(met) or 'none'}; "
                  f"not met - {'; '.join(missed) or 'none'}.", ""]
    if len(recs) >= 2:
        p, q = recs[-2], recs[-1]
        changes = []
        for label, fn in (("Kr", lambda x: x["Kr_MF"]), ("mean force peak", force_peak),
                          ("incident height", lambda x: x["H_incident"])):
            for c in ("absorbing", "none"):
                if label == "Kr" and c == "none":
                    continue
                changes.append((f"{label} {'with' if c == 'absorbing' else 'without'}",
                                fn(q[c]) / fn(p[c]) - 1.0))
        ok = all(abs(v) < BW_CONVERGED for _, v in changes)
        lines += [f"From dp = {p['dp']:g} to {q['dp']:g} m: " + ", ".join(f"{k} {_pct(v, 1, True)}" for k, v in changes)
                  + f"; {'all' if ok else 'not all'} within {BW_CONVERGED * 100:.0f} %.", ""]
        summary.append(("Breakwater", f"convergence, dp = {p['dp']:g} to {q['dp']:g} m: Kr, force peak, incident H",
                        f"largest change {_pct(max(abs(v) for _, v in changes), 1)}",
                        f"within {BW_CONVERGED * 100:.0f} %", ok, q))
    summary = [("Breakwater", f"dp = {fin['dp']:g} m: Kr (Mansard & Funke) / paddle reading, with absorption",
                f"{a['Kr_MF']:.3f} / {a['Kr_paddle']:.3f}", "paper: 0.47 / 0.42",
                None if crit is None else crit["Kr"] and crit["paddle_reading"], fin),
               ("Breakwater", f"dp = {fin['dp']:g} m: wall force, mean peak, with / without absorption",
                f"{force_peak(a):.0f} / {force_peak(n):.0f} N/m", "paper: about 130 / 320 N/m",
                None if crit is None else crit["force_with"] and crit["force_without"], fin),
               ("Breakwater", f"dp = {fin['dp']:g} m: wave-height variation at 2 m, with / without",
                f"{a['height_variation_2m']:.4f} / {n['height_variation_2m']:.4f} m", "paper: 0.004 / 0.023 m",
                None if crit is None else crit["variation_with"] and crit["variation_without"], fin),
               *summary]
    return _Section("Breakwater (Didier & Neves 2012)", lines + _provenance_block(res, list(reversed(keys))),
                    summary, list(dict.fromkeys(keys + ["breakwater"])))


def _so_keys(res: dict) -> list:
    keys = [k for k in res if k.startswith("second_order")]
    order = {SO_CASES[c].key_prefix: i for i, c in enumerate(SO_CASES)}
    return sorted(keys, key=lambda k: (order.get(so_prefix(res[k]["case"], "none"), 9), res[k]["control"] != "none",
                                       res[k]["dp"]))


def _sec_second_order(res: dict) -> _Section | None:
    keys = _so_keys(res)
    if not keys:
        return None
    lines = ["A flat flume with a piston, driven once with first-order and once with second-order (Madsen 1971) "
             "motion. The second harmonic along a line of gauges is fitted to C Z_1(x)^2 + F e^{-i k_2 x} (the "
             "bound part scaled by the measured first harmonic, `analysis.second_harmonics`); F is the free "
             "second harmonic, the spurious wave second-order generation is to remove. The window starts when "
             "the free wave has passed the last gauge and ends before the end wall's reflection is back. "
             "**Criterion: |F| at least 3 times smaller with second-order generation.** The correction ratio "
             "(F_2 - F_1)/(-F_1) is what the second-order stroke changed as a share of the free wave it had to "
             "cancel (1 + 0i: exact). The two waves have the same Ursell number, inside Madsen's range:", ""]
    for name in SO_CASES:
        s = next((res[k] for k in keys if res[k]["case"] == name), None)
        if s:
            lines.append(f"- `{name}`: H = {s['height']:g} m, T = {s['period']:g} s, H/d = {s['height'] / D:.2f}, "
                         f"H/L = {s['steepness']:.3f}, Ursell {s['ursell']:.1f} (limit {s['ursell_limit']:.1f}); "
                         f"{s['length']:g} m flume, {len(s['gauges'])} gauges over {s['gauges'][0]:g}-{s['gauges'][-1]:g} m "
                         f"(beat length {s['beat_length']:.2f} m), window {s['window'][0]:g}-{s['window'][1]:g} s; "
                         f"free wave of a first-order piston by the theory {_mm(s['free_theory'])} mm.")
    lines += ["", "Command: `python tools/validate.py --only second_order --so-dp DP --so-case CASE "
              "[--so-control absorbing]`.", "",
              "| case | paddle | dp (m) | free F, first-order (mm) | free F, second-order (mm) | ratio | at least 3 "
              "| correction ratio | model misfit | figure |", "|---|---|---|---|---|---|---|---|---|---|"]
    for k in keys:
        s = res[k]
        c = s["correction_ratio"]
        lines.append(f"| {s['case']} | {'plain piston' if s['control'] == 'none' else 'absorbing'} | {s['dp']:g} | "
                     f"{_mm(s['first']['free_amplitude'])} | {_mm(s['second']['free_amplitude'])} | "
                     f"**{s['free_ratio']:.1f}** | {_yes(s['free_ratio'] >= 3)} | {c[0]:.2f} {c[1]:+.2f}i | "
                     f"{100 * s['first']['residual']:.0f} / {100 * s['second']['residual']:.0f} % | "
                     f"{_fig(so_figure(s), 'figure')} |")
    steep = next((res[k] for k in keys if res[k]["case"] == "steep" and res[k]["control"] == "none"), None)
    if steep:
        f1 = steep["first"]
        mild = [res[k] for k in keys if res[k]["case"] == "mild"]
        missed = [f"{'plain piston' if s['control'] == 'none' else 'absorbing'} at dp {s['dp']:g} m" for s in mild
                  if s["free_ratio"] < 3]
        lines += ["", ("The mild wave meets the criterion in every run, " if not missed else
                       "The mild wave meets the criterion except with the " + ", ".join(missed) + "; it does ")
                  + "better with the absorbing paddle, whose target then holds the Stokes bound harmonic. "
                  "The steep wave (H/L = "
                  f"{steep['steepness']:.3f}) does not: its fitted bound harmonic is "
                  f"{_pct(f1['bound_amplitude'] / f1['stokes_bound_amplitude'] - 1)} above Stokes' second-order value "
                  f"and the two-wave model misses {100 * f1['residual']:.0f} % of its second harmonic, so the wave is "
                  "beyond a second-order theory; the case loader warns when second-order generation is asked "
                  "for above H/L = 0.04."]
    lines.append("")
    summary = []
    for name in SO_CASES:
        s = next((res[k] for k in keys if res[k]["case"] == name and res[k]["control"] == "none"), None)
        if s:
            summary.append((f"Second-order generation, {name} wave", f"free second harmonic, first / second order, "
                            f"dp {s['dp']:g} m", f"{s['free_ratio']:.1f}", "at least 3", s["free_ratio"] >= 3, s))
    return _Section("Second-order generation (Madsen 1971)", lines + _provenance_block(res, keys), summary, keys)


IRR_RECOMMENDED = "irregular_repeats_cubic_gauges4_5to20dp_calibrated_measured_dp0.0085"
IRR_BASELINE = "irregular_dp0.01"               # the wall flume with the case's paddle, quadratic kernel


def _irr_config(r: dict) -> str:
    """A whole-repeat-period or still-water record's configuration in words."""
    absorber = IRR_ABSORBERS[r["absorber"]][3] or "long-wave gain"
    g, n = r.get("gauge_offset", IRR_GAUGE), r.get("gauge_count", 1)
    gauges = f"{n} gauges {g:g}-{_strip_end(g, n):g} dp" if n > 1 else f"gauge {g:g} dp"
    return f"{r['kernel']}, {absorber}, {gauges}"


def _sec_irregular(res: dict) -> _Section | None:
    wall = _wall_flume_runs(res)
    short = [k for k in res if k.startswith("irregular_repeats_")]
    still = [k for k in res if k.startswith("still_")]
    if not (wall or short or still):
        return None
    short.sort(key=lambda k: (k != IRR_RECOMMENDED, abs(res[k]["hs"] - IRR_HS) > 1e-9, res[k]["dp"],
                              res[k]["ratio"]))
    w = irregular_windows()
    lines = [f"An {IRR_LENGTH:g} m flat flume closed by a vertical wall, d = {D} m; a JONSWAP sea (gamma 3.3, seed 1) "
             f"of Hs = {IRR_HS} m (Hs/d = {IRR_HS / D:.2f}) and Tp = {IRR_TP} s made of the harmonics of a repeat "
             "period, so that a window of whole repeat periods holds every component, and the peak, on a Fourier "
             "bin. Mansard & Funke separate the wave leaving the paddle from the wave arriving at it, on gauges at "
             f"{', '.join(f'{v:g}' for v in IRR_SEP)} m (generation, 0.5-3 fp) or on {len(IRR_ARRAY)} gauges every "
             "0.025 m over 0.6-1.05 m (absorption, 0.5-1.5 fp: above 1.5 fp the bound second harmonics, which "
             "travel with their primaries, outweigh the free waves and a linear separation cannot place them).",
             "",
             "- **Generation**: the incident Hm0 and Tp over one repeat period after the ramp, before the wall's "
             "reflection is back, against the target signal. Criteria: Hm0 within 10 %, Tp within 5 %. "
             "*Calibrated*: with the wave maker's gains (`wave.gains`, `pysph-driver calibrate`) made from an "
             "uncalibrated run, as a laboratory calibrates its wave maker.",
             "- **Absorption**: after the target stops and the generated waves have passed the gauges, every wave "
             "leaving the paddle is its reflection of what the wall sent back. Criterion: leaving / arriving Hm0 "
             "below 10 %. A plain piston, which reflects everything, is the control.", ""]
    summary, keys = [], []
    rec = res.get(IRR_RECOMMENDED)
    base = res.get(IRR_BASELINE)
    # generation
    lines += ["### Generation", "", "| configuration | dp (m) | Hm0 error | Tp error | met |", "|---|---|---|---|---|"]
    if rec and "generation" in rec:
        g = rec["generation"]
        ok = abs(g["Hm0_error"]) <= 0.10 and abs(g["Tp_error"]) <= 0.05
        lines.append(f"| **recommended**: {_irr_config(rec)}, calibrated | {rec['dp']:g} | "
                     f"{_pct(g['Hm0_error'], 1, True)} | {_pct(g['Tp_error'], 1, True)} | {_yes(ok)} |")
        summary.append(("Irregular waves, generation", "incident Hm0 / Tp, recommended set-up, calibrated",
                        f"{_pct(g['Hm0_error'], 1, True)} / {_pct(g['Tp_error'], 1, True)}", "within 10 % / 5 %", ok, rec))
    for k, r in wall:
        if _absorber(r) != "long_wave" or _walls(r) != "repulsive" or _kernel(r) != "quadratic":
            continue
        for label, g in (("uncalibrated", r["generation"]), ("calibrated", r.get("generation_calibrated"))):
            if g:
                ok = abs(g["Hm0_error"]) <= 0.10 and abs(g["Tp_error"]) <= 0.05
                lines.append(f"| quadratic kernel, the case's paddle, {label} | {r['dp']:g} | "
                             f"{_pct(g['Hm0_error'], 1, True)} | {_pct(g['Tp_error'], 1, True)} | {_yes(ok)} |")
        keys.append(k)
    if base:
        g = base["generation"]
        summary.append(("Irregular waves, generation", f"incident Hm0, quadratic kernel, uncalibrated, dp {base['dp']:g} m",
                        _pct(g["Hm0_error"], 1, True), "within 10 %", abs(g["Hm0_error"]) <= 0.10, base))
    lines += ["", "Uncalibrated, the flume loses 11-20 % of Hm0 between the paddle and the gauges, more for the "
              "shorter components (the damping of [damping.md](validation/damping.md)); the calibration takes it "
              "out. Tp is on the target's bin in every run. "
              + (f"Figure (spectra and windows of `{IRR_BASELINE}`): {_fig(IRR_BASELINE + '.png')}."
                 if base else ""), ""]
    # absorption over whole repeat periods
    if short:
        lin = res[short[0]]["linear_flume_perfect_absorber"]
        lines += ["### Absorption over whole repeat periods", "",
                  f"Repeat period {IRR_SHORT['repeat']:g} s (5 Tp), target stopped at {IRR_SHORT['stop']:g} s; the "
                  f"separation over one repeat period starting every 0.1 s from {IRR_SHORT['starts'][0]:g} to "
                  f"{IRR_SHORT['starts'][-1]:g} s, the leaving and arriving Hm0 pooled over the "
                  f"{len(IRR_SHORT['starts'])} windows. On a linear flume with a perfect absorber this measure reads "
                  + " / ".join(_pct(lin[d]) for d in ("0", "0.1", "0.2")) + " (damping 0 / 0.1 / 0.2 per metre at fp; "
                  "`tools/irregular_synthetic.py`). Generation over one repeat period from "
                  f"{_short_generation_window()[0]:g} s. The recommended set-up is the cubic-spline kernel (its waves "
                  "follow linear dispersion, docs/methods.md section 2), the absorber's dispersive gain fitted to the "
                  "measured paddle (`pysph-driver paddle-response`, then `paddle.absorber_response`), a strip of 4 "
                  "absorption gauges, and the wave maker calibrated once.", "",
                  "Command: `python tools/validate.py --only irregular_absorption --irr-dp DP --irr-kernel cubic "
                  "--irr-absorber ABSORBER [--irr-gauge-count N] [--irr-calibrated]` (the lines below give each one's).", "",
                  "| configuration | dp (m) | Hs (m) | calibrated | Hm0 arriving, leaving (mm) | leaving / arriving "
                  "| below 10 % | generation Hm0 / Tp error |", "|---|---|---|---|---|---|---|---|"]
        for k in short:
            r = res[k]
            g = r.get("generation")
            gen = (f"{_pct(g['Hm0_error'], 1, True)} / {_pct(g['Tp_error'], 1, True)}" if g else "not measured")
            name = f"**{_irr_config(r)}**" if k == IRR_RECOMMENDED else _irr_config(r)
            lines.append(f"| {name} | {r['dp']:g} | {r['hs']:g} | {'yes' if r.get('calibrated') else 'no'} | "
                         f"{_mm(r['Hm0_towards_paddle'])}, {_mm(r['Hm0_from_paddle'])} | **{_pct(r['ratio'])}** | "
                         f"{_yes(r['ratio'] < 0.10)} | {gen} |")
        if rec:
            summary.append(("Irregular waves, absorption", "leaving / arriving Hm0, recommended set-up",
                            _pct(rec["ratio"]), "below 10 %", rec["ratio"] < 0.10, rec))
        plain = res.get("irregular_repeats_cubic_delay_dp0.01")
        if plain:
            summary.append(("Irregular waves, absorption", "the same, plain set-up: one gauge at 5 dp, uncalibrated, dp 0.01 m",
                            _pct(plain["ratio"]), "below 10 %", plain["ratio"] < 0.10, plain))
        small = [res[k] for k in short if abs(res[k]["hs"] - IRR_HS) > 1e-9]
        lines += [""]
        if rec and "per_frequency" in rec:
            pf = rec["per_frequency"]
            lines.append("Per Fourier bin, leaving / arriving for the recommended set-up: "
                         + ", ".join(f"{100 * a / b:.0f} % ({f:.2f} Hz)" for f, a, b in
                                     zip(pf["f"], pf["leaving"], pf["arriving"]))
                         + "; the lowest bin carries little energy.")
            lines.append("")
        if small:
            lines.append(f"On the smaller sea (Hs = {small[0]['hs']:g} m) every set-up reads more: what leaves the "
                         f"paddle ({min(_mm(r['Hm0_from_paddle']) for r in small)}-"
                         f"{max(_mm(r['Hm0_from_paddle']) for r in small)} mm) hardly depends on what arrives, "
                         "and the still-water runs below show where it comes from.")
        lines.append("")
        keys += short
    # the first measure and the variants it was read on
    other = [(k, r) for k, r in wall if k not in keys]
    if other or wall:
        lines += ["### Superseded: absorption over one 8.5 s window", "",
                  f"The first measure (repeat period {IRR_REPEAT:g} s, target stopped at {w['stop_time']:g} s, "
                  f"window {w['absorption'][0]:g}-{w['absorption'][1]:g} s) cannot resolve a reflection under 10 %: "
                  "the arriving wave is not stationary over a window shorter than its repeat period, and on the "
                  "linear flume a perfect absorber reads 16-19 % on it (`tools/irregular_synthetic.py`). What it "
                  "gave (leaving / arriving Hm0, 0.5-1.5 fp unless stated):", ""]
        for k, r in wall:
            a = r["absorption"]
            ab = a["absorbing"]
            first = ab.get("ratio_first_order_array", ab.get("ratio_first_order"))
            fig = ""
            what = (f"{_walls(r)} walls, {_kernel(r)} kernel, {IRR_ABSORBERS[_absorber(r)][3] or 'long-wave gain'}"
                    + (f", {len(ab['array_gauges'])}-gauge array" if "array_gauges" in ab else ""))
            val = (f"{_pct(first)}" if first is not None else f"{_pct(ab['ratio'])} over 0.5-3 fp")
            ctl = f"; plain piston {_pct(a['none']['ratio'])} over 0.5-3 fp" if "none" in a else ""
            why = {"dynamic": ": over dynamic boundary particles the water level creeps up and the absorber reads "
                              "it as a reflected wave",
                   "extrapolated": ": walls held at the fluid's pressure damp as much as repulsive ones, "
                                   f"and the arriving {_mm(ab['Hm0_towards_paddle'], 1)} mm is at the noise"}.get(_walls(r), "")
            lines.append(f"- {what}, dp {r['dp']:g} m: {val}{ctl}{why}.{fig}")
            if k not in keys:
                keys.append(k)
        beach = res.get("irregular_beach_design_dp0.02")
        if beach:
            bg = beach["generation"]
            lines.append(f"- The first design (a 12 m beach flume for the generation, a 6 m wall flume for the "
                         f"absorption, dp 0.02 m): Hm0 {_pct(bg['Hm0_error'], 1, True)} against the nominal Hs but "
                         f"{_pct(bg['Hm0_incident'] / bg['Hm0_target_record'] - 1, 1, True)} against the target signal "
                         "over its window: with the components between Fourier bins a record of a minute is not the "
                         "target spectrum. Replaced by the repeat-period design.")
            keys.append("irregular_beach_design_dp0.02")
        lines.append("")
    # still water
    if still:
        still.sort(key=lambda k: (res[k]["control"] != "none", res[k].get("gauge_offset", IRR_GAUGE)))
        s0 = res[still[0]]
        lines += ["### The wall flume in still water", "",
                  f"The whole-repeat-period design with a sea of Hs = {1e3 * STILL_HS:g} mm: what leaves the paddle "
                  "over the same windows is what the flume and its paddle make by themselves. Beside the array's "
                  f"pooled Hm0 (0.5-1.5 fp), over {s0['spectra_window'][0]:g}-{s0['spectra_window'][1]:g} s: the "
                  "paddle gauge's Hm0, and that of the wave Biesel's piston theory makes of the paddle's motion.", "",
                  "| paddle | leaving / arriving Hm0 (mm) | separation residual (mm) | paddle gauge (mm) "
                  "| wave of the paddle's motion (mm) |", "|---|---|---|---|---|"]
        for k in still:
            c = res[k]
            who = ("plain piston (at rest)" if c["control"] == "none" else f"absorbing: {_irr_config(c)}")
            lines.append(f"| {who}, dp {c['dp']:g} m | {_mm(c['Hm0_from_paddle'])} / {_mm(c['Hm0_towards_paddle'])} | "
                         f"{_mm(c['Hm0_noise'])} | {_mm(c['Hm0_paddle_gauge'])} | {_mm(c['Hm0_radiated_by_motion'])} |")
        lines += ["", "The surface within a few dp of the paddle moves in the wave band several times more than "
                  "the waves a metre away, even in front of a piston at rest; the absorbing paddle answers that "
                  "motion and sends out a wave of its own, less with its gauge further out. That wave is a floor "
                  "under what the absorption measure can show at dp = 0.01 m; it has not been measured at a "
                  "finer dp.", ""]
        keys += still
    return _Section("Irregular waves (JONSWAP): generation and absorption", lines + _provenance_block(res, keys),
                    summary, keys + (["irregular"] if "irregular" in res else []))


def _sec_overtopping(res: dict) -> _Section | None:
    o = res.get("overtopping")
    if not o:
        return None
    runs = _overtopping_runs(res)
    n_win = sum(1 for t0 in o["event_start"] if o["window"][0] <= t0 < o["window"][1])
    ok = o["max_abs_mismatch_particles"] <= 1.0
    e71, e75 = o["eurotop"]["7.1"], o["eurotop"]["7.5"]
    lines = ["`cases/overtopping.toml`: a caisson with a 0.2 m crest, freeboard Rc = "
             f"{o['rc']:.3f} m (Rc/H = {o['rc'] / H:.2f}), regular waves H = {H} m, T = {T} s in d = {D} m, absorbing "
             "paddle; the basin behind the caisson starts dry. A gauge on the middle of the crest integrates the "
             "discharge every step; the check is the fluid volume found behind the gauge line (bookkeeping). "
             "**Criterion: the two agree within one particle volume (dp^2) per event.** The mean discharge is "
             f"taken over {o['window'][0]:g}-{o['window'][1]:g} s, once the train is steady at the caisson.", "",
             "Command: `python tools/validate.py --only overtopping --ot-dp DP`.", "",
             "| dp (m) | Rc / dp | events | largest gauge - bookkeeping per event (dp^2) | met | mean discharge (l/s/m) "
             "| incident H (m) |", "|---|---|---|---|---|---|---|"]
    for _k, c in runs:
        lines.append(f"| {c['dp']:g} | {c['rc'] / c['dp']:.1f} | {c['n_events']} | {c['max_abs_mismatch_particles']:.2f} | "
                     f"{_yes(c['max_abs_mismatch_particles'] <= 1.0)} | {1000 * c['q_mean']:.2f} | {c['H_incident']:.4f} |")
    lines += ["", f"At dp = {o['dp']:g} m, over the whole run the gauge counts {o['total_volume']:.5f} m^3/m against "
              f"{o['total_bookkeeping']:.5f} m^3/m ({o['total_mismatch_particles']:+.2f} particle volumes); "
              f"{n_win} events in the window give **{1000 * o['q_mean']:.2f} l/s/m**. EurOtop 2018 for the measured "
              f"incident height ({o['H_incident']:.3f} m): Eq. 7.1 (vertical wall, no influencing foreshore) "
              f"{1000 * e71['q']:.2f} l/s/m (one sigma {1000 * e71['q_low']:.2f}-{1000 * e71['q_high']:.2f}), Eq. 7.5 "
              f"(influencing foreshore, non-impulsive) {1000 * e75['q']:.2f} ({1000 * e75['q_low']:.2f}-"
              f"{1000 * e75['q_high']:.2f}). The formulas are for irregular waves and a storm mean, with a spread "
              "of heights; with a regular wave every wave reaches the crest, and at this Rc/H they are at the edge "
              "of their data, so the comparison is indicative."]
    if len(runs) > 1:
        q = {c["dp"]: c["q_mean"] for _k, c in runs}
        d = sorted(q)
        lines.append("")
        lines.append(f"The discharge is **not converged in dp**: from dp = {d[1]:g} to {d[0]:g} m it still rises by "
                     f"{_pct(q[d[0]] / q[d[1]] - 1, 0)}; at Rc below one dp the repulsive crest holds the water back. "
                     "A freeboard of a few particle spacings at least is needed.")
    lines.append("")
    keys = [k for k, _c in runs]
    return _Section("Overtopping of a low-crested caisson", lines + _provenance_block(res, keys),
                    [("Overtopping", f"gauge against bookkeeping per event, dp {o['dp']:g} m",
                      f"{o['max_abs_mismatch_particles']:.2f} dp^2", "at most 1 dp^2", ok, o),
                     ("Overtopping", f"mean discharge, dp {o['dp']:g} m", f"{1000 * o['q_mean']:.2f} l/s/m",
                      f"EurOtop Eq. 7.5: {1000 * e75['q']:.2f} l/s/m ({1000 * e75['q_low']:.2f}-{1000 * e75['q_high']:.2f})",
                      None, o)],
                    keys + ["overtopping"])


def _sec_density(res: dict) -> _Section | None:
    dn = res.get("density")
    if not dn:
        return None
    v = dn["variants"]
    lines = [f"`cases/breakwater.toml` with the absorbing paddle at dp = {dn['dp']:g} m for {dn['tmax']:g} s, with "
             "the Shepard filter near the structure (the case, the paper's choice), the filter everywhere, and "
             "delta-SPH density diffusion (Molteni & Colagrossi 2009, delta = 0.1) instead. Measured: the mean "
             f"zero-crossing wave height along the flume over {dn['window'][0]:g}-{dn['window'][1]:g} s (in front "
             "of a reflective wall, a partial standing wave) and the noise on the wall force (rms of F minus its "
             "running mean over T/10). A comparison, without a criterion.", "",
             f"Command: `python tools/validate.py --only density --density-dp {dn['dp']:g} --density-tmax {dn['tmax']:g}`.", "",
             "| treatment | " + " | ".join(f"H at {x:g} m" for x in dn["gauges"]) + " | force noise (N/m) | "
             "noise / mean peak | Kr |", "|---|" + "---|" * (len(dn["gauges"]) + 3)]
    for name, c in v.items():
        lines.append(f"| {name} | " + " | ".join(f"{h:.4f}" for h in c["H_mean"]) +
                     f" | {c['force_noise_rms']:.1f} | {_pct(c['noise_over_peak'])} | {c['Kr_MF']:.3f} |")
    lines += ["", "At this resolution the treatment matters less than dp: all three lose about 40 % of the height "
              "between 0.5 and 3.5 m (the damping of [damping.md](validation/damping.md)). delta-SPH damps most and "
              "gives the noisiest wall force. The comparison at dp = 0.01 m has not been made. "
              f"Figure: {_fig('density_treatments.png')}.", ""]
    return _Section("Density treatments (breakwater case)", lines + _provenance_block(res, ["density"]),
                    [("Density treatments", "wall-force noise / mean peak: "
                      + ", ".join(v.keys()), " / ".join(_pct(c["noise_over_peak"]) for c in v.values()),
                      "a comparison", None, dn)],
                    ["density"])


def _config_text(c: dict) -> str:
    k = c["configuration"]
    kernel = {"wendland": "Wendland", "cubic": "cubic-spline"}.get(k["kernel"], k["kernel"])
    visc = {"laminar_sps": "laminar + SPS", "laminar": "laminar viscosity",
            "artificial": f"artificial viscosity alpha = {k.get('alpha', 'n/a')}"}.get(k["viscosity"], k["viscosity"])
    walls = {"repulsive": "repulsive walls", "mdbc": "mDBC walls"}.get(k["boundary"], f"{k['boundary']} walls")
    diff = {"fourtakas": ", Fourtakas diffusion", "molteni": ", delta-SPH"}.get(k["density_diffusion"], "")
    settle = f", {k['settle']:g} s settling" if k.get("settle") else ""
    return f"{kernel} kernel, {visc}, {walls}{diff}{settle}"


def _dp_keys(res: dict, prefix: str) -> list:
    """The keys of the records kept per dp under prefix, finest first."""
    return sorted((k for k in res if k.startswith(prefix)), key=lambda k: res[k]["dp"])


def _sec_propagation(res: dict) -> _Section | None:
    keys = _dp_keys(res, "propagation_dp")
    if not keys:
        return None
    lines = ["The 12 m flat flume of `cases/flat_flume.toml` (d = 0.266 m, H = 0.10 m, T = 1.3 s, plain piston, "
             "gauges every 0.5 m) with the paper's set-up and with the recommended one "
             "(`cases/breakwater_recommended.toml`'s physics). At each gauge the height is twice the amplitude of "
             "the fundamental, fitted with the second harmonic over whole periods from one period after the ramped "
             "front has passed (group velocity) until one period before the end wall's reflection could arrive "
             "(phase velocity). The generated height at 0.5 m is compared with Biesel's for the stroke the paddle "
             "made. Criteria (for the recommended set-up at dp = 0.01 m): the height at 1, 2, 3 and 4 m within "
             "3 % of that at 0.5 m, and the height at 0.5 m within 5 % of Biesel's.", ""]
    summary = []
    for key in keys:
        p = res[key]
        lines += [f"Command: `python tools/validate.py --only propagation --prop-dp {p['dp']:g}` "
                  f"(or `python tools/flat_flume.py run`/`analyse`).", "",
                  "| set-up | H(0.5) (m) | Biesel (m) | H(0.5) / Biesel | H(1)/H(0.5) | H(2)/H(0.5) | H(3)/H(0.5) | "
                  "H(4)/H(0.5) | heights kept (3 %) | generation (5 %) |", "|---|---|---|---|---|---|---|---|---|---|"]
        for name, c in p["configs"].items():
            r = c["ratio_to_first"]
            i0 = int(np.argmin(np.abs(np.array(c["gauges"]) - 0.5)))
            lines.append(f"| {name}: {_config_text(c)} | {c['heights'][i0]:.4f} | {c['biesel_height']:.4f} | "
                         f"{c['generation_ratio']:.3f} | " + " | ".join(f"{r[x]:.3f}" for x in ("1", "2", "3", "4"))
                         + f" | {_yes(c['criteria']['keep_3pc_at_1_to_4m'])} | {_yes(c['criteria']['generation_within_5pc'])} |")
            worst = max(abs(r[x] - 1.0) for x in ("1", "2", "3", "4"))
            if name == "recommended":
                summary.append(("Propagation, 12 m flat flume", f"recommended set-up, dp = {p['dp']:g} m: H(1-4 m) / H(0.5 m)",
                                f"worst {_pct(-worst, 1)}", "within 3 %", c["criteria"]["keep_3pc_at_1_to_4m"], p))
                summary.append(("Propagation, 12 m flat flume", f"recommended set-up, dp = {p['dp']:g} m: H(0.5 m) / Biesel",
                                _pct(c["generation_ratio"] - 1.0, 1, True), "within 5 %",
                                c["criteria"]["generation_within_5pc"], p))
        heights = " / ".join(f"{name}: " + ", ".join("n/a" if h is None else f"{h:.4f}" for h in c["heights"][:11])
                             for name, c in p["configs"].items())
        figure = _fig(f"propagation_dp{p['dp']:g}.png")
        lost = {name: 1.0 - c["ratio_to_first"]["4"] for name, c in p["configs"].items()}
        lines += ["", f"Heights at 0.5, 1, ..., 5.5 m (m) - {heights}. Figure: {figure}.", ""]
        rec = p["configs"].get("recommended", {})
        if rec.get("second_heights"):
            h1, h2 = (np.array([np.nan if v is None else v for v in rec[k][:11]]) for k in ("heights", "second_heights"))
            lo, hi = int(np.nanargmin(h2)), int(np.nanargmax(h2))
            r = float(np.corrcoef(h1[np.isfinite(h1 + h2)], h2[np.isfinite(h1 + h2)])[0, 1])
            lines += ["The height of the second harmonic at the same gauges (recommended set-up, m): "
                      + ", ".join("n/a" if v is None else f"{v:.4f}" for v in rec["second_heights"][:11])
                      + f". A first-order piston also makes a free second harmonic, which beats with the bound one "
                      f"along the flume (the beat length is 2.1 m for this wave) and trades energy with the "
                      f"fundamental: the second harmonic is highest at {c['gauges'][hi]:g} m and lowest at "
                      f"{c['gauges'][lo]:g} m, and the fundamental's height moves against it (correlation "
                      f"{r:+.2f} over 0.5-5.5 m). So the heights above swing with the beat as well as falling with "
                      "the damping, and H(x)/H(0.5 m) mixes the two.", ""]
        if {"paper", "recommended"} <= set(lost):
            def names(which):
                return " and ".join(f"the {n} set-up" for n in which) or "neither set-up"
            kept = [n for n, c in p["configs"].items() if c["criteria"]["keep_3pc_at_1_to_4m"]]
            low = [n for n, c in p["configs"].items() if c["generation_ratio"] is not None and c["generation_ratio"] < 1.0]
            lines += [f"Between 0.5 and 4 m the paper's set-up loses {_pct(lost['paper'], 0)} of the height, the "
                      f"recommended one {_pct(lost['recommended'], 0)}. Kept within the 3 % asked at this dp: "
                      f"{names(kept)}; less than Biesel's height at 0.5 m: {names(low)}.", ""]
    return _Section("Wave propagation along a flat flume", lines + _provenance_block(res, keys), summary, keys)


def _sec_rest(res: dict) -> _Section | None:
    keys = _dp_keys(res, "breakwater_at_rest_dp")
    if not keys:
        return None
    lines = ["The breakwater flume with the paddle still (wave height 1e-9 m) for 10 s, with the paper's set-up "
             "(`cases/breakwater.toml`) and the recommended one (`cases/breakwater_recommended.toml`). From 2 s on: "
             "the 99th percentile and the maximum of the fluid particles' speed at every snapshot (every 0.5 s) "
             "against 0.005 and 0.02 sqrt(g d) (8 and 32 mm/s); the free surface at the case's gauges against its "
             "level at t = 0 (within 1 mm); the fluid particles inside a solid (the run's monitor: none); the mean "
             "horizontal force on the breakwater wall against rho g h^2 / 2 over the crest, within 2 %, h the height "
             "over the crest of the level the gauges read at t = 0 (the still-water depth, 0.266 m, rounded to the "
             "lattice's rows; 0.085 m and 35.4 N/m for the case's depth).", ""]
    summary = []
    for key in keys:
        p = res[key]
        lines += [f"Command: `python tools/validate.py --only breakwater_at_rest --rest-dp {p['dp']:g}` "
                  f"(or `python tools/still_water.py run`/`analyse`).", "",
                  "| set-up | speed p99 / sqrt(gd) | max / sqrt(gd) | surface (mm) | inside solids | wall force / "
                  "hydrostatic | all met |", "|---|---|---|---|---|---|---|"]
        for name, c in p["configs"].items():
            ok = all(c["criteria"].values())
            lines.append(f"| {name}: {_config_text(c)} | {c['speed_p99_max']:.4f} | {c['speed_max']:.4f} | "
                         f"{1e3 * c['level_deviation_m']:.2f} | {c['inside_solids_max']} | "
                         f"{c['wall_force_ratio']:.3f} ({c['wall_force']:.1f} / {c['wall_force_hydrostatic']:.1f} N/m) | {_yes(ok)} |")
            summary.append(("Still water, breakwater flume", f"{name} set-up, dp = {p['dp']:g} m: speeds, level, "
                            "leaks, wall force", "misses: " + ", ".join(k.replace("_", " ") for k, v in c["criteria"].items() if not v) if not all(c["criteria"].values()) else "all within",
                            "p99 < 8 mm/s, max < 32 mm/s, 1 mm, none, 2 %", ok, p))
        lines.append("")
    return _Section("Still water in the breakwater flume", lines + _provenance_block(res, keys), summary, keys)


def _sec_breakwater_recommended(res: dict) -> _Section | None:
    keys = _dp_keys(res, "breakwater_recommended_dp")
    if not keys:
        return None
    lines = ["`cases/breakwater_recommended.toml`: the breakwater flume of the section above with the recommended "
             "set-up, 40 s with the absorbing paddle and with a plain piston, analysed in the same window. "
             f"Criteria, from the paper's results: Kr (Mansard & Funke) {BW_KR} +- {BW_KR_TOL}; the wall force's mean "
             f"per-wave peak within {BW_FORCE_TOL * 100:.0f} % of {BW_FORCE[0]:.0f} N/m with absorption and "
             f"{BW_FORCE[1]:.0f} N/m without; the wave-height variation at x = 2 m at most {BW_VARIATION_WITH} m with "
             f"absorption and at least {BW_VARIATION_WITHOUT} m without.", ""]
    summary = []
    for key in keys:
        b = res[key]
        a, n, c = b["absorbing"], b["none"], b["criteria"]
        lines += [f"Command: `python tools/validate.py --only breakwater_recommended --dp {b['dp']:g} "
                  f"--tmax {b['tmax']:g}`.", "",
                  "| quantity | with absorption | without | criterion (with / without) | met |", "|---|---|---|---|---|",
                  f"| reflection coefficient, Mansard & Funke | {a['Kr_MF']:.3f} | {n['Kr_MF']:.3f} | "
                  f"{BW_KR} +- {BW_KR_TOL} / - | {_yes(c['Kr'])} |",
                  f"| wall force, mean per-wave peak | {force_peak(a):.0f} N/m | {force_peak(n):.0f} N/m | "
                  f"{BW_FORCE[0]:.0f} / {BW_FORCE[1]:.0f} N/m +- {BW_FORCE_TOL * 100:.0f} % | "
                  f"{_yes(c['force_with'])} / {_yes(c['force_without'])} |",
                  f"| the same after a 0.1 s running mean (the impacts, 10-30 ms long, smoothed out) | "
                  f"{a.get('force_mean_peak_smoothed', math.nan):.0f} N/m | "
                  f"{n.get('force_mean_peak_smoothed', math.nan):.0f} N/m | | |",
                  f"| wave-height variation at x = 2 m | {a['height_variation_2m']:.4f} m | "
                  f"{n['height_variation_2m']:.4f} m | at most {BW_VARIATION_WITH} / at least {BW_VARIATION_WITHOUT} m | "
                  f"{_yes(c['variation_with'])} / {_yes(c['variation_without'])} |",
                  f"| the same over whole waves (longer than 0.75 T) | {a['height_variation_2m_whole']:.4f} m | "
                  f"{n['height_variation_2m_whole']:.4f} m | | |",
                  f"| mean wave height at x = 2 m | {a['H_mean_2m']:.4f} m | {n['H_mean_2m']:.4f} m | | |",
                  f"| incident height (Mansard & Funke) | {a['H_incident']:.4f} m | {n['H_incident']:.4f} m | | |",
                  f"| mean paddle position (drift) | {1000 * a['paddle_mean_x']:+.1f} mm | "
                  f"{1000 * n['paddle_mean_x']:+.1f} mm | | |", ""]
        summary.append(("Breakwater, recommended set-up", f"dp = {b['dp']:g} m: Kr, wall force with / without, "
                        "height variation with / without",
                        f"{a['Kr_MF']:.3f}; {force_peak(a):.0f} / {force_peak(n):.0f} N/m; "
                        f"{a['height_variation_2m']:.4f} / {n['height_variation_2m']:.4f} m",
                        "the paper's tolerances", all(c.values()), b))
    return _Section("Breakwater with the recommended set-up", lines + _provenance_block(res, keys), summary, keys)


_SECTIONS = (_sec_dam_break, _sec_generation, _sec_breakwater, _sec_second_order, _sec_irregular,
             _sec_overtopping, _sec_density, _sec_propagation, _sec_rest, _sec_breakwater_recommended)


def _anchor(title: str) -> str:
    import re
    return re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-")


def render_report(results: dict) -> str:
    """docs/validation.md from the records."""
    sections = [s for s in (f(results) for f in _SECTIONS) if s is not None]
    shown = {k for s in sections for k in s.keys}
    rest = [k for k in results if k not in shown]
    if rest:
        sections.append(_Section("Other records", ["Records the sections above do not show.", "",
                                                   *(_prov_line(k, results[k]) for k in rest), ""], [], rest))
    lines = ["# Validation", "",
             "The validation cases of the flume: for each, its set-up, the command that remakes it, the result "
             "beside its criterion or reference, its figure, and where the numbers come from. This file is "
             "generated from the records in `docs/validation/results.json` by `python tools/validate.py --report`; "
             "the figures are in `docs/validation/figures/`.", "",
             "Each record names the commit of the code that made it, its date, the CPU model, the thread count, "
             "the wall time and the command. A record is *reproduced by the current code* when the code "
             "(fortran/, pysph_driver/, meson.build, meson.options) is unchanged since its commit; otherwise it "
             "is marked as not re-run with the current code. Wall times depend on the CPU and on what else ran "
             "beside them; records made before runs kept their machine say \"CPU not recorded\".", "",
             "| case | quantity | result | criterion / reference | met? | current code | section |",
             "|---|---|---|---|---|---|---|"]
    for i, s in enumerate(sections, 1):
        s.title = f"{i}. {s.title}"
        for case, quantity, result, crit, met, rec in s.summary:
            lines.append(f"| {case} | {quantity} | {result} | {crit} | "
                         f"{'-' if met is None else _yes(met)} | {'yes' if reproduced(rec)[0] else 'no'} | "
                         f"[{i}](#{_anchor(s.title)}) |")
    lines.append("")
    for s in sections:
        lines += [f"## {s.title}", "", *s.lines]
    while lines and lines[-1] == "":
        lines.pop()
    return "\n".join(lines) + "\n"


def write_report(results: dict) -> None:
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(render_report(results))
    print(f"wrote {REPORT}")


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description="The validation runs and docs/validation.md.")
    ap.add_argument("--only", choices=("dam_break", "generation", "breakwater", "second_order", "overtopping",
                                       "irregular", "irregular_absorption", "still_water", "density",
                                       "propagation", "breakwater_at_rest", "breakwater_recommended"))
    ap.add_argument("--report", action="store_true",
                    help="rewrite the report from the records only (no runs)")
    ap.add_argument("--runs", type=Path, default=RUNS, help="directory of the runs")
    ap.add_argument("--results", type=Path, default=RESULTS, help="the records (JSON)")
    ap.add_argument("--report-to", type=Path, default=REPORT,
                    help="the report; its figures and the breakwater table go to <stem>/ beside it")
    ap.add_argument("--irr-dp", type=float, default=H / 5, help="dp of the irregular-wave runs")
    ap.add_argument("--irr-controls", default="absorbing,none",
                    help="irregular: the paddles run in the wall flume (absorbing first; none is the control)")
    ap.add_argument("--irr-boundary", choices=IRR_WALLS, default="repulsive",
                    help="irregular: the walls of the wall flume (bed, paddle, end wall)")
    ap.add_argument("--irr-absorber", choices=tuple(IRR_ABSORBERS), default="long_wave",
                    help="irregular: the absorbing paddle's variant: delay (it reads its gauge D/sqrt(g d) earlier, "
                         "paddle.absorber_delay), dispersive (paddle.absorber_gain) or measured (the "
                         "dispersive gain fitted to the paddle response IRR_RESPONSE)")
    ap.add_argument("--irr-absorber-delay", action="store_true", help="the same as --irr-absorber delay")
    ap.add_argument("--irr-kernel", choices=IRR_KERNELS, default="quadratic",
                    help="kernel of the wall flume: the paper's quadratic, or the cubic spline (docs/methods.md section 2)")
    ap.add_argument("--irr-array", action="store_true",
                    help="irregular: the gauge array IRR_ARRAY as well, and the absorption also separated on it")
    ap.add_argument("--irr-hs", type=float, default=IRR_HS,
                    help="irregular_absorption: the target's Hs (m); the wall flume's own unless asked")
    ap.add_argument("--irr-calibrated", action="store_true",
                    help="irregular: the generation again with the flume's calibration from the run at --irr-dp; "
                         "irregular_absorption: the run with the calibration from the uncalibrated one")
    ap.add_argument("--irr-gauge-offset", type=float, default=IRR_GAUGE,
                    help="irregular_absorption, still_water: the absorbing paddle's gauge, dp in front of it")
    ap.add_argument("--irr-gauge-count", type=int, default=1,
                    help="irregular_absorption, still_water: a strip of this many absorption gauges, "
                         f"{IRR_GAUGE_SPACING:g} dp apart from --irr-gauge-offset on, their mean used")
    ap.add_argument("--irr-gains-from", default=None,
                    help="irregular_absorption with --irr-calibrated: the gains of this results.json record")
    ap.add_argument("--still-control", choices=("absorbing", "none"), default="absorbing",
                    help="still_water: the paddle (absorbing, with --irr-absorber and --irr-kernel; or a plain piston)")
    ap.add_argument("--density-dp", type=float, default=0.02, help="dp of the density-treatment runs")
    ap.add_argument("--density-tmax", type=float, default=20.0, help="flume time of the density-treatment runs")
    ap.add_argument("--ot-dp", type=float, default=H / 5, help="dp of the overtopping run")
    ap.add_argument("--prop-dp", type=float, default=H / 10, help="dp of the flat-flume propagation runs (m)")
    ap.add_argument("--rest-dp", type=float, default=H / 10, help="dp of the still-water breakwater runs (m)")
    ap.add_argument("--so-dp", type=float, default=H / 5, help="dp of the second-order runs")
    ap.add_argument("--so-case", choices=("both", *SO_CASES), default="both",
                    help="which second-order case to run")
    ap.add_argument("--so-control", choices=("none", "absorbing"), default="none",
                    help="paddle control of the second-order runs (none: a plain piston)")
    ap.add_argument("--tmax", type=float, default=40.0, help="breakwater: flume time (s)")
    ap.add_argument("--dp", type=float, default=0.01, help="breakwater: particle spacing (m)")
    ap.add_argument("--threads", type=int, default=2)
    return ap


def main(argv: list[str] | None = None) -> int:
    global RUNS, RESULTS, REPORT, FIGS
    args = parser().parse_args(argv)
    RUNS, RESULTS, REPORT = args.runs.resolve(), args.results.resolve(), args.report_to.resolve()
    FIGS = REPORT.parent / REPORT.stem / "figures"
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    if args.report:
        if args.only:
            raise SystemExit("--report writes the report from the records only: not with --only")
        write_report(results)
        return 0
    if args.irr_hs != IRR_HS and args.only != "irregular_absorption":
        raise SystemExit("--irr-hs: only with --only irregular_absorption")
    if args.irr_gains_from and not (args.irr_calibrated and args.only == "irregular_absorption"):
        raise SystemExit("--irr-gains-from: only with --only irregular_absorption --irr-calibrated")
    if args.irr_gauge_offset != IRR_GAUGE and args.only not in ("irregular_absorption", "still_water"):
        raise SystemExit("--irr-gauge-offset: only with --only irregular_absorption or still_water")
    if args.irr_gauge_count != 1 and args.only not in ("irregular_absorption", "still_water"):
        raise SystemExit("--irr-gauge-count: only with --only irregular_absorption or still_water")
    if not 1 <= args.irr_gauge_count <= 64:
        raise SystemExit(f"--irr-gauge-count: {args.irr_gauge_count} is not between 1 and 64")
    if not 0.0 < args.irr_hs < 0.5 * D:
        raise SystemExit(f"--irr-hs: {args.irr_hs:g} m is not between 0 and half the depth ({0.5 * D:g} m)")
    RUNS.mkdir(parents=True, exist_ok=True)
    FIGS.mkdir(parents=True, exist_ok=True)
    made: dict = {}
    if args.only in (None, "dam_break"):
        print("dam break (SPHysics Case1):")
        made["dam"] = dam_break(args.threads)
        made["dam"]["provenance"] = _provenance("dam_break")
    if args.only in (None, "generation"):
        print("generation:")
        made["gen"] = generation(H / 10, args.threads)
        made["gen"]["provenance"] = _provenance("generation")
    if args.only in (None, "breakwater"):
        print("breakwater:")
        # the paper's figures and the full table from the finest dp on record
        kept = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
        dps = [v["dp"] for k, v in kept.items() if k.startswith("breakwater_dp") or k == "breakwater"]
        made["bw"] = breakwater(args.dp, args.tmax, args.threads, figures=args.dp <= min(dps, default=args.dp))
        made["bw"]["provenance"] = _provenance("breakwater")
    if args.only in (None, "second_order"):
        made["so"] = []
        for name in (SO_CASES if args.so_case == "both" else (args.so_case,)):
            print(f"second order ({name}):")
            made["so"].append(second_order(args.so_dp, args.threads, SO_CASES[name], args.so_control))
            made["so"][-1]["provenance"] = _provenance("second_order")
    if args.only in (None, "overtopping"):
        print("overtopping:")
        made["ot"] = overtopping(args.ot_dp, args.threads)
        made["ot"]["provenance"] = _provenance("overtopping")
    if args.only == "irregular":        # long: only on request
        print("irregular:")
        controls = tuple(c.strip() for c in args.irr_controls.split(","))
        if controls[0] != "absorbing" or not set(controls) <= {"absorbing", "none"}:
            raise SystemExit("--irr-controls: absorbing first, then optionally none")
        absorber = "delay" if args.irr_absorber_delay else args.irr_absorber
        irr = irregular(args.irr_dp, args.threads, controls, args.irr_boundary, absorber, args.irr_array,
                        args.irr_kernel)
        if args.irr_calibrated:
            irr["generation_calibrated"] = irregular_calibrated(args.irr_dp, args.threads, args.irr_boundary,
                                                                absorber, args.irr_array, args.irr_kernel)
        irr["provenance"] = _provenance("irregular")
        irregular_figure(irr)
        made["irr"] = irr
    if args.only == "irregular_absorption":   # one run: only on request
        print("irregular absorption over whole repeat periods:")
        made["irr_short"] = irregular_short(args.irr_dp, args.threads,
                                            "delay" if args.irr_absorber_delay else args.irr_absorber,
                                            args.irr_kernel, args.irr_hs, args.irr_calibrated, args.irr_gauge_offset,
                                            args.irr_gains_from, args.irr_gauge_count)
        made["irr_short"]["provenance"] = _provenance("irregular_absorption")
    if args.only == "still_water":      # one run: only on request
        print("the wall flume in still water:")
        made["still"] = still_water(args.irr_dp, args.threads, args.still_control,
                                    "delay" if args.irr_absorber_delay else args.irr_absorber, args.irr_kernel,
                                    args.irr_gauge_offset, args.irr_gauge_count)
        made["still"]["provenance"] = _provenance("still_water")
    if args.only == "density":          # three runs: only on request
        print("density treatments:")
        made["dens"] = density(args.density_dp, args.density_tmax, args.threads)
        made["dens"]["provenance"] = _provenance("density")
    if args.only == "propagation":      # two runs: only on request
        print("propagation along a flat flume:")
        made["prop"] = propagation(args.prop_dp, args.threads)
        made["prop"]["provenance"] = _provenance("propagation")
    if args.only == "breakwater_recommended":   # two long runs: only on request
        print("breakwater, recommended set-up:")
        made["bw_rec"] = breakwater(args.dp, args.tmax, args.threads, RECOMMENDED_CASE, "breakwater_recommended",
                                    figures=False)
        made["bw_rec"]["provenance"] = _provenance("breakwater_recommended")
    if args.only == "breakwater_at_rest":   # two runs: only on request
        print("still water in the breakwater flume:")
        made["rest"] = breakwater_at_rest(args.rest_dp, args.threads)
        made["rest"]["provenance"] = _provenance("breakwater_at_rest")
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}   # as it is now, after the runs
    store_records(results, **made)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1, default=float))
    write_report(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
