"""The wall-force record's step statistics: per-wave peaks and means that do not depend on
the probe interval."""
from __future__ import annotations

import numpy as np
from conftest import CASES


def _run(tmp_path, interval: float):
    from pysph_driver.api import read_results
    from pysph_driver.case import load_case
    from pysph_driver.runner import Run
    case = load_case(CASES / "breakwater.toml", ["particles.dp=0.04", "time.t_end=0.6",
                                                  f"time.probe_interval={interval}", "time.snapshot_interval=0.6"])
    out = tmp_path / f"p{interval:g}"
    run = Run(case, out_dir=out, threads=1)
    assert run.run().status == "completed"
    run.writer.h5.close()
    return read_results(out).force


def test_force_peaks_and_means_do_not_depend_on_the_probe_interval(tmp_path):
    """Sampled every 0.01 s and every 0.02 s, the same run gives the same largest force of
    each 0.02 s (exactly: the same steps) and the same mean force over it (the time means of
    two 0.01 s intervals, weighted by their lengths); the instantaneous samples miss peaks."""
    fine, coarse = _run(tmp_path, 0.01), _run(tmp_path, 0.02)
    tf, tc = fine.time, coarse.time
    assert fine.fx_max is not None and fine.fx_mean is not None
    # every coarse sample is also a fine one (the same step lands on both)
    idx = np.searchsorted(tf, tc)
    assert np.array_equal(tf[idx], tc)
    for k in range(1, tc.size):
        a, b = idx[k - 1] + 1, idx[k] + 1            # the fine samples inside the coarse interval
        assert fine.fx_max[0, a:b].max() == coarse.fx_max[0, k]
        span = np.diff(tf[idx[k - 1]:b])
        mean = np.sum(fine.fx_mean[0, a:b] * span) / span.sum()
        assert abs(mean - coarse.fx_mean[0, k]) <= 1e-9 * max(1.0, abs(mean))
        # each statistic is bounded by the instantaneous samples it summarises
        assert coarse.fx_max[0, k] >= coarse.fx[0, k] - 1e-12
    # the record resolves something: the step maxima exceed the sampled force somewhere
    assert np.any(coarse.fx_max[0, 1:] > coarse.fx[0, 1:] + 1e-6)
