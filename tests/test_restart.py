"""Runs that survive: checkpoint/restart bitwise, SIGINT, SIGKILL, instability."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import CASES, REPO, run_cli

# The breakwater flume at a coarse resolution: absorbing paddle, SPS, repulsive walls,
# partial Shepard filter, gauges and wall force: every piece of state a restart must carry.
COARSE = ["--dp", "0.03", "--set", "time.snapshot_interval=0.05", "--set", "time.probe_interval=0.005"]


def _series(path: Path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as fh:
        for grp in ("gauges", "paddle", "force", "overtopping"):
            if grp not in fh and grp == "overtopping":
                continue
            for name, ds in fh[grp].items():
                out[f"{grp}/{name}"] = ds[()]
        keys = sorted(fh["snapshots"], key=int)
        out["snapshot_times"] = np.array([fh["snapshots"][k].attrs["time"] for k in keys])
        last = fh["snapshots"][keys[-1]]
        for name in last:
            out[f"last/{name}"] = last[name][()]
        out["status"] = fh["run"].attrs["status"]
    return out


def _assert_identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if k == "status":
            assert a[k] == b[k] == "completed"
            continue
        assert a[k].shape == b[k].shape, k
        # bitwise: NaN where NaN, every other bit equal
        assert np.array_equal(a[k], b[k], equal_nan=True), k


@pytest.mark.parametrize("case_file, extra", [
    ("breakwater.toml", []),
    # mDBC walls and wall contact, whose candidate lists live from one sort to the next
    # (a short settling: what is tested is the restart, not the settling)
    ("breakwater_recommended.toml", ["time.settle=0.3"]),
])
def test_restart_is_bitwise_identical(tmp_path, case_file, extra):
    """2N steps in one go == N steps, checkpoint, restart, N steps (arrays and time series)."""
    from pysph_driver.case import load_case
    from pysph_driver.runner import Run
    # an overtopping gauge on the (submerged) berm crest: its running volume is state too
    overrides = ["particles.dp=0.03", "time.t_end=0.4", "time.snapshot_interval=0.05",
                 "time.probe_interval=0.005", "probes.overtopping=[[4.263, 0.181]]", *extra]
    case = load_case(CASES / case_file, overrides)
    full = Run(case, out_dir=tmp_path / "full", threads=1)
    res = full.run()
    assert res.status == "completed"
    n_total = res.steps
    final_full = full.engine.snapshot(("x", "z", "u", "w", "rho", "p", "kind"))
    del full

    part = Run(load_case(CASES / case_file, overrides), out_dir=tmp_path / "part", threads=1)
    stop_at = n_total // 2

    def stop(run):
        if run.step_number >= stop_at:
            run.stop_requested = True
    part.progress = stop
    res = part.run()
    assert res.status == "interrupted" and res.steps == stop_at
    ck = tmp_path / "part" / "checkpoint.npz"
    assert ck.exists()
    del part

    rest = Run.from_checkpoint(ck, threads=1)
    assert rest.step_number == stop_at
    res = rest.run()
    assert res.status == "completed" and res.steps == n_total
    final_rest = rest.engine.snapshot(("x", "z", "u", "w", "rho", "p", "kind"))
    rest.writer.h5.close()
    for k in final_full:
        assert np.array_equal(final_full[k], final_rest[k]), k
    full_series = _series(tmp_path / "full" / "run.h5")
    _assert_identical(full_series, _series(tmp_path / "part" / "run.h5"))
    assert np.abs(full_series["overtopping/discharge"]).max() > 0


def test_a_run_stopped_while_it_settles_goes_on_bitwise(tmp_path):
    """A stop (SIGTERM, SIGINT) while the case settles before t = 0 (time.settle) is acted on
    at the next step with a checkpoint, as in the run: the restart settles on from there and
    the run is bit for bit the uninterrupted one."""
    from pysph_driver.case import load_case
    from pysph_driver.runner import Run
    overrides = ["particles.dp=0.03", "time.settle=0.2", "time.t_end=0.1", "time.snapshot_interval=0.05",
                 "time.probe_interval=0.005"]
    full = Run(load_case(CASES / "breakwater.toml", overrides), out_dir=tmp_path / "full", threads=1)
    assert full.run().status == "completed"
    del full

    part = Run(load_case(CASES / "breakwater.toml", overrides), out_dir=tmp_path / "part", threads=1)

    def stop(run):
        if run.settle_elapsed is not None and run.settle_elapsed >= 0.1:
            run.stop_requested = True
    part.progress = stop
    res = part.run()
    assert res.status == "interrupted" and "while settling, 0.1" in res.message, res.message
    ck = tmp_path / "part" / "checkpoint.npz"
    assert ck.exists()
    with h5py.File(tmp_path / "part" / "run.h5", "r") as fh:
        assert len(fh["snapshots"]) == 0        # nothing of the run itself yet
    del part

    rest = Run.from_checkpoint(ck, threads=1)
    assert 0.1 <= rest.settle_elapsed < 0.2
    assert rest.run().status == "completed"
    rest.writer.h5.close()
    _assert_identical(_series(tmp_path / "full" / "run.h5"), _series(tmp_path / "part" / "run.h5"))


def test_a_kept_checkpoint_branches_the_run_bitwise(tmp_path):
    """output.checkpoint_at keeps checkpoint_t<T>.npz at the first step past each T without
    changing the run; `run --restart` from it into a copy of the finished run's directory
    (cut back to T) repeats the rest of the run bit for bit (the way the soak's restarted run
    branches off the uninterrupted one), a restart past T does not write it again, and
    --overwrite takes them for the run's own files."""
    import shutil
    args = [*COARSE, "--tmax", "0.4", "--set", "output.checkpoint_at=[0.15, 0.3]"]
    full = tmp_path / "full"
    res = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(full), "--quiet", "--threads", "1", *args)
    assert res.returncode == 0, res.stderr
    kept = sorted(p.name for p in full.glob("checkpoint_t*.npz"))
    assert kept == ["checkpoint_t0.15.npz", "checkpoint_t0.3.npz"], kept
    branch = tmp_path / "branch"
    branch.mkdir()
    for name in ("run.h5", "case.toml"):
        shutil.copy2(full / name, branch / name)
    res = run_cli("run", str(CASES / "breakwater.toml"), "--restart", str(full / "checkpoint_t0.15.npz"),
                  "--out", str(branch), "--quiet", "--threads", "1", *args)
    assert res.returncode == 0, res.stderr
    _assert_identical(_series(full / "run.h5"), _series(branch / "run.h5"))
    # the branch passed 0.3 s again: it keeps its own, and none for 0.15 s (before its start)
    assert sorted(p.name for p in branch.glob("checkpoint_t*.npz")) == ["checkpoint_t0.3.npz"]
    # the kept checkpoints are the run's own files: --overwrite replaces the directory
    res = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(full), "--overwrite", "--quiet",
                  "--threads", "1", *COARSE, "--tmax", "0.1")
    assert res.returncode == 0, res.stderr
    assert not list(full.glob("checkpoint_t*.npz"))
    bad = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(tmp_path / "bad"), *COARSE,
                  "--set", "output.checkpoint_at=[0.3, 0.15]")
    assert bad.returncode == 2 and "output.checkpoint_at" in bad.stderr and not (tmp_path / "bad").exists()


