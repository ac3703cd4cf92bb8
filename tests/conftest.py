"""Test helpers: paths to the SPHysics decks and reference output carried in the repository,
and small case builders."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASES = REPO / "cases"
#: The SPHysics v2.2 2-D input decks Case1, 2, 3, 4 and 7 (cases/sphysics/README.md).
SPHYSICS_DECKS = CASES / "sphysics"
#: SPHysics v2.2's own output of Case1 (tests/data/README.md).
SPHYSICS_CASE1 = REPO / "tests" / "data" / "sphysics" / "case1"


def load_tool(name: str):
    """A script of tools/ as a module (the tools are not part of the package)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(f"tool_{name}", REPO / "tools" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod           # dataclasses in a tool look their module up
    spec.loader.exec_module(mod)
    return mod


def still_water_case(boundary: str = "repulsive", dp: float = 0.01, t_end: float = 2.0,
                     extra: str = "", lattice: str = "sc") -> str:
    """TOML of a 1 m x 0.5 m tank of still water."""
    return f"""
name = "still_water_{boundary}"
[flume]
bed = [[0.0, 0.0], [1.0, 0.0]]
height = 0.8
[water]
still_water_depth = 0.5
lattice = "{lattice}"
[particles]
dp = {dp}
[physics]
boundary = "{boundary}"
{extra}
[time]
t_end = {t_end}
"""


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 600, env: dict | None = None):
    """Run `python -m pysph_driver ARGS` and return the CompletedProcess."""
    e = dict(os.environ)
    e.setdefault("OMP_NUM_THREADS", "2")
    if env:
        e.update(env)
    return subprocess.run([sys.executable, "-m", "pysph_driver", *args], cwd=cwd or REPO,
                          capture_output=True, text=True, timeout=timeout, env=e)
