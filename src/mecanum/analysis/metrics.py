"""Numbers from a run's log: tracking errors per axis, command deviations, effort.

Errors are world-frame (as the paper's Fig. 6): e_x, e_y in metres, e_phi in radians.
Reports (:func:`format_table`) show millimetres and degrees, labelled.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["axis_stats", "tracking_metrics", "bench_row_metrics", "metrics_from_sums", "estimate_metrics", "SUMMARY_METRIC_KEYS",
           "PAPER_BOUNDS", "format_table"]

#: The paper's reported bounds (NOTES, "Reported results"), SI units.
PAPER_BOUNDS = {
    "max_abs_ex_m": 0.011,
    "max_abs_ey_m": 0.017,
    "max_abs_ephi_rad": math.radians(0.34),
    "max_abs_dvx_mps": 0.0011,
    "max_abs_dvy_mps": 0.0009,
    "max_abs_domega_radps": 0.00054,
    "max_abs_wheel_speed_error_radps": 0.05,
    "steps": 1072,
}


def axis_stats(e: np.ndarray, dt: float) -> dict:
    """max |e|, RMS, mean and IAE (integral of |e| dt) of one error signal."""
    e = np.asarray(e, dtype=float)
    if len(e) == 0:
        return {"max_abs": 0.0, "rms": 0.0, "mean": 0.0, "iae": 0.0}
    a = np.abs(e)
    return {"max_abs": float(a.max()), "rms": float(np.sqrt(np.mean(e * e))), "mean": float(e.mean()),
            "iae": float(a.sum() * dt)}


def tracking_metrics(result, robot=None) -> dict:
    """A flat dict of metrics of a :class:`~mecanum.sim.loop.Result` (keys carry their unit).

    Always: steps, duration_s, per-axis max_abs/rms/mean/iae of ex, ey (m) and ephi (rad),
    position-error norm max/rms (m), control effort (integral of sum |w_i| dt, rad).
    With a supervised controller logging ur/un: the network-minus-reference command
    deviations (u_r - u_n; Fig. 10), the wheel-speed deviation J (u_r - u_n) (Fig. 12) by
    ``robot``'s J (default: the paper's robot), and the final training cost.
    The definitions are :func:`metrics_from_sums`'s, shared with the batch simulator.
    """

    n = len(result)
    e = np.vstack([result[c] for c in ("ex", "ey", "ephi")])  # (3, N), rows contiguous
    a = np.abs(e)
    pos = np.hypot(result["ex"], result["ey"])
    w = np.abs(np.column_stack([result[c] for c in ("w_fl", "w_fr", "w_rl", "w_rr")]))
    sums = dict(e_max=a.max(axis=1) if n else np.zeros(3), e_sq=(e * e).sum(axis=1), e_sum=e.sum(axis=1),
                e_abs=a.sum(axis=1), pos_max=pos.max() if n else 0.0, pos_sq=(pos**2).sum(), effort=w.sum(),
                wheel_max=w.max() if n else 0.0,
                pose_faults=result["pose_fault"].sum() if "pose_fault" in result else 0)
    if "un1" in result:
        du, dw = command_deviation(result, robot)
        sums.update(du_max=np.abs(du).max(axis=0), dw_max=np.abs(dw).max(),
                    cost_last=result["cost"][-1], cost_max=result["cost"].max(), guard_events=result["guard"].sum())
    m = metrics_from_sums(n, result.dt, **sums)
    if result.info.get("sensor", "truth") != "truth":
        m.update(estimate_metrics(result))
    return {k: int(v) if k in _COUNT_KEYS else float(v) for k, v in m.items()}


def bench_row_metrics(result) -> dict:
    """The bench row's tracking metrics of ``result`` (steps, rms_position_error_m, max_position_error_m,
    max_abs_ephi_rad, iae_ephi_rad, control_effort_rad), each by :func:`tracking_metrics`' expression on
    the same arrays: the same doubles (tests/test_bench_row.py), without the metrics the row does not show
    (docs/decisions.md#rollout-overhead). Also ``pos`` (N,) the position error norm and ``wheels`` (N, 4) |w|."""
    n, dt = len(result), result.dt
    pos = np.hypot(result["ex"], result["ey"])
    w = np.abs(np.column_stack([result[c] for c in ("w_fl", "w_fr", "w_rl", "w_rr")]))
    ephi = np.abs(result["ephi"])  # (tracking_metrics' row 2 of |(ex, ey, ephi)|: the same contiguous values)
    cnt = np.maximum(n, 1)
    return {"steps": n, "rms_position_error_m": float(np.sqrt((pos**2).sum() / cnt)),
            "max_position_error_m": float(pos.max() if n else 0.0),
            "max_abs_ephi_rad": float(ephi.max() if n else 0.0), "iae_ephi_rad": float(ephi.sum() * dt),
            "control_effort_rad": float(w.sum() * dt), "pos": pos, "wheels": w}


def estimate_metrics(result) -> dict:
    """How far what the controller saw (``x_meas, y_meas, phi_meas``) was from the true pose, per logged step.

    ``max_estimate_error_m`` / ``rms_estimate_error_m``: position error norm (m);
    ``max_estimate_error_rad``: |heading error| (rad, wrapped); ``final_drift_m`` /
    ``final_drift_rad``: both at the last logged step. Added to :func:`tracking_metrics` for a
    sensor other than ``truth`` only (docs/decisions.md#sensing-metrics).
    """
    if len(result) == 0:
        return {k: 0.0 for k in ("max_estimate_error_m", "rms_estimate_error_m", "max_estimate_error_rad",
                                 "final_drift_m", "final_drift_rad")}
    pos = np.hypot(result["x_meas"] - result["x"], result["y_meas"] - result["y"])
    d = result["phi_meas"] - result["phi"]
    ang = np.abs(np.arctan2(np.sin(d), np.cos(d)))
    return {"max_estimate_error_m": float(pos.max()), "rms_estimate_error_m": float(np.sqrt(np.mean(pos * pos))),
            "max_estimate_error_rad": float(ang.max()), "final_drift_m": float(pos[-1]),
            "final_drift_rad": float(ang[-1])}


def command_deviation(result, robot=None) -> tuple[np.ndarray, np.ndarray]:
    """Reference minus network command: u_r - u_n (N, 3) (Fig. 10) and its wheel speeds J (u_r - u_n) (N, 4)
    in rad/s (Fig. 12), by ``robot``'s J (default: the paper's robot)."""
    from mecanum.model.robot import Robot

    du = np.column_stack([result[f"ur{i}"] - result[f"un{i}"] for i in (1, 2, 3)])
    return du, du @ (robot or Robot()).jacobian().T


#: Metrics that count (steps, events): ints in :func:`tracking_metrics`'s dict.
_COUNT_KEYS = ("steps", "guard_events", "pose_faults")
_AXES = (("ex", "m"), ("ey", "m"), ("ephi", "rad"))

#: Every key :func:`metrics_from_sums` returns (with a supervised network's ``du_max``...), in a
#: fixed order: the columns of a sweep's results.csv (tests check the two agree).
SUMMARY_METRIC_KEYS = (
    "steps", "duration_s",
    *[f"{s}_{ax}_{u}" for ax, u in _AXES for s in ("max_abs", "rms", "mean", "iae")],
    "max_position_error_m", "rms_position_error_m", "control_effort_rad", "max_abs_wheel_speed_radps",
    "max_abs_dvx_mps", "max_abs_dvy_mps", "max_abs_domega_radps", "max_abs_wheel_speed_error_radps",
    "final_cost", "max_cost", "guard_events", "pose_faults",
)


def metrics_from_sums(steps, dt, e_max, e_sq, e_sum, e_abs, pos_max, pos_sq, effort, wheel_max, pose_faults,
                      du_max=None, dw_max=None, cost_last=None, cost_max=None, guard_events=None) -> dict:
    """The summary metrics (keys and definitions of :func:`tracking_metrics`) from per-step accumulations.

    Each argument is a number, or an array with one entry per rollout (then every metric is
    such an array; the batch simulator accumulates these step by step). ``steps``: control
    steps N; ``dt``: control period (s); ``e_max``, ``e_sq``, ``e_sum``, ``e_abs``: 3 entries
    (ex, ey in m, ephi in rad) of max |e|, sum e^2, sum e, sum |e| over the steps; ``pos_max``,
    ``pos_sq``: max and sum of squares of the position-error norm (m); ``effort``: sum of
    sum_i |w_i| (rad/s); ``wheel_max``: max |w_i| (rad/s); ``pose_faults``: held steps. With a
    supervised network also: ``du_max`` (3 entries: max |u_r - u_n| per component, m/s, m/s,
    rad/s), ``dw_max`` (max |J (u_r - u_n)|, rad/s), ``cost_last``, ``cost_max``, ``guard_events``.
    """
    cnt = np.maximum(steps, 1)  # an empty run has zero sums and zero metrics
    m: dict = {"steps": steps, "duration_s": steps * dt}
    for j, (ax, unit) in enumerate(_AXES):
        m[f"max_abs_{ax}_{unit}"] = e_max[j]
        m[f"rms_{ax}_{unit}"] = np.sqrt(e_sq[j] / cnt)
        m[f"mean_{ax}_{unit}"] = e_sum[j] / cnt
        m[f"iae_{ax}_{unit}"] = e_abs[j] * dt
    m["max_position_error_m"] = pos_max
    m["rms_position_error_m"] = np.sqrt(pos_sq / cnt)
    m["control_effort_rad"] = effort * dt
    m["max_abs_wheel_speed_radps"] = wheel_max
    m["pose_faults"] = pose_faults
    if du_max is not None:
        m["max_abs_dvx_mps"] = du_max[0]
        m["max_abs_dvy_mps"] = du_max[1]
        m["max_abs_domega_radps"] = du_max[2]
        m["max_abs_wheel_speed_error_radps"] = dw_max
        m["final_cost"] = cost_last
        m["max_cost"] = cost_max
        m["guard_events"] = guard_events
    return m


def format_table(rows: list[tuple[str, dict]], bounds: dict | None = None) -> str:
    """A plain-text table of runs (name, metrics) in mm and degrees, with the paper's bounds."""
    head = f"{'run':<34} {'max|ex| mm':>10} {'max|ey| mm':>10} {'max|ephi| deg':>13} {'rms pos mm':>10} {'steps':>6}"
    lines = [head, "-" * len(head)]
    for name, m in rows:
        lines.append(f"{name:<34} {1e3 * m['max_abs_ex_m']:>10.2f} {1e3 * m['max_abs_ey_m']:>10.2f} "
                     f"{math.degrees(m['max_abs_ephi_rad']):>13.3f} {1e3 * m['rms_position_error_m']:>10.2f} "
                     f"{m['steps']:>6d}")
    if bounds:
        lines.append(f"{'paper bound (Ly et al. 2023)':<34} {1e3 * bounds['max_abs_ex_m']:>10.2f} "
                     f"{1e3 * bounds['max_abs_ey_m']:>10.2f} {math.degrees(bounds['max_abs_ephi_rad']):>13.3f} "
                     f"{'-':>10} {bounds['steps']:>6d}")
    return "\n".join(lines)