def _start(case_args: list[str], out: Path) -> subprocess.Popen:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "pysph_driver", "run", str(CASES / "breakwater.toml"),
                             "--out", str(out), "--quiet", "--threads", "1", *case_args],
                            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_snapshots(out: Path, proc: subprocess.Popen, n: int, timeout: float = 120.0) -> None:
    """Wait until the running job has flushed at least n snapshots (read with HDF5's
    file locking off, as a reader beside a live writer)."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        assert proc.poll() is None, proc.communicate()
        try:
            with h5py.File(out / "run.h5", "r", locking=False) as fh:
                if len(fh["snapshots"]) >= n:
                    return
        except (OSError, KeyError):
            pass
        time.sleep(0.2)
    pytest.fail("the run did not write snapshots in time")


def test_sigint_checkpoint_then_restart_completes_identically(tmp_path):
    args = COARSE + ["--tmax", "1.5"]
    ref = _start(args, tmp_path / "ref")          # the uninterrupted run, on the other core
    out = tmp_path / "cut"
    proc = _start(args, out)
    _wait_for_snapshots(out, proc, 3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 4, err
    assert "Traceback" not in err
    assert "interrupted at t =" in err and "--restart" in err
    ck = out / "checkpoint.npz"
    assert ck.exists()
    with h5py.File(out / "run.h5", "r") as fh:
        assert fh["run"].attrs["status"] == "interrupted"
    again = run_cli("run", str(CASES / "breakwater.toml"), "--restart", str(ck), "--quiet", "--threads", "1",
                    *args, env={"OMP_NUM_THREADS": "1"})
    assert again.returncode == 0, again.stderr
    _, err = ref.communicate(timeout=600)
    assert ref.returncode == 0, err
    _assert_identical(_series(tmp_path / "ref" / "run.h5"), _series(out / "run.h5"))
    # --stop-at: the same stop at a flume time chosen beforehand (status 4, checkpoint there)
    stopped = tmp_path / "stopped"
    res = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(stopped), "--quiet", "--threads", "1",
                  "--stop-at", "0.9", *args, env={"OMP_NUM_THREADS": "1"})
    assert res.returncode == 4 and "interrupted at t = 0.9" in res.stderr, res.stderr
    from pysph_driver import checkpoint
    state, _ = checkpoint.load(stopped / "checkpoint.npz")
    assert 0.9 <= state["time"] < 0.9 + 1e-3
    again = run_cli("run", str(CASES / "breakwater.toml"), "--restart", str(stopped / "checkpoint.npz"), "--quiet",
                    "--threads", "1", *args, env={"OMP_NUM_THREADS": "1"})
    assert again.returncode == 0, again.stderr
    _assert_identical(_series(tmp_path / "ref" / "run.h5"), _series(stopped / "run.h5"))


def test_sigkill_leaves_a_readable_file(tmp_path):
    out = tmp_path / "killed"
    proc = _start(COARSE + ["--tmax", "5"], out)
    _wait_for_snapshots(out, proc, 4)
    time.sleep(0.3)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    with h5py.File(out / "run.h5", "r") as fh:
        keys = sorted(fh["snapshots"], key=int)
        assert len(keys) >= 4
        times = np.array([fh["snapshots"][k].attrs["time"] for k in keys])
        assert np.allclose(np.diff(times), 0.05, atol=2e-3)   # snapshots at the first step past each 0.05 s
        for k in keys:          # every snapshot complete
            s = fh["snapshots"][k]
            assert s["x"].shape == s["z"].shape == s["p"].shape and s["x"].size > 100
            assert np.isfinite(s["x"][()]).all()
        # the time series are flushed with each snapshot: they reach the last one
        tg = fh["gauges"]["time"][()]
        assert fh["gauges"]["eta"].shape == (fh["gauges"]["x"].size, tg.size)
        assert tg.size > 0 and tg[-1] >= times[-1] - 0.005 - 1e-9
        assert np.all(np.diff(tg) > 0)
        assert fh["paddle"]["time"].size == fh["paddle"]["x"].size > 0
        assert fh["force"]["fx"].shape[1] == fh["force"]["time"].size > 0


def test_a_failed_write_stops_the_run_and_keeps_the_records(tmp_path):
    """A disk that fills while run.h5 grows, made by a file-size limit on the run's process
    (RLIMIT_FSIZE: every write past it fails with EFBIG, as one past a full disk fails with
    ENOSPC): one line naming the file and the reason, exit status 2, no traceback; the
    snapshots and time series flushed before it stay readable, and the readers skip the
    snapshot the failure cut off."""
    import resource

    out = tmp_path / "full"
    limit = 400_000          # bytes: about five snapshots of this flume

    def small_disk():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    env = dict(os.environ, OMP_NUM_THREADS="1")
    res = subprocess.run([sys.executable, "-m", "pysph_driver", "run", str(CASES / "breakwater.toml"),
                          "--out", str(out), "--quiet", "--threads", "1", "--tmax", "3", *COARSE],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=300, preexec_fn=small_disk)
    assert res.returncode == 2, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and "Exception ignored" not in res.stderr, res.stderr[-3000:]
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("pysph-driver: error:")]
    assert len(errors) == 1 and f"{out / 'run.h5'}: writing failed (File too large)" in errors[0], res.stderr
    assert res.stderr.strip().splitlines()[-1] == errors[0]
    kept = float(errors[0].split("records up to t = ")[1].split(" s")[0])
    assert (out / "run.h5").stat().st_size <= limit
    with h5py.File(out / "run.h5", "r") as fh:
        tg = fh["gauges"]["time"][()]
        assert tg.size > 0 and tg[-1] >= kept - 0.005 and np.all(np.diff(tg) > 0)
        assert fh["gauges"]["eta"].shape == (fh["gauges"]["x"].size, tg.size)
    from pysph_driver.output import RunFile
    with RunFile(out) as rf:
        times = rf.snapshot_times()
        assert times.size >= 3 and times[-1] >= kept - 0.06
        for i in range(times.size):
            assert rf.snapshot(i)["x"].size > 0
    vtk = tmp_path / "vtk"
    again = run_cli("export-vtk", str(out), "--out", str(vtk), env={"OMP_NUM_THREADS": "1"})
    assert again.returncode == 0, again.stderr
    assert len(list(vtk.glob("*.vtu"))) == times.size


def test_unstable_run_stops_with_message_and_keeps_output(tmp_path):
    """dt forced 20x above what the CFL condition allows: the run must stop within a few
    steps with a clear message, exit code 3, and a readable run.h5."""
    out = tmp_path / "bad"
    r = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(out), "--quiet", "--threads", "1",
                "--dp", "0.03", "--tmax", "1.0", "--set", "time.variable_dt=false",
                "--set", "time.dt_initial=0.008", env={"OMP_NUM_THREADS": "1"})
    assert r.returncode == 3, r.stderr
    assert "Traceback" not in r.stderr
    line = [ln for ln in r.stderr.splitlines() if ln.startswith("pysph-driver:") and "went unstable" in ln]
    assert line, r.stderr
    assert "step" in line[0] and "output kept" in line[0]
    with h5py.File(out / "run.h5", "r") as fh:
        assert fh["run"].attrs["status"] == "unstable"
        steps = int(fh["run"].attrs["steps"])
        assert steps < 30
        assert len(fh["snapshots"]) >= 1         # the initial state is intact
        x0 = fh["snapshots"][sorted(fh["snapshots"])[0]]["x"][()]
        assert np.isfinite(x0).all()


def _rewrite_state(ck: Path, **changes) -> None:
    """Rewrite a checkpoint's state record with some entries changed (None: removed)."""
    import json
    with np.load(ck) as data:
        arrays = {k: data[k] for k in data.files}
    state = json.loads(arrays.pop("state").tobytes().decode())
    for k, v in changes.items():
        state.pop(k, None) if v is None else state.__setitem__(k, v)
    with open(ck, "wb") as fh:
        np.savez(fh, state=np.frombuffer(json.dumps(state).encode(), dtype=np.uint8), **arrays)


