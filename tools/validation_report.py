"""The validation report, docs/validation.md (tools/validate.py --report): a function of
results.json and of the repository's history, which says whether a record's commit has the
current code.  One section per validation case (set-up, command, results beside their criteria
or references, figures, provenance) and the summary table that opens the document."""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from flat_flume import damping_and_beat  # noqa: E402
from flume_designs import (  # noqa: E402
    IRR_ARRAY,
    IRR_HS,
    IRR_LENGTH,
    IRR_REPEAT,
    IRR_SEP,
    IRR_TP,
    D,
    H,
    T,
    breakwater_configuration,
    irregular_windows,
)
from validation_constants import (  # noqa: E402
    BREAKWATER_FIGURES,
    BW_CONVERGED,
    BW_DRIFT,
    BW_FORCE,
    BW_FORCE_TOL,
    BW_KR,
    BW_KR_TOL,
    BW_MATCH,
    BW_PADDLE,
    BW_PADDLE_TOL,
    BW_VARIATION_WITH,
    BW_VARIATION_WITHOUT,
    GEN_T_END,
    IRR_ABSORBERS,
    IRR_BASELINE,
    IRR_GAUGE,
    IRR_RECOMMENDED,
    IRR_SHORT,
    PAPER_DP,
    RECOMMENDED_CASE,
    REPORT,
    SNAPSHOT_FIGURES_FROM,
    SO_CASES,
    SOAK_DRIFT,
    SOAK_LAST,
    SOAK_VOLUME,
    STILL_HS,
    _absorber,
    _code_unchanged,
    _dp_keys,
    _kernel,
    _overtopping_runs,
    _short_generation_window,
    _strip_end,
    _wall_flume_runs,
    _walls,
    force_peak,
    match_paper_resolution,
    paper_criteria,
    so_figure,
    so_prefix,
)

from pysph_driver import waves  # noqa: E402


