"""The bench row's metrics (analysis.metrics.bench_row_metrics) are tracking_metrics' doubles, bit for bit."""

import struct

import numpy as np
import pytest

from mecanum.analysis.metrics import bench_row_metrics, tracking_metrics
from mecanum.controllers import create
from mecanum.experiments.bench import _row, _trajectory
from mecanum.sim.build import build_simulation, load_config
from mecanum.sim.loop import BASE_COLUMNS, Result

KEYS = ("rms_position_error_m", "max_position_error_m", "max_abs_ephi_rad", "iae_ephi_rad", "control_effort_rad")


def _same(result):
    m, t = tracking_metrics(result, result.robot), bench_row_metrics(result)
    assert t["steps"] == m["steps"]
    for k in KEYS:
        assert struct.pack("<d", t[k]) == struct.pack("<d", m[k]), k


@pytest.mark.parametrize("controller", ["feedforward", "reference", "nn", "nn_learn_first", "pid", "holonomic",
                                        "nn_adaptive"])
def test_row_metrics_are_tracking_metrics(controller):
    cfg = load_config()
    for path, profile in (("circle", "paper"), ("s_curve", "arc_length")):
        traj = _trajectory(cfg, path, profile)
        for scn in ("nominal", "noise", "lag_saturation", "push"):
            _same(build_simulation(cfg, traj, create(controller, cfg), scn).run(cfg.simulation.seed))


def test_row_metrics_with_a_sensor_long_run_and_odd_values():
    cfg = load_config().replace(**{"simulation.sensor": "odometry"})
    traj = _trajectory(cfg, "default", "paper")
    res = build_simulation(cfg, traj, create("reference", cfg), "wheel_mismatch").run(0)
    _same(res)
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 7, 1000, 20_001):
        data = rng.standard_normal((n, len(BASE_COLUMNS))) * rng.choice([1e-9, 1.0, 1e6], (n, len(BASE_COLUMNS)))
        if n > 5:
            data[3, BASE_COLUMNS.index("ephi")] = -0.0
        _same(Result(BASE_COLUMNS, data, (0.0, 0.0, 0.0), 0.01, {}, res.robot))
    data = np.ones((5, len(BASE_COLUMNS)))
    data[2, BASE_COLUMNS.index("ex")] = np.nan
    m = bench_row_metrics(Result(BASE_COLUMNS, data, (0.0, 0.0, 0.0), 0.01))
    assert np.isnan(m["rms_position_error_m"]) and np.isnan(m["max_position_error_m"])


def test_row_saturated_fraction_and_step_times():
    cfg = load_config()
    traj = _trajectory(cfg, "circle", "paper")
    res = build_simulation(cfg, traj, create("reference", cfg), "lag_saturation", time_controller=True).run(0)
    w = np.abs(np.column_stack([res[c] for c in ("w_fl", "w_fr", "w_rl", "w_rr")])).max(axis=1)
    limit = float(np.median(w))
    row, _, _ = _row(("reference", "circle", "paper", "lag_saturation"), res, limit)
    assert row["saturated_fraction"] == float(np.mean(w >= limit * (1 - 1e-9)))
    ns = res.info["step_ns"]
    assert (row["step_ns_median"], row["step_ns_p95"]) == (int(np.median(ns)), int(np.percentile(ns, 95)))