@pytest.mark.parametrize("version, says", [("0123456789ab", "written by code 0123456789ab"),
                                           (None, "does not name the code")])
def test_restart_refuses_a_checkpoint_of_other_code(tmp_path, version, says):
    """A run continued with other code would mix two versions in one result: refused with one
    line naming the checkpoint, exit status 2, the run directory left as it was."""
    from pysph_driver.case import load_case
    from pysph_driver.provenance import code_version
    from pysph_driver.runner import Run
    case = load_case(CASES / "breakwater.toml", ["particles.dp=0.04", "time.t_end=0.2"])
    run = Run(case, out_dir=tmp_path / "run", threads=1)
    run.progress = lambda r: setattr(r, "stop_requested", r.step_number >= 5)
    assert run.run().status == "interrupted"
    run.writer.h5.close()
    del run
    ck = tmp_path / "run" / "checkpoint.npz"
    _rewrite_state(ck, code_version=version)
    before = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    res = run_cli("run", str(CASES / "breakwater.toml"), "--restart", str(ck), "--quiet", "--threads", "1",
                  "--dp", "0.04", "--tmax", "0.2", env={"OMP_NUM_THREADS": "1"})
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(ck) in lines[0] and says in lines[0], res.stderr
    assert code_version() in lines[0]
    assert {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()} == before


