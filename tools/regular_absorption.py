"""The absorbing paddle's reflection of one frequency, measured in a wall flume.

A regular train is generated, stopped, comes back from the end wall and meets the absorbing
paddle.  Over a window in which only the arriving train and the paddle's answer are at the
gauge array, Mansard & Funke's least-squares separation on the array's gauges in the band
0.9-1.1 f gives the wave leaving the paddle and the wave arriving at it; their ratio is the
paddle's reflection at f.  It prints both waves, the ratio, and the separation's floor
(``Separation.Hm0_noise``: the Hm0 the fit's residual puts on each wave).

    python tools/regular_absorption.py RUN --period 1.0 --window 12.0 17.0 [--k-from 3.0 6.0]

--k-from T0 T1: also separate with the SPH train's own wavenumber and decay, measured from
the phase and amplitude of the generated train across the array over T0-T1 (before any
reflection is back), instead of linear theory's k and no decay.

RUN: a run directory (or its run.h5); the gauges used are those at 0.6-1.05 m (the array
of tools/validate.py, IRR_ARRAY).  The cases are
docs/validation/cases/regular_train_*.toml.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from pysph_driver.analysis import harmonic_amplitudes, mansard_funke  # noqa: E402
from pysph_driver.output import RunFile  # noqa: E402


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


def _amplitudes(t, eta, rows, f: float, window, dt: float = 0.01) -> np.ndarray:
    """Complex amplitude at f of each gauge over the window (analysis.harmonic_amplitudes on
    the records resampled uniformly)."""
    tu = window[0] + dt * np.arange(int(round((window[1] - window[0]) / dt)))
    E = np.vstack([np.interp(tu, t, eta[i]) for i in rows])
    return harmonic_amplitudes(E, dt, 1.0 / f, (tu[0], tu[-1]), t0=tu[0], n_harmonics=1)[:, 0]


def own_wave(run: str, period: float, window, x_range=(0.6, 1.05)) -> tuple[float, float]:
    """(k, decay per metre) of the generated train across the array over the window: the
    slope of its unwrapped phase and of its log amplitude against x."""
    with RunFile(run) as rf:
        t, x, eta = rf.gauges()
    rows = [i for i, xx in enumerate(x) if x_range[0] - 1e-9 <= xx <= x_range[1] + 1e-9]
    z, xs = _amplitudes(t, eta, rows, 1.0 / period, window), np.asarray(x)[rows]
    return float(-np.polyfit(xs, np.unwrap(np.angle(z)), 1)[0]), float(-np.polyfit(xs, np.log(np.abs(z)), 1)[0])


def reflection_own_wave(run: str, period: float, window, k: float, decay: float, x_range=(0.6, 1.05)) -> dict:
    """Leaving / arriving at the array's first gauge from the two-wave fit with the complex
    wavenumber k - i decay (each wave decays in its own direction of travel)."""
    with RunFile(run) as rf:
        t, x, eta = rf.gauges()
    rows = [i for i, xx in enumerate(x) if x_range[0] - 1e-9 <= xx <= x_range[1] + 1e-9]
    z, xs = _amplitudes(t, eta, rows, 1.0 / period, window), np.asarray(x)[rows]
    kap = k - 1j * decay
    a = np.column_stack([np.exp(-1j * kap * xs), np.exp(1j * kap * xs)])
    c = np.linalg.lstsq(a, z, rcond=None)[0]
    x0 = xs.min()
    leaving, arriving = abs(c[0] * np.exp(-1j * kap * x0)), abs(c[1] * np.exp(1j * kap * x0))
    return {"H_leaving": 2 * leaving, "H_arriving": 2 * arriving, "ratio": leaving / arriving,
            "residual_rms": float(np.sqrt(np.mean(np.abs(z - a @ c) ** 2)))}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run")
    p.add_argument("--period", type=float, required=True)
    p.add_argument("--window", type=float, nargs=2, required=True, metavar=("T0", "T1"))
    p.add_argument("--k-from", type=float, nargs=2, metavar=("T0", "T1"))
    a = p.parse_args()
    r = reflection(a.run, a.period, a.window)
    print(f"{a.run}: T = {a.period:g} s, {a.window[0]:g}-{a.window[1]:g} s, {r['gauges']} gauges: "
          f"leaving {1e3 * r['H_leaving']:.2f} mm, arriving {1e3 * r['H_arriving']:.2f} mm, "
          f"leaving / arriving {100 * r['ratio']:.1f} % (floor: {1e3 * r['Hm0_noise']:.2f} mm Hm0 on each)")
    if a.k_from:
        from pysph_driver.waves import wavenumber
        with RunFile(a.run) as rf:
            depth = rf.case().water.still_water_depth
        k, decay = own_wave(a.run, a.period, a.k_from)
        o = reflection_own_wave(a.run, a.period, a.window, k, decay)
        print(f"  the train's own wave over {a.k_from[0]:g}-{a.k_from[1]:g} s: k = {k:.3f} /m "
              f"({k / float(wavenumber(a.period, depth)):.3f} of linear theory's), decay {decay:.3f} /m; "
              f"separated with it: leaving {1e3 * o['H_leaving']:.2f} mm, arriving {1e3 * o['H_arriving']:.2f} mm "
              f"at the first gauge, {100 * o['ratio']:.1f} % (residual {1e3 * o['residual_rms']:.3f} mm rms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
