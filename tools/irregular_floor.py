"""The separation's own floor in the irregular wall flume.

For each run of docs/validation/runs/ named on the command line, Mansard & Funke's
least-squares separation on the three gauges (0.6, 0.79, 1.05 m) over 0.5-1.5 fp, in three
windows: before any reflection reaches the gauges (2.3-9.7 s), the generation window and the
absorption window of tools/validate.py.  Beside the Hm0 moving away from and towards the
paddle it prints the separation's floor, ``Separation.Hm0_noise``: with three gauges and two
unknown waves each frequency leaves one complex degree of freedom; its residual estimates
the gauges' noise variance s^2 (whatever the two-wave model does not explain: SPH surface
noise, bound harmonics, dispersion error), and s^2 (A^H A)^-1 is the variance it puts on
each separated amplitude.

    python tools/irregular_floor.py irregular_wall_absorbing_delay_dp0.01 ...
    python tools/irregular_floor.py --array irregular_wall_absorbing_delay_array_dp0.01

(--array: the 20 gauges of IRR_ARRAY instead of the three.)
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import validate as v  # noqa: E402

from pysph_driver.analysis import mansard_funke  # noqa: E402


def floor(run: str, window, gauges=v.IRR_SEP) -> tuple[float, float, float]:
    """(Hm0 away from the paddle, Hm0 towards it, Hm0 of the residual noise on each), m."""
    *_, x, _, E = v._separation(v.RUNS / run, window, gauges)
    sep = mansard_funke(E, x, 0.01, v.D, band=(v.IRR_FIRST_ORDER[0] / v.IRR_TP, v.IRR_FIRST_ORDER[1] / v.IRR_TP))
    return sep.Hm0_incident, sep.Hm0_reflected, sep.Hm0_noise


def main() -> int:
    w = v.irregular_windows()
    windows = {"before any reflection": (2.3, 9.7), "generation": w["generation"], "absorption": w["absorption"]}
    args = sys.argv[1:]
    gauges = v.IRR_ARRAY if "--array" in args else v.IRR_SEP
    for run in (a for a in args if a != "--array"):
        for name, win in windows.items():
            hi, hr, hn = floor(run, win, gauges)
            print(f"{run}  {name} {win[0]:g}-{win[1]:g} s: away from the paddle {1e3 * hi:.2f} mm, "
                  f"towards it {1e3 * hr:.2f} mm, residual noise on each {1e3 * hn:.2f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
