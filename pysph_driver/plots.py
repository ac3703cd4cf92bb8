"""Figures (matplotlib, Agg, PNG) of the paper's results (Didier & Neves 2012) and of the
comparison with SPHysics.

The wave-flume figures take :class:`pysph_driver.report.RunData` objects (their
``gauges``, ``paddle``, ``force``, ``window``, ``case`` attributes) and write one PNG each:

=========================================  ==============================================
``fig4_paddle_eta.png``                    eta_R, eta_target, eta_SPH at the paddle gauge
``fig5_paddle_position.png``               paddle position and its running mean (drift)
``fig6_fig7_gauges.png``                   free surface at x = 2.0 m and 2.5 m (two panels)
``fig8_wall_force.png``                    horizontal force on the structure(s)
``fig9_snapshots_pressure[_B].png``        particles near the wall coloured by pressure
``fig9_snapshots_velocity[_B].png``        ... and by velocity magnitude
``fig10_gauge_with_without_absorption.png``  run A vs run B at x = 2.0 m
``fig11_force_with_without_absorption.png``  run A vs run B, wall force
=========================================  ==============================================

Each function returns the Path written, or raises :class:`NoData` when the run holds
nothing to draw.  :func:`plot_compare` draws the SPHysics comparison of ``compare``.
Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot state), which
renders with the Agg backend.
"""
from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

DPI = 110
_STYLES = ["-", "--", ":", "-."]
_COLOURS = ["tab:blue", "tab:red", "tab:green", "tab:purple"]


class NoData(Exception):
    """The run holds nothing for this figure (the reason is the message)."""


def _figure(nrows: int = 1, ncols: int = 1, size=(9.0, 4.0), **kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _save(fig, out_dir, name: str) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=DPI)
    log.debug("wrote %s", path)
    return path


def _label(run) -> str:
    return f"{run.label} ({run.control})"


def _xfmt(x: float) -> str:
    s = f"{x:g}"
    return s if any(c in s for c in ".e") else s + ".0"


