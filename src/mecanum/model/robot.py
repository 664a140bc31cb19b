"""The mecanum robot: Jacobian, inverse and forward kinematics, wheel-speed saturation.

Wheel arrays are always ordered (front_left, front_right, rear_left, rear_right), see
:data:`WHEEL_ORDER`. Rollers in the common "X" layout seen from above (the layout ROS 2's
mecanum_drive_controller assumes): driving sideways to the left turns front_left and
rear_right backwards.

The paper (eq. 1) numbers its wheels 1..4 without a picture; its J rows correspond, in this
layout, to (rear_left, rear_right, front_right, front_left) (NOTES item 2). The mapping is
:data:`PAPER_WHEEL_ORDER`: ``ours[:, PAPER_TO_OURS] == paper`` row-wise, i.e. row i of the
paper's J equals row ``PAPER_TO_OURS[i]`` of :meth:`Robot.jacobian`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from mecanum.fields import spec

__all__ = ["RobotConfig", "Robot", "saturate_wheels", "WHEEL_ORDER", "PAPER_WHEEL_ORDER", "PAPER_TO_OURS", "paper_jacobian"]


#: The paper's robot's wheel-acceleration limit (rad/s^2): measured under the MuJoCo model's torque
#: limit with the chassis shared over four wheels (docs/physics.md#wheel-acceleration).
MAX_WHEEL_ACCEL = 100.0


def saturate_wheels(fl: float, fr: float, rl: float, rr: float, m: float) -> tuple[float, float, float, float]:
    """The four wheel speeds scaled together so that none exceeds ``m`` (rad/s) in magnitude (unchanged
    when none does): the saturation of :meth:`Robot.wheel_speeds_scalar`."""
    peak = max(abs(fl), abs(fr), abs(rl), abs(rr))
    if peak > m:
        k = m / peak
        return fl * k, fr * k, rl * k, rr * k
    return fl, fr, rl, rr


@dataclass(frozen=True)
class RobotConfig:
    """``[robot]``: geometry and limits (the paper's robot by default)."""

    # physically sensible ranges (decisions#physical-ranges): a 1 mm wheel, a 1 cm chassis, 0.01 rad/s
    wheel_radius: float = spec(0.030, "float", "m", "Wheel radius r.", lo=1e-3, hi=1)
    wheelbase: float = spec(0.316, "float", "m", "Distance L between the front and rear axles.", lo=1e-2, hi=10)
    track: float = spec(0.270, "float", "m", "Distance d between the left and right wheels.", lo=1e-2, hi=10)
    max_wheel_speed: float | None = spec(None, "float", "rad/s",
                                         "Largest wheel speed magnitude; all four wheels are scaled together "
                                         "to respect it. Unset: unlimited.", lo=1e-2, hi=1e4, optional=True)
    max_wheel_accel: float | None = spec(MAX_WHEEL_ACCEL, "float", "rad/s^2",
                                         "Largest wheel acceleration magnitude the `time_optimal` timing profile "
                                         "plans for (default: what the MuJoCo model's motors give the paper's "
                                         "robot, docs/physics.md). Unset: unlimited.", lo=0, hi=1e6, lo_open=True,
                                         optional=True)

WHEEL_ORDER = ("front_left", "front_right", "rear_left", "rear_right")
#: The wheel the paper's row i (wheel i+1) is, in our names.
PAPER_WHEEL_ORDER = ("rear_left", "rear_right", "front_right", "front_left")
#: Row i of the paper's J is row PAPER_TO_OURS[i] of ours.
PAPER_TO_OURS = tuple(WHEEL_ORDER.index(name) for name in PAPER_WHEEL_ORDER)


def paper_jacobian(r: float = 0.030, L: float = 0.316, d: float = 0.270) -> np.ndarray:
    """The paper's J of eq. 1 in its own wheel numbering (4x3, rad/m and rad)."""
    lr = (L + d) / 2.0 / r
    return np.array([
        [1 / r, 1 / r, -lr],
        [1 / r, -1 / r, lr],
        [1 / r, 1 / r, lr],
        [1 / r, -1 / r, -lr],
    ])


@dataclass(frozen=True)
class Robot:
    """Geometry of a four-mecanum-wheel robot.

    Parameters
    ----------
    wheel_radius : float
        Wheel radius r in metres (paper: 0.030).
    wheelbase : float
        Distance L between front and rear axles in metres (paper: 0.316).
    track : float
        Distance d between left and right wheels in metres (paper: 0.270).
    max_wheel_speed : float or None
        Largest wheel speed magnitude in rad/s; None means unlimited.
    max_wheel_accel : float or None
        Largest wheel acceleration magnitude in rad/s^2 (the ``time_optimal`` profile's); None: unlimited.
    """

    wheel_radius: float = 0.030
    wheelbase: float = 0.316
    track: float = 0.270
    max_wheel_speed: float | None = None
    max_wheel_accel: float | None = None

    def __post_init__(self):
        from mecanum.fields import check_field

        for name in ("wheel_radius", "wheelbase", "track", "max_wheel_speed", "max_wheel_accel"):  # the ranges, from Python too
            object.__setattr__(self, name, check_field(RobotConfig, f"robot.{name}", getattr(self, name)))

    @functools.cached_property
    def lever(self) -> float:
        """The rotation lever arm l = (L + d) / 2 in metres. (Computed once: a Robot is frozen, and the plant
        and the inverse kinematics read it every step; docs/decisions.md#general-step-loop.)"""
        return 0.5 * (self.wheelbase + self.track)

    def jacobian(self) -> np.ndarray:
        """J (4x3) mapping a body twist [v_x, v_y, omega] to wheel speeds (rad/s), our wheel order."""
        r, l = self.wheel_radius, self.lever
        return np.array([
            [1.0, -1.0, -l],  # front_left
            [1.0, 1.0, l],    # front_right
            [1.0, 1.0, -l],   # rear_left
            [1.0, -1.0, l],   # rear_right
        ]) / r

    def jacobian_pinv(self) -> np.ndarray:
        """J+ = (J^T J)^-1 J^T (3x4), mapping wheel speeds to the least-squares body twist."""
        r, l = self.wheel_radius, self.lever
        return (r / 4.0) * np.array([
            [1.0, 1.0, 1.0, 1.0],
            [-1.0, 1.0, 1.0, -1.0],
            [-1.0 / l, 1.0 / l, -1.0 / l, 1.0 / l],
        ])

    def wheel_speeds(self, twist) -> np.ndarray:
        """Inverse kinematics: body twists ``(..., 3)`` (m/s, m/s, rad/s) -> wheel speeds ``(..., 4)`` rad/s."""
        tw = np.asarray(twist, dtype=float)
        if tw.shape[-1:] != (3,):
            raise ValueError(f"twist: last axis must have length 3 [v_x, v_y, omega] (got shape {tw.shape})")
        return tw @ self.jacobian().T

    def body_twist(self, wheel_speeds) -> np.ndarray:
        """Forward kinematics (J+): wheel speeds ``(..., 4)`` rad/s -> body twists ``(..., 3)``."""
        w = np.asarray(wheel_speeds, dtype=float)
        if w.shape[-1:] != (4,):
            raise ValueError(f"wheel_speeds: last axis must have length 4 (FL, FR, RL, RR) (got shape {w.shape})")
        return w @ self.jacobian_pinv().T

    def saturate(self, wheel_speeds) -> np.ndarray:
        """Scale each set of four wheel speeds ``(..., 4)`` by one factor so none exceeds max_wheel_speed.

        Scaling all four together keeps the direction of motion (clipping each wheel alone
        would bend the path). Unchanged when max_wheel_speed is None.
        """
        w = np.asarray(wheel_speeds, dtype=float)
        if self.max_wheel_speed is None:
            return w.copy()
        peak = np.max(np.abs(w), axis=-1, keepdims=True)
        over = peak > self.max_wheel_speed
        scale = np.divide(self.max_wheel_speed, peak, out=np.ones_like(peak), where=over)
        return w * scale

    # --- scalar twins for the single-robot hot loop -------------------------------------
    def wheel_speeds_scalar(self, vx: float, vy: float, om: float) -> tuple[float, float, float, float]:
        """Scalar IK with saturation applied: returns (w_fl, w_fr, w_rl, w_rr) in rad/s."""
        inv_r = 1.0 / self.wheel_radius
        lo = self.lever * om
        fl = (vx - vy - lo) * inv_r
        fr = (vx + vy + lo) * inv_r
        rl = (vx + vy - lo) * inv_r
        rr = (vx - vy + lo) * inv_r
        m = self.max_wheel_speed
        return (fl, fr, rl, rr) if m is None else saturate_wheels(fl, fr, rl, rr, m)

    def wheel_speeds_rows(self, vx, vy, om, out=None):
        """:meth:`wheel_speeds_scalar` for B twists given as rows (B,) (a (3, B) twist), element by
        element the same operations: returns (wheel speeds (4, B) FL, FR, RL, RR, saturated;
        their magnitudes (4, B); the peak magnitude of each rollout (B,)). ``out``: a (4, B)
        array to write the wheel speeds into."""
        W = np.empty((4,) + np.shape(vx)) if out is None else out
        inv_r = 1.0 / self.wheel_radius
        lo = self.lever * om
        vmv = vx - vy
        vpv = vx + vy
        np.multiply(vmv - lo, inv_r, out=W[0])
        np.multiply(vpv + lo, inv_r, out=W[1])
        np.multiply(vpv - lo, inv_r, out=W[2])
        np.multiply(vmv + lo, inv_r, out=W[3])
        aw = np.abs(W)
        peak = np.max(aw, axis=0)
        m = self.max_wheel_speed
        if m is not None:
            over = peak > m
            if over.any():
                W *= np.where(over, m / np.where(over, peak, 1.0), 1.0)
                np.abs(W, out=aw)
                peak = np.max(aw, axis=0)
        return W, aw, peak

    def body_twist_scalar(self, fl: float, fr: float, rl: float, rr: float) -> tuple[float, float, float]:
        """Scalar FK (J+): wheel speeds rad/s -> (v_x, v_y, omega)."""
        q = 0.25 * self.wheel_radius
        return (q * (fl + fr + rl + rr), q * (-fl + fr + rl - rr), q * (-fl + fr - rl + rr) / self.lever)
