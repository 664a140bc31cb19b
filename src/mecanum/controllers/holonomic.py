"""World-frame holonomic feedback, as FRC/FTC robot libraries ship it.

The shape of WPILib's ``HolonomicDriveController`` (and PathPlanner's
``PPHolonomicDriveController``): three independent PID controllers on the world-frame
errors x_d - x, y_d - y and wrap(phi_d - phi), each added to the reference's velocity
feed-forward, and the resulting field-relative velocity rotated into the robot frame
(``ChassisSpeeds.fromFieldRelativeSpeeds``):

    v_xW = vx_d cos(phi_d) - vy_d sin(phi_d) + PID_x(e_x)
    v_yW = vx_d sin(phi_d) + vy_d cos(phi_d) + PID_y(e_y)      (the body twist rotated into the world)
    Omega = Omega_d + PID_phi(e_phi)
    [v_x, v_y] = R(phi)^T [v_xW, v_yW]

Each PID is WPILib's discrete one: integral += e dt (clamped to +-integral_limit),
derivative = (e - e_prev) / dt (zero on the first step), the heading error wrapped
(``enableContinuousInput(-pi, pi)``). WPILib profiles its heading setpoint; here the
trajectory already gives phi_d and Omega_d, so Omega_d is the heading feed-forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

from mecanum.fields import check_field, spec
from mecanum.model.geometry import wrap_angle_scalar

__all__ = ["HolonomicController"]


@dataclass(frozen=True)
class HolonomicConfig:
    """``[holonomic]``: world-frame PID on x, y, heading plus velocity feed-forward (WPILib style)."""

    kp_xy: float = spec(3.0, "float", "1/s", "Proportional gain of the x and y controllers.", lo=0, hi=1000)
    ki_xy: float = spec(0.0, "float", "1/s^2", "Integral gain of the x and y controllers.", lo=0, hi=1000)
    kd_xy: float = spec(0.0, "float", "-", "Derivative gain of the x and y controllers.", lo=0, hi=100)
    kp_heading: float = spec(3.0, "float", "1/s", "Proportional gain of the heading controller.", lo=0, hi=1000)
    ki_heading: float = spec(0.0, "float", "1/s^2", "Integral gain of the heading controller.", lo=0, hi=1000)
    kd_heading: float = spec(0.0, "float", "-", "Derivative gain of the heading controller.", lo=0, hi=100)
    integral_limit: float = spec(0.1, "float", "m s or rad s", "Clamp on each integral state |int e dt|.",
                                 lo=0, hi=1e3, lo_open=True)
    feedforward: bool = spec(True, "bool", "-", "Add the reference velocity (the body twist rotated by phi_d, Omega_d).")


class HolonomicController:
    """PID on world-frame x, y and heading plus velocity feed-forward, rotated into the robot frame.

    Parameters
    ----------
    kp_xy, ki_xy, kd_xy : float
        Gains of the x and y controllers (1/s, 1/s^2, dimensionless).
    kp_heading, ki_heading, kd_heading : float
        Gains of the heading controller (1/s, 1/s^2, dimensionless).
    integral_limit : float
        Clamp on each integral state (m s for x and y, rad s for heading).
    feedforward : bool
        Add the reference velocity; without it the controller is pure feedback.
    """

    name = "holonomic"
    log_columns = ("vx_world", "vy_world")

    def __init__(self, kp_xy=3.0, ki_xy=0.0, kd_xy=0.0, kp_heading=3.0, ki_heading=0.0, kd_heading=0.0,
                 integral_limit=0.1, feedforward=True):

        kp_xy, ki_xy, kd_xy = (check_field(HolonomicConfig, f"holonomic.{n}_xy", v) for n, v in (("kp", kp_xy), ("ki", ki_xy), ("kd", kd_xy)))
        kp_heading, ki_heading, kd_heading = (check_field(HolonomicConfig, f"holonomic.{n}_heading", v) for n, v in
                                              (("kp", kp_heading), ("ki", ki_heading), ("kd", kd_heading)))
        integral_limit = check_field(HolonomicConfig, "holonomic.integral_limit", integral_limit)
        feedforward = check_field(HolonomicConfig, "holonomic.feedforward", feedforward)
        self.gxy = (float(kp_xy), float(ki_xy), float(kd_xy))
        self.gth = (float(kp_heading), float(ki_heading), float(kd_heading))
        self.ilim = float(integral_limit)
        self.ff = 1.0 if feedforward else 0.0
        self.dt = 0.1
        self._reset_state()

    def _reset_state(self):
        self.integral = (0.0, 0.0, 0.0)
        self.prev = None
        self._last = (0.0, 0.0)

    def reset(self, trajectory=None, robot=None) -> None:
        """Clear the integral and derivative states; take dt (s) from the trajectory."""
        if trajectory is not None:
            self.dt = float(trajectory.dt)
        self._reset_state()

    def command(self, k, t, pose, ref):
        """Body twist (m/s, m/s, rad/s) for the measured pose (m, m, rad) and reference sample."""
        x, y, phi = pose
        xd, yd, phd, vd, vyd, omd = ref
        ex, ey, eth = xd - x, yd - y, wrap_angle_scalar(phd - phi)
        dt, lim = self.dt, self.ilim
        i0, i1, i2 = self.integral
        i0 = max(-lim, min(lim, i0 + ex * dt))
        i1 = max(-lim, min(lim, i1 + ey * dt))
        i2 = max(-lim, min(lim, i2 + eth * dt))
        p = self.prev
        if p is None:
            d0 = d1 = d2 = 0.0
        else:
            d0, d1, d2 = (ex - p[0]) / dt, (ey - p[1]) / dt, wrap_angle_scalar(eth - p[2]) / dt
        kp, ki, kd = self.gxy
        ff, ffy = self.ff * vd, self.ff * vyd
        cd, sd = math.cos(phd), math.sin(phd)
        vxw = ff * cd - ffy * sd + kp * ex + ki * i0 + kd * d0
        vyw = ff * sd + ffy * cd + kp * ey + ki * i1 + kd * d1
        hp, hi, hd = self.gth
        om = self.ff * omd + hp * eth + hi * i2 + hd * d2
        self.integral, self.prev = (i0, i1, i2), (ex, ey, eth)
        self._last = (vxw, vyw)
        c, s = math.cos(phi), math.sin(phi)
        return c * vxw + s * vyw, -s * vxw + c * vyw, om

    def log_values(self) -> tuple:
        return self._last


def from_config(cfg):
    h = cfg.holonomic
    return HolonomicController(h.kp_xy, h.ki_xy, h.kd_xy, h.kp_heading, h.ki_heading, h.kd_heading,
                               h.integral_limit, h.feedforward)
