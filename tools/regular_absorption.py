"""The absorbing paddle's reflection of one frequency, measured in a wall flume (issue 9).

A regular train is generated, stopped, comes back from the end wall and meets the absorbing
paddle.  Over a window in which only the arriving train and the paddle's answer are at the
gauge array, Mansard & Funke's least-squares separation on the array's gauges in the band
0.9-1.1 f gives the wave leaving the paddle and the wave arriving at it; their ratio is the
paddle's reflection at f.  It prints both waves, the ratio, and the separation's floor
(``Separation.Hm0_noise``: the Hm0 the fit's residual puts on each wave).

    python tools/regular_absorption.py RUN --period 1.0 --window 12.0 17.0

RUN: a run directory (or its run.h5); the gauges used are those at 0.6-1.05 m (the array
of tools/validate.py, IRR_ARRAY).  docs/validation/notes.md (issue 9) gives the runs.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from pysph_driver.analysis import mansard_funke          # noqa: E402
from pysph_driver.output import RunFile                  # noqa: E402


def reflection(run: str, period: float, window, x_range=(0.6, 1.05), dt: float = 0.01) -> dict:
    """Leaving and arriving wave heights (m) at the array, their ratio and the floor."""
    with RunFile(run) as rf:
        t, x, eta = rf.gauges()
        depth = rf.case().water.still_water_depth
    keep = [i for i, xx in enumerate(x) if x_range[0] - 1e-9 <= xx <= x_range[1] + 1e-9]
    if len(keep) < 3:
        raise SystemExit(f"{run}: fewer than three gauges in {x_range[0]:g}-{x_range[1]:g} m")
    n = int(round((window[1] - window[0]) / dt))
    tu = window[0] + dt * np.arange(n)
    if tu[-1] > t[-1] + 1e-9:
        raise SystemExit(f"{run}: the record ends at {t[-1]:g} s, before the window ends ({window[1]:g} s)")
    E = np.vstack([np.interp(tu, t, eta[i]) for i in keep])
    f = 1.0 / period
    # Mansard & Funke's "incident" wave goes away from the paddle: here the paddle's answer
    sep = mansard_funke(E, np.asarray(x)[keep], dt, depth, band=(0.9 * f, 1.1 * f))
    return {"gauges": len(keep), "H_leaving": sep.H_incident, "H_arriving": sep.H_reflected,
            "ratio": sep.H_incident / sep.H_reflected, "Hm0_noise": sep.Hm0_noise}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run")
    p.add_argument("--period", type=float, required=True)
    p.add_argument("--window", type=float, nargs=2, required=True, metavar=("T0", "T1"))
    a = p.parse_args()
    r = reflection(a.run, a.period, a.window)
    print(f"{a.run}: T = {a.period:g} s, {a.window[0]:g}-{a.window[1]:g} s, {r['gauges']} gauges: "
          f"leaving {1e3 * r['H_leaving']:.2f} mm, arriving {1e3 * r['H_arriving']:.2f} mm, "
          f"leaving / arriving {100 * r['ratio']:.1f} % (floor: {1e3 * r['Hm0_noise']:.2f} mm Hm0 on each)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