def _gauge_label(r: dict) -> str:
    """The report's note of a record whose absorbing paddle's gauge is not the case's."""
    g, n = r.get("gauge_offset", IRR_GAUGE), r.get("gauge_count", 1)
    if n > 1:
        return f", mean of {n} gauges {g:g}-{_strip_end(g, n):g} dp"
    return "" if abs(g - IRR_GAUGE) < 1e-12 else f", gauge {g:g} dp"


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
    wall = _wall_text(p.get("wall_s"))
    runs = rec.get("wall_s")
    if isinstance(runs, list) and len(runs) > 1:     # a record of several runs: the time of each
        wall += " (" + " and ".join(_wall_text(w) for w in runs) + ")"
    return (f"- `{key}`: commit {p.get('commit', 'not recorded')} ({p.get('date', 'date not recorded')}), {cpu}, "
            f"{threads}, wall time {wall}; `{p.get('command', 'command not recorded')}`. "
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


def _num(x, fmt: str, unit: str = "") -> str:
    """A number for a table cell, "n/a" where the record has none (None or NaN)."""
    return "n/a" if x is None or not math.isfinite(x) else format(x, fmt) + unit


def _bw_cells(recs: list, fn, fmt: str, absorbing_only: bool = False) -> list:
    """One table cell per record: "with / without absorption" ("-" without where the
    quantity is the absorber's own)."""
    out = []
    for r in recs:
        v = [fn(r[c]) for c in ("absorbing", "none")]
        cells = [_num(x, fmt) for x in v]
        if absorbing_only:
            cells[1] = "-"
        out.append(" / ".join(cells))
    return out


_CONTROL_WORDS = {"absorbing": "with absorption", "none": "without absorption"}


def _paper_misses(rec: dict, crit: dict) -> list[str]:
    """What the records measure about each of the paper's numbers the run misses."""
    a, n = rec["absorbing"], rec["none"]
    out = []
    same = []
    if crit["Kr"]:
        same.append(f"the reflection the structure sends back (Kr {a['Kr_MF']:.3f} against {BW_KR})")
    sm = a.get("force_mean_peak_smoothed", math.nan)
    if math.isfinite(sm) and abs(sm / BW_FORCE[0] - 1.0) <= BW_FORCE_TOL:
        same.append(f"the quasi-static wall force with absorption once its 10-30 ms impacts are smoothed out "
                    f"({sm:.0f} N/m after a 0.1 s running mean, against about {BW_FORCE[0]:.0f})")
    wr = a.get("paddle_reached", math.nan)
    if math.isfinite(wr) and abs(wr - BW_PADDLE) <= BW_PADDLE_TOL:
        same.append(f"the reflected wave that reaches the paddle ({wr:.3f} H/2 in the fundamental, against the "
                    f"paddle reading {BW_PADDLE} the paper reports)")
    if same:
        out.append("Reproduced: " + "; ".join(same) + ". Not reproduced, with what the records measure:")

    f = _num
    if crit["paddle_reading"] is False and math.isfinite(a.get("paddle_reached", math.nan)):
        out.append(f"- Paddle reading: {a['Kr_paddle']:.3f} ({f(a['paddle_reading_fundamental'], '.3f')} in the "
                   f"fundamental), where the fundamental of the reflected wave reaching the paddle's gauge is "
                   f"{a['paddle_reached']:.3f} H/2 (two-wave fit at the separation gauges, Kr "
                   f"{f(a['Kr_two_waves'], '.3f')}, carried back undamped). The reading is eta_target - eta_measured: "
                   f"it also holds the piston's own error, target - incident = {f(a['paddle_generation_error'], '.3f')} "
                   f"H/2, and what the two waves do not account for at the gauge, "
                   f"{f(a['paddle_gauge_misfit'], '.3f')} H/2 (of which the piston's near field, by linear theory, is "
                   f"{f(a.get('paddle_near_field'), '.3f')} H/2); those take the reading below the wave that arrives.")
    for c, key, label in (("absorbing", "force_with", "with absorption"), ("none", "force_without", "without")):
        r, target = (a, n)[c == "none"], BW_FORCE[c == "none"]
        if crit[key] is False:
            out.append(f"- Wall force {label}: mean per-wave peak {force_peak(r):.0f} N/m over every step, "
                       f"{r['force_mean_peak']:.0f} N/m over the 0.01 s samples and "
                       f"{f(r.get('force_mean_peak_smoothed'), '.0f')} N/m after a 0.1 s running mean "
                       f"({_pct(r.get('force_mean_peak_smoothed', math.nan) / target - 1.0, 0, True)} from the "
                       f"paper's {target:.0f} N/m): the peaks are impacts of the breaking crest on the wall, 10-30 ms "
                       "long, and how high they read depends on how often the force is sampled.")
    for c, key, label in (("absorbing", "variation_with", "with absorption"), ("none", "variation_without", "without")):
        r = (a, n)[c == "none"]
        if crit[key] is False:
            out.append(f"- Height variation at x = 2 m {label}: {r['height_variation_2m']:.4f} m over the "
                       f"zero-crossing waves, {f(r.get('height_variation_2m_whole'), '.4f')} m over whole waves "
                       "(period above 0.75 T): the partial standing wave there splits some waves into two "
                       "zero-crossings. Fitted period by period, the fundamental's height at x = 2 m ranges over "
                       f"{f(1000 * r.get('fundamental_range_2m', math.nan), '.1f')} mm: the waves differ from one to "
                       "the next, while the fundamental's incident and reflected heights at the separation gauges, "
                       "fitted over 3 periods, range over "
                       f"{f(1000 * r.get('incident_height_range', math.nan), '.1f')} and "
                       f"{f(1000 * r.get('reflected_height_range', math.nan), '.1f')} mm.")
    if crit["drift"] is False and math.isfinite(a.get("paddle_mean_eta_reflected", math.nan)):
        u = math.sqrt(waves.G / D) * a["paddle_mean_eta_reflected"]
        out.append(f"- Paddle drift: mean position {1000 * a['paddle_mean_x']:+.1f} mm, drifting at "
                   f"{1000 * a['paddle_drift_rate']:+.2f} mm/s; the absorber adds sqrt(g/d) eta_R to the target's "
                   f"velocity and the mean of eta_R at its gauge is {1000 * a['paddle_mean_eta_reflected']:+.3f} mm, "
                   f"{1000 * u:+.2f} mm/s (Schaffer & Klopman 2000); `paddle.drift_correction` with the absorber's "
                   "high-pass (`paddle.absorber_highpass`), both off in the paper's set-up, held the paddle "
                   "within about 1 mm of rest at dp = 0.02 m (docs/methods.md section 10).")
    return out + [""] if out else []


def still_force_order(still: list[tuple[float, float]]) -> str:
    """The still-water wall force's convergence from its two finest dp: the deficit
    1 - F/F_hydrostatic taken as C dp^p, its observed order p, the force Richardson's
    extrapolation gives at dp -> 0, and the dp at which the deficit would fall to 2 %."""
    pts = sorted(still)[:2]
    if len(pts) < 2:
        return ""
    (d2, v2), (d1, v1) = pts
    e1, e2 = 1.0 - v1, 1.0 - v2
    if not (e1 > e2 > 0.0):
        return ""
    order = math.log(e1 / e2) / math.log(d1 / d2)
    limit = v2 + (v2 - v1) / ((d1 / d2) ** order - 1.0)
    d_two = d2 * (0.02 / e2) ** (1.0 / order)
    return (f" From dp = {d1:g} to {d2:g} m the deficit falls as dp^{order:.2f}; extrapolated to dp -> 0 "
            f"(Richardson) the force reads {limit:.3f} of hydrostatic, and the deficit would be 2 % at "
            f"dp = {1000 * d_two:.1f} mm: the wall force converges to the hydrostatic one at first order "
            f"in dp, and dp = {d2:g} m is {d2 / d_two:.1f} times the dp that would reach 2 %.")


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
                                      f"--tmax {r['tmax']:g}"
                                      + (f" --bw-controls {','.join(r['controls'])}" if r.get("controls") else "")
                                      + "`" for r in recs) + ". The runs' probe records are committed "
             "([validation/data](validation/data/README.md)): `python tools/breakwater_ladder.py record` remakes these "
             "numbers from them.", "",
             "Each cell: with absorption / without.", "",
             "| quantity | Didier & Neves | " + " | ".join(f"dp = {r['dp']:g} m" for r in recs) + " |",
             "|---|---|" + "---|" * len(recs)]

    def row(label, paper, fn, fmt, absorbing_only=False):
        cells = _bw_cells(recs, fn, fmt, absorbing_only)
        if paper or any(c not in ("n/a / n/a", "n/a / -") for c in cells):   # a quantity older records lack: no row
            lines.append(f"| {label} | {paper} | " + " | ".join(cells) + " |")
    row("reflection coefficient, Mansard & Funke", "0.47 / -", lambda x: x["Kr_MF"], ".3f")
    row("the paddle's reading a_R / (H/2)", "0.42 / -", lambda x: x["Kr_paddle"], ".3f")
    row("the paddle's reading, fundamental only", "", lambda x: x.get("paddle_reading_fundamental", math.nan), ".3f")
    row("the reflected wave reaching the paddle's gauge, fundamental / (H/2)", "",
        lambda x: x.get("paddle_reached", math.nan), ".3f")
    row("its generation error there, target - incident, fundamental / (H/2)", "",
        lambda x: x.get("paddle_generation_error", math.nan), ".3f")
    row("its record less the two waves there, fundamental / (H/2)", "",
        lambda x: x.get("paddle_gauge_misfit", math.nan), ".3f")
    row("incident height at the separation gauges (m)", "", lambda x: x["H_incident"], ".4f")
    row("wall force, mean per-wave peak (N/m)", "about 130 / 320", force_peak, ".0f")
    row("the same over the probe samples only (N/m)", "", lambda x: x["force_mean_peak"], ".0f")
    row("the same after a 0.1 s running mean, the impacts smoothed out (N/m)", "",
        lambda x: x.get("force_mean_peak_smoothed", math.nan), ".0f")
    row("wall force in still water, 0.5-2 s, before the first wave / rho g h^2 / 2 over the crest", "",
        lambda x: x.get("force_still", math.nan) / x.get("force_still_hydrostatic", math.nan), ".3f")
    row("wall force, largest (N/m)", "", lambda x: x.get("force_max_steps") if math.isfinite(
        x.get("force_max_steps", math.nan)) else x["force_max"], ".0f")
    row("wave-height variation at x = 2 m (m)", "0.004 / 0.023", lambda x: x["height_variation_2m"], ".4f")
    row("the same over whole waves, period above 0.75 T (m)", "",
        lambda x: x.get("height_variation_2m_whole", math.nan), ".4f")
    row("the fundamental at x = 2 m, fitted period by period: its height's range (m)", "",
        lambda x: x.get("fundamental_range_2m", math.nan), ".4f")
    row("mean wave height at x = 2 m (m)", "", lambda x: x["H_mean_2m"], ".4f")
    row("mean paddle position (mm)", "", lambda x: 1000 * x["paddle_mean_x"], "+.1f")
    row("paddle drift rate, fitted (mm/s)", "", lambda x: 1000 * x.get("paddle_drift_rate", math.nan), "+.2f")
    row("the absorber's mean correction sqrt(g/d) mean(eta_R) (mm/s)", "",
        lambda x: 1000 * math.sqrt(waves.G / D) * x.get("paddle_mean_eta_reflected", math.nan), "+.2f",
        absorbing_only=True)
    row("mean free surface at the paddle gauge (mm)", "1", lambda x: 1000 * x["mean_eta_paddle"], ".1f")
    still = [(r["dp"], r["absorbing"].get("force_still", math.nan) / r["absorbing"].get("force_still_hydrostatic", math.nan))
             for r in recs]
    still = [(d, v) for d, v in still if math.isfinite(v)]
    if still:
        lines += ["", "In still water, before the first wave reaches the wall (0.5-2 s), the wall force reads "
                  + ", ".join(f"{v:.3f} of rho g h^2 / 2 at dp = {d:g} m" for d, v in still)
                  + " (h over the crest from the level the gauges read at t = 0): the repulsive walls hold the "
                  "water off the crest and the wall by about a particle spacing, so the water pressing on the "
                  "wall is shallower than the flume's by an amount that falls with dp."]
        lines[-1] += still_force_order(still)
    partial = [r for r in recs if r.get("controls")]
    if partial:
        lines += ["", "; ".join(f"At dp = {r['dp']:g} m only the run {' and '.join(_CONTROL_WORDS[c] for c in r['controls'])} "
                                "is made so far: the other column reads n/a" for r in partial) + "."]
    # the figures and the full table come from the finest dp with both runs; a finer record
    # of one run adds the figures it could give
    figs = next((r for r in reversed(recs) if not r.get("controls")), fin)
    for r in recs:
        if r.get("controls") and r.get("figures") and r["dp"] < figs["dp"]:
            lines += ["", f"Figures at dp = {r['dp']:g} m, {' and '.join(_CONTROL_WORDS[c] for c in r['controls'])} "
                      "(numbered as the paper's): "
                      + ", ".join(_fig(f"dp{r['dp']:g}/{f}", f) for f in r["figures"]) + "."]
    # a pair remade from committed records (no snapshots) redraws all but Fig. 9, which stays
    # from the runs that kept snapshots
    own = [f for f in BREAKWATER_FIGURES if f in figs.get("figures", BREAKWATER_FIGURES)]
    kept = [f for f in BREAKWATER_FIGURES if f not in own]
    lines += ["", "Figures (numbered as the paper's, from dp = " f"{figs['dp']:g} m): "
              + ", ".join(_fig(f) for f in own) + ". Full analysis table at that dp: "
              "[breakwater_table.txt](validation/breakwater_table.txt)."]
    if kept:
        lines += ["", f"From {SNAPSHOT_FIGURES_FROM} (the committed records keep no particle snapshots to draw "
                  "them at a finer dp): " + ", ".join(_fig(f) for f in kept) + "."]
    lines += [""]
    summary = []
    a = fin["absorbing"]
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
        missed = [names[k] for k, v in crit.items() if v is False]
        unrun = [names[k] for k, v in crit.items() if v is None]
        lines += [f"At the paper's dp, against the paper's results: met - {'; '.join(met) or 'none'}; "
                  f"not met - {'; '.join(missed) or 'none'}"
                  + (f"; not run yet - {'; '.join(unrun)}" if unrun else "") + ".", ""]
        lines += _paper_misses(fin, crit)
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
        known = [(k, v) for k, v in changes if math.isfinite(v)]
        ok = all(abs(v) < BW_CONVERGED for _, v in known)
        lines += [f"From dp = {p['dp']:g} to {q['dp']:g} m: "
                  + ", ".join(f"{k} {_pct(v, 1, True) if math.isfinite(v) else 'n/a (not run)'}" for k, v in changes)
                  + f"; {('all' if ok else 'not all') if len(known) == len(changes) else ('so far all' if ok else 'not all')}"
                  f" within {BW_CONVERGED * 100:.0f} %.", ""]
        if known:
            summary.append(("Breakwater", f"convergence, dp = {p['dp']:g} to {q['dp']:g} m: Kr, force peak, incident H"
                            + ("" if len(known) == len(changes) else ", with absorption only"),
                            f"largest change {_pct(max(abs(v) for _, v in known), 1)}",
                            f"within {BW_CONVERGED * 100:.0f} %", ok if len(known) == len(changes) or not ok else None,
                            q))
    def pair(fn, fmt):
        return " / ".join(_bw_cells([fin], fn, fmt))
    summary = [("Breakwater", f"dp = {fin['dp']:g} m: Kr (Mansard & Funke) / paddle reading, with absorption",
                f"{a['Kr_MF']:.3f} / {a['Kr_paddle']:.3f}", "paper: 0.47 / 0.42",
                None if crit is None else crit["Kr"] and crit["paddle_reading"], fin),
               ("Breakwater", f"dp = {fin['dp']:g} m: wall force, mean peak, with / without absorption",
                f"{pair(force_peak, '.0f')} N/m", "paper: about 130 / 320 N/m",
                None if crit is None else crit["force_with"] and crit["force_without"], fin),
               ("Breakwater", f"dp = {fin['dp']:g} m: wave-height variation at 2 m, with / without",
                f"{pair(lambda x: x['height_variation_2m'], '.4f')} m", "paper: 0.004 / 0.023 m",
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
             "cancel (1 + 0i: exact). The stream-function wave maker (`wave.stream_function`, docs/methods.md "
             "section 10) is run beside them where the record has it; its target is a stream-function wave of the "
             "same crest-to-trough height, whose fundamental is lower than H/2. The two waves have the same "
             "Ursell number, inside Madsen's range:", ""]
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
              "| correction ratio | model misfit | free F, stream function (mm) | ratio | figure |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k in keys:
        s = res[k]
        c = s["correction_ratio"]
        lines.append(f"| {s['case']} | {'plain piston' if s['control'] == 'none' else 'absorbing'} | {s['dp']:g} | "
                     f"{_mm(s['first']['free_amplitude'])} | {_mm(s['second']['free_amplitude'])} | "
                     f"**{s['free_ratio']:.1f}** | {_yes(s['free_ratio'] >= 3)} | {c[0]:.2f} {c[1]:+.2f}i | "
                     f"{100 * s['first']['residual']:.0f} / {100 * s['second']['residual']:.0f} % | "
                     + (f"{_mm(s['stream']['free_amplitude'])} | **{s['free_ratio_stream']:.1f}** | " if "stream" in s
                        else "not run | | ")
                     + f"{_fig(so_figure(s), 'figure')} |")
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
    # records that name them: the kernel support and, for walls of particle layers, their
    # depth, shear and contact; the generation's order
    kernel += " kernel" + (f" with h = {k['h_coefficient']:g} sqrt(2) dp" if "h_coefficient" in k else "")
    if "wall_layers" in k and k["boundary"] != "repulsive":
        shear = ", no viscous shear" if k["wall_viscosity_factor"] == 0 else ""
        contact = ", contact" if k["wall_contact"] else ""
        walls = f"{walls} ({k['wall_layers']} layers{shear}{contact})"
    order = (", stream-function generation" if k.get("stream_function")
             else ", second-order generation" if k.get("second_order") else "")
    return f"{kernel}, {visc}, {walls}{diff}{settle}{order}"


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
                  "H(4)/H(0.5) | damping (%/m) | beat (+- %) | heights kept (3 %) | generation (5 %) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for name, c in p["configs"].items():
            r = c["ratio_to_first"]
            i0 = int(np.argmin(np.abs(np.array(c["gauges"]) - 0.5)))
            db = damping_and_beat(c["gauges"], c["heights"])
            split = "n/a | n/a" if db is None else f"{100 * db['damping_per_m']:.2f} | {100 * db['beat_amplitude']:.1f}"
            lines.append(f"| {name}: {_config_text(c)} | {c['heights'][i0]:.4f} | {c['biesel_height']:.4f} | "
                         f"{c['generation_ratio']:.3f} | " + " | ".join(f"{r[x]:.3f}" for x in ("1", "2", "3", "4"))
                         + f" | {split} | {_yes(c['criteria']['keep_3pc_at_1_to_4m'])} | "
                         f"{_yes(c['criteria']['generation_within_5pc'])} |")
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
                      "the damping, and H(x)/H(0.5 m) mixes the two. The columns damping and beat tell them apart: "
                      "ln H(x) fitted along the gauges with a loss per metre and a sinusoid of the best beat length "
                      "(1.5-3.5 m; `flat_flume.damping_and_beat`). A beat of amplitude A alone, without any damping, "
                      "takes H(x)/H(0.5 m) down to about 1 - 2A over 1-4 m when the gauge at 0.5 m stands on a crest "
                      "of the beat: above 1.5 % it can fail the 3 % criterion by itself.", ""]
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
        only = "" if set(p["configs"]) == {"paper", "recommended"} else " --rest-setups " + " ".join(p["configs"])
        lines += [f"Command: `python tools/validate.py --only breakwater_at_rest --rest-dp {p['dp']:g}{only}` "
                  f"(or `python tools/still_water.py run`/`analyse`).", "",
                  "| set-up | speed p99 / sqrt(gd) | max / sqrt(gd) | surface (mm) | inside solids | wall force / "
                  "hydrostatic | the fluid's lowest row over the crest / gap to the wall (mm) | all met |",
                  "|---|---|---|---|---|---|---|---|"]
        for name, c in p["configs"].items():
            ok = all(c["criteria"].values())
            off = [c.get(k) for k in ("lowest_row_above_crest_m", "wall_gap_m")]
            lines.append(f"| {name}: {_config_text(c)} | {c['speed_p99_max']:.4f} | {c['speed_max']:.4f} | "
                         f"{1e3 * c['level_deviation_m']:.2f} | {c['inside_solids_max']} | "
                         f"{c['wall_force_ratio']:.3f} ({c['wall_force']:.1f} / {c['wall_force_hydrostatic']:.1f} N/m) | "
                         + " / ".join("n/a" if v is None else f"{1e3 * v:.1f}" for v in off) + f" | {_yes(ok)} |")
            summary.append(("Still water, breakwater flume", f"{name} set-up, dp = {p['dp']:g} m: speeds, level, "
                            "leaks, wall force", "misses: " + ", ".join(k.replace("_", " ") for k, v in c["criteria"].items() if not v) if not all(c["criteria"].values()) else "all within",
                            "p99 < 8 mm/s, max < 32 mm/s, 1 mm, none, 2 %", ok, p))
        lines.append("")
    return _Section("Still water in the breakwater flume", lines + _provenance_block(res, keys), summary, keys)


