"""``pysph-driver sweep CASE --vary KEY=V1,V2,... [--vary ...]``: parameter sweeps on dask.

The product of the ``--vary`` values is run as separate runs, one directory each, named
from the varied values (``DIR/wave.height=0.08_wave.period=1.3/``).  Every run's case is
CASE with the ``--set`` overrides (and ``--tmax``/``--dp``), then the varied values.  The
runs are executed on `dask.distributed <https://distributed.dask.org>`_: by default a
:class:`~dask.distributed.LocalCluster` of ``--workers N`` processes with one thread each
(the Fortran core holds one particle set per process, and each run uses one OpenMP
thread), or the workers of a running scheduler (``--scheduler tcp://HOST:PORT``; they must
see the same file system and have pysph-driver installed, e.g.
``dask worker tcp://HOST:PORT --nworkers 8 --nthreads 1``).

Each task builds its case, runs it (:class:`pysph_driver.runner.Run`, ``threads=1``) into
its directory and returns the summary numbers of :func:`pysph_driver.report.analyse`
(:func:`summarise`): the Mansard & Funke reflection coefficient and incident/reflected
heights, the Goda & Suzuki Kr, the reflection estimated at the paddle, H_mean at each
gauge and the force peaks of each structure, with the run's status.  The table is written
to ``DIR/summary.csv`` (rewritten as runs finish, so an interrupted sweep leaves the rows
it had, the others ``pending``) and printed at the end.

Resuming: a run whose ``run.h5`` says ``/run`` status ``completed`` is not run again; its
summary is read back from the file.  Interrupt a sweep (Ctrl-C), run the same command
again and only the unfinished runs are redone.  A completed run of a *different* case
(e.g. the sweep was started with another ``--tmax``) is refused rather than overwritten.

Before anything runs, every case of the sweep is built and validated: bad input stops
the sweep with one line and exit status 2, and nothing is written.
"""
from __future__ import annotations

import contextlib
import csv
import itertools
import json
import logging
import math
import os
import re
import signal
import threading
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

from .errors import FlumeError, InputError

log = logging.getLogger(__name__)

#: statuses of a row: the run's own ("completed", "unstable", "interrupted"), or
#: "failed" (the task raised), "pending" (not run yet)
SUMMARY_FILE = "summary.csv"
_NAME_SAFE = re.compile(r"[^A-Za-z0-9._+\-=,\[\]]")

# The Fortran core is one particle set per process: two runs in the threads of one worker
# process would overwrite each other's state.  Tasks in one process take turns.
_ENGINE_LOCK = threading.Lock()


# ---------------------------------------------------------------------------------------
# the plan


@dataclass
class Point:
    """One run of the sweep: the varied values (text, as given), its directory name and the
    case overrides that make it."""
    values: dict[str, str]
    name: str
    overrides: list[str]

    def directory(self, out_dir: Path) -> Path:
        return Path(out_dir) / self.name


def split_values(text: str) -> list[str]:
    """'0.06,0.08' -> ['0.06', '0.08']; commas inside [...] or quotes do not split
    ('[[0,1,0,2]],[[0,2,0,2]]' gives two arrays)."""
    out, depth, cur, quote = [], 0, [], None
    for ch in text:
        if quote:
            cur.append(ch)
            if ch == quote:
                quote = None
            continue
        if ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return out


def parse_vary(item: str) -> tuple[str, list[str]]:
    """``KEY=V1,V2,...`` -> (KEY, [V1, V2, ...])."""
    if "=" not in item:
        raise InputError(f"--vary needs KEY=V1,V2,..., got {item!r}", "command line")
    key, text = item.split("=", 1)
    key = key.strip()
    if not key or not all(key.split(".")):
        raise InputError(f"--vary: bad key {key!r}", "command line")
    values = split_values(text)
    if any(v == "" for v in values):
        raise InputError(f"--vary {key}: empty value in {text!r}", "command line", key=key)
    if len(set(values)) != len(values):
        raise InputError(f"--vary {key}: repeated value in {text!r}", "command line", key=key)
    return key, values


def _safe(text: str) -> str:
    return _NAME_SAFE.sub("", text.replace("/", "-").replace(" ", ""))


def plan(varies: list[tuple[str, list[str]]], overrides: list[str] | None = None) -> list[Point]:
    """The runs of a sweep: the product of the varied values, in the order given (the last
    --vary changes fastest)."""
    keys = [k for k, _ in varies]
    if not keys:
        raise InputError("a sweep needs at least one --vary KEY=V1,V2,...", "command line")
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise InputError(f"--vary given twice for {', '.join(dup)}", "command line")
    points, names = [], set()
    for combo in itertools.product(*[vals for _, vals in varies]):
        values = dict(zip(keys, combo))
        name = "_".join(f"{k}={_safe(v)}" for k, v in values.items())
        if len(name) > 200:                      # file names are limited to 255 bytes
            import hashlib
            name = name[:180] + "_" + hashlib.sha1(name.encode()).hexdigest()[:12]
        if name in names:
            raise InputError(f"two runs of the sweep would share the directory {name!r}", "command line")
        names.add(name)
        points.append(Point(values, name, list(overrides or []) + [f"{k}={v}" for k, v in values.items()]))
    return points


