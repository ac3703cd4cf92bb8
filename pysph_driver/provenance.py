"""Where a result comes from: the code version and the machine, recorded in every run.h5
and in every validation record, so that a figure can always be traced to the commit and
the CPU that made it."""
from __future__ import annotations

import functools
import platform
import subprocess
from pathlib import Path

from . import __version__

_ROOT = Path(__file__).resolve().parent.parent
# the paths whose content decides a run's results (documents and tests do not)
CODE_PATHS = ("fortran", "pysph_driver", "meson.build", "meson.options")


def _git(*args: str) -> str | None:
    try:
        res = subprocess.run(["git", "-C", str(_ROOT), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The git commit of the source tree the package runs from (with ``+modified`` when the
    code paths differ from it), or the package version when it is not a git checkout (an
    installed wheel)."""
    if not (_ROOT / ".git").exists():
        return __version__
    commit = _git("rev-parse", "--short=12", "HEAD")
    if not commit:
        return __version__
    dirty = _git("status", "--porcelain", "--", *CODE_PATHS)
    return commit + ("+modified" if dirty else "")


@functools.lru_cache(maxsize=1)
def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; with family and model numbers when the name
    is generic, as on virtual machines)."""
    info: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())
    except OSError:
        return platform.processor() or platform.machine()
    name = info.get("model name", platform.machine())
    if "cpu family" in info:
        name += f" (family {info['cpu family']} model {info.get('model', '?')})"
    return name
