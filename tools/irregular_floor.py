"""The separation's own floor in the irregular wall flume (issue 9, Must show 1).

For each run of docs/validation/runs/ named on the command line, Mansard & Funke's
least-squares separation on the three gauges (0.6, 0.79, 1.05 m) over 0.5-1.5 fp, in three
windows: before any reflection reaches the gauges (2.3-9.7 s), the generation window and the
absorption window of tools/validate.py.  Beside the Hm0 moving away from and towards the
paddle it prints the Hm0 that the fit's residual implies on each direction: with three
gauges and two unknown waves each frequency leaves one complex degree of freedom; its
residual estimates the gauges' noise variance s^2 (whatever the two-wave model does not
explain: SPH surface noise, bound harmonics, dispersion error), and s^2 (A^H A)^-1 is the
variance it puts on each separated amplitude.

    python tools/irregular_floor.py irregular_wall_absorbing_delay_dp0.01 ...
    python tools/irregular_floor.py --array irregular_wall_absorbing_delay_array_dp0.01

(--array: the 20 gauges of IRR_ARRAY instead of the three.)
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import validate as v                                     # noqa: E402
from pysph_driver.output import RunFile                  # noqa: E402
from pysph_driver.waves import wavenumber                # noqa: E402


def floor(run: str, window, gauges=v.IRR_SEP) -> tuple[float, float, float]:
    """(Hm0 away from the paddle, Hm0 towards it, Hm0 of the residual noise on each), m."""
    with RunFile(v.RUNS / run) as rf:
        t, x, eta = rf.gauges()
    keep = [i for i, xx in enumerate(x) if any(abs(xx - s) < 1e-9 for s in gauges)]
    if len(keep) != len(gauges):
        raise SystemExit(f"{run}: the run has {len(keep)} of the {len(gauges)} gauges")
    xs = np.asarray(x)[keep] - min(gauges)
    dt = 0.01
    n = int(round((window[1] - window[0]) / dt))
    tu = window[0] + dt * np.arange(n)
    Z = np.fft.rfft(np.vstack([np.interp(tu, t, eta[i]) for i in keep]), axis=1) * 2 / n
    f = np.fft.rfftfreq(n, dt)
    m_i = m_r = m_n = 0.0
    for fi in np.where((f >= v.IRR_FIRST_ORDER[0] / v.IRR_TP) & (f <= v.IRR_FIRST_ORDER[1] / v.IRR_TP))[0]:
        k = float(wavenumber(1.0 / f[fi], v.D))
        A = np.stack([np.exp(-1j * k * xs), np.exp(1j * k * xs)], axis=1)
        z = np.linalg.lstsq(A, Z[:, fi], rcond=None)[0]
        s2 = np.sum(np.abs(Z[:, fi] - A @ z) ** 2) / (len(xs) - 2)
        cov = s2 * np.linalg.inv(A.conj().T @ A)
        m_i += abs(z[0]) ** 2 / 2
        m_r += abs(z[1]) ** 2 / 2
        m_n += cov[0, 0].real / 2
    return 4 * np.sqrt(m_i), 4 * np.sqrt(m_r), 4 * np.sqrt(m_n)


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