# ---------------------------------------------------------------------------------------
# summaries


def _num(v) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def summarise(run_dir: str | Path, window=None) -> dict:
    """The sweep's numbers of one run, from :func:`pysph_driver.report.analyse` (NaN where
    the analysis cannot give a value, e.g. a record shorter than the analysis window):

    ``Kr``, ``H_incident``, ``H_reflected`` (Mansard & Funke), ``Kr_gs`` (Goda & Suzuki),
    ``Kr_paddle`` (a_R / (H/2) at the paddle), ``H_mean_x<x>`` for each gauge,
    ``F_peak_<name>`` (mean per-wave maximum of fx, N/m) and ``F_max_<name>`` (largest fx in
    the window) for each structure in probes.forces; and ``time`` (simulated), ``steps``,
    ``wall_time``, ``status`` from the run record."""
    from .report import analyse
    ra = analyse(run_dir, window)
    info = ra.run.info
    row: dict = {"status": str(info.get("status", "no run record"))}
    mf, gs, pr = ra.mf, ra.gs, ra.paddle_reflection
    row["Kr"] = mf.Kr if mf else math.nan
    row["H_incident"] = mf.H_incident if mf else math.nan
    row["H_reflected"] = mf.H_reflected if mf else math.nan
    row["Kr_gs"] = gs.Kr if gs else math.nan
    row["Kr_paddle"] = pr.ratio if pr else math.nan
    for x, st in ra.gauges.items():
        row[f"H_mean_x{x:g}"] = st.H_mean if st is not None and st.n_waves else math.nan
    for name, fs in ra.forces.items():
        row[f"F_peak_{name}"] = fs.mean_peak if fs is not None else math.nan
    for name, fs in ra.forces.items():
        row[f"F_max_{name}"] = fs.overall_max if fs is not None else math.nan
    row["time"] = _num(info.get("time"))
    row["steps"] = int(info["steps"]) if "steps" in info else None
    row["wall_time"] = _num(info.get("wall_time"))
    return row


def run_status(run_dir: str | Path) -> str | None:
    """The /run status of DIR/run.h5 ("completed", "unstable", "interrupted"), or None if
    there is no readable run file or it has no run record (killed)."""
    p = Path(run_dir) / "run.h5"
    if not p.is_file():
        return None
    import h5py
    try:
        with h5py.File(p, "r") as fh:
            if "run" not in fh or "status" not in fh["run"].attrs:
                return None
            s = fh["run"].attrs["status"]
            return s.decode() if isinstance(s, bytes) else str(s)
    except (OSError, KeyError):
        return None


def _same_case(run_dir: Path, case) -> bool:
    """Whether the completed run in run_dir was made from this case (compared after
    resolving both with the current case code, so new keys with defaults do not count)."""
    import h5py

    from .case import stored_case, to_dict
    try:
        with h5py.File(Path(run_dir) / "run.h5", "r") as fh:
            stored = fh.attrs["case_toml"]
        stored = stored.decode() if isinstance(stored, bytes) else str(stored)
        old = stored_case(stored, str(run_dir / "run.h5"))
    except (OSError, KeyError, InputError):
        return False
    canon = lambda c: json.loads(json.dumps(to_dict(c)))  # noqa: E731
    return canon(old) == canon(case)


def run_point(case_path: str, overrides: list[str], run_dir: str, threads: int = 1) -> dict:
    """The dask task: build the case, run it into run_dir and return :func:`summarise`'s row
    (plus ``reused``: True if a completed run was found and read back instead, and
    ``message``).  Never raises for a failed run: the row has status "failed"."""
    with _ENGINE_LOCK:
        return _run_point(case_path, overrides, Path(run_dir), threads)


