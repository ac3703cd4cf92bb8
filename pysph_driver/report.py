"""The analysis table and figures of a flume run, as Didier & Neves (2012) give theirs.

:func:`analyse_run` reads a ``run.h5`` (:mod:`pysph_driver.rundata`), analyses it
(:mod:`pysph_driver.runanalysis`) and returns a printable text table: run summary,
reflection, zero-crossing statistics per gauge, per-wave force peaks per structure, the
paddle drift and the mean free surface at the paddle gauge, with the paper's values beside
ours; a value the data cannot give is printed ``n/a`` with the reason in the notes.  With
``figures=DIR`` it also draws the paper's Figs. 4-9 (and Figs. 10-11 with ``against=``, a
second run, e.g. without absorption; see :mod:`pysph_driver.plots`), with ``json_path`` it
writes the headline numbers (:func:`pysph_driver.runanalysis.results_dict`).
"""
from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import analysis as an
from .analysis import running_mean  # noqa: F401 - re-exported for tools/
from .runanalysis import STEADY_PERIODS, RunAnalysis, analyse, gauge_label, monitor_summary, results_dict
from .rundata import RunData, load_run  # noqa: F401 - re-exported for tools/ and tests

log = logging.getLogger(__name__)

NA = "n/a"

# The paper's values (Didier & Neves 2012), printed beside ours for the breakwater case.
PAPER = {
    "dp": "0.00397",
    "particles": "69,692",
    "simulated time": "40 s",
    "Kr_mf": "0.47",
    "paddle_ratio": "0.42",
    "height_variation_2.0": "0.004 abs. / 0.023 none",
    "force_peak": "~130 abs. / ~320 none",
    "mean_eta_paddle": "0.001",
}


# ---------------------------------------------------------------------------------------
# the text table


