"""``pysph-driver bench``: the speed of the engine, in microseconds per particle-step.

For each case, particle count and thread count, a fresh Python process (the Fortran core
is process-global, so thread counts and memory measurements stay clean) builds the case
with the particle spacing that gives about the requested number of *fluid* particles,
takes a few warm-up steps through :class:`~pysph_driver.runner.Run` and then times
``--steps`` steps ``--repeats`` times (3 by default).  Reported per measurement:

- ``particles``: all particles (fluid + boundary; the per-particle figures use this), and
  the fluid count;
- ``us_per_particle_step``: median over the repeats of wall time / (steps * particles),
  and ``us_per_particle_step_best``, their minimum: on a machine shared with other jobs
  the best of many repeats is the figure they disturbed least (``best`` in the table);
- ``steps_per_s``: from the same median;
- ``python_share``: 1 - (time spent in ``api_step``, as the Engine counts it) / (time of
  the whole loop), median over the repeats; what is outside ``api_step`` is the Python
  loop (paddle control, probes) and the absorbing paddle's free-surface gauge;
- ``rss_bytes_per_particle``: peak resident set size during the measurement (VmHWM,
  reset after the imports) minus the resident size before the particles are generated,
  per particle: it includes the Python-side particle generation and everything the run
  allocates; and ``fortran_bytes_per_particle``: the
  arrays the Fortran core allocates (``api_memory``), per particle.

Cases: ``dam_break`` is cases/dam_break.toml (Wendland, artificial viscosity, dynamic
boundaries, MLS filter, XSPH); ``flume`` is cases/breakwater.toml (quadratic kernel,
laminar + SPS, repulsive boundaries with the wall gradient correction, absorbing piston,
Shepard filter near the structure).
"""
from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

CASES = {"dam_break": "dam_break.toml", "flume": "breakwater.toml"}
DEFAULT_PARTICLES = (5000, 20000, 80000, 320000)
DEFAULT_THREADS = (1, 2)
WARMUP_STEPS = 10
REPEATS = 3


def case_path(name: str) -> Path:
    """The case file of a benchmark case (cases/ beside the package, or the cwd's)."""
    fname = CASES[name]
    for base in (Path(__file__).resolve().parent.parent / "cases", Path.cwd() / "cases"):
        if (base / fname).exists():
            return base / fname
    raise FileNotFoundError(f"cannot find cases/{fname}")


def default_steps(n: int) -> int:
    """Steps per repeat: about 2e6 particle-steps (10 to 200 steps)."""
    return int(min(200, max(10, 2.0e6 / n)))


def spacing_for(name: str, n_fluid: int) -> float:
    """Particle spacing that gives about n_fluid fluid particles (the fluid count scales as
    dp^-2: measured at a coarse spacing, then refined once at the estimate)."""
    from .case import load_case
    from .geometry import build_particles
    import logging
    logging.getLogger("pysph_driver").setLevel(logging.WARNING)
    path = case_path(name)
    dp = load_case(path).particles.dp
    for _ in range(2):
        p = build_particles(load_case(path, [f"particles.dp={dp!r}"]))
        dp = dp * math.sqrt(p.n_fluid / n_fluid)
        if p.n_fluid < 4 * n_fluid and n_fluid < 4 * p.n_fluid and _ > 0:
            break
    return float(f"{dp:.5g}")


