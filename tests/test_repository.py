"""The repository stands on its own and its files speak of the software: no file reads
data from outside the repository, none holds an absolute path of a machine, and none
speaks of how the work was organised (that history is git's)."""
from __future__ import annotations

import re

from conftest import REPO

WORDS = re.compile(r"(\bstop\s[0-9]+|\bissue\s[0-9]+|must\sshow|\bsessions?\b)", re.I)
OUTSIDE = re.compile(r"\.\./shared|parents\[1\]\.parent")
MACHINE_PATH = re.compile(r"(?<![\w.])/(work|home|root|tmp|mnt|Users)/")
TEXT = {".py", ".md", ".toml", ".f90", ".c", ".inc", ".txt", ".json", ".build", ".options", ".csv"}


def _files():
    yield REPO / "README.md"
    yield REPO / "Makefile"
    yield REPO / "meson.build"
    for top in ("docs", "pysph_driver", "fortran", "tests", "tools", "cases", ".ci"):
        for p in sorted((REPO / top).rglob("*")):
            if p.is_file() and (p.suffix in TEXT or p.parent.name == ".ci") and "__pycache__" not in p.parts:
                yield p


def test_no_file_reads_outside_the_repository_or_names_a_machine_path():
    for p in _files():
        text = p.read_text(errors="replace")
        assert not OUTSIDE.search(text), (str(p.relative_to(REPO)), OUTSIDE.search(text).group(0))
        assert not MACHINE_PATH.search(text), (str(p.relative_to(REPO)), MACHINE_PATH.search(text).group(0))


def test_no_file_speaks_of_how_the_work_was_organised():
    for p in _files():
        m = WORDS.search(p.read_text(errors="replace"))
        assert not m, (str(p.relative_to(REPO)), m.group(0))


def test_the_sphysics_data_the_tests_use_is_in_the_repository():
    decks = REPO / "cases" / "sphysics"
    for case in ("Case1", "Case2", "Case3", "Case4", "Case7"):
        assert (decks / case / f"{case}.txt").stat().st_size > 1000, case
    ref = REPO / "tests" / "data" / "sphysics" / "case1"
    for name in ("IPART.gz", "PART_0025.gz", "PART_0100.gz", "DT", "front_and_column.csv"):
        assert (ref / name).stat().st_size > 0, name