def test_a_checkpoint_holds_every_particle_field_of_the_core(tmp_path):
    """The particle fields have one table (fortran/sph_fields.fypp): the core allocates,
    permutes and counts exactly those, Python sees each as a view of n values, and a
    checkpoint holds each one, so that a field added to the table needs nothing in Python."""
    from pysph_driver.case import load_case
    from pysph_driver.engine import particle_fields
    from pysph_driver.runner import Run
    fields = particle_fields()
    assert len(fields) == len(set(fields)) >= 37 and {"x", "rho", "kind", "id", "txx", "cs"} <= set(fields)
    run = Run(load_case(CASES / "breakwater.toml", ["particles.dp=0.04", "time.t_end=0.01"]), out_dir=tmp_path / "r",
              threads=1)
    eng = run.engine
    n = eng.ps.n
    kinds = {name: np.asarray(getattr(eng.ps, name)) for name in fields}
    assert all(a.shape == (n,) for a in kinds.values())
    per_particle = sum(a.dtype.itemsize for a in kinds.values())
    assert float(eng._api.api_memory()) >= n * per_particle
    ck = run.write_checkpoint()
    with np.load(ck) as data:
        saved = {k[3:] for k in data.files if k.startswith("ps_")}
    assert saved == set(fields)


def test_a_second_run_into_a_busy_directory_is_refused(tmp_path):
    """One run writes into a directory at a time: a second run with --overwrite into the
    directory of a run going on gets one line and exit status 2 (it would have deleted the
    live run's files), and the first goes on undisturbed."""
    out = tmp_path / "busy"
    first = _start(COARSE + ["--tmax", "2.0"], out)
    _wait_for_snapshots(out, first, 1)
    try:
        res = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(out), "--quiet", "--threads", "1",
                      *COARSE, "--tmax", "2.0", "--overwrite", env={"OMP_NUM_THREADS": "1"})
        assert res.returncode == 2, res.stderr
        lines = [line for line in res.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and "another run is writing into this directory" in lines[0], res.stderr
        assert first.poll() is None and (out / "run.h5").exists()      # still running, nothing deleted
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)


