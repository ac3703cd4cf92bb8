"""The wave leaving the absorbing paddle at frequencies where nothing arrives to reflect.

In the regular trains against the wall (band_reflection.CUBIC_TRAINS) the paddle should send
back only its reflection of the train, at the train's frequency.  Mansard & Funke on the
20-gauge array over each train's window also finds waves leaving the paddle at the other
Fourier bins of the irregular sea's band (0.5-1.5 fp).  Part of that is the measure's own
leakage (the window holds the front or tail of a stopped train), so the same design is read
on the linear flume of tools/irregular_synthetic.py with a perfect absorber (damping delta =
0.1 per metre at fp, the 5 m flume), and the SPH excess over it is taken in quadrature.
Read as a spectral density (amplitude a on a bin of width df: S = a^2 / (2 df)), the excess
gives the leaving Hm0 it alone would put into the band of the irregular design:

    Hm0 = 4 sqrt(S * (1.5 - 0.5) fp)

set beside the leaving Hm0 measured in the whole-repeat-period runs (results.json).

    python tools/leaving_floor.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import validate as v  # noqa: E402
from band_reflection import CUBIC_TRAINS  # noqa: E402

BAND = (v.IRR_FIRST_ORDER[0] / v.IRR_TP, v.IRR_FIRST_ORDER[1] / v.IRR_TP)


def _other_bins(sep, period: float, window) -> float:
    """Mean spectral density (m^2/Hz) leaving the paddle at the band's bins other than the train's."""
    df = 1.0 / (window[1] - window[0])
    f = sep.freq
    others = (f >= BAND[0]) & (f <= BAND[1]) & (np.abs(f - 1.0 / period) > 0.5 * df)
    return float(np.mean(np.abs(sep.Z_I[others]) ** 2 / (2 * df)))


def floor_density(run_dir: Path, period: float, window, delta: float = 0.1) -> tuple[float, float]:
    """(SPH, linear flume with a perfect absorber): the density leaving at the other bins."""
    import irregular_synthetic as syn

    from pysph_driver import waves
    from pysph_driver.analysis import mansard_funke
    from pysph_driver.paddle import StoppedWave
    sep, *_ = v._separation(run_dir, window, v.IRR_ARRAY)
    x = np.asarray(v.IRR_ARRAY)
    target = StoppedWave(waves.RegularWave(height=0.02, period=period, depth=v.D, ramp_duration=1.0), 8.0, 1.0)
    _, eta = syn.synthetic_records(x, 0.0, delta, target=target, length=5.0)
    i0, n = int(round(window[0] / syn.DT)), int(round((window[1] - window[0]) / syn.DT))
    lin = mansard_funke(eta[:, i0:i0 + n], x, syn.DT, v.D, band=(0.5 / v.IRR_TP, 3.0 / v.IRR_TP))
    return _other_bins(sep, period, window), _other_bins(lin, period, window)


def gauge_against_array(run_dir: Path) -> dict:
    """Over the whole-repeat-period windows, 0.5-1.5 fp, as Hm0 (m): the wave arriving at the
    array, the absorbing paddle's own gauge (`eta_measured`) and its difference from the array's
    two separated waves carried back to the paddle's mean position (linear dispersion; the
    paddle's evanescent modes and the SPH surface at the wall are in that difference)."""
    from pysph_driver import waves
    from pysph_driver.analysis import _amplitude_spectra, mansard_funke
    from pysph_driver.output import RunFile
    t, xa, ea = v._gauge_records(run_dir, v.IRR_ARRAY)
    with RunFile(run_dir) as rf:
        p = rf.series("paddle")
    sums = np.zeros(3)
    n = int(round(v.IRR_SHORT["repeat"] / 0.01))
    for t0 in v.IRR_SHORT["starts"]:
        tu = t0 + 0.01 * np.arange(n)
        sep = mansard_funke(np.vstack([np.interp(tu, t, e) for e in ea]), xa, 0.01, v.D, band=BAND)
        k = np.asarray(waves.wavenumber(1.0 / sep.freq, v.D)).reshape(-1)
        freq, Z, _ = _amplitude_spectra(np.interp(tu, p["time"], p["eta_measured"])[None, :], 0.01)
        gauge = Z[0, [int(np.argmin(np.abs(freq - f))) for f in sep.freq]]
        d = float(np.mean(np.interp(tu, p["time"], p["x"]))) - xa[0]
        field = sep.Z_I * np.exp(-1j * k * d) + sep.Z_R * np.exp(1j * k * d)
        sums += [np.sum(np.abs(sep.Z_R) ** 2), np.sum(np.abs(gauge) ** 2), np.sum(np.abs(gauge - field) ** 2)]
    arriving, gauge, difference = 4 * np.sqrt(sums / len(v.IRR_SHORT["starts"]) / 2)
    return {"arriving": arriving, "gauge": gauge, "difference": difference}


def _hm0(s: float) -> float:
    return 4 * float(np.sqrt(max(s, 0.0) * (BAND[1] - BAND[0])))


def main() -> int:
    excess = []
    for name, period, window in CUBIC_TRAINS:
        s_sph, s_lin = floor_density(v.RUNS / name, period, window)
        excess.append(s_sph - s_lin)
        print(f"T = {period:g} s, {window[0]:g}-{window[1]:g} s, leaving at the band's other bins as Hm0 over the "
              f"band: SPH {1e3 * _hm0(s_sph):.2f} mm, linear flume's perfect absorber {1e3 * _hm0(s_lin):.2f} mm, "
              f"excess {1e3 * _hm0(s_sph - s_lin):.2f} mm")
    hm0_floor = _hm0(float(np.mean(excess)))
    print(f"mean excess: leaving Hm0 over {v.IRR_FIRST_ORDER[0]:g}-{v.IRR_FIRST_ORDER[1]:g} fp {1e3 * hm0_floor:.2f} mm, "
          f"whatever arrives; alone it is under 10 % of an arriving Hm0 above {1e4 * hm0_floor:.1f} mm")
    results = json.loads((v.DOCS / "validation" / "results.json").read_text())
    for key, r in results.items():
        if key.startswith("irregular_repeats_"):
            print(f"{key}: Hs {r['hs']:g} m, arriving {1e3 * r['Hm0_towards_paddle']:.2f} mm, leaving "
                  f"{1e3 * r['Hm0_from_paddle']:.2f} mm (floor {1e3 * hm0_floor:.2f}); ratio {100 * r['ratio']:.1f} %, "
                  f"the floor alone {100 * hm0_floor / r['Hm0_towards_paddle']:.1f} %")
            run = v.RUNS / v._irr_short_name(r["dp"], r["absorber"], r["kernel"], r["hs"], bool(r.get("calibrated")))
            if v._complete(run):
                g = gauge_against_array(run)
                print(f"  the absorber's gauge: {1e3 * g['gauge']:.2f} mm; minus the array's field at the paddle: "
                      f"{1e3 * g['difference']:.2f} mm ({100 * g['difference'] / g['arriving']:.0f} % of the arriving)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
