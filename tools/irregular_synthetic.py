"""The wall flume's absorption measure on a linear flume whose answer is known.

A linear model of tools/validate.py's irregular wall flume: the paddle at x = 0 sends the
target wave (the same components, ramp, stop and seed as the SPH runs) plus R times what
arrives at it; the wall at x = L reflects everything; on the way each component decays as
exp(-delta (f / fp)^2 s) over the distance s it travels.  In the frequency domain, on a time
base long enough for the round trips to die out,

    leaving at the paddle   a = T / (1 - R G e^{-2 i k L}),   G = exp(-2 L delta (f/fp)^2)
    at a gauge x            eta = a e^{-i k x} + R^{-1} (a - T) e^{+i k x}

(the second term is the wave coming back from the wall).  The records are sampled at the
20 gauges of IRR_ARRAY (or the 3 of IRR_SEP), optionally with white noise, and measured with
the very windows, band and separation of tools/validate.py.  The measured leaving / arriving
Hm0 against the R that was put in is the measure's own error on this design.

    python tools/irregular_synthetic.py [--delta 0.15] [--noise 0.0003] [--three]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import flume_designs as v  # noqa: E402

from pysph_driver import waves  # noqa: E402
from pysph_driver.analysis import mansard_funke  # noqa: E402
from pysph_driver.paddle import StoppedWave  # noqa: E402

DT = 0.01
T_BASE = 400.0            # s: the signal lasts ~26 s; (R G)^n has died out long before


def irregular_target() -> StoppedWave:
    """The target of the SPH wall flume: the same components, ramps and stop."""
    return StoppedWave(v.wall_flume_wave(), v.irregular_windows()["stop_time"], v.IRR_RAMP)


def synthetic_records(x, R: complex, delta: float, noise: float = 0.0, seed: int = 0, target=None,
                      length: float = v.IRR_LENGTH, period: float = v.IRR_TP):
    """(t, eta[gauge, t]) of the linear wall flume with paddle reflection R (the same for all
    f); target: the paddle's target (default: the irregular one), length: paddle to wall (m),
    period: where the damping is delta."""
    target = irregular_target() if target is None else target
    t = DT * np.arange(int(T_BASE / DT))
    T = np.fft.rfft(target.elevation(0.0, t))
    f = np.fft.rfftfreq(t.size, DT)
    k = np.zeros_like(f)
    k[1:] = waves.wavenumber(1.0 / f[1:], v.D)
    G = np.exp(-2.0 * length * delta * (f * period) ** 2)
    wall = G * np.exp(-2j * k * length)
    a = T / (1.0 - R * wall)
    back = a * wall                                   # the wall's reflection, as it reaches x = 0
    rng = np.random.default_rng(seed)
    eta = np.vstack([np.fft.irfft(a * np.exp(-1j * k * xx) + back * np.exp(1j * k * xx), t.size)
                     for xx in x])
    if noise:
        eta = eta + noise * rng.standard_normal(eta.shape)
    return t, eta


def measured_ratio(x, R: float, delta: float, noise: float = 0.0) -> tuple[float, float, float, float]:
    """(leaving / arriving Hm0 in the absorption window over 0.5-1.5 fp, arriving Hm0,
    residual floor Hm0, Hm0 of the incident wave in the generation window)."""
    t, eta = synthetic_records(x, R, delta, noise)
    w = v.irregular_windows()
    out = []
    for (t0, t1), band in ((w["absorption"], v.IRR_FIRST_ORDER), (w["generation"], (0.5, 3.0))):
        n = int(round((t1 - t0) / DT))
        i0 = int(round(t0 / DT))
        sep = mansard_funke(eta[:, i0:i0 + n], x, DT, v.D, band=(band[0] / v.IRR_TP, band[1] / v.IRR_TP))
        out.append(sep)
    a, g = out
    return a.Hm0_incident / a.Hm0_reflected, a.Hm0_reflected, a.Hm0_noise, g.Hm0_incident


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--delta", type=float, nargs="+", default=[0.0, 0.15],
                    help="damping at fp (1/m); it grows as f^2")
    ap.add_argument("--noise", type=float, default=0.0, help="white noise on every gauge (m rms)")
    ap.add_argument("--three", action="store_true", help="the 3 separation gauges instead of the 20")
    ap.add_argument("--R", type=float, nargs="+", default=[0.0, 0.05, 0.10, 0.15])
    args = ap.parse_args()
    x = np.asarray(v.IRR_SEP if args.three else v.IRR_ARRAY)
    print(f"{len(x)} gauges, windows {v.irregular_windows()}")
    print("delta (1/m) | R put in | measured leaving / arriving | arriving Hm0 (mm) | floor (mm) | "
          "generation Hm0 (mm)")
    for delta in args.delta:
        for R in args.R:
            ratio, arr, fl, gen = measured_ratio(x, R, delta, args.noise)
            print(f"{delta:g} | {R:.3f} | {ratio:.4f} | {1e3 * arr:.2f} | {1e3 * fl:.2f} | {1e3 * gen:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
