"""The absorbing paddle's reflection of the irregular sea, from its reflection per frequency
(the regular trains of docs/validation/cases/regular_train_T*_delay_cubic.toml).

The absorber is linear at these heights, so the Hm0 it sends back is its reflection per
frequency Kr(f), measured on regular trains (tools/regular_absorption.py), weighted by the
spectrum arriving at it:

    Kr_irr = sqrt(sum S_arr(f) Kr(f)^2 / sum S_arr(f))     over 0.5-1.5 fp

S_arr is the wave arriving at the paddle in the absorption window of the irregular wall flume
(tools/validate.py; Mansard & Funke on the 20-gauge array, whose dominant wave it resolves),
Kr(f) is linear between the trains and held at the end values beyond them.  The weighting
with the target's spectrum is printed beside it.

    python tools/band_reflection.py [--irregular irregular_wall_cubic_absorbing_delay_array_dp0.01]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import regular_absorption as ra  # noqa: E402
import validate as v  # noqa: E402

# The cubic-kernel trains (docs/validation/cases/regular_train_T*_delay_cubic.toml): run, period (s), window (s)
CUBIC_TRAINS = (("regular_train_T1.6_delay_cubic", 1.6, (10.5, 15.3)),
                ("regular_train_T1.3_delay_cubic", 1.3, (10.3, 15.5)),
                ("regular_train_T1.15_delay_cubic", 1.15, (10.5, 15.1)),
                ("regular_train_T1.0_delay_cubic", 1.0, (12.0, 17.0)))


def band_reflection(f_trains, kr_trains, f, S) -> float:
    """sqrt(sum S Kr^2 / sum S) with Kr linear in f between the trains, held beyond them."""
    order = np.argsort(f_trains)
    kr = np.interp(f, np.asarray(f_trains)[order], np.asarray(kr_trains)[order])
    return float(np.sqrt(np.sum(S * kr ** 2) / np.sum(S)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--irregular", default="irregular_wall_cubic_absorbing_delay_array_dp0.01")
    a = ap.parse_args()
    f_tr, kr_tr = [], []
    for name, period, window in CUBIC_TRAINS:
        run = v.RUNS / name
        r = ra.reflection(str(run), period, window)
        f_tr.append(1.0 / period)
        kr_tr.append(r["ratio"])
        print(f"T = {period:g} s ({1 / period:.3f} Hz), {window[0]:g}-{window[1]:g} s: leaving "
              f"{1e3 * r['H_leaving']:.2f} mm, arriving {1e3 * r['H_arriving']:.2f} mm, Kr {100 * r['ratio']:.1f} %")
    w = v.irregular_windows()
    sep, *_ = v._separation(v.RUNS / a.irregular, w["absorption"], v.IRR_ARRAY)
    band = (sep.freq >= v.IRR_FIRST_ORDER[0] / v.IRR_TP) & (sep.freq <= v.IRR_FIRST_ORDER[1] / v.IRR_TP)
    f = sep.freq[band]
    arriving = band_reflection(f_tr, kr_tr, f, sep.S_R[band])
    wave = v.wall_flume_wave()
    fw = wave.frequencies
    tb = (fw >= v.IRR_FIRST_ORDER[0] / v.IRR_TP) & (fw <= v.IRR_FIRST_ORDER[1] / v.IRR_TP)
    target = band_reflection(f_tr, kr_tr, fw[tb], wave.spectral_density[tb])
    print(f"over {v.IRR_FIRST_ORDER[0]:g}-{v.IRR_FIRST_ORDER[1]:g} fp: Kr_irr {100 * arriving:.1f} % weighted by the "
          f"spectrum arriving at the paddle in {a.irregular}'s absorption window "
          f"({w['absorption'][0]:g}-{w['absorption'][1]:g} s, {band.sum()} frequencies), "
          f"{100 * target:.1f} % by the target's spectrum")
    return 0


if __name__ == "__main__":
    sys.exit(main())
