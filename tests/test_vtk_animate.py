"""export-vtk and animate: a tiny dam-break run (and a synthetic windowed run file) exported
to .vtu/.pvd and read back with meshio; a gif animation with at least two frames."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from conftest import CASES

from pysph_driver import animate, cli, vtk_export
from pysph_driver.errors import InputError


def _cli(argv: list[str]) -> int:
    """Parse argv with the CLI's parser and run its handler (InputError propagates, so a
    test sees the message that main() would print as one line)."""
    args = cli._build_parser().parse_args(argv)
    return cli.HANDLERS[args.command](args)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    from pysph_driver.case import load_case
    from pysph_driver.runner import Run
    case = load_case(CASES / "dam_break.toml",
                     ["particles.dp=0.1", "time.t_end=0.02", "time.snapshot_interval=0.01"])
    out = tmp_path_factory.mktemp("dam_break") / "run"
    result = Run(case, out_dir=out, threads=1).run()
    assert result.status == "completed"
    return out


def _pvd(path: Path) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def test_export_vtk_reads_back(tiny_run, tmp_path):
    import meshio

    from pysph_driver.output import RunFile
    out = tmp_path / "vtk"
    assert _cli(["export-vtk", str(tiny_run / "run.h5"), str(out)]) == 0
    with RunFile(tiny_run) as rf:
        times = rf.snapshot_times()
        snaps = [rf.snapshot(i) for i in range(times.size)]
    assert times.size >= 3
    entries = _pvd(out / "particles.pvd")
    assert [f for _, f in entries] == [f"particles_{i:05d}.vtu" for i in range(times.size)]
    assert np.allclose([t for t, _ in entries], times, rtol=0, atol=1e-12)
    for (_t, name), snap in zip(entries, snaps):
        m = meshio.read(out / name)
        n = snap["x"].size
        assert m.points.shape == (n, 3)
        assert np.array_equal(m.points[:, 0], snap["x"])
        assert np.all(m.points[:, 1] == 0.0)
        assert np.array_equal(m.points[:, 2], snap["z"])
        assert set(m.point_data) == {"velocity", "pressure", "density", "kind", "mass"}
        v = m.point_data["velocity"]
        assert v.shape == (n, 3)
        assert np.array_equal(v[:, 0], snap["u"]) and np.array_equal(v[:, 2], snap["w"])
        assert np.all(v[:, 1] == 0.0)
        assert np.array_equal(m.point_data["pressure"], snap["p"])
        assert np.array_equal(m.point_data["density"], snap["rho"])
        assert np.array_equal(m.point_data["kind"], snap["kind"])
        assert sum(len(c.data) for c in m.cells if c.type == "vertex") == n
    # the fluid moved between the first and the last snapshot
    assert not np.array_equal(snaps[0]["x"], snaps[-1]["x"])


def _synthetic_windowed_run(path: Path) -> list[dict]:
    """A run.h5 in output.py's layout whose snapshots hold a varying subset of particles
    (output.snapshot_window) with their original indices in "index"."""
    import h5py
    rng = np.random.default_rng(3)
    snaps = []
    with h5py.File(path, "w") as h:
        h.attrs["case"] = json.dumps({"name": "synthetic"})
        h.attrs["dp"] = 0.05
        g = h.create_group("snapshots")
        for k, n in enumerate((7, 5, 9)):
            s = {"x": rng.uniform(1, 2, n), "z": rng.uniform(0, 1, n), "u": rng.normal(size=n),
                 "w": rng.normal(size=n), "rho": 1000 + rng.normal(size=n),
                 "p": rng.uniform(0, 1e3, n), "kind": rng.integers(0, 3, n).astype(np.int32),
                 "index": np.sort(rng.choice(40, n, replace=False)).astype(np.int32)}
            d = g.create_group(f"{k:05d}")
            d.attrs["time"] = 0.25 * k
            for key, v in s.items():
                d.create_dataset(key, data=v)
            s["time"] = 0.25 * k
            snaps.append(s)
        h.create_group("run").attrs["status"] = "completed"
    return snaps


def test_export_vtk_window_and_every(tmp_path):
    import meshio
    snaps = _synthetic_windowed_run(tmp_path / "run.h5")
    files, pvd = vtk_export.export_vtk(tmp_path, tmp_path / "vtk", prefix="win", every=2)
    assert [f.name for f in files] == ["win_00000.vtu", "win_00002.vtu"]
    assert _pvd(pvd) == [(0.0, "win_00000.vtu"), (0.5, "win_00002.vtu")]
    for f, snap in zip(files, snaps[::2]):
        m = meshio.read(f)
        assert m.points.shape == (snap["x"].size, 3)
        assert np.array_equal(m.point_data["index"], snap["index"])
        assert np.array_equal(m.point_data["pressure"], snap["p"])


def test_export_vtk_bad_input(tmp_path):
    with pytest.raises(InputError, match="no such run file"):
        vtk_export.export_vtk(tmp_path / "missing", tmp_path / "out")
    (tmp_path / "junk.h5").write_text("not hdf5")
    with pytest.raises(InputError, match="HDF5"):
        vtk_export.export_vtk(tmp_path / "junk.h5", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_animate_gif_has_frames(tiny_run, tmp_path):
    from PIL import Image
    out = tmp_path / "anim.gif"
    assert _cli(["animate", str(tiny_run), str(out), "--field", "speed", "--fps", "5",
                          "--dpi", "40"]) == 0
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames >= 2


def test_animate_mp4_without_ffmpeg_is_one_line_error(tiny_run, tmp_path, monkeypatch):
    from matplotlib import animation as mpl_animation
    monkeypatch.setattr(mpl_animation.writers, "is_available", lambda name: False)
    out = tmp_path / "anim.mp4"
    with pytest.raises(InputError) as exc:
        animate.animate(tiny_run, out)
    msg = exc.value.one_line()
    assert "ffmpeg" in msg and "\n" not in msg
    assert not out.exists()
    with pytest.raises(InputError, match="unknown animation format"):
        animate.animate(tiny_run, tmp_path / "anim.avi")


def test_new_subcommands_bad_input_is_one_line(tmp_path):
    """export-vtk, animate and sweep through main(): bad input gives exit status 2 and one
    line on stderr, no traceback, nothing written."""
    import contextlib
    import io
    case = str(CASES / "breakwater.toml")
    (tmp_path / "junk.h5").write_text("not hdf5")
    out = tmp_path / "out"
    cases = [["export-vtk"], ["export-vtk", str(tmp_path / "missing"), str(out)],
             ["export-vtk", str(tmp_path / "junk.h5"), str(out)],
             ["export-vtk", str(tmp_path), str(out), "--every", "0"],
             ["animate", str(tmp_path / "missing"), str(out / "a.gif")],
             ["animate", str(tmp_path / "missing"), str(out / "a.avi")],
             ["animate", str(tmp_path / "missing"), str(out / "a.gif"), "--field", "q"],
             ["animate", str(tmp_path / "missing"), str(out / "a.gif"), "--fps", "nan"],
             ["sweep", case], ["sweep", case, "--vary", "wave.height", "--out", str(out)],
             ["sweep", case, "--vary", "wave.height=0.1,x", "--out", str(out)],
             ["sweep", case, "--vary", "nokey=1,2", "--out", str(out)],
             ["sweep", case, "--vary", "wave.height=0.1", "--workers", "0", "--out", str(out)],
             ["sweep", case, "--vary", "wave.height=0.1", "--scheduler", "garbage", "--out", str(out)],
             ["sweep", str(tmp_path / "missing.toml"), "--vary", "wave.height=0.1", "--out", str(out)]]
    for argv in cases:
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(argv)
        lines = [line for line in err.getvalue().splitlines() if line.strip()]
        assert code == 2, (argv, err.getvalue())
        assert len(lines) == 1 and lines[0].startswith("pysph-driver: error: "), (argv, lines)
        assert not out.exists(), argv


def test_writers_take_out_and_refuse_to_overwrite(tiny_run, tmp_path):
    """export-vtk, export-csv and animate take --out like run (the positional form still
    works); an existing output is refused unless --overwrite, which replaces only the files
    of the command's own kinds and refuses a folder holding anything else."""
    from conftest import run_cli
    vtk = tmp_path / "vtk"
    assert run_cli("export-vtk", str(tiny_run), "--out", str(vtk)).returncode == 0
    n = len(list(vtk.glob("*.vtu")))
    again = run_cli("export-vtk", str(tiny_run), str(vtk))
    assert again.returncode == 2 and "--overwrite" in again.stderr
    assert run_cli("export-vtk", str(tiny_run), "--out", str(vtk), "--overwrite", "--every", "2").returncode == 0
    assert 0 < len(list(vtk.glob("*.vtu"))) < n                 # replaced, not added to
    (vtk / "notes.txt").write_text("mine")
    res = run_cli("export-vtk", str(tiny_run), "--out", str(vtk), "--overwrite")
    assert res.returncode == 2 and "notes.txt" in res.stderr and (vtk / "notes.txt").exists()
    csv_dir = tmp_path / "csv"
    assert run_cli("export-csv", str(tiny_run), "--out", str(csv_dir)).returncode == 0
    (csv_dir / "old.csv").write_text("t\n")
    assert run_cli("export-csv", str(tiny_run), "--out", str(csv_dir)).returncode == 2
    assert run_cli("export-csv", str(tiny_run), "--out", str(csv_dir), "--overwrite").returncode == 0
    gif = tmp_path / "a.gif"
    gif.write_bytes(b"old")
    res = run_cli("animate", str(tiny_run), "--out", str(gif))
    assert res.returncode == 2 and gif.read_bytes() == b"old"
    both = run_cli("export-csv", str(tiny_run), str(tmp_path / "x"), "--out", str(tmp_path / "y"))
    assert both.returncode == 2 and "two outputs" in both.stderr
