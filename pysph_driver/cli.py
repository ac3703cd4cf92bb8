"""The ``pysph-driver`` command line.

Bad input of any kind ends with one line ``pysph-driver: error: <what, where>`` on stderr
and exit status 2, before anything is written.  A run that goes unstable stops with a
clear message (exit status 3) and keeps what it had written.
"""
from __future__ import annotations

import argparse
import logging
import math
import os
import sys
from pathlib import Path

from .bench import DEVELOP_TIME
from .errors import EngineError, FlumeError, InputError, OutputError
from .inputs import load_any_case

log = logging.getLogger("pysph_driver")

EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 1, 2, 3, 4


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad command lines as one line with exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise InputError(message, "command line")


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number: {text!r}")
    return v


def _int_at_least(minimum: int, words: str):
    """argparse type: an integer of at least `minimum` ("must be WORDS" otherwise)."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"must be {words}: {text!r}")
        return v
    return parse


_positive_int = _int_at_least(1, "a positive integer")
_count = _int_at_least(0, "0 or more")


EPILOG = ("exit status: 0 done; 1 an internal error or a failure of the engine; 2 bad input (the "
          "one line names the file, line or key; nothing is written), or output that could not be "
          "written (disk full: what was written before stays readable); 3 the run went unstable, or a "
          "monitor passed its limit with checks.on_breach = \"stop\" (what was written is kept); 4 "
          "interrupted (Ctrl-C or SIGTERM: a checkpoint is written, continue with run --restart)")


def _build_parser() -> argparse.ArgumentParser:
    from . import __version__
    from .provenance import code_version
    p = _Parser(prog="pysph-driver", description="A semi-infinite numerical wave flume (2-D SPH).",
                epilog=EPILOG)
    p.add_argument("--version", action="version", version=f"pysph-driver {__version__} (code {code_version()})")
    p.add_argument("--verbose", "-v", action="store_true", help="debug logging")
    # accepted after the subcommand as well (SUPPRESS: the value given before it stays)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--verbose", "-v", action="store_true", default=argparse.SUPPRESS, help="debug logging")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    _add = sub.add_parser

    def add_parser(name, **kw):
        return _add(name, parents=[common], epilog=EPILOG, **kw)
    sub.add_parser = add_parser

    r = sub.add_parser("run", help="run a case (TOML) or an SPHysics deck")
    r.add_argument("case", help="case file (TOML) or SPHysics input deck")
    r.add_argument("--out", help="output directory (default: runs/<case name>)")
    r.add_argument("--tmax", type=_positive_float, metavar="SECONDS",
                   help="simulated time, s (overrides time.t_end)")
    r.add_argument("--dp", type=_positive_float, metavar="METRES", help="particle spacing, m (overrides particles.dp)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case key, e.g. --set wave.height=0.08 (repeatable)")
    r.add_argument("--threads", type=_positive_int,
                   help="OpenMP threads (default: OMP_NUM_THREADS or all cores; on a machine whose load "
                        "leaves fewer free cores, they sleep while they wait unless OMP_WAIT_POLICY is set, "
                        "and the run says so)")
    r.add_argument("--legacy-output", action="store_true", help="also write SPHysics PART/IPART/EPART/DT files")
    r.add_argument("--overwrite", action="store_true",
                   help="replace an existing run directory of the flume's own (refused if it holds anything else)")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    r.add_argument("--restart", metavar="CHECKPOINT", help="continue from a checkpoint (appends to its run directory)")
    r.add_argument("--stop-at", type=float, metavar="SECONDS",
                   help="stop at this flume time (s) with a checkpoint, as Ctrl-C would (exit status 4); "
                        "continue with --restart")

    e = sub.add_parser("export-csv", help="write the time series of a run as CSV files")
    e.add_argument("run", help="run.h5 (or its directory)")
    e.add_argument("dir", nargs="?", help="output directory (or --out DIR)")
    e.add_argument("--out", metavar="DIR", help="output directory")
    e.add_argument("--overwrite", action="store_true", help="replace the CSV files of an existing directory "
                   "(refused if it holds anything else)")

    e = sub.add_parser("export-records", help="copy a run's records without its snapshots (a small run.h5 "
                       "to share or re-analyse)")
    e.add_argument("run", help="run.h5 (or its directory)")
    e.add_argument("dir", nargs="?", help="output directory (or --out DIR)")
    e.add_argument("--out", metavar="DIR", help="output directory: run.h5 and case.toml")
    e.add_argument("--overwrite", action="store_true", help="replace the run.h5 and case.toml of an existing "
                   "directory (refused if it holds anything else)")

    c = sub.add_parser("convert", help="convert an SPHysics deck to a TOML case")
    c.add_argument("deck", help="SPHysics 2-D input deck")
    c.add_argument("--out", "--to", dest="out", required=True, metavar="FILE", help="TOML file to write")
    c.add_argument("--overwrite", action="store_true", help="replace an existing file")

    m = sub.add_parser("compare", help="compare a run with SPHysics output (PART/DT files)")
    m.add_argument("run", help="run.h5 (or its directory)")
    m.add_argument("reference", help="directory with SPHysics PART_NNNN, DT and INDAT files")
    m.add_argument("--plot", help="directory for overlay figures")

    a = sub.add_parser("analyse", help="wave analysis of a run: reflection, statistics, forces, figures")
    a.add_argument("run", help="run.h5 (or its directory)")
    a.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"), help="analysis window (s)")
    a.add_argument("--figures", help="directory for the figures")
    a.add_argument("--against", help="a second run to overlay (e.g. without absorption)")
    a.add_argument("--json", metavar="FILE", help="also write the headline numbers as JSON (kr_mansard_funke, "
                   "paddle_reflection, force_mean_peak in N/m, force_max in N/m, height_variation_x2 in m, "
                   "incident_height in m, paddle_mean_position in m, ...); a list of two with --against")

    o = sub.add_parser("overtopping", help="overtopping events, volumes against bookkeeping, mean discharge beside EurOtop")
    o.add_argument("run", help="run.h5 (or its directory)")
    o.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="window of the mean discharge (s; default: all events)")
    o.add_argument("--hm0", type=_positive_float,
                   help="incident wave height for EurOtop (m; default: the case's target H or Hs)")

    k = sub.add_parser("calibrate", help="the flume's calibration gains of an irregular wave from a run "
                       "(incident spectrum at the separation gauges against the target)")
    k.add_argument("run", help="run.h5 (or its directory) of an irregular wave with wave.repeat_period")
    k.add_argument("--start", type=float, required=True, metavar="T0",
                   help="start of the window (s): after the ramp, once every component has reached the gauges")
    k.add_argument("--periods", type=int, default=1, help="repeat periods in the window (default 1)")
    k.add_argument("--max-gain", type=float, default=2.0, help="gains are clipped to [1/G, G] (default 2)")

    r = sub.add_parser("paddle-response", help="the paddle's wave at its absorption gauge against linear theory, "
                       "per band, from a generation run (the absorber's calibration: paddle.absorber_response)")
    r.add_argument("run", help="run.h5 (or its directory) of a piston run, read before any reflection comes back")
    r.add_argument("--band", nargs=2, type=_positive_float, metavar=("F0", "F1"),
                   help="frequencies (Hz; default 0.5-1.5 times the wave's (peak) frequency)")
    r.add_argument("--bands", type=_positive_int, default=8, help="bands over it (default 8)")
    r.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="window (s; default: from 0 until the first reflection from the flume's end could "
                        "be back at the gauge, at the long-wave speed)")

    v = sub.add_parser("export-vtk", help="write the particle snapshots as VTK (.vtu + .pvd) for ParaView",
                       description="One .vtu per snapshot (points (x, 0, z); velocity, pressure, density, "
                                   "kind as point data) and a .pvd time series to open in ParaView.")
    v.add_argument("run", help="run.h5 (or its directory)")
    v.add_argument("dir", nargs="?", help="output directory (or --out DIR)")
    v.add_argument("--out", metavar="DIR", help="output directory")
    v.add_argument("--overwrite", action="store_true", help="replace the VTK files of an existing directory "
                   "(refused if it holds anything else)")
    v.add_argument("--every", type=_positive_int, default=1, metavar="N",
                   help="write every N-th snapshot only (default 1)")
    v.add_argument("--prefix", default="particles", help="file name prefix (default: particles)")
    v.add_argument("--ascii", action="store_true", help="ASCII instead of compressed binary data")

    n = sub.add_parser("animate", help="animate the particle snapshots (.gif, or .mp4 with ffmpeg)",
                       description="An animation of the snapshots of a run, particles coloured by a field.")
    n.add_argument("run", help="run.h5 (or its directory)")
    n.add_argument("file", nargs="?", help="output file: .gif (Pillow) or .mp4 (needs ffmpeg) (or --out FILE)")
    n.add_argument("--out", metavar="FILE", help="output file")
    n.add_argument("--overwrite", action="store_true", help="replace an existing file")
    n.add_argument("--field", choices=("p", "speed", "rho"), default="p",
                   help="colour by pressure (p, default), speed or density (rho)")
    n.add_argument("--fps", type=_positive_float, default=10.0, help="frames per second (default 10)")
    n.add_argument("--every", type=_positive_int, default=1, metavar="N",
                   help="use every N-th snapshot only (default 1)")
    n.add_argument("--dpi", type=_positive_int, default=100, help="resolution (default 100)")

    s = sub.add_parser("sweep", help="run the product of parameter values as separate runs (dask)",
                       description="Run CASE for every combination of the --vary values, in parallel on "
                                   "dask.distributed; finished runs are not redone; DIR/summary.csv holds "
                                   "the reflection, wave heights and force peaks of every run.")
    s.add_argument("case", help="case file (TOML) or SPHysics input deck")
    s.add_argument("--vary", action="append", default=[], required=True, metavar="KEY=V1,V2,...",
                   help="a case key and its values, e.g. --vary wave.height=0.06,0.08 (repeatable; "
                        "commas inside [...] do not split)")
    s.add_argument("--out", help="sweep directory (default: runs/<case name>_sweep)")
    s.add_argument("--workers", type=_positive_int,
                   help="local worker processes, one thread each (default: the number of cores, "
                        "at most one per run)")
    s.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="use a running dask scheduler instead of a local cluster")
    s.add_argument("--tmax", type=_positive_float, metavar="SECONDS",
                   help="simulated time, s (overrides time.t_end)")
    s.add_argument("--dp", type=_positive_float, metavar="METRES", help="particle spacing, m (overrides particles.dp)")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case key in every run (repeatable)")

    b = sub.add_parser("bench", help="measure the speed of the engine",
                       description="Without --run: steps from rest of two built-in set-ups (not case files) at "
                                   "several sizes and thread counts. With --run CASE: whole runs of a case from a "
                                   "developed state, as a user's run goes (docs/performance.md).")
    b.add_argument("--case", choices=("dam_break", "flume"), default=None,
                   help="the built-in set-up: a dam break in a box, or a flume of still water with a piston "
                        "(default: both)")
    b.add_argument("--particles", type=_positive_int, nargs="+", metavar="N",
                   help="particle counts to measure (default: a ladder up to about 80,000)")
    b.add_argument("--threads", type=_count, nargs="+", metavar="N",
                   help="thread counts to measure (default 1 and all cores; --run: all cores, several "
                        "counts timed in turn within each repeat, 0 for the run's own default: no --threads)")
    b.add_argument("--steps", type=_positive_int, default=None, help="time steps per repeat (default: by size)")
    b.add_argument("--repeats", type=_positive_int, default=3,
                   help="timed repeats per measurement (default 3); the table gives their median and best")
    b.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case key in every measurement (repeatable), e.g. physics.precision=mixed")
    b.add_argument("--json", metavar="FILE", help="write the results as JSON")
    b.add_argument("--run", metavar="CASE",
                   help="time whole runs of CASE (a TOML case or a deck) from a developed state: "
                        "each repeat continues a checkpoint taken at --develop seconds for --tmax "
                        "seconds with `pysph-driver run --restart`, probes, paddle and output and all")
    b.add_argument("--dp", type=_positive_float, metavar="METRES",
                   help="--run: particle spacing, m (overrides particles.dp)")
    b.add_argument("--tmax", type=_positive_float, metavar="SECONDS", help="--run: flume time timed, s (default 1)")
    b.add_argument("--develop", type=_positive_float, default=DEVELOP_TIME,
                   help="--run: flume time of the developed state (default 5 s, after the wave ramp)")
    b.add_argument("--state-dir", help="--run: where developed states are kept (default runs/bench)")
    b.add_argument("--busy", type=int, default=0, metavar="N",
                   help="--run: keep N cores busy with spinning processes while timing (a shared machine; "
                        "each run picks its OpenMP wait policy as a user's run does)")
    return p


def _usable_output(out: Path) -> None:
    """InputError, before anything is written, if the output directory cannot be made or
    written into: the first ancestor that exists must be a writable directory."""
    probe = out
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"cannot make the output directory: {probe} is not a directory", str(out))
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"cannot write into {probe}", str(out))


def _cmd_run(args) -> int:
    cores = _thread_policy(args.threads)           # before the core loads
    if cores is None and "OMP_WAIT_POLICY" in os.environ and (os.cpu_count() or 1) > 1:
        cores = _free_cores()      # measured once, for the thread count and the busy warning
    args.threads = default_threads(args.threads, cores)
    overrides = list(args.set)
    if args.tmax is not None:
        overrides.append(f"time.t_end={args.tmax!r}")
    if args.dp is not None:
        overrides.append(f"particles.dp={args.dp!r}")
    case = load_any_case(args.case, overrides)
    progress = None
    if args.quiet:      # no live line, and none of the runner's log lines every 30 s either
        logging.getLogger("pysph_driver.runner").setLevel(logging.WARNING)
    elif sys.stderr.isatty():
        from .progress import ProgressLine
        progress = ProgressLine(case.time.t_end)
    from .runner import Run
    if args.stop_at is not None and not (args.stop_at > 0.0 and math.isfinite(args.stop_at)):
        raise InputError(f"--stop-at must be a positive time in seconds, got {args.stop_at:g}", "command line")
    if args.restart:
        ck = Path(args.restart)
        if not ck.is_file():
            raise InputError("no such checkpoint file", str(ck))
        # a restart continues the run in its directory, as it was started: options that would
        # change that are refused, not dropped
        if args.overwrite:
            raise InputError("--overwrite with --restart: a restart continues the run in its directory "
                             "and replaces nothing", "command line")
        out = Path(args.out) if args.out else ck.parent
        if args.legacy_output and not (out / "IPART").exists():
            raise InputError("--legacy-output with --restart: the run did not write SPHysics files from its "
                             "start (a restart keeps the run's own output)", "command line")
        run = Run.from_checkpoint(ck, case=case, out_dir=out, threads=args.threads, progress=progress)
        log.info("%s: restarted from %s at t = %.5f s (step %d)", case.name, ck, run.time, run.step_number)
    else:
        out = Path(args.out) if args.out else Path("runs") / case.name
        _usable_output(out)
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            if not args.overwrite:
                raise InputError("output directory exists (use --overwrite to replace it)", str(out))
            from .output import RunLock, foreign_entries
            # the lock first (refused when a run writes there), then the look at what is there:
            # another overwrite may be emptying the directory; the lock is kept until this run writes
            held = RunLock(out) if out.is_dir() else None
            foreign = foreign_entries(out)
            if foreign:
                if held is not None:
                    held.abandon()
                shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
                raise InputError(f"--overwrite replaces only a run directory of the flume's own; this one "
                                 f"holds {shown}: choose another --out", str(out))
        else:
            held = None
        # everything that can fail on input (case, geometry, motion file) fails here, before
        # the output directory is touched
        try:
            run = Run(case, threads=args.threads, progress=progress)
        except BaseException:
            if held is not None:
                held.abandon()
            raise
        if held is not None:
            from .output import empty_locked_directory
            empty_locked_directory(out, held)
        run.attach_output(out, legacy=args.legacy_output or case.output.legacy, lock=held)
        log.info("%s: %d particles (%d fluid), dp = %g m, h = %.4g m, c0 = %.3g m/s, %d thread(s); output %s",
                 case.name, run.particles.n, run.particles.n_fluid, case.particles.dp, case.h, case.c0,
                 run.engine.threads(), out)
    warn_if_busy(run.engine.threads(), cores)
    _stop_on_signals(run)
    if args.stop_at is not None:
        if not args.stop_at > run.time:        # a restart's time is known once it is loaded
            raise InputError(f"--stop-at {args.stop_at:g} s is not after the checkpoint's time "
                             f"({run.time:g} s)", "command line")
        run.stop_at = args.stop_at
    result = run.run()
    if progress is not None:
        progress.close()
    if result.status == "unstable":
        print(f"pysph-driver: {result.message}; output kept in {out}", file=sys.stderr)
        return EXIT_UNSTABLE
    if result.status == "interrupted":
        print(f"pysph-driver: {result.message}; output kept in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    log.info("completed: %d steps, t = %.4f s, %.1f s wall; results in %s", result.steps, result.time,
             result.wall_time, out / "run.h5")
    return EXIT_OK


def _stop_on_signals(run) -> None:
    """SIGINT/SIGTERM: finish the current step, flush, checkpoint, then exit non-zero."""
    import signal

    def handler(signum, frame):  # noqa: ARG001
        if run.stop_requested:      # a second signal: give up at once
            raise KeyboardInterrupt
        run.stop_requested = True
        log.warning("signal %d: stopping after this step (checkpoint follows)", signum)

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def _output_location(args, positional: str) -> Path:
    """The output of a writer: --out, or the positional form kept for older command lines."""
    given = [v for v in (getattr(args, positional), args.out) if v]
    if not given:
        raise InputError("give the output with --out", "command line")
    if len(given) == 2 and Path(given[0]) != Path(given[1]):
        raise InputError(f"two outputs given ({given[0]} and --out {given[1]}): give one", "command line")
    out = Path(given[0])
    _usable_output(out)
    return out


def _writer_directory(args, positional: str, suffixes: tuple[str, ...]) -> Path:
    """An export directory: new or empty, or with --overwrite one holding nothing but files
    of this writer's kinds (which are removed first); refused otherwise, before anything is
    written."""
    out = _output_location(args, positional)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", str(out))
    if out.is_dir() and any(out.iterdir()):
        if not args.overwrite:
            raise InputError("output directory exists and is not empty (use --overwrite to replace its files)",
                             str(out))
        entries = list(out.iterdir())
        foreign = [p.name for p in entries if not (p.is_file() and p.suffix.lower() in suffixes)]
        if foreign:
            raise InputError(f"--overwrite replaces only the files this command writes ({', '.join(suffixes)}); "
                             f"this directory holds {', '.join(sorted(foreign)[:3])}", str(out))
        for p in entries:
            p.unlink()
    return out


def _cmd_export_csv(args) -> int:
    from .output import export_csv
    run = _existing_run(args.run)
    out = _writer_directory(args, "dir", (".csv",))
    for p in export_csv(run, out):
        print(p)
    return EXIT_OK


def _cmd_export_records(args) -> int:
    from .output import export_records
    run = _existing_run(args.run)
    out = _writer_directory(args, "dir", (".h5", ".toml"))
    if out.resolve() == run.parent.resolve():
        raise InputError("is the run's own directory: give another --out", str(out))
    p = export_records(run, out)
    print(f"{p} ({p.stat().st_size / 1e6:.1f} MB, from {run.stat().st_size / 1e6:.1f} MB)")
    return EXIT_OK


def _existing_run(path: str) -> Path:
    from .output import open_run
    return open_run(path)


def _cmd_convert(args) -> int:
    from .case import to_toml
    from .legacy import load_deck_case
    case = load_deck_case(args.deck)
    out = Path(args.out)
    _usable_output(out.parent if str(out.parent) else Path("."))
    if out.exists() and not args.overwrite:
        raise InputError("exists (use --overwrite to replace it)", str(out))
    if out.is_dir():
        raise InputError("is a directory: give the TOML file to write", str(out))
    out.write_text(to_toml(case))
    print(out)
    return EXIT_OK


def _cmd_compare(args) -> int:
    from .legacy import compare_with_sphysics
    run = _existing_run(args.run)
    rows = compare_with_sphysics(run, args.reference)
    keys = ("front", "column", "kinetic", "potential", "mean_density", "count")
    head = f"{'t_ref':>8} {'t':>8} " + " ".join(f"{k:>13} {'SPHysics':>11} {'rel':>7}" for k in keys)
    print(head)
    for r in rows:
        cells = []
        for k in keys:
            cells.append(f"{r['ours'][k]:13.5g} {r['sphysics'][k]:11.5g} {100 * r['relative'][k]:6.2f}%")
        print(f"{r['time_ref']:8.4f} {r['time']:8.4f} " + " ".join(cells))
    if args.plot:
        from .plots import plot_compare
        for p in plot_compare(rows, args.plot):
            print(p)
    return EXIT_OK


def _cmd_analyse(args) -> int:
    from .report import analyse_run
    run = _existing_run(args.run)
    against = _existing_run(args.against) if args.against else None
    if args.json:
        jp = Path(args.json)
        if jp.is_dir() or not jp.parent.is_dir():
            raise InputError("cannot write the JSON file here (no such directory, or a directory)", str(jp))
    text = analyse_run(run, window=args.window, figures=args.figures, against=against, json_path=args.json)
    print(text)
    return EXIT_OK


def _cmd_overtopping(args) -> int:
    from .case import bed_height
    from .output import RunFile
    from .overtopping import summary
    run = _existing_run(args.run)
    with RunFile(run) as rf:
        has = "overtopping" in rf.h5
        case = rf.case() if has else None
    if not has:
        raise InputError("the run has no overtopping gauge (probes.overtopping)", str(run))
    wv = case.wave
    hm0 = args.hm0 or (wv.hs if wv.type == "irregular" else wv.height)
    swl = case.water.still_water_depth
    x_wall = case.probes.overtopping[0][0]
    print(summary(run, swl, hm0, window=tuple(args.window) if args.window else None,
                  depth_at_wall=swl - bed_height(case.flume.bed, x_wall)))
    return EXIT_OK


def _cmd_calibrate(args) -> int:
    from .wavemaker import run_calibration
    run = _existing_run(args.run)
    cal = run_calibration(run, args.start, args.periods, args.max_gain)
    print("# [wave] calibration from " + str(run) + f", {args.start:g}-{cal.end:g} s, gauges "
          + ", ".join(f"{x:g}" for x in cal.gauges) + " m")
    print("gains = [" + ", ".join(f"[{f:.5f}, {gv:.4f}]" for f, gv in cal.gains) + "]")
    return EXIT_OK


def _cmd_paddle_response(args) -> int:
    from .wavemaker import run_paddle_response
    run = _existing_run(args.run)
    pr = run_paddle_response(run, args.band, args.bands, tuple(args.window) if args.window else None)
    r = pr.response
    print(f"# the paddle's wave at its gauge ({pr.where}) against linear theory (Biesel + near field), "
          f"{r.window[0]:g}-{r.window[1]:g} s of {run}")
    print(f"# {'f (Hz)':>8} {'gain':>7} {'phase':>7} {'coherence':>9}")
    for (f, gain, ph), c in zip(r.rows(), r.coherence):
        print(f"# {f:8.3f} {gain:7.3f} {ph:7.1f} {c:9.3f}")
    good = [row for row, c in zip(r.rows(), r.coherence) if c >= 0.9]
    if len(good) < len(r.rows()):
        print(f"# {len(r.rows()) - len(good)} band(s) with coherence under 0.9 left out")
    print("[paddle]\nabsorber_gain = \"dispersive\"")
    print("absorber_response = [" + ", ".join(f"[{f:g}, {g:g}, {ph:g}]" for f, g, ph in good) + "]")
    return EXIT_OK


def _cmd_export_vtk(args) -> int:
    from .vtk_export import export_vtk
    run = _existing_run(args.run)
    out = _writer_directory(args, "dir", (".vtu", ".pvd"))
    files, pvd = export_vtk(run, out, prefix=args.prefix, every=args.every, binary=not args.ascii)
    print(f"{pvd} ({len(files)} snapshot file(s))")
    return EXIT_OK


def _cmd_animate(args) -> int:
    from .animate import animate
    run = _existing_run(args.run)
    out = _output_location(args, "file")
    if out.exists() and not args.overwrite:
        raise InputError("exists (use --overwrite to replace it)", str(out))
    if out.is_dir():
        raise InputError("is a directory: give a .gif or .mp4 file", str(out))
    print(animate(run, out, field=args.field, fps=args.fps, every=args.every, dpi=args.dpi))
    return EXIT_OK


def _cmd_sweep(args) -> int:
    """The summary table on stdout, one line per finished run on stderr; exit status 0 if
    every run completed, 3 if some went unstable or were interrupted, 1 if some failed."""
    _thread_policy()
    from .sweep import format_table, parse_vary, run_sweep
    overrides = list(args.set)
    if args.tmax is not None:
        overrides.append(f"time.t_end={args.tmax!r}")
    if args.dp is not None:
        overrides.append(f"particles.dp={args.dp!r}")
    if args.scheduler and args.workers:
        log.warning("--workers is ignored with --scheduler (the scheduler's workers are used)")
    varies = [parse_vary(v) for v in args.vary]
    _sigterm_interrupts()
    res = run_sweep(args.case, varies, overrides, out_dir=args.out, workers=args.workers,
                    scheduler=args.scheduler,
                    echo=lambda text: print(text, file=sys.stderr, flush=True))
    print(format_table(res.keys, res.rows))
    print(f"summary: {res.summary}")
    return res.exit_status


def _sigterm_interrupts() -> None:
    """SIGTERM as Ctrl-C: the sweep closes its dask cluster and exits with status 4."""
    import signal

    def handler(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def _cmd_bench(args) -> int:
    _thread_policy()
    if args.run:
        from .bench import run_main
        overrides = list(args.set)
        if args.dp is not None:
            overrides.append(f"particles.dp={args.dp!r}")
        case = load_any_case(args.run, overrides)      # bad input: the one-line error, before any run
        return run_main(args, case, overrides)
    if args.threads and 0 in args.threads:
        raise InputError("--threads 0 (the run's default) only with --run", "--threads")
    from .bench import main as bench_main
    return bench_main(args)


HANDLERS = {"run": _cmd_run, "export-csv": _cmd_export_csv, "export-records": _cmd_export_records,
            "convert": _cmd_convert,
            "compare": _cmd_compare, "analyse": _cmd_analyse, "bench": _cmd_bench,
            "overtopping": _cmd_overtopping,
            "calibrate": _cmd_calibrate, "paddle-response": _cmd_paddle_response,
            "export-vtk": _cmd_export_vtk, "animate": _cmd_animate, "sweep": _cmd_sweep}


def _busy_now(cores: int, seconds: float = 0.05) -> float | None:
    """Cores busy now (Linux /proc/stat over `seconds`; this process sleeps meanwhile), None
    where it cannot be read.  The load average lags by a minute: a run started just after
    another ended would find the machine busy."""
    import time

    def sample():
        with open("/proc/stat") as fh:
            v = [float(x) for x in fh.readline().split()[1:]]
        return sum(v), v[3] + (v[4] if len(v) > 4 else 0.0)       # total, idle + iowait
    try:
        t0, i0 = sample()
        time.sleep(seconds)
        t1, i1 = sample()
    except (OSError, ValueError, IndexError):
        return None
    return cores * (1.0 - (i1 - i0) / (t1 - t0)) if t1 > t0 else None


def _free_cores() -> tuple[float, float, int] | None:
    """(free cores, busy cores, cores): busy now where /proc/stat tells, else by the 1-minute
    load average; None where neither does."""
    cores = os.cpu_count() or 1
    busy = _busy_now(cores)
    if busy is None:
        try:
            busy = os.getloadavg()[0]
        except OSError:
            return None
    return cores - busy, busy, cores


def _thread_policy(threads: int | None = None) -> tuple[float, float, int] | None:
    """OpenMP threads that sleep while they wait (OMP_WAIT_POLICY=passive) when the load at
    the start leaves fewer free cores than threads, unless the user chose a policy.  On a
    busy core, threads that spin for their partners collapse a run (breakwater, dp = 0.01 m,
    2 threads beside a busy loop on one of 2 cores: 0.84 us per particle-step spinning, 0.37
    sleeping); on free cores spinning is faster (0.24 against 0.29), so it stays OpenMP's
    default there.  Read by the OpenMP runtime when the core is loaded, after this.  Called
    by the commands that run the core, before it loads; returns the cores measured (for
    warn_if_busy), None when nothing was measured."""
    if "OMP_WAIT_POLICY" in os.environ:
        return None
    n = threads or int(os.environ.get("OMP_NUM_THREADS", "0") or 0) or (os.cpu_count() or 1)
    if n < 2:
        return None
    free = _free_cores()
    if free is not None and n > max(free[0], 0.0) + 0.5:
        os.environ["OMP_WAIT_POLICY"] = "passive"
    return free


def default_threads(threads: int | None, free: tuple[float, float, int] | None = None) -> int | None:
    """A run's thread count: the user's (--threads, OMP_NUM_THREADS); else every core, or
    the cores the load at the start leaves free when that is fewer, said in one line.  Beside
    a busy loop on one of 2 cores, 2 threads took 1.40 times the wall time of 1 (the demo
    case, docs/performance.md): a thread that shares its core holds the others up at every
    parallel loop.  `free`: the cores _thread_policy measured (measured here when not given)."""
    cores = os.cpu_count() or 1
    if threads or os.environ.get("OMP_NUM_THREADS") or cores < 2:
        return threads
    free = free if free is not None else _free_cores()
    if free is None:
        return threads
    n = min(cores, max(1, int(free[0] + 0.5)))
    if n >= cores:
        return threads
    log.warning("the machine is busy (%.1f of %d cores in use): the run takes %d thread(s), the cores left "
                "free (--threads sets the count)", free[1], cores, n)
    return n


def warn_if_busy(threads: int, free: tuple[float, float, int] | None = None) -> None:
    """One line when the machine's load leaves fewer free cores than the run's threads (two
    or more: fewer would help).  `free`: the cores _thread_policy measured (measured here
    when not given)."""
    if threads < 2:               # one thread has nothing to give up
        return
    free = free if free is not None else _free_cores()
    if free is None:
        return
    free, load, cores = free
    if threads > max(free, 0.0) + 0.5:
        log.warning("the machine is busy (%.1f of %d cores in use): %d threads may be slower than %d "
                    "(--threads sets the count; they sleep while they wait unless OMP_WAIT_POLICY is set)",
                    load, cores, threads, max(1, int(free + 0.5)))


def main(argv: list[str] | None = None) -> int:
    command_line = argv is None            # the pysph-driver command, not a call from Python
    argv = sys.argv[1:] if argv is None else argv
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    try:
        parser = _build_parser()
        args = parser.parse_args(argv)
        if getattr(args, "verbose", False):
            logging.getLogger().setLevel(logging.DEBUG)
        if args.command is None:
            parser.print_help()
            return EXIT_INPUT
        return HANDLERS[args.command](args)
    except InputError as exc:
        print(f"pysph-driver: error: {exc.one_line()}", file=sys.stderr)
        return EXIT_INPUT
    except OutputError as exc:
        print(f"pysph-driver: error: {exc}", file=sys.stderr)
        if command_line:
            # the HDF5 library keeps the file whose writes failed open and tries to flush it
            # again when the process exits, which can crash it: end here, the records on
            # disk are those of the last successful flush
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(EXIT_INPUT)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("pysph-driver: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except EngineError as exc:
        print(f"pysph-driver: engine error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except FlumeError as exc:
        print(f"pysph-driver: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as exc:      # a path the system refuses (missing folder, no permission, disk full)
        print(f"pysph-driver: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT
    except SystemExit as exc:  # argparse --help
        return int(exc.code or 0)
    except Exception as exc:  # noqa: BLE001 - last resort: one line, no traceback
        if os.environ.get("PYSPH_DEBUG"):
            raise
        print(f"pysph-driver: internal error: {type(exc).__name__}: {exc} (set PYSPH_DEBUG=1 for a traceback)",
              file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