def test_two_overwrites_of_one_directory_at_once_leave_one_run(tmp_path):
    """Two `run --overwrite` started together into one finished run's directory: the
    directory stays locked from the check through the emptying to the run, so one of them
    runs and the other gets one line and exit status 2 (with the lock taken only after the
    directory was emptied, both ran, the second deleting the first's files while it wrote)."""
    out = tmp_path / "twice"
    args = COARSE + ["--tmax", "0.3"]
    res = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(out), "--quiet", "--threads", "1", *args,
                  env={"OMP_NUM_THREADS": "1"})
    assert res.returncode == 0, res.stderr
    procs = [_start(args + ["--overwrite"], out) for _ in range(2)]
    results = [(p.wait(timeout=300), p.communicate()[1]) for p in procs]
    codes = sorted(code for code, _ in results)
    assert codes == [0, 2], results
    err = next(e for code, e in results if code == 2)
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "another run is writing into this directory" in lines[0], err
    with h5py.File(out / "run.h5", "r") as fh:
        assert fh["run"].attrs["status"] == "completed"
        assert len(fh["snapshots"]) == 7


@pytest.mark.parametrize("mode", ["warn", "stop"])
def test_monitors_against_their_limits(tmp_path, mode):
    """The run's monitors (particles inside solids, fluid volume, mean level, the paddle's
    drift from its target) go to run.h5 at every probe sample; a limit of [checks] that a
    monitor passes warns once, or stops the run with exit status 3 keeping what it wrote."""
    out = tmp_path / mode
    res = run_cli("run", str(CASES / "breakwater.toml"), "--out", str(out), "--dp", "0.04", "--tmax", "2.0",
                  "--threads", "1", "--set", "checks.max_paddle_drift=0.001", "--set", f"checks.on_breach={mode}",
                  "--set", "checks.max_volume_change=0.01", env={"OMP_NUM_THREADS": "1"})
    says = [line for line in res.stderr.splitlines() if "monitor paddle_drift" in line]
    with h5py.File(out / "run.h5", "r") as fh:
        m = {k: fh["monitors"][k][()] for k in fh["monitors"]}
        status = fh["run"].attrs["status"]
    assert set(m) == {"time", "inside_solids", "fluid_volume", "mean_level", "paddle_drift"}
    assert np.isnan(m["paddle_drift"][m["time"] < 1.3 - 0.02]).all()      # a whole period first
    assert np.abs(m["fluid_volume"] / m["fluid_volume"][0] - 1).max() < 0.01   # that limit holds
    if mode == "warn":
        assert res.returncode == 0 and status == "completed" and len(says) == 1, res.stderr
        assert m["time"][-1] == pytest.approx(2.0, abs=0.011)
    else:
        assert res.returncode == 3 and status == "unstable" and says, res.stderr
        assert m["time"][-1] < 2.0 and abs(m["paddle_drift"][-1]) > 0.001
