"""Standing waves in a closed tank: the SPH flume's wave frequency against linear theory.

    python tools/standing_wave.py --dp 0.01 --mode 1 2 --kernel quadratic cubic [--period 1.0]
        [--depth 0.266] [--amplitude 0.01] [--duration 4] [--threads 1] [--set KEY=VALUE ...]

The tank is `mode` half wavelengths of the linear wave of `period` long, so its mode has
k = mode pi / L and linear theory's frequency omega^2 = g k tanh(k d) is exactly 1/period.
The water starts level with the mode's linear velocity field (the standing wave
eta = a cos(kx) sin(omega t) at t = 0, when the surface is flat and the pressure
hydrostatic):

    u = a omega sin(kx) cosh(k(z + d)) / sinh(kd),  w = -a omega cos(kx) sinh(k(z + d)) / sinh(kd)

(z from the still water level).  Gauges every L/20 are projected on cos(kx), and a damped
sine a e^{-gamma t} sin(omega t + phi) fitted to that modal amplitude gives the SPH flume's
frequency and damping.  The physics is the validation flume's (quadratic kernel, laminar +
SPS, repulsive walls, c0 = 12 sqrt(gd), no density filter) unless --set says otherwise.
docs/methods.md section 2 gives the measurements; tests/test_standing_wave.py
runs the coarse version.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from pysph_driver import waves  # noqa: E402
from pysph_driver.case import apply_override, case_from_dict  # noqa: E402
from pysph_driver.geometry import FLUID  # noqa: E402
from pysph_driver.runner import Run  # noqa: E402


def tank_case(dp: float, mode: int, period: float = 1.0, depth: float = 0.266,
              duration: float = 4.0, kernel: str = "quadratic", overrides=()):
    """The closed tank whose `mode`-th standing mode has linear period `period`."""
    k = float(waves.wavenumber(period, depth))
    length = mode * math.pi / k
    gauges = np.linspace(0.05 * length, 0.95 * length, 19)
    data = {
        "name": "standing_wave",
        "flume": {"bed": [[0.0, 0.0], [length, 0.0]], "height": 2.0 * depth},
        "water": {"still_water_depth": depth},
        "particles": {"dp": dp},
        "physics": {"kernel": kernel, "viscosity": "laminar_sps", "boundary": "repulsive",
                    "sound_speed_coefficient": 12.0, "density_filter": "none"},
        "time": {"t_end": duration, "probe_interval": 0.01, "snapshot_interval": 10.0 * duration},
        "paddle": {"type": "none"},
        "probes": {"gauges": [round(float(x), 5) for x in gauges]},
    }
    for item in overrides:
        apply_override(data, item)
    return case_from_dict(data, "standing_wave"), k, gauges


def start_standing_wave(run: Run, k: float, depth: float, amplitude: float, omega: float) -> None:
    """Give the fluid the linear velocity field of eta = a cos(kx) sin(omega t) at t = 0."""
    e = run.engine
    fluid = e.kind == FLUID
    x = np.asarray(e.x)[fluid]
    zb = np.asarray(e.z)[fluid]          # height above the bed (z + d)
    s = amplitude * omega / math.sinh(k * depth)
    e.u[fluid] = s * np.sin(k * x) * np.cosh(k * zb)
    e.w[fluid] = -s * np.cos(k * x) * np.sinh(k * zb)


def modal_amplitude(eta: np.ndarray, x: np.ndarray, k: float) -> np.ndarray:
    """Least-squares amplitude of cos(kx) in each row of eta[time, gauge]."""
    c = np.cos(k * x)
    return eta @ c / (c @ c)


def fit_damped_sine(t: np.ndarray, a: np.ndarray, omega0: float) -> dict:
    """a(t) ~ A e^{-gamma t} sin(omega t + phi): omega and gamma by a grid search around
    omega0 (the amplitude and phase by linear least squares at each point), then refined."""
    def misfit(omega, gamma):
        m = np.exp(-gamma * t)[:, None] * np.stack([np.sin(omega * t), np.cos(omega * t)], 1)
        c, *_ = np.linalg.lstsq(m, a, rcond=None)
        return float(np.sum((m @ c - a) ** 2)), c

    def search(omegas, gammas):
        best = None
        for om in omegas:
            for ga in gammas:
                r, c = misfit(om, ga)
                if best is None or r < best[0]:
                    best = (r, om, ga, c)
        return best

    r, om, ga, c = search(np.linspace(0.7, 1.4, 141) * omega0, np.linspace(-0.2, 1.5, 35))
    r, om, ga, c = search(np.linspace(om - 0.01 * omega0, om + 0.01 * omega0, 81),
                          np.linspace(ga - 0.05, ga + 0.05, 21))
    return {"omega": om, "decay": ga, "amplitude": math.hypot(*c),
            "rms": math.sqrt(r / len(a))}


def measure(dp: float, mode: int, kernel: str = "quadratic", period: float = 1.0,
            depth: float = 0.266, amplitude: float = 0.01, duration: float = 4.0,
            threads: int = 1, overrides=()) -> dict:
    """Run the tank and return the fitted frequency against linear theory."""
    case, k, gauges = tank_case(dp, mode, period, depth, duration, kernel, overrides)
    omega_lin = math.sqrt(case.physics.g * k * math.tanh(k * depth))
    run = Run(case, threads=threads)
    start_standing_wave(run, k, depth, amplitude, omega_lin)
    res = run.run()
    if res.status != "completed":
        raise RuntimeError(f"standing wave dp={dp} mode={mode} {kernel}: {res.status} {res.message}")
    t, eta = run.probes.gauges.pending()
    fit = fit_damped_sine(t, modal_amplitude(eta, gauges, k), omega_lin)
    return {"dp": dp, "mode": mode, "kernel": kernel, "kd": k * depth,
            "particles": run.particles.n, "frequency_ratio": fit["omega"] / omega_lin, **fit}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dp", type=float, nargs="+", default=[0.01])
    ap.add_argument("--mode", type=int, nargs="+", default=[1])
    ap.add_argument("--kernel", nargs="+", default=["quadratic", "cubic"])
    ap.add_argument("--period", type=float, default=1.0)
    ap.add_argument("--depth", type=float, default=0.266)
    ap.add_argument("--amplitude", type=float, default=0.01)
    ap.add_argument("--duration", type=float, default=4.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    print("| kernel | dp (m) | mode | kd | particles | f_SPH / f_linear | decay (1/s) | fit rms (mm) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for kernel in a.kernel:
        for dp in a.dp:
            for mode in a.mode:
                r = measure(dp, mode, kernel, a.period, a.depth, a.amplitude, a.duration,
                            a.threads, a.set)
                print(f"| {kernel} | {dp:g} | {mode} | {r['kd']:.2f} | {r['particles']} | "
                      f"{r['frequency_ratio']:.4f} | {r['decay']:.3f} | {1e3 * r['rms']:.2f} |",
                      flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
