"""Numbers from a run's log: tracking errors per axis, command deviations, effort.

Errors are world-frame (as the paper's Fig. 6): e_x, e_y in metres, e_phi in radians.
Reports (:func:`format_table`) show millimetres and degrees, labelled.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["axis_stats", "tracking_metrics", "PAPER_BOUNDS", "format_table"]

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
    """A flat dict of metrics of a :class:`~mecanum.simulate.Result` (keys carry their unit).

    Always: steps, duration_s, per-axis max_abs/rms/mean/iae of ex, ey (m) and ephi (rad),
    position-error norm max/rms (m), control effort (integral of sum |w_i| dt, rad).
    With a supervised controller logging ur/un: the network-minus-reference command
    deviations (u_r - u_n; Fig. 10), the wheel-speed deviation J (u_r - u_n) (Fig. 12),
    and the final training cost.
    """
    from .robot import Robot

    dt = result.dt
    m: dict = {"steps": int(result.steps), "duration_s": float(result.steps * dt)}
    for ax, unit in (("ex", "m"), ("ey", "m"), ("ephi", "rad")):
        for key, val in axis_stats(result[ax], dt).items():
            m[f"{key}_{ax}_{unit}"] = val
    pos = np.hypot(result["ex"], result["ey"])
    m["max_position_error_m"] = float(pos.max()) if len(pos) else 0.0
    m["rms_position_error_m"] = float(np.sqrt(np.mean(pos**2))) if len(pos) else 0.0
    w = np.column_stack([result[c] for c in ("w_fl", "w_fr", "w_rl", "w_rr")])
    m["control_effort_rad"] = float(np.abs(w).sum() * dt)
    m["max_abs_wheel_speed_radps"] = float(np.abs(w).max()) if len(w) else 0.0
    m["pose_faults"] = int(result["pose_fault"].sum()) if "pose_fault" in result else 0
    if "un1" in result:
        du = np.column_stack([result[f"ur{i}"] - result[f"un{i}"] for i in (1, 2, 3)])
        m["max_abs_dvx_mps"] = float(np.abs(du[:, 0]).max())
        m["max_abs_dvy_mps"] = float(np.abs(du[:, 1]).max())
        m["max_abs_domega_radps"] = float(np.abs(du[:, 2]).max())
        jac = (robot or Robot()).jacobian()
        m["max_abs_wheel_speed_error_radps"] = float(np.abs(du @ jac.T).max())
        m["final_cost"] = float(result["cost"][-1])
        m["max_cost"] = float(result["cost"].max())
        m["guard_events"] = int(result["guard"].sum())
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
