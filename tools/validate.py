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
- soak: the breakwater flume at dp = 0.01 m for 300 s with the absorbing paddle, with and
  without the drift correction, and the first again from the checkpoint it kept half-way
  (--restart): the paddle's mean position over the last 100 s, the fluid volume, particles
  inside solids, and whether the restart repeats the run bitwise (on demand only: hours).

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
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import validation_constants  # noqa: E402
import validation_report  # noqa: E402
import validation_runs  # noqa: E402

# every name of the validation stays importable from validate (the tools and the tests use
# them), from the module that defines it
from flume_designs import (  # noqa: E402, F401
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
from validation_constants import (  # noqa: E402, F401
    _CODE_UNCHANGED,
    BREAKWATER_FIGURES,
    BW_CONVERGED,
    BW_DRIFT,
    BW_FORCE,
    BW_FORCE_TOL,
    BW_KR,
    BW_KR_TOL,
    BW_PADDLE,
    BW_PADDLE_TOL,
    BW_VARIATION_WITH,
    BW_VARIATION_WITHOUT,
    DAM_BREAK_CHECKS,
    DAM_BREAK_DECK,
    DAM_BREAK_REF,
    DAM_BREAK_TMAX,
    DAM_BREAK_TOLERANCE,
    DENSITY_GAUGES,
    DENSITY_VARIANTS,
    DOCS,
    FIGS,
    GEN_LENGTH,
    GEN_T_END,
    IRR_ABSORBERS,
    IRR_ALONG,
    IRR_BASELINE,
    IRR_GAUGE,
    IRR_GAUGE_SPACING,
    IRR_KERNELS,
    IRR_RECOMMENDED,
    IRR_RESPONSE,
    IRR_SHORT,
    IRR_WALLS,
    OT_WINDOW,
    PAPER_CASE,
    PAPER_DP,
    RECOMMENDED_CASE,
    REPO,
    REPORT,
    RESULTS,
    RUNS,
    SO_CASES,
    SOAK_DP,
    SOAK_DRIFT,
    SOAK_LAST,
    SOAK_T,
    SOAK_VOLUME,
    STILL_HS,
    SecondOrderCase,
    _absorber,
    _code_unchanged,
    _dp_keys,
    _gauge_tag,
    _hs_tag,
    _irr_key,
    _irr_name,
    _irr_short_key,
    _irr_short_name,
    _kernel,
    _kernel_tag,
    _overtopping_runs,
    _short_generation_window,
    _still_key,
    _still_name,
    _strip_end,
    _wall_flume_runs,
    _walls,
    _walls_tag,
    breakwater_criteria,
    force_peak,
    paper_criteria,
    so_figure,
    so_prefix,
)
from validation_report import (  # noqa: E402, F401
    _SECTIONS,
    _anchor,
    _bw_cells,
    _config_text,
    _fig,
    _gauge_label,
    _irr_config,
    _mm,
    _pct,
    _prov_line,
    _provenance_block,
    _sec_breakwater,
    _sec_breakwater_recommended,
    _sec_dam_break,
    _sec_density,
    _sec_generation,
    _sec_irregular,
    _sec_overtopping,
    _sec_propagation,
    _sec_rest,
    _sec_second_order,
    _sec_soak,
    _Section,
    _so_keys,
    _wall_text,
    _yes,
    render_report,
    reproduced,
    write_report,
)
from validation_runs import (  # noqa: E402, F401
    _SECTION_RUNS,
    _band_hm0,
    _complete,
    _gauge_records,
    _irregular_case,
    _physics_args,
    _provenance,
    _run,
    _separation,
    _short_generation,
    _tool,
    _whole_wave_variation,
    breakwater,
    breakwater_at_rest,
    dam_break,
    density,
    generation,
    irregular,
    irregular_calibrated,
    irregular_figure,
    irregular_short,
    overtopping,
    pooled_absorption,
    propagation,
    recommended_overrides,
    second_order,
    soak,
    still_water,
    store_records,
)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description="The validation runs and docs/validation.md.")
    ap.add_argument("--only", choices=("dam_break", "generation", "breakwater", "second_order", "overtopping",
                                       "irregular", "irregular_absorption", "still_water", "density",
                                       "propagation", "breakwater_at_rest", "breakwater_recommended", "soak"))
    ap.add_argument("--report", action="store_true",
                    help="rewrite the report from the records only (no runs)")
    ap.add_argument("--runs", type=Path, default=RUNS, help="directory of the runs")
    ap.add_argument("--accept-runs", action="store_true",
                    help="analyse the completed runs in --runs as they are, whichever commit made them (a "
                         "record names its runs' commit and must have one only); without it a run of "
                         "another code is made again")
    ap.add_argument("--results", type=Path, default=RESULTS, help="the records (JSON)")
    ap.add_argument("--report-to", type=Path, default=REPORT,
                    help="the report; its figures and the breakwater table go to <stem>/ beside it")
    ap.add_argument("--irr-dp", type=float, default=H / 5, help="dp of the irregular-wave runs")
    ap.add_argument("--soak-dp", type=float, default=SOAK_DP, help="soak: dp of its three runs (m)")
    ap.add_argument("--soak-tmax", type=float, default=SOAK_T, help="soak: the runs' length (s, more than "
                    f"{SOAK_LAST:g} s: the criteria are read over the last {SOAK_LAST:g} s)")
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
    ap.add_argument("--rest-setups", nargs="+", choices=("paper", "recommended"), default=["paper", "recommended"],
                    help="the set-ups of the still-water runs (default both)")
    ap.add_argument("--so-dp", type=float, default=H / 5, help="dp of the second-order runs")
    ap.add_argument("--so-case", choices=("both", *SO_CASES), default="both",
                    help="which second-order case to run")
    ap.add_argument("--so-control", choices=("none", "absorbing"), default="none",
                    help="paddle control of the second-order runs (none: a plain piston)")
    ap.add_argument("--tmax", type=float, default=40.0, help="breakwater: flume time (s)")
    ap.add_argument("--dp", type=float, default=0.01, help="breakwater: particle spacing (m)")
    ap.add_argument("--bw-controls", choices=("absorbing,none", "absorbing", "none"), default="absorbing,none",
                    help="breakwater, breakwater_recommended: the runs to make, with absorption, without, or both "
                         "(default); a record "
                         "of one holds n/a for the other")
    ap.add_argument("--threads", type=int, default=2)
    return ap