def _legend(ax) -> None:
    """Legend outside the axes, on the right (the curves fill the panel)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)


def _shade_window(ax, run) -> None:
    w = getattr(run, "window", None)
    if w is not None:
        ax.axvspan(w[0], w[1], color="0.92", zorder=0, label="analysis window")


def running_mean(y: np.ndarray, n: int) -> np.ndarray:
    from .analysis import running_mean as rm
    return rm(np.asarray(y, float), n)


# ---------------------------------------------------------------------------------------
# Figs. 4-8


def fig4_paddle_eta(runs, out_dir) -> Path:
    """Fig. 4: eta_R (reflected), eta_target and eta_SPH (measured) at the paddle gauge."""
    runs = [r for r in runs if r.paddle and "eta_measured" in r.paddle]
    if not runs:
        raise NoData("no /paddle record")
    fig, axes = _figure(len(runs), 1, size=(9.0, 3.2 * len(runs) + 0.6), sharex=True)
    for ax, run in zip(axes[:, 0], runs):
        p = run.paddle
        t = p["time"]
        _shade_window(ax, run)
        ax.plot(t, p["eta_target"], color="0.4", lw=1.0, ls="--", label=r"$\eta_{target}$")
        ax.plot(t, p["eta_measured"], color="tab:blue", lw=1.0, label=r"$\eta_{SPH}$ (measured)")
        ax.plot(t, p["eta_reflected"], color="tab:red", lw=1.0, label=r"$\eta_R = \eta_{target} - \eta_{SPH}$")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(r"$\eta$ at the paddle gauge [m]")
        ax.set_title(f"Fig. 4 Free surface at the paddle gauge - {_label(run)}")
        _legend(ax)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    return _save(fig, out_dir, "fig4_paddle_eta.png")


def fig5_paddle_position(runs, out_dir) -> Path:
    """Fig. 5: paddle position X_b - X_rest and its running mean over one period (drift)."""
    runs = [r for r in runs if r.paddle and "x" in r.paddle]
    if not runs:
        raise NoData("no /paddle record")
    fig, axes = _figure(size=(9.0, 4.0))
    ax = axes[0, 0]
    _shade_window(ax, runs[0])
    for i, run in enumerate(runs):
        t, x = run.paddle["time"], run.paddle["x"]
        c = _COLOURS[i % 4]
        ax.plot(t, x, color=c, lw=1.0, ls=_STYLES[i % 4], label=f"X_b {_label(run)}")
        n = int(round(run.period / run.dt))
        ax.plot(t, running_mean(x, n), color=c, lw=2.0, alpha=0.6,
                label=f"drift: running mean over T = {run.period:g} s")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"paddle position $X_b - X_{rest}$ [m]")
    ax.set_title("Fig. 5 Paddle position and its drift")
    _legend(ax)
    ax.grid(alpha=0.3)
    return _save(fig, out_dir, "fig5_paddle_position.png")


def _gauge_row(run, x: float):
    t, gx, eta = run.gauges
    m = np.flatnonzero(np.isclose(gx, x, atol=1e-6)) if gx.size else np.zeros(0, int)
    if not m.size or not t.size:
        return None
    return t, eta[int(m[0])]


def fig6_fig7_gauges(runs, out_dir, xs=None) -> Path:
    """Figs. 6-7: free surface at the gauges x = 2.0 m and 2.5 m (the case's first two
    probes.gauges), one panel each; several runs are overlaid."""
    if xs is None:
        xs = list(runs[0].case.probes.gauges)[:2] or list(runs[0].gauges[1][:2])
    xs = [float(x) for x in xs]
    if not xs or all(_gauge_row(r, x) is None for r in runs for x in xs):
        raise NoData("no gauge record at the case's gauges")
    fig, axes = _figure(len(xs), 1, size=(9.0, 3.0 * len(xs) + 0.6), sharex=True)
    for k, (ax, x) in enumerate(zip(axes[:, 0], xs)):
        _shade_window(ax, runs[0])
        for i, run in enumerate(runs):
            g = _gauge_row(run, x)
            if g is None:
                continue
            ax.plot(g[0], g[1], color=_COLOURS[i % 4], ls=_STYLES[i % 4], lw=1.0, label=_label(run))
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(r"$\eta$ [m]")
        ax.set_title(f"Fig. {6 + k} Free surface at x = {_xfmt(x)} m")
        _legend(ax)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    return _save(fig, out_dir, "fig6_fig7_gauges.png")


def fig8_wall_force(runs, out_dir, peaks=None) -> Path:
    """Fig. 8: horizontal force fx on each recorded structure; per-wave maxima marked
    (``peaks``: per run, the ``RunAnalysis.forces`` dict)."""
    runs_f = [r for r in runs if r.force is not None and r.force[0].size]
    if not runs_f:
        raise NoData("no /force record")
    names = list(dict.fromkeys(n for r in runs_f for n in r.force[1]))
    fig, axes = _figure(len(names), 1, size=(9.0, 3.4 * len(names) + 0.6), sharex=True)
    for ax, name in zip(axes[:, 0], names):
        _shade_window(ax, runs_f[0])
        for i, run in enumerate(runs):
            if run.force is None or name not in run.force[1]:
                continue
            t, fx = run.force[0], run.force[2][run.force[1].index(name)]
            c = _COLOURS[i % 4]
            ax.plot(t, fx, color=c, ls=_STYLES[i % 4], lw=0.9, label=_label(run))
            fs = (peaks[i] or {}).get(name) if peaks and i < len(peaks) else None
            if fs is not None and fs.n_waves:
                ax.plot(fs.t_max, fs.peaks, "v", color=c, ms=5, label=f"per-wave maximum, {run.label}")
                ok = np.isfinite(fs.second)
                if ok.any():
                    ax.plot(fs.t_second[ok], fs.second[ok], "^", color=c, ms=4, mfc="none",
                            label=f"second peak, {run.label}")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(r"$F_x$ [N/m]")
        ax.set_title(f"Fig. 8 Horizontal force on '{name}'")
        _legend(ax)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    return _save(fig, out_dir, "fig8_wall_force.png")


# ---------------------------------------------------------------------------------------
# Fig. 9: particle snapshots near the wall


def pick_snapshot_times(run, forces: dict | None = None, n: int = 4) -> list[float]:
    """Up to n snapshot times: those nearest the largest force in the analysis window (an
    impact, as in the paper), else the last snapshots of the window (or of the record)."""
    ts = np.asarray(run.snapshot_times, float)
    if ts.size == 0:
        return []
    w = run.window
    inside = ts[(ts >= w[0]) & (ts <= w[1])] if w is not None else ts
    pool = inside if inside.size else ts
    t_star = None
    for fs in (forces or {}).values():
        if fs is not None and math.isfinite(fs.t_overall_max):
            t_star = fs.t_overall_max
            break
    if t_star is None:
        chosen = pool[-n:]
    else:
        chosen = pool[np.argsort(np.abs(pool - t_star), kind="stable")[:n]]
    return sorted(float(t) for t in chosen)


def fig9_snapshots(run, out_dir, field: str = "pressure", times=None, suffix: str = "") -> Path:
    """Fig. 9: particles near the wall at 2-4 snapshot times coloured by pressure
    (``field="pressure"``) or by velocity magnitude (``field="velocity"``)."""
    from .output import RunFile
    if field not in ("pressure", "velocity"):
        raise ValueError(f"field must be 'pressure' or 'velocity', got {field!r}")
    times = list(times) if times is not None else pick_snapshot_times(run)
    if not times:
        raise NoData("the run has no snapshots")
    all_t = np.asarray(run.snapshot_times, float)
    snaps = []
    with RunFile(run.path) as rf:
        for t in times:
            k = int(np.argmin(np.abs(all_t - t)))
            s = rf.snapshot(k)
            need = ("x", "z", "p") if field == "pressure" else ("x", "z", "u", "w")
            if not all(f in s for f in need):
                raise NoData(f"the snapshots lack {', '.join(f for f in need if f not in s)} "
                             f"(output.fields)")
            snaps.append(s)
    xw = run.wall_x()
    dp = float(run.case.particles.dp)
    x_lo = xw - 0.8
    xs = np.concatenate([s["x"] for s in snaps])
    if xs.size:
        x_lo = max(x_lo, float(xs.min()))
    x_hi = xw + max(3 * dp, 0.03)
    vals, zmax = [], run.case.water.still_water_depth
    for s in snaps:
        kind = s.get("kind", np.zeros(s["x"].size, int))
        fl = (kind == 0) & (s["x"] >= x_lo) & (s["x"] <= x_hi)
        v = s["p"][fl] if field == "pressure" else np.hypot(s["u"][fl], s["w"][fl])
        vals.append(v)
        if fl.any():
            zmax = max(zmax, float(s["z"][fl].max()))
    allv = np.concatenate(vals) if vals else np.zeros(0)
    allv = allv[np.isfinite(allv)]
    if allv.size:
        vmin, vmax = np.percentile(allv, [1, 99])
        if field == "velocity":
            vmin = 0.0
        if not vmax > vmin:
            vmax = vmin + 1.0
    else:
        vmin, vmax = 0.0, 1.0
    nc = len(snaps)
    ncols = 2 if nc > 1 else 1
    nrows = int(math.ceil(nc / ncols))
    width = 11.0 if ncols == 2 else 6.5
    z_hi = min(zmax + 0.08, run.case.flume.height + 0.05)
    aspect = (z_hi + 0.02) / (x_hi - x_lo)
    panel_w = (width - 1.2) / ncols
    fig, axes = _figure(nrows, ncols, size=(width, nrows * panel_w * aspect + 1.0))
    # marker area: one dp across in points
    pts_per_m = panel_w * 72.0 / (x_hi - x_lo)
    ms = max(0.5, (0.9 * dp * pts_per_m) ** 2)
    sc = None
    label = "p [Pa]" if field == "pressure" else "|u| [m/s]"
    for k, ax in enumerate(axes.ravel()):
        if k >= nc:
            ax.set_visible(False)
            continue
        s = snaps[k]
        kind = s.get("kind", np.zeros(s["x"].size, int))
        inwin = (s["x"] >= x_lo) & (s["x"] <= x_hi)
        b = (kind != 0) & inwin
        fl = (kind == 0) & inwin
        ax.scatter(s["x"][b], s["z"][b], s=ms, c="0.55", marker="s", linewidths=0)
        v = s["p"][fl] if field == "pressure" else np.hypot(s["u"][fl], s["w"][fl])
        sc = ax.scatter(s["x"][fl], s["z"][fl], s=ms, c=v, cmap="viridis" if field == "pressure" else "plasma",
                        vmin=vmin, vmax=vmax, linewidths=0)
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(-0.02, z_hi)
        ax.set_aspect("equal")
        ax.set_title(f"t = {s['time']:.2f} s", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
    if sc is not None:
        fig.colorbar(sc, ax=axes.ravel().tolist(), label=label, shrink=0.9)
    what = "pressure" if field == "pressure" else "velocity magnitude"
    fig.suptitle(f"Fig. 9 Particles near the wall coloured by {what} - {_label(run)}")
    return _save(fig, out_dir, f"fig9_snapshots_{field}{suffix}.png")


# ---------------------------------------------------------------------------------------
# Figs. 10-11: with vs without absorption


def fig10_gauge_comparison(run_a, run_b, out_dir, x: float | None = None) -> Path:
    """Fig. 10: free surface at x = 2.0 m (the case's first gauge), run A vs run B."""
    if x is None:
        g = list(run_a.case.probes.gauges) or list(run_a.gauges[1][:1])
        if not g:
            raise NoData("no gauges")
        x = float(g[0])
    ga, gb = _gauge_row(run_a, x), _gauge_row(run_b, x)
    if ga is None or gb is None:
        raise NoData(f"no gauge at x = {x:g} m in both runs")
    fig, axes = _figure(size=(9.0, 4.0))
    ax = axes[0, 0]
    _shade_window(ax, run_a)
    ax.plot(ga[0], ga[1], color=_COLOURS[0], lw=1.0, label=_label(run_a))
    ax.plot(gb[0], gb[1], color=_COLOURS[1], lw=1.0, ls="--", label=_label(run_b))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\eta$ [m]")
    ax.set_title(f"Fig. 10 Free surface at x = {_xfmt(x)} m with and without absorption")
    _legend(ax)
    ax.grid(alpha=0.3)
    return _save(fig, out_dir, "fig10_gauge_with_without_absorption.png")


def fig11_force_comparison(run_a, run_b, out_dir, name: str | None = None) -> Path:
    """Fig. 11: horizontal force on the wall (the first recorded structure), A vs B."""
    if run_a.force is None or run_b.force is None:
        raise NoData("a run has no /force record")
    if name is None:
        common = [n for n in run_a.force[1] if n in run_b.force[1]]
        if not common:
            raise NoData("the runs record no common structure")
        name = common[0]
    fig, axes = _figure(size=(9.0, 4.0))
    ax = axes[0, 0]
    _shade_window(ax, run_a)
    for i, run in enumerate((run_a, run_b)):
        t, fx = run.force[0], run.force[2][run.force[1].index(name)]
        ax.plot(t, fx, color=_COLOURS[i], ls=_STYLES[i], lw=0.9, label=_label(run))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$F_x$ [N/m]")
    ax.set_title(f"Fig. 11 Horizontal force on '{name}' with and without absorption")
    _legend(ax)
    ax.grid(alpha=0.3)
    return _save(fig, out_dir, "fig11_force_with_without_absorption.png")


# ---------------------------------------------------------------------------------------
# comparison with SPHysics (``pysph-driver compare --plot``)


def plot_compare(rows, out_dir) -> list[Path]:
    """Overlays ours vs SPHysics of the rows of :func:`pysph_driver.legacy.compare_with_sphysics`:
    compare_front_column.png (surge front, water column at the left wall),
    compare_energy.png (kinetic, potential energy), compare_density.png (mean density, count)."""
    rows = list(rows)
    if not rows:
        log.warning("plot_compare: no rows to plot")
        return []
    t_ours = np.array([r["time"] for r in rows], float)
    t_ref = np.array([r["time_ref"] for r in rows], float)

    def col(side, key):
        return np.array([float(r[side].get(key, np.nan)) for r in rows], float)

    panels = {
        "compare_front_column.png": ("SPHysics comparison: surge front and water column",
                                     [("front", "surge front x [m]"),
                                      ("column", "water column height at the left wall [m]")]),
        "compare_energy.png": ("SPHysics comparison: energies of the fluid",
                               [("kinetic", "kinetic energy [J/m]"),
                                ("potential", "potential energy [J/m]")]),
        "compare_density.png": ("SPHysics comparison: mean density and fluid particles",
                                [("mean_density", r"mean density [kg/m$^3$]"),
                                 ("count", "fluid particles [-]")]),
    }
    paths = []
    for name, (title, keys) in panels.items():
        fig, axes = _figure(len(keys), 1, size=(8.0, 3.0 * len(keys) + 0.6), sharex=True)
        for ax, (key, ylabel) in zip(axes[:, 0], keys):
            ax.plot(t_ref, col("sphysics", key), "o-", color="0.3", ms=3, lw=1.0, label="SPHysics")
            ax.plot(t_ours, col("ours", key), "s--", color="tab:blue", ms=3, lw=1.0, label="pysph-driver")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        axes[-1, 0].set_xlabel("t [s]")
        fig.suptitle(title)
        paths.append(_save(fig, out_dir, name))
    return paths