@dataclass
class Row:
    section: str
    label: str
    value: object
    fmt: str = ".4g"
    paper: str = ""

    def cell(self) -> str:
        v = self.value
        if v is None:
            return NA
        if isinstance(v, str):
            return v
        if isinstance(v, (bool, np.bool_)):
            return str(bool(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        v = float(v)
        return format(v, self.fmt) if math.isfinite(v) else NA


def _rows(ra: RunAnalysis, paper: bool) -> list[Row]:
    rd, R = ra.run, []
    P = PAPER if paper else {}
    add = lambda sec, label, value, fmt=".4g", pk=None: R.append(  # noqa: E731
        Row(sec, label, value, fmt, P.get(pk, "") if pk else ""))
    S = "Run"
    case = rd.case
    add(S, "case", case.name)
    add(S, "paddle control", rd.control)
    add(S, "dp [m]", float(rd.attrs.get("dp", case.particles.dp)), ".4g", "dp")
    npart, nfl = rd.attrs.get("n_particles"), rd.attrs.get("n_fluid")
    add(S, "particles (fluid)", f"{int(npart)} ({int(nfl)})" if npart is not None and nfl is not None else None,
        pk="particles")
    t_sim = rd.info.get("time", rd.t_end)
    add(S, "simulated time [s]", float(t_sim) if t_sim is not None else None, ".4g", "simulated time")
    add(S, "steps", int(rd.info["steps"]) if "steps" in rd.info else None)
    add(S, "status", str(rd.info.get("status", "no run record")))
    if "wall_time" in rd.info:
        add(S, "wall time [s]", float(rd.info["wall_time"]), ".4g")
    if "dropped" in rd.info:
        add(S, "dropped particles", int(rd.info["dropped"]))
    if int(rd.info.get("wall_contacts", 0)):
        add(S, "fluid particles put back on a wall's face", int(rd.info["wall_contacts"]))
    wv = case.wave
    add(S, "target wave", f"{wv.type} H = {rd.height:g} m, T = {rd.period:g} s, ramp {wv.ramp:g} s")
    add(S, "analysis window [s]", f"{ra.window[0]:.3f}-{ra.window[1]:.3f}" if ra.window else None)
    add(S, "spectral window [s]", (f"{ra.spectral_window[0]:.3f}-{ra.spectral_window[1]:.3f} "
                                   f"({round((ra.spectral_window[1] - ra.spectral_window[0]) / rd.period)} T)")
        if ra.spectral_window else None)

    S = "Reflection"
    sep = sorted(float(v) for v in case.probes.separation_gauges)
    mf, gs = ra.mf, ra.gs
    gtxt = ", ".join(f"{x:g}" for x in sep)
    add(S, f"M&F Kr (x = {gtxt} m)", mf.Kr if mf else None, ".3f", "Kr_mf")
    add(S, "M&F H_incident = sqrt(8 m0) [m]", mf.H_incident if mf else None, ".4f")
    add(S, "M&F H_reflected [m]", mf.H_reflected if mf else None, ".4f")
    add(S, "M&F Hm0 incident [m]", mf.Hm0_incident if mf else None, ".4f")
    add(S, "M&F Hm0 reflected [m]", mf.Hm0_reflected if mf else None, ".4f")
    add(S, "M&F band [Hz]", f"{mf.band[0]:.3g}-{mf.band[1]:.3g} (f_p {mf.f_peak:.3g}, df {mf.df:.3g})"
        if mf else None)
    add(S, "M&F excluded frequencies",
        (an._ranges(np.array([e[0] for e in mf.excluded]), mf.df) or "none") if mf else None)
    mff = ra.mf_fundamental
    add(S, "M&F Kr, fundamental 0.5-1.5/T", mff.Kr if mff else None, ".3f")
    dx = f"{sep[0]:g}, {sep[1]:g}" if len(sep) >= 2 else "-"
    add(S, f"G&S Kr (x = {dx} m)", gs.Kr if gs else None, ".3f")
    add(S, "G&S H_incident [m]", gs.H_incident if gs else None, ".4f")
    add(S, "G&S H_reflected [m]", gs.H_reflected if gs else None, ".4f")
    add(S, "G&S excluded frequencies",
        (an._ranges(np.array([e[0] for e in gs.excluded]), gs.df) or "none") if gs else None)
    pr = ra.paddle_reflection
    add(S, "paddle: a_R / (H/2)", pr.ratio if pr else None, ".3f", "paddle_ratio")
    add(S, "paddle: a_R = sqrt2 rms(eta_R) [m]", pr.amplitude_reflected if pr else None, ".4f")
    fw, pad = ra.fundamental, ra.paddle
    add(S, "two-wave fit of the fundamental: Kr", fw.Kr if fw else None, ".3f")
    fh = ra.fundamental_heights
    add(S, f"the same over {STEADY_PERIODS}-period windows: H_incident range [m]", f"{fh[:, 1].min():.4f}-{fh[:, 1].max():.4f}"
        if fh is not None else None)
    add(S, f"the same over {STEADY_PERIODS}-period windows: H_reflected range [m]", f"{fh[:, 2].min():.4f}-{fh[:, 2].max():.4f}"
        if fh is not None else None)
    # the fundamental at the paddle's gauge, in units of H/2 (runanalysis._paddle_gauge_budget):
    # eta_R = (target - incident) - reflected - (what the two waves leave out at the gauge)
    for key, label in (("budget_reflected", "reflected wave reaching it"),
                       ("budget_eta_reflected", "its reading eta_R"),
                       ("budget_incident", "incident wave it made"),
                       ("budget_generation_error", "target - incident"),
                       ("budget_gauge_misfit", "record - (incident + reflected)"),
                       ("budget_near_field", "the piston's near field, linear theory")):
        add(S, f"paddle gauge, fundamental / (H/2): {label}", pad.get(key), ".3f")

    S = "Gauges"
    if not ra.gauges:
        add(S, "gauges", None)
    for x, st in ra.gauges.items():
        ok = st is not None and st.n_waves > 0
        pre = f"x = {gauge_label(x)} m:"
        add(S, f"{pre} n waves", st.n_waves if st is not None else None)
        add(S, f"{pre} H_mean [m]", st.H_mean if ok else None, ".4f")
        add(S, f"{pre} H_1/3 [m]", st.H_1_3 if ok else None, ".4f")
        add(S, f"{pre} H_max [m]", st.H_max if ok else None, ".4f")
        add(S, f"{pre} T_mean [s]", st.T_mean if ok else None, ".3f")
        R.append(Row(S, f"{pre} height variation [m]", st.height_variation if ok else None, ".4f",
                     P.get("height_variation_2.0", "") if abs(x - 2.0) < 1e-6 else ""))

    S = "Forces"
    if not ra.forces:
        add(S, "force record", None)
    for name, fs in ra.forces.items():
        pre = f"{name}:"
        has = fs is not None and fs.n_waves > 0
        add(S, f"{pre} n waves", fs.n_waves if fs is not None else None)
        add(S, f"{pre} mean per-wave max fx [N/m]", fs.mean_peak if has else None, ".1f", "force_peak")
        add(S, f"{pre} max per-wave max fx [N/m]", fs.max_peak if has else None, ".1f")
        if fs is not None and np.isfinite(fs.step_max):
            add(S, f"{pre} the same over every step [N/m]", fs.mean_step_peak if has else None, ".1f",
                "force_peak")
            add(S, f"{pre} largest fx of any step [N/m]", fs.step_max, ".1f")
        add(S, f"{pre} overall max fx [N/m] (t)", f"{fs.overall_max:.1f} ({fs.t_overall_max:.2f} s)"
            if fs is not None else None)
        add(S, f"{pre} mean fx [N/m]", fs.mean_fx if fs is not None else None, ".1f")
        add(S, f"{pre} second peak: waves, mean [N/m]",
            (f"{fs.n_second} of {fs.n_waves}" + (f", {fs.mean_second:.1f}" if fs.n_second else ""))
            if has else None)

    S = "Paddle"
    Pd = ra.paddle
    add(S, "mean position (drift) [m]", Pd.get("mean_x"), ".4f")
    add(S, "mean position - target [m]", Pd.get("mean_x_minus_target"), ".4f")
    add(S, "drift, last - first period [m]", Pd.get("drift_change"), ".4f")
    add(S, "drift rate, fitted [mm/s]", 1e3 * Pd["drift_rate"] if "drift_rate" in Pd else None, "+.3f")
    add(S, "mean u - u_target [mm/s]", 1e3 * Pd["mean_u_minus_target"] if "mean_u_minus_target" in Pd
        else None, "+.3f")
    add(S, "mean eta_R at gauge [mm]", 1e3 * Pd["mean_eta_reflected"] if "mean_eta_reflected" in Pd
        else None, "+.3f")
    add(S, "excursion in window [m]", Pd.get("excursion"), ".4f")
    add(S, "target stroke S [m]", Pd.get("stroke_target"), ".4f")
    add(S, "range over record [m]", f"{Pd['record_min']:.4f}..{Pd['record_max']:.4f}"
        if "record_min" in Pd else None)
    add(S, "mean free surface at gauge [m]", Pd.get("mean_eta"), ".4f", "mean_eta_paddle")
    add(S, "mean target eta at (moving) gauge [m]", Pd.get("mean_eta_target"), ".4f")

    S = "Monitors"
    if not ra.run.monitors:             # a run.h5 from before the monitors
        return R
    mon = monitor_summary(ra.run.monitors)
    add(S, "most fluid particles inside solids", mon["inside_solids_max"])
    add(S, "largest change of the fluid's volume [%]",
        None if mon["volume_change_max"] is None else 100 * mon["volume_change_max"], ".3f")
    add(S, "largest change of the mean level [m]", mon["mean_level_change_max"], ".4f")
    add(S, "paddle's drift from its target, last period [m]", mon["paddle_drift_end"], ".4f")
    return R


def _na_reasons(ra: RunAnalysis, rows: list[Row]) -> None:
    """A section whose rows hold n/a without a note gets one (the reason is always printed)."""
    for sec in dict.fromkeys(r.section for r in rows):
        if any(r.cell() == NA for r in rows if r.section == sec) and not ra.notes.get(sec):
            ra.note(sec, "n/a: the data do not allow this value (see the other notes)")


SECTION_TITLES = {
    "Run": "Run",
    "Reflection": "Reflection (Mansard & Funke 1980; Goda & Suzuki 1976; direct at the paddle)",
    "Gauges": "Free-surface gauges: zero down-crossing statistics",
    "Forces": "Horizontal force on the structures (per wave period)",
    "Paddle": "Paddle",
    "Monitors": "Monitors over the whole run (run.h5 /monitors)",
}


def format_report(analyses: list[RunAnalysis], figures: list[tuple[str, str]] | None = None) -> str:
    """The text table of one or two runs (side by side); figures: (what, path or reason)."""
    paper = all(a.run.case.name == "breakwater" for a in analyses[:1])
    per_run = [_rows(a, paper) for a in analyses]
    for a, rows in zip(analyses, per_run):
        _na_reasons(a, rows)
    order: list[tuple[str, str]] = []
    cells: list[dict] = []
    papers: dict = {}
    for rows in per_run:
        d = {}
        for r in rows:
            key = (r.section, r.label)
            if key not in papers:
                order.append(key)
                papers[key] = r.paper
            d[key] = r.cell()
        cells.append(d)
    # group the keys by section, in the order of the sections
    sections = list(dict.fromkeys(k[0] for k in order))
    tags = ["A", "B", "C", "D"]
    heads = [f"{tags[i]}: {a.run.label} [{a.run.control}]" if len(analyses) > 1 else
             f"{a.run.label} [{a.run.control}]" for i, a in enumerate(analyses)]
    w0 = max(len(k[1]) for k in order) + 2
    widths = [max([len(heads[i])] + [len(c) for c in cells[i].values()]) + 2 for i in range(len(analyses))]
    show_paper = paper and any(papers.values())
    lines = []
    title = "Wave-flume analysis: " + " vs ".join(str(a.run.path) for a in analyses)
    lines.append(title)
    if show_paper:
        lines.append("paper: Didier & Neves (2012), dp = 0.00397 m, 40 s; "
                     "'abs.' with absorption, 'none' without")
    head = " " * w0 + "".join(f"{h:<{w}}" for h, w in zip(heads, widths)) + ("paper" if show_paper else "")
    rule = "-" * len(head.rstrip())
    for sec in sections:
        lines.append("")
        lines.append(f"== {SECTION_TITLES.get(sec, sec)}")
        keys = [k for k in order if k[0] == sec]
        if all(cells[i].get(k, NA) in (NA, "-") for k in keys for i in range(len(analyses))):
            # nothing the data allow in this section: its notes say why, no rows of n/a
            lines.append(f"  (all {len(keys)} values n/a)")
            keys = []
        else:
            lines.append(head.rstrip())
            lines.append(rule)
        for key in keys:
            row = f"{key[1]:<{w0}}" + "".join(f"{cells[i].get(key, '-'):<{widths[i]}}"
                                             for i in range(len(analyses)))
            if show_paper:
                row += papers[key]
            lines.append(row.rstrip())
        for i, a in enumerate(analyses):
            for text in a.notes.get(sec, []):
                tag = f"[{tags[i]}] " if len(analyses) > 1 else ""
                lines.append(f"  note {tag}{text}")
    if figures is not None:
        lines.append("")
        lines.append("== Figures")
        for what, where in figures:
            lines.append(f"{what:<{w0}}{where}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# the figures


def make_figures(analyses: list[RunAnalysis], out_dir) -> list[tuple[str, str]]:
    """Draw Figs. 4-9 (and 10-11 with two runs) into out_dir; returns (what, path or reason)."""
    from . import plots
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = [a.run for a in analyses]
    done: list[tuple[str, str]] = []

    def attempt(what, fn, *args, **kw):
        try:
            p = fn(*args, **kw)
        except plots.NoData as exc:
            done.append((what, f"skipped: {exc}"))
            log.info("%s skipped: %s", what, exc)
            return
        except Exception as exc:  # noqa: BLE001 - one failed figure must not lose the table
            log.exception("%s failed", what)
            done.append((what, f"failed: {type(exc).__name__}: {exc}"))
            return
        done.append((what, str(p)))

    attempt("Fig. 4 (paddle signals)", plots.fig4_paddle_eta, runs, out)
    attempt("Fig. 5 (paddle position)", plots.fig5_paddle_position, runs, out)
    attempt("Figs. 6-7 (gauges)", plots.fig6_fig7_gauges, runs, out)
    attempt("Fig. 8 (wall force)", plots.fig8_wall_force, runs, out,
            peaks=[a.forces for a in analyses])
    for i, a in enumerate(analyses):
        suffix = "" if i == 0 else "_B"
        times = plots.pick_snapshot_times(a.run, a.forces)
        for fld in ("pressure", "velocity"):
            attempt(f"Fig. 9 ({fld}{', run B' if i else ''})", plots.fig9_snapshots, a.run, out,
                    field=fld, times=times, suffix=suffix)
    if len(runs) >= 2:
        attempt("Fig. 10 (gauge, with/without)", plots.fig10_gauge_comparison, runs[0], runs[1], out)
        attempt("Fig. 11 (force, with/without)", plots.fig11_force_comparison, runs[0], runs[1], out)
    else:
        done.append(("Figs. 10-11 (with/without)", "skipped: no --against run to compare with"))
    return done


def analyse_run(run_path, window=None, figures=None, against=None, json_path=None) -> str:
    """Analyse a run (and optionally a second one, ``against``) and return the text table;
    with ``figures`` (a directory) also draw the paper's figures there."""
    analyses = [analyse(run_path, window)]
    if against is not None:
        analyses.append(analyse(against, window))
    if json_path is not None:
        res = [results_dict(a) for a in analyses]
        Path(json_path).write_text(json.dumps(res[0] if len(res) == 1 else res, indent=2) + "\n")
    if figures is not None:
        figs = make_figures(analyses, figures)
    else:
        figs = [("figures", "not drawn (no figures directory given)")]
    return format_report(analyses, figs)