def _run_point(case_path: str, overrides: list[str], run_dir: Path, threads: int) -> dict:
    t0 = _time.perf_counter()
    try:
        if run_status(run_dir) == "completed":
            row = summarise(run_dir)
            row.update(reused=True, message="completed earlier")
            return row
        from .inputs import load_any_case
        from .output import empty_locked_directory
        from .runner import Run
        case = load_any_case(case_path, overrides)
        run = Run(case, threads=threads)
        held = None
        if run_dir.is_dir():
            held = empty_locked_directory(run_dir)     # locked from the emptying to the run
        elif run_dir.exists():
            run_dir.unlink()
        run.attach_output(run_dir, legacy=case.output.legacy, lock=held)
        result = run.run()
        try:
            row = summarise(run_dir)
        except Exception as exc:  # noqa: BLE001 - a run whose analysis fails still counts
            row = {"status": result.status}
            result.message += f"; analysis failed: {type(exc).__name__}: {exc}"
        row.update(status=result.status, message=result.message, reused=False)
        return row
    except InputError as exc:
        return {"status": "failed", "message": exc.one_line(), "reused": False}
    except Exception as exc:  # noqa: BLE001 - one failed run must not lose the sweep
        return {"status": "failed", "message": " ".join(f"{type(exc).__name__}: {exc}".split()), "reused": False,
                "wall_time": _time.perf_counter() - t0}


# ---------------------------------------------------------------------------------------
# the table


FIXED_COLUMNS = ("status", "Kr", "H_incident", "H_reflected", "Kr_gs", "Kr_paddle")
TAIL_COLUMNS = ("time", "steps", "wall_time", "run", "message")


def _columns(keys: list[str], rows: list[dict]) -> list[str]:
    extra: list[str] = []
    for r in rows:
        for k in r:
            if k not in extra and k not in keys and k not in FIXED_COLUMNS and k not in TAIL_COLUMNS \
                    and k != "reused":
                extra.append(k)
    gauges = [k for k in extra if k.startswith("H_mean_")]
    peaks = [k for k in extra if k.startswith("F_peak_")]
    maxima = [k for k in extra if k.startswith("F_max_")]
    rest = [k for k in extra if k not in gauges + peaks + maxima]
    return list(keys) + list(FIXED_COLUMNS) + gauges + peaks + maxima + rest + list(TAIL_COLUMNS)


def _cell(v, csv_style: bool) -> str:
    if v is None:
        return "" if csv_style else "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "" if csv_style else "n/a"
        return f"{v:.6g}" if csv_style else f"{v:.4g}"
    return str(v)


def csv_name(col: str) -> str:
    """A summary column's name in summary.csv, its unit at the end (the varied keys, the
    reflection coefficients, status, steps, run and message as they are)."""
    if col in ("time", "wall_time"):
        return col + "_s"
    if col.startswith(("H_", "F_")):
        return col + ("_m" if col.startswith("H_") else "_N_per_m")
    return col


def write_summary(path: Path, keys: list[str], rows: list[dict]) -> Path:
    """DIR/summary.csv: one row per run (varied values first, then status and numbers;
    empty cells where a value is not available; every column's unit ends its name)."""
    cols = _columns(keys, rows)
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c if c in keys else csv_name(c) for c in cols])
        for r in rows:
            w.writerow([_cell(r.get(c), True) for c in cols])
    os.replace(tmp, path)
    return path