def _setup_note(made_with: dict | None) -> list[str]:
    """A line saying so when a record of the recommended case was made with another set-up
    than the case has now (nothing when they are the same)."""
    from pysph_driver.case import load_case, to_dict
    now = breakwater_configuration(to_dict(load_case(RECOMMENDED_CASE)))
    if made_with == now:
        return []
    if made_with is None:
        return ["These runs were made with an earlier set-up of `cases/breakwater_recommended.toml` than the "
                "case has now (the record does not name it); the command above makes them with the case as it "
                "stands.", ""]
    changed = ", ".join(f"{k} {made_with.get(k)} (now {v})" for k, v in now.items() if made_with.get(k) != v)
    return [f"These runs were made with an earlier set-up of the case: {changed}.", ""]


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
        v = _num
        lines += [f"Command: `python tools/validate.py --only breakwater_recommended --dp {b['dp']:g} "
                  f"--tmax {b['tmax']:g}`.", "",
                  "| quantity | with absorption | without | criterion (with / without) | met |", "|---|---|---|---|---|",
                  f"| reflection coefficient, Mansard & Funke | {v(a['Kr_MF'], '.3f')} | {v(n['Kr_MF'], '.3f')} | "
                  f"{BW_KR} +- {BW_KR_TOL} / - | {_yes(c['Kr'])} |",
                  f"| wall force, mean per-wave peak | {v(force_peak(a), '.0f', ' N/m')} | {v(force_peak(n), '.0f', ' N/m')} | "
                  f"{BW_FORCE[0]:.0f} / {BW_FORCE[1]:.0f} N/m +- {BW_FORCE_TOL * 100:.0f} % | "
                  f"{_yes(c['force_with'])} / {_yes(c['force_without'])} |",
                  f"| the same after a 0.1 s running mean (the impacts, 10-30 ms long, smoothed out) | "
                  f"{v(a.get('force_mean_peak_smoothed', math.nan), '.0f', ' N/m')} | "
                  f"{v(n.get('force_mean_peak_smoothed', math.nan), '.0f', ' N/m')} | | |",
                  f"| wave-height variation at x = 2 m | {v(a['height_variation_2m'], '.4f', ' m')} | "
                  f"{v(n['height_variation_2m'], '.4f', ' m')} | at most {BW_VARIATION_WITH} / at least "
                  f"{BW_VARIATION_WITHOUT} m | {_yes(c['variation_with'])} / {_yes(c['variation_without'])} |",
                  f"| the same over whole waves (longer than 0.75 T) | {v(a['height_variation_2m_whole'], '.4f', ' m')} | "
                  f"{v(n['height_variation_2m_whole'], '.4f', ' m')} | | |",
                  f"| mean wave height at x = 2 m | {v(a['H_mean_2m'], '.4f', ' m')} | {v(n['H_mean_2m'], '.4f', ' m')} | | |",
                  f"| incident height (Mansard & Funke) | {v(a['H_incident'], '.4f', ' m')} | "
                  f"{v(n['H_incident'], '.4f', ' m')} | | |",
                  f"| mean paddle position (drift) | {v(1000 * a['paddle_mean_x'], '+.1f', ' mm')} | "
                  f"{v(1000 * n['paddle_mean_x'], '+.1f', ' mm')} | | |", ""]
        if b.get("controls"):
            lines += [f"Only the run {' and '.join(_CONTROL_WORDS[k] for k in b['controls'])} is in this record: "
                      "the other column reads n/a.", ""]
        lines += _setup_note(b.get("configuration"))
        paper_met = all(c.values())
        ref = res.get(f"breakwater_dp{PAPER_DP:g}")
        match = match_paper_resolution(b, ref) if ref is not None else []
        match_met = bool(match) and all(ok for *_, ok in match)
        if match and all(ok is not None for *_, ok in match):
            lines += [f"Against this flume with the paper's set-up at the paper's resolution (`cases/breakwater.toml`, "
                      f"dp = {PAPER_DP:g} m, the section above), within {100 * BW_MATCH:.0f} %:", "",
                      f"| quantity | recommended, dp = {b['dp']:g} m | paper's set-up, dp = {PAPER_DP:g} m | "
                      f"difference | within {100 * BW_MATCH:.0f} % |", "|---|---|---|---|---|"]
            for label, mine, theirs, ok in match:
                fmt = ".3f" if "Mansard" in label else ".0f" if "N/m" in label else ".4f"
                lines.append(f"| {label} | {mine:{fmt}} | {theirs:{fmt}} | {100 * (mine / theirs - 1):+.1f} % | "
                             f"{_yes(ok)} |")
            lines.append("")
        reached = ("the paper's tolerances" if paper_met else
                   f"within {100 * BW_MATCH:.0f} % of the paper-resolution runs" if match_met else
                   "neither the paper's tolerances nor, where the paper-resolution runs exist, 5 % of them")
        lines += [f"Reached: {reached}.", ""]
        summary.append(("Breakwater, recommended set-up", f"dp = {b['dp']:g} m: Kr, wall force with / without, "
                        "height variation with / without",
                        f"{v(a['Kr_MF'], '.3f')}; {v(force_peak(a), '.0f')} / {v(force_peak(n), '.0f')} N/m; "
                        f"{v(a['height_variation_2m'], '.4f')} / {v(n['height_variation_2m'], '.4f')} m",
                        f"the paper's tolerances, or within {100 * BW_MATCH:.0f} % of the paper-resolution runs",
                        paper_met or match_met, b))
    return _Section("Breakwater with the recommended set-up", lines + _provenance_block(res, keys), summary, keys)