def _status_kb(field: str) -> float | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return float(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def _rss_now() -> float:
    v = _status_kb("VmRSS")
    if v is None:
        import resource
        v = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0
    return v


def _reset_peak() -> None:
    """Reset the peak RSS (VmHWM) so that it measures from now on (Linux)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass


def _rss_peak() -> float:
    v = _status_kb("VmHWM")
    if v is None:
        import resource
        v = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0
    return v


def _worker(spec: dict) -> dict:
    """One measurement (runs in its own process)."""
    import logging
    logging.getLogger("pysph_driver").setLevel(logging.WARNING)
    from .case import load_case
    from .runner import Run
    from . import flumecore  # noqa: F401  (load the extension before the baseline)
    rss0 = _rss_now()
    _reset_peak()
    case = load_case(spec["case_file"], [f"particles.dp={spec['dp']!r}", *spec.get("set", [])])
    run = Run(case, threads=spec["threads"])
    n = run.particles.n
    for _ in range(WARMUP_STEPS):
        run.step()
    e = run.engine
    times, shares = [], []
    steps = spec["steps"]
    for _ in range(int(spec.get("repeats", REPEATS))):
        w0 = e.wall_seconds
        t0 = time.perf_counter()
        for _ in range(steps):
            run.step()
        t = time.perf_counter() - t0
        times.append(t)
        shares.append(max(0.0, 1.0 - (e.wall_seconds - w0) / t))
    rss1 = _rss_peak()
    fortran = float(e._api.api_memory())
    t = statistics.median(times)
    return {"case": spec["name"], "threads": e.threads(), "particles": n,
            "fluid": run.particles.n_fluid, "dp": spec["dp"], "steps": steps,
            "us_per_particle_step": 1e6 * t / (steps * n), "steps_per_s": steps / t,
            "us_per_particle_step_best": 1e6 * min(times) / (steps * n), "repeats": len(times),
            "python_share": statistics.median(shares),
            "rss_bytes_per_particle": (rss1 - rss0) / n,
            "fortran_bytes_per_particle": fortran / n,
            "sorts": e.statistics().sorts, "dt": run.dt, "set": spec.get("set", [])}


def measure(name: str, dp: float, threads: int, steps: int, overrides: list | None = None,
            repeats: int = REPEATS) -> dict:
    """Run one measurement in a fresh process (overrides: case keys, "key=value")."""
    spec = {"name": name, "case_file": str(case_path(name)), "dp": dp, "threads": threads,
            "steps": steps, "set": list(overrides or []), "repeats": repeats}
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1",
               OMP_PROC_BIND=os.environ.get("OMP_PROC_BIND", "false"))
    code = ("import json, sys; from pysph_driver.bench import _worker; "
            "print('BENCH ' + json.dumps(_worker(json.loads(sys.argv[1]))))")
    proc = subprocess.run([sys.executable, "-c", code, json.dumps(spec)], env=env,
                          capture_output=True, text=True)
    for line in proc.stdout.splitlines():
        if line.startswith("BENCH "):
            return json.loads(line[6:])
    raise RuntimeError(f"benchmark of {name} (dp {dp}, {threads} threads) failed:\n"
                       f"{proc.stderr.strip()[-2000:]}")


HEADER = (f"{'case':<10} {'threads':>7} {'particles':>10} {'fluid':>9} {'dp (m)':>9} "
          f"{'us/particle-step':>16} {'best':>6} {'steps/s':>9} {'python':>7} {'rss B/p':>8} {'core B/p':>8}")


def format_row(r: dict) -> str:
    return (f"{r['case']:<10} {r['threads']:>7d} {r['particles']:>10d} {r['fluid']:>9d} "
            f"{r['dp']:>9.5f} {r['us_per_particle_step']:>16.3f} {r['us_per_particle_step_best']:>6.3f} "
            f"{r['steps_per_s']:>9.1f} "
            f"{100 * r['python_share']:>6.1f}% {r['rss_bytes_per_particle']:>8.0f} "
            f"{r['fortran_bytes_per_particle']:>8.0f}")


def main(args) -> int:
    cases = [args.case] if getattr(args, "case", None) else list(CASES)
    sizes = list(args.particles or DEFAULT_PARTICLES)
    threads = list(args.threads or DEFAULT_THREADS)
    overrides = list(getattr(args, "set", None) or [])
    results = []
    if overrides:
        from .case import load_case
        for name in cases:                 # bad keys or values: the CLI's one-line error, before any run
            load_case(case_path(name), overrides)
        print("case settings: " + ", ".join(overrides), flush=True)
    print(HEADER, flush=True)
    for name in cases:
        for n in sizes:
            dp = spacing_for(name, n)
            steps = args.steps or default_steps(n)
            for t in threads:
                r = measure(name, dp, t, steps, overrides, getattr(args, "repeats", REPEATS))
                results.append(r)
                print(format_row(r), flush=True)
    if getattr(args, "json", None):
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0
