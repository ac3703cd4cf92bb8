"""Fuzz tests of the TOML case reader and the CLI: thousands of generated bad
inputs give a one-line InputError (or a valid case), never another exception."""
from __future__ import annotations

import contextlib
import io
import random

from conftest import CASES

from pysph_driver.case import case_from_text
from pysph_driver.cli import main
from pysph_driver.errors import InputError

BASE = (CASES / "breakwater.toml").read_text()
GARBAGE = ["", "=", "[", "]", "[[", "]]", '"', "'''", "nan", "inf", "-1", "0", "1e999", "true",
           "[1, 2", "{a = 1}", "x = ", "\x00", "é", "\t", "#", "[flume]", "[[flume.walls]]",
           "dp = -0.01", "bed = [[1, 0], [0, 0]]", "height = 0.0", "kernel = 'nope'",
           "still_water_depth = 9", "gauges = [99]", "forces = ['ghost']", "t_end = -5",
           "x = 1e10", "regions = [[0, 1, 2]]", "lattice = 3", "h_coefficient = 'a'"]


def _mutations(rng: random.Random, n: int):
    lines = BASE.splitlines()
    for _ in range(n):
        ls = list(lines)
        op = rng.randrange(6)
        i = rng.randrange(len(ls))
        if op == 0:
            del ls[i]
        elif op == 1 and i + 1 < len(ls):
            ls[i], ls[i + 1] = ls[i + 1], ls[i]
        elif op == 2:
            ls.insert(i, rng.choice(GARBAGE))
        elif op == 3 and "=" in ls[i]:
            key = ls[i].split("=", 1)[0]
            ls[i] = key + "= " + rng.choice(GARBAGE)
        elif op == 4:
            ls = ls[: rng.randrange(len(ls))]
        else:
            text = "\n".join(ls)
            k = rng.randrange(max(len(text), 1))
            text = text[:k] + rng.choice(GARBAGE) + text[k + 1:]
            ls = text.splitlines()
        yield "\n".join(ls)


def test_toml_reader_fuzz():
    rng = random.Random(2026)
    refused = 0
    for text in _mutations(rng, 1200):
        try:
            case_from_text(text, "fuzz.toml")
        except InputError as exc:
            msg = str(exc)
            assert "\n" not in msg and msg.startswith("fuzz.toml"), msg
            refused += 1
    assert refused > 400


def _cli(argv):
    err = io.StringIO()
    out = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(argv)
    return code, err.getvalue()


def test_cli_fuzz(tmp_path):
    rng = random.Random(7)
    good = str(CASES / "breakwater.toml")
    words = ["run", "analyse", "export-csv", "export-vtk", "animate", "convert", "compare", "overtopping",
             "calibrate", "paddle-response", "sweep", "bench", "--out", "--tmax",
             "--dp", "--set", "--threads", "--to", "--window", "--figures", "-1", "0", "abc",
             "1e9", "nan", good, str(tmp_path / "missing.toml"), str(tmp_path), "wave.height=x",
             "physics.kernel=bad", "x=1", "=", "--nope", "--overwrite"]
    codes = set()
    for _ in range(400):
        argv = [rng.choice(words) for _ in range(rng.randrange(1, 6))]
        runs = {"run", "calibrate", "paddle-response", "sweep"}      # these run the flume
        if "bench" in argv or (good in argv and runs & set(argv)):
            continue              # not fuzz: real work
        code, err = _cli(argv)
        # 1 is cli.main's status for an internal error (a bug): a crash must not pass
        assert "Traceback" not in err and "internal error" not in err, (argv, err)
        assert code in (0, 2), (argv, code, err)
        if code == 2:
            assert len([l for l in err.splitlines() if l.strip()]) <= 1 or "usage" in err, (argv, err)
        codes.add(code)
    assert 2 in codes