def _share_locations() -> None:
    """Set RUNS, RESULTS, REPORT and FIGS, as main() has made them from the command line, in the
    modules whose functions read them (each reads them as its own globals)."""
    for mod in (validation_constants, validation_runs, validation_report):
        for name in ("RUNS", "RESULTS", "REPORT", "FIGS"):
            if hasattr(mod, name):
                setattr(mod, name, globals()[name])


def main(argv: list[str] | None = None) -> int:
    global RUNS, RESULTS, REPORT, FIGS
    args = parser().parse_args(argv)
    RUNS, RESULTS, REPORT = args.runs.resolve(), args.results.resolve(), args.report_to.resolve()
    FIGS = REPORT.parent / REPORT.stem / "figures"
    _share_locations()
    validation_runs.ACCEPT_COMPLETED = args.accept_runs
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
        dps = [v["dp"] for k, v in kept.items()
               if (k.startswith("breakwater_dp") or k == "breakwater") and not v.get("controls")]
        made["bw"] = breakwater(args.dp, args.tmax, args.threads, figures=args.dp <= min(dps, default=args.dp),
                                controls=tuple(args.bw_controls.split(",")))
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
                                    figures=False, controls=tuple(args.bw_controls.split(",")))
        made["bw_rec"]["provenance"] = _provenance("breakwater_recommended")
    if args.only == "breakwater_at_rest":   # two runs: only on request
        print("still water in the breakwater flume:")
        made["rest"] = breakwater_at_rest(args.rest_dp, args.threads, tuple(args.rest_setups))
        made["rest"]["provenance"] = _provenance("breakwater_at_rest")
    if args.only == "soak":             # three long runs: only on request
        if not args.soak_tmax > SOAK_LAST:
            raise SystemExit(f"--soak-tmax: {args.soak_tmax:g} s is not longer than the {SOAK_LAST:g} s read at the end")
        print("the long-run soak:")
        made["soak"] = soak(args.soak_dp, args.threads, args.soak_tmax)
        made["soak"]["provenance"] = _provenance("soak")
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}   # as it is now, after the runs
    store_records(results, **made)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=1, default=float))
    write_report(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