def _sec_soak(res: dict) -> _Section | None:
    keys = _dp_keys(res, "soak_dp")
    if not keys:
        return None
    t_end, tau = res[keys[0]]["t_end"], res[keys[0]].get("drift_time")
    corrected = ("the drift correction (`paddle.drift_correction = true`, Schaffer & Klopman 2000"
                 + ("" if tau is None else f", `paddle.drift_time_constant = {tau:g}`, with the absorber's high-pass "
                    f"`paddle.absorber_highpass = {tau:g}`, without which the absorber holds the paddle where the "
                    "level at its gauge matches the target's, docs/methods.md section 10") + ")")
    lines = ["The paper's breakwater flume (`cases/breakwater.toml`) left running: the absorbing paddle for "
             f"{t_end:g} s, with {corrected} and without it (the paper's absorber). Criteria over the last "
             f"{SOAK_LAST:g} s: the paddle's mean position within "
             f"{1e3 * SOAK_DRIFT:g} mm of rest; over the whole run, the fluid volume within "
             f"{100 * SOAK_VOLUME:g} % of its start and no fluid particle inside a solid (the run's monitors, "
             "run.h5 /monitors, as `pysph-driver analyse RUN` prints them). A third run, the first continued "
             "from the checkpoint it kept half-way (`output.checkpoint_at`) with `--restart`, must repeat its "
             "second half bitwise.", ""]
    summary = []
    for key in keys:
        p = res[key]
        lines += [f"Command: `python tools/validate.py --only soak --soak-dp {p['dp']:g} --soak-tmax "
                  f"{p['t_end']:g}`; the monitors of one run: `pysph-driver analyse "
                  f"docs/validation/runs/{p['runs']['drift_correction']['run']} --window "
                  f"{p['t_end'] - SOAK_LAST:g} {p['t_end']:g}`.", "",
                  f"| paddle, dp = {p['dp']:g} m | mean position, last {SOAK_LAST:g} s (mm) | largest drift from "
                  "its target there (mm) | volume change, largest (%) | inside solids | mean level change, largest "
                  "(mm) | Kr | wall force, mean peak (N/m) | H variation at 2 m (m) | all met |",
                  "|---|---|---|---|---|---|---|---|---|---|"]

        def num(v, scale=1.0, fmt=".2f"):
            return "n/a" if v is None else format(scale * v, fmt)
        for name, r in p["runs"].items():
            ok = all(r["criteria"].values())
            lines.append(f"| {name.replace('_', ' ')} | {num(r['paddle_mean_last'], 1e3)} | "
                         f"{num(r['paddle_drift_max_last'], 1e3)} | {num(r['volume_change_max'], 100, '.3f')} | "
                         f"{r['inside_solids_max']} | {num(r['mean_level_change_max'], 1e3)} | "
                         f"{num(r['kr_mansard_funke'], 1, '.3f')} | {num(r['force_mean_peak'], 1, '.0f')} | "
                         f"{num(r['height_variation_x2'], 1, '.4f')} | {_yes(ok)} |")
        lines.append("")
        for name, r in p["runs"].items():
            if r["paddle_mean_per_20s"]:
                lines.append(f"Mean paddle position per 20 s, {name.replace('_', ' ')} (mm): "
                             + ", ".join(f"{1e3 * v:+.1f}" for v in r["paddle_mean_per_20s"]) + ".")
        rs = p["restart"]
        lines += ["", f"Continued from the checkpoint kept at t = {rs['stopped_at']:g} s: "
                  + ("bitwise identical to the uninterrupted run (the time series and the last snapshot)."
                     if rs["identical"] else "differs from the uninterrupted run in " + ", ".join(rs["differ"]) + "."),
                  ""]
        r = p["runs"]["drift_correction"]
        ok = all(r["criteria"].values())
        summary.append(("Long-run soak", f"{p['t_end']:g} s with the drift correction, dp = {p['dp']:g} m: paddle, "
                        "volume, leaks", f"{num(r['paddle_mean_last'], 1e3)} mm, "
                        f"{num(r['volume_change_max'], 100, '.3f')} %, {r['inside_solids_max']}",
                        f"{1e3 * SOAK_DRIFT:g} mm, {100 * SOAK_VOLUME:g} %, none", ok, p))
        summary.append(("Long-run soak", "restart half-way", "identical" if rs["identical"] else "differs",
                        "bitwise identical", rs["identical"], p))
    return _Section(f"A long run: {t_end:g} s of the breakwater flume", lines + _provenance_block(res, keys), summary, keys)


_SECTIONS = (_sec_dam_break, _sec_generation, _sec_breakwater, _sec_second_order, _sec_irregular,
             _sec_overtopping, _sec_density, _sec_propagation, _sec_rest, _sec_breakwater_recommended,
             _sec_soak)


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