def format_table(keys: list[str], rows: list[dict]) -> str:
    """The summary as an aligned text table (message and run directory left out)."""
    cols = [c for c in _columns(keys, rows) if c not in ("message", "run")]
    cells = [[_cell(r.get(c), False) for c in cols] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    for row in cells:
        lines.append("  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip())
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# running


@contextlib.contextmanager
def _workers_ignore_sigint():
    """Start worker processes with SIGINT ignored (the disposition survives fork and exec,
    and Python then installs no KeyboardInterrupt handler): Ctrl-C reaches the whole process
    group, and only this process should act on it, by closing the cluster, rather than
    every worker printing a traceback."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@dataclass
class SweepResult:
    rows: list[dict]
    keys: list[str]
    summary: Path
    ran: int = 0
    reused: int = 0
    failed: list[str] = field(default_factory=list)

    @property
    def exit_status(self) -> int:
        """0 all completed, 3 some unstable/interrupted, 1 some failed."""
        st = [r.get("status") for r in self.rows]
        if any(s == "failed" for s in st):
            return 1
        if any(s != "completed" for s in st):
            return 3
        return 0


def _point_case(load, case_path: Path, point: Point, varies: list[tuple[str, list[str]]]):
    """The case of one point of the sweep; a mistake in a varied value is named as the
    --vary item the user typed (``--vary wave.hieght=0.06,0.08``), not as a --set."""
    try:
        return load(case_path, point.overrides)
    except InputError as exc:
        for key, values in varies:
            if exc.source == f"command line, --set {key}={point.values[key]}":
                raise InputError(exc.message, f"command line, --vary {key}={','.join(values)}") from None
        raise


def run_sweep(case_path: str | Path, varies: list[tuple[str, list[str]]],
              overrides: list[str] | None = None, out_dir: str | Path | None = None,
              workers: int | None = None, scheduler: str | None = None,
              echo=None) -> SweepResult:
    """Run (or resume) a sweep; see the module docstring.  ``varies``: [(key, [values])];
    ``overrides``: ``key=value`` strings applied to every run before the varied values.
    ``echo(text)`` is called with one progress line per finished run (default: log)."""
    from .inputs import load_any_case
    echo = echo or log.info
    case_path = Path(case_path).resolve()
    points = plan(varies, overrides)
    keys = [k for k, _ in varies]
    # every case is built and validated before anything is written or started
    cases = [_point_case(load_any_case, case_path, p, varies) for p in points]
    out = Path(out_dir) if out_dir is not None else Path("runs") / f"{cases[0].name}_sweep"
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", str(out))
    rows: list[dict] = []
    todo: list[int] = []
    for i, (p, case) in enumerate(zip(points, cases)):
        d = p.directory(out)
        base = {**p.values, "run": p.name}
        if run_status(d) == "completed":
            if not _same_case(d, case):
                raise InputError("holds a completed run of a different case (other --set, --tmax, "
                                 "--dp or case file?); remove it or choose another --out", str(d))
            try:
                row = summarise(d)
            except Exception as exc:  # noqa: BLE001 - a completed run is never overwritten
                rows.append({**base, "status": "failed", "message": " ".join(
                    f"cannot analyse the completed run: {type(exc).__name__}: {exc}".split())})
                continue
            rows.append({**base, **row, "message": "completed earlier"})
        else:
            rows.append({**base, "status": "pending"})
            todo.append(i)
    summary = out / SUMMARY_FILE
    result = SweepResult(rows, keys, summary, reused=sum(r.get("status") == "completed" for r in rows))
    if result.reused:
        echo(f"{result.reused} of {len(points)} run(s) already completed in {out}: not run again")
    if not todo:
        out.mkdir(parents=True, exist_ok=True)
        write_summary(summary, keys, rows)
        return result

    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise FlumeError("pysph-driver sweep needs dask.distributed: pip install 'dask[distributed]'") from None
    # dask's own INFO lines (scheduler/worker start and stop) would drown the sweep's lines
    for name in ("distributed", "dask"):
        if logging.getLogger(name).getEffectiveLevel() < logging.WARNING:
            logging.getLogger(name).setLevel(logging.WARNING)
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:   # ValueError: a malformed address
            raise InputError(f"cannot connect to the dask scheduler ({exc})", "--scheduler") from None
        where = f"scheduler {scheduler}"
    else:
        n = workers or min(len(todo), os.cpu_count() or 1)
        # one thread per worker process: each process holds one Fortran particle set; no
        # dashboard (it would need bokeh and a free port 8787).  Worker logs up to ERROR are
        # silenced: on Ctrl-C a worker can outlive the scheduler by a heartbeat and log its
        # failed heartbeat with a traceback; a run's own failure reaches the sweep's row
        # through its future (KilledWorker or the run's exception)
        with _workers_ignore_sigint():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   scheduler_kwargs={"dashboard": False}, dashboard_address=None,
                                   silence_logs=logging.CRITICAL)
        client = Client(cluster)
        where = f"a local cluster of {n} worker process(es)"
    t_start = _time.perf_counter()
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_summary(summary, keys, rows)
        echo(f"running {len(todo)} run(s) on {where}; results in {out}")
        futures = {}
        for i in todo:
            p = points[i]
            fut = client.submit(run_point, str(case_path), p.overrides, str(p.directory(out).resolve()),
                                1, key=f"pysph-sweep-{p.name}-{os.getpid()}-{_time.time_ns()}",
                                pure=False, retries=0)
            futures[fut] = i
        done = 0
        for fut in as_completed(list(futures)):
            i = futures[fut]
            p = points[i]
            try:
                row = fut.result()
            except Exception as exc:  # noqa: BLE001 - e.g. a worker that died (KilledWorker)
                row = {"status": "failed", "message": " ".join(f"{type(exc).__name__}: {exc}".split()),
                       "reused": False}
            reused = bool(row.pop("reused", False))
            rows[i] = {**p.values, "run": p.name, **row}
            done += 1
            if reused:
                result.reused += 1
            else:
                result.ran += 1
            if row.get("status") == "failed":
                result.failed.append(p.name)
            write_summary(summary, keys, rows)
            kr = row.get("Kr")
            extra = f", Kr {kr:.3f}" if isinstance(kr, float) and math.isfinite(kr) else ""
            wt = row.get("wall_time")
            took = f" in {wt:.1f} s" if isinstance(wt, float) and math.isfinite(wt) else ""
            echo(f"[{done}/{len(todo)}] {p.name}: {row.get('status')}{extra}{took}"
                 + (f" ({row.get('message')})" if row.get("status") != "completed" else ""))
    finally:
        try:
            client.close()
        finally:
            if cluster is not None:
                cluster.close()
    echo(f"sweep done in {_time.perf_counter() - t_start:.1f} s: {result.ran} run, "
         f"{result.reused} reused, {len(result.failed)} failed")
    return result
