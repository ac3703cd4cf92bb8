"""Run f90wrap and f2py-f90wrap for the meson build (f90wrap writes into the current
directory, so we run it inside the build directory and fix the generated module's import
of the extension so that it works inside the pysph_driver package).

usage: run_f90wrap.py OUTDIR KIND_MAP MODULE_NAME source.f90 [...]
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    outdir, kind_map, name, *sources = argv
    outdir = Path(outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)
    kind_map = str(Path(kind_map).resolve())
    sources = [str(Path(s).resolve()) for s in sources]
    bindir = Path(sys.executable).parent
    f90wrap = [sys.executable, "-m", "f90wrap"]
    if (bindir / "f90wrap").exists():
        f90wrap = [str(bindir / "f90wrap")]
    subprocess.run(f90wrap + ["-m", name, "-k", kind_map, *sources],
                   cwd=outdir, check=True, stdout=subprocess.DEVNULL)
    wrappers = [str(outdir / f"f90wrap_{Path(s).stem}.f90") for s in sources]
    f2py = bindir / "f2py-f90wrap"
    cmd = [str(f2py)] if f2py.exists() else [sys.executable, "-c",
                                               "from f90wrap.scripts.f2py_f90wrap import main; main()"]
    subprocess.run(cmd + ["--f2cmap", kind_map, "-m", f"_{name}", "--lower", *wrappers],
                   cwd=outdir, check=True, stdout=subprocess.DEVNULL)
    py = outdir / f"{name}.py"
    text, n = re.subn(rf"^import _{name}\b", f"from . import _{name}", py.read_text(), flags=re.M)
    if n != 1:
        sys.exit(f"run_f90wrap.py: {py.name} does not import _{name} as expected: f90wrap changed its output")
    py.write_text(text)
    # f2py-f90wrap makes every wrapped call catch SIGINT and longjmp out of the Fortran
    # routine, which would leave a time step half done (and OpenMP threads behind).  Keep
    # Python's own handler instead: it runs when the call returns, so Ctrl-C stops the run
    # cleanly after the current step (the driver then writes a checkpoint).
    cmod = outdir / f"_{name}module.c"
    ctext = cmod.read_text()
    handler = "PyOS_setsig(SIGINT, f90wrap_abort_int_handler)"
    if handler not in ctext:
        sys.exit(f"run_f90wrap.py: {cmod.name} does not install f90wrap's SIGINT handler as expected: "
                 "f90wrap changed its output, and Ctrl-C would no longer stop a run cleanly")
    cmod.write_text(ctext.replace(handler, "PyOS_getsig(SIGINT)"))
    # f2py writes the wrappers file only when needed: make sure meson finds it
    (outdir / f"_{name}-f2pywrappers.f").touch(exist_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
